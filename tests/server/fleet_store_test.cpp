// The fleet stores on their own (pace/server/fleet_store.h): one contract run against the SQLite store and
// the Redis store — round trips, the revision rule (a write older than the stored one changes nothing),
// active notes in issue order after reopening, the audit log's order — then what is particular to each:
// upgrading an old SQLite database, a path that cannot be opened; Redis killed (SIGKILL) and restarted on
// its append-only file, Redis down, key prefixes, messages between replicas. Each test has its own temporary
// directory and its own redis-server on a free loopback port; no pace-server, no model.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "../support/redis_server.h"
#include "pace/server/config.h"
#include "pace/server/redis_fleet_store.h"
#include "pace/server/sqlite_fleet_store.h"

namespace pace::server {
namespace {

struct TempDir {
  std::filesystem::path path = std::filesystem::temp_directory_path() /
                               ("fleet-store-test-" + std::to_string(::getpid()) + "-" +
                                std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  TempDir() { std::filesystem::create_directories(path); }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string db() const { return (path / "fleet.db").string(); }
};

TrackedNote Note(const std::string& id, NoteState state, uint64_t revision, int64_t issued = 0) {
  TrackedNote n;
  n.instruction_id = id;
  n.robot_id = "r1";
  n.issued_by = "supervisor";
  Instruction in;
  in.direction = Direction::kLeft;
  in.severity = 2;
  in.distance_m = 7.0;
  in.distance = DistanceBin::kMedium;
  n.instructions = {in};
  n.issued_unix_ns = issued;
  n.expires_unix_ns = issued + 1000;
  n.state = state;
  n.revision = revision;
  return n;
}

enum class StoreKind { kSqlite, kRedis };

class FleetStoreContractTest : public ::testing::TestWithParam<StoreKind> {
 protected:
  void SetUp() override {
    if (GetParam() == StoreKind::kRedis) {
      redis_ = std::make_unique<testing::RedisServer>(PACE_REDIS_SERVER, dir_.path.string());
      const std::string why = redis_->Start();
      ASSERT_EQ(why, "") << why;
    }
  }
  // A new handle on the same data: another SQLite connection to the file, another Redis connection.
  StatusOr<std::unique_ptr<FleetStore>> Open() {
    if (GetParam() == StoreKind::kSqlite) return OpenSqliteFleetStore(dir_.db());
    RedisStoreConfig c;
    c.address = redis_->address();
    return OpenRedisFleetStore(c);
  }
  TempDir dir_;
  std::unique_ptr<testing::RedisServer> redis_;
};

INSTANTIATE_TEST_SUITE_P(Stores, FleetStoreContractTest,
                         ::testing::Values(StoreKind::kSqlite, StoreKind::kRedis),
                         [](const ::testing::TestParamInfo<StoreKind>& i) {
                           return i.param == StoreKind::kSqlite ? std::string("Sqlite")
                                                                : std::string("Redis");
                         });

TEST_P(FleetStoreContractTest, NotesRoundTripAndAnOlderRevisionNeverOverwritesANewerOne) {
  auto store = Open();
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  TrackedNote acked = Note("n1", NoteState::kAcknowledged, 3);
  acked.travelled_m = 2.5;
  ASSERT_TRUE((*store)->SaveNote(acked).ok());
  // The DELIVERED write (revision 2) arrives late, from another thread: it must not undo the ack.
  ASSERT_TRUE((*store)->SaveNote(Note("n1", NoteState::kDelivered, 2)).ok());
  StatusOr<std::optional<TrackedNote>> got = (*store)->LoadNote("n1", "r1");
  ASSERT_TRUE(got.ok());
  ASSERT_TRUE(got->has_value());
  EXPECT_EQ((*got)->state, NoteState::kAcknowledged);
  EXPECT_EQ((*got)->revision, 3u);
  EXPECT_DOUBLE_EQ((*got)->travelled_m, 2.5);
  EXPECT_FALSE((*got)->odometry_mark_m.has_value()) << "no mark stored: none read back";
  ASSERT_EQ((*got)->instructions.size(), 1u);
  EXPECT_EQ((*got)->instructions[0].severity, 2);
  EXPECT_DOUBLE_EQ(*(*got)->instructions[0].distance_m, 7.0);
  // The same revision again replaces (a repeated write is harmless); a newer one wins.
  TrackedNote retired = Note("n1", NoteState::kRetired, 4);
  retired.odometry_mark_m = 1234.5;
  ASSERT_TRUE((*store)->SaveNote(retired).ok());
  EXPECT_EQ((*(*store)->LoadNote("n1", "r1"))->state, NoteState::kRetired);
  EXPECT_EQ((*(*store)->LoadNote("n1", "r1"))->odometry_mark_m, 1234.5) << "the mark travels with the note";
  EXPECT_FALSE((*(*store)->LoadNote("n1", "r2")).has_value());  // per robot
}

TEST_P(FleetStoreContractTest, ActiveNotesComeBackInIssueOrderAfterReopening) {
  {
    auto store = Open();
    ASSERT_TRUE(store.ok());
    ASSERT_TRUE((*store)->SaveNote(Note("late", NoteState::kDelivered, 1, /*issued=*/200)).ok());
    ASSERT_TRUE((*store)->SaveNote(Note("early", NoteState::kAccepted, 1, /*issued=*/100)).ok());
    ASSERT_TRUE((*store)->SaveNote(Note("gone", NoteState::kExpired, 2, /*issued=*/50)).ok());
    ASSERT_TRUE((*store)->SaveEstop("r1", {true, "fire", 1}).ok());
    ASSERT_TRUE((*store)->SaveEstop("r1", {false, "", 2}).ok());
    ASSERT_TRUE((*store)->SaveEstop("r1", {true, "stale", 1}).ok());  // older than the clear: ignored
    ASSERT_TRUE(
        (*store)->Audit({1, "supervisor", "send", "early", "r1", "DELIVERY_STATE_ACCEPTED", "x"}).ok());
    ASSERT_TRUE(
        (*store)->Audit({2, "server", "deliver", "early", "r1", "DELIVERY_STATE_DELIVERED", ""}).ok());
    // Retiring "late" takes it out of the active ones.
    ASSERT_TRUE((*store)->SaveNote(Note("late", NoteState::kRetired, 2, /*issued=*/200)).ok());
    ASSERT_TRUE((*store)->SaveNote(Note("later", NoteState::kAcknowledged, 3, /*issued=*/300)).ok());
  }
  auto store = Open();
  ASSERT_TRUE(store.ok());
  StatusOr<std::vector<TrackedNote>> active = (*store)->LoadActiveNotes();
  ASSERT_TRUE(active.ok());
  ASSERT_EQ(active->size(), 2u);
  EXPECT_EQ((*active)[0].instruction_id, "early");
  EXPECT_EQ((*active)[1].instruction_id, "later");
  EXPECT_EQ((*active)[1].state, NoteState::kAcknowledged);
  EXPECT_EQ((*active)[1].revision, 3u);
  auto stops = (*store)->LoadEstops();
  ASSERT_TRUE(stops.ok());
  ASSERT_EQ(stops->count("r1"), 1u);
  EXPECT_FALSE(stops->at("r1").engaged);
  EXPECT_EQ(stops->at("r1").revision, 2u);
  auto audit = (*store)->ReadAudit();
  ASSERT_TRUE(audit.ok());
  ASSERT_EQ(audit->size(), 2u);
  EXPECT_EQ((*audit)[0].action, "send");
  EXPECT_EQ((*audit)[1].action, "deliver");
  EXPECT_EQ((*audit)[0].stamp_unix_ns, 1);
  EXPECT_EQ((*audit)[0].detail, "x");
  // One robot's active notes (what a replica reads when the robot connects): "early" and "later" are r1's;
  // r2's note and the robot "r" (a prefix of r1 and r2 in the Redis key) are not.
  TrackedNote other = Note("theirs", NoteState::kAccepted, 1, /*issued=*/150);
  other.robot_id = "r2";
  ASSERT_TRUE((*store)->SaveNote(other).ok());
  StatusOr<std::vector<TrackedNote>> r1 = (*store)->LoadActiveNotesOf("r1");
  ASSERT_TRUE(r1.ok());
  ASSERT_EQ(r1->size(), 2u);
  EXPECT_EQ((*r1)[0].instruction_id, "early");
  EXPECT_EQ((*r1)[1].instruction_id, "later");
  ASSERT_EQ((*store)->LoadActiveNotesOf("r2")->size(), 1u);
  EXPECT_TRUE((*store)->LoadActiveNotesOf("r")->empty());
}

TEST(SqliteFleetStoreTest, ADatabaseFromBeforeRevisionsAndMarksIsUpgradedInPlace) {
  TempDir dir;
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(dir.db().c_str(), &db), SQLITE_OK);
  // The schema as the first release wrote it, with one latched stop.
  ASSERT_EQ(
      sqlite3_exec(db,
                   "CREATE TABLE notes (instruction_id TEXT NOT NULL, robot_id TEXT NOT NULL, issued_by "
                   "TEXT, instructions BLOB NOT NULL, issued_unix_ns INTEGER, expires_unix_ns INTEGER,"
                   " travelled_m REAL, state INTEGER, PRIMARY KEY (instruction_id, robot_id));"
                   "CREATE TABLE estop (robot_id TEXT PRIMARY KEY, engaged INTEGER, reason TEXT);"
                   "INSERT INTO estop VALUES ('r1', 1, 'old stop');",
                   nullptr, nullptr, nullptr),
      SQLITE_OK);
  sqlite3_close(db);
  auto store = OpenSqliteFleetStore(dir.db());
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  auto stops = (*store)->LoadEstops();
  ASSERT_TRUE(stops.ok());
  EXPECT_TRUE(stops->at("r1").engaged);
  EXPECT_EQ(stops->at("r1").revision, 0u);
  ASSERT_TRUE((*store)->SaveEstop("r1", {false, "", 1}).ok());
  EXPECT_FALSE((*store)->LoadEstops()->at("r1").engaged);
  ASSERT_TRUE((*store)->SaveNote(Note("n1", NoteState::kAccepted, 1)).ok());
  EXPECT_EQ((*(*store)->LoadNote("n1", "r1"))->revision, 1u);
  TrackedNote marked = Note("n2", NoteState::kAccepted, 1);
  marked.odometry_mark_m = 8.0;
  ASSERT_TRUE((*store)->SaveNote(marked).ok());
  EXPECT_EQ((*(*store)->LoadNote("n2", "r1"))->odometry_mark_m, 8.0) << "the odometry column was added";
}

TEST(SqliteFleetStoreTest, APathThatCannotBeOpenedNamesTheSetting) {
  TempDir dir;
  auto store = OpenSqliteFleetStore((dir.path / "no-such-dir" / "fleet.db").string());
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(store.status().message().find("fleet_db_path"), std::string::npos) << store.status().message();
}

// A redis-server of the test's own in a temporary directory, and a store configuration for it.
struct OwnRedis {
  TempDir dir;
  testing::RedisServer redis{PACE_REDIS_SERVER, dir.path.string()};
  std::string Start() { return redis.Start(); }
  RedisStoreConfig Config() const {
    RedisStoreConfig c;
    c.address = redis.address();
    return c;
  }
};

TEST(RedisFleetStoreTest, NothingAcknowledgedIsLostWhenRedisIsKilledAndRestarted) {
  OwnRedis own;
  ASSERT_EQ(own.Start(), "");
  testing::RedisServer& redis = own.redis;
  RedisStoreConfig c = own.Config();
  auto store = OpenRedisFleetStore(c);
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  // 50 notes, each write acknowledged before the next; then SIGKILL (appendfsync everysec: a process crash
  // keeps every acknowledged write, only a machine crash may lose the last second).
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE((*store)->SaveNote(Note("n" + std::to_string(i), NoteState::kAccepted, 1, i)).ok());
  }
  ASSERT_TRUE((*store)->SaveEstop("r1", {true, "fire", 1}).ok());
  redis.Kill();
  // While Redis is down every call fails at once, naming the address.
  Status down = (*store)->SaveNote(Note("while-down", NoteState::kAccepted, 1, 99));
  EXPECT_EQ(down.code(), StatusCode::kUnavailable);
  EXPECT_NE(down.message().find(redis.address()), std::string::npos) << down.message();
  ASSERT_EQ(redis.Start(), "");  // the same port and data directory
  // The same store object reconnects by itself.
  StatusOr<std::vector<TrackedNote>> active = (*store)->LoadActiveNotes();
  ASSERT_TRUE(active.ok()) << active.status().ToString();
  EXPECT_EQ(active->size(), 50u);
  EXPECT_TRUE((*store)->LoadEstops()->at("r1").engaged);
}

// Messages between replicas (fleet_store.h): a message published on a channel reaches the subscriber with
// the store's prefix taken off; another channel's does not. When Redis is killed and restarted the
// subscription comes back by itself, and on_subscribed runs again (twice in all), so the subscriber knows
// to read the ledger for what it missed.
TEST(RedisFleetStoreTest, SubscribersGetTheirChannelsAndResubscribeAfterARestart) {
  OwnRedis own;
  ASSERT_EQ(own.Start(), "");
  testing::RedisServer& redis = own.redis;
  RedisStoreConfig c = own.Config();
  auto sub = OpenRedisFleetStore(c);
  auto pub = OpenRedisFleetStore(c);
  ASSERT_TRUE(sub.ok() && pub.ok());
  std::mutex mu;
  std::condition_variable cv;
  std::vector<std::string> got;
  int subscribed = 0;
  ASSERT_TRUE((*sub)
                  ->Subscribe(
                      {"replica:B", "fleet"},
                      [&](const std::string& channel, const std::string& message) {
                        std::lock_guard<std::mutex> lock(mu);
                        got.push_back(channel + " " + message);
                        cv.notify_all();
                      },
                      [&] {
                        std::lock_guard<std::mutex> lock(mu);
                        ++subscribed;
                        cv.notify_all();
                      })
                  .ok());
  auto wait = [&](const std::function<bool()>& done) {
    std::unique_lock<std::mutex> lock(mu);
    return cv.wait_for(lock, std::chrono::seconds(10), done);
  };
  ASSERT_TRUE(wait([&] { return subscribed == 1; }));
  ASSERT_TRUE((*pub)->Publish("replica:A", "not for B").ok());
  ASSERT_TRUE((*pub)->Publish("replica:B", "sync\tr1").ok());
  ASSERT_TRUE((*pub)->Publish("fleet", "sync\tr2\tr3").ok());
  ASSERT_TRUE(wait([&] { return got.size() >= 2; }));
  EXPECT_EQ(got, (std::vector<std::string>{"replica:B sync\tr1", "fleet sync\tr2\tr3"}));
  redis.Kill();
  ASSERT_EQ(redis.Start(), "");
  ASSERT_TRUE(wait([&] { return subscribed == 2; })) << "no resubscription after the restart";
  ASSERT_TRUE((*pub)->Publish("fleet", "after").ok());
  ASSERT_TRUE(wait([&] { return got.size() == 3; }));
  EXPECT_EQ(got.back(), "fleet after");
  (*sub)->Unsubscribe();  // returns promptly although the subscription blocks in a read
}

// Presence (fleet_store.h): written with an expiry, cleared only by the replica that holds it, read back
// with its telemetry; robots without an entry are absent from the answer.
TEST(RedisFleetStoreTest, PresenceExpiresAndIsClearedOnlyByItsHolder) {
  OwnRedis own;
  ASSERT_EQ(own.Start(), "");
  RedisStoreConfig c = own.Config();
  auto store = OpenRedisFleetStore(c);
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  EXPECT_TRUE((*store)->shared());
  RobotPresence p{"A", 123, true, Pose2D{1.5, -2.0, 0.25}, Twist2D{0.75, -0.1}};
  ASSERT_TRUE((*store)->SavePresence({{"r1", p}}, 60000).ok());
  auto got = (*store)->LoadPresence({"r1", "r2"});
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  ASSERT_EQ(got->size(), 1u);
  const RobotPresence& q = got->at("r1");
  EXPECT_EQ(q.replica, "A");
  EXPECT_EQ(q.last_seen_unix_ns, 123);
  EXPECT_TRUE(q.observed);
  EXPECT_EQ(q.pose.x, 1.5);  // %.17g round-trips a double exactly
  EXPECT_EQ(q.pose.y, -2.0);
  EXPECT_EQ(q.pose.theta, 0.25);
  EXPECT_EQ(q.velocity.v, 0.75);
  EXPECT_EQ(q.velocity.omega, -0.1);
  // Another replica's clear leaves it; the holder's removes it.
  ASSERT_TRUE((*store)->ClearPresence("r1", "B").ok());
  EXPECT_EQ((*store)->LoadPresence({"r1"})->size(), 1u);
  ASSERT_TRUE((*store)->ClearPresence("r1", "A").ok());
  EXPECT_TRUE((*store)->LoadPresence({"r1"})->empty());
  // Not written again: gone after its expiry (200 ms; Redis expires keys on access).
  ASSERT_TRUE((*store)->SavePresence({{"r2", p}}, 200).ok());
  EXPECT_EQ((*store)->LoadPresence({"r2"})->size(), 1u);
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  EXPECT_TRUE((*store)->LoadPresence({"r2"})->empty());
}

TEST(SqliteFleetStoreTest, KeepsNoPresence) {
  TempDir dir;
  auto store = OpenSqliteFleetStore((dir.path / "f.db").string());
  ASSERT_TRUE(store.ok());
  EXPECT_FALSE((*store)->shared());
  RobotPresence p;
  p.replica = "A";
  ASSERT_TRUE((*store)->SavePresence({{"r1", p}}, 60000).ok());
  EXPECT_TRUE((*store)->LoadPresence({"r1"})->empty());
}

TEST(RedisFleetStoreTest, OpeningAServerThatIsNotThereNamesTheSetting) {
  TempDir dir;
  testing::RedisServer redis(PACE_REDIS_SERVER, dir.path.string());
  ASSERT_EQ(redis.Start(), "");
  const std::string address = redis.address();
  redis.Kill();
  RedisStoreConfig c;
  c.address = address;
  auto store = OpenRedisFleetStore(c);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(store.status().message().find("fleet_redis \"" + address + "\""), std::string::npos)
      << store.status().message();
  c.address = "no-port";
  EXPECT_EQ(OpenRedisFleetStore(c).status().code(), StatusCode::kInvalidArgument);
}

TEST(RedisFleetStoreTest, TheServerConfigNamesABadRedisSetting) {
  ServerConfig config;
  config.fleet_redis = "no-port";
  Status s = config.Validate();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("fleet_redis"), std::string::npos) << s.message();
  config.fleet_redis = "127.0.0.1:6379";
  config.fleet_redis_prefix = "";
  EXPECT_EQ(config.Validate().message(), "fleet_redis_prefix is empty");
  config.fleet_redis_prefix = "pace:";
  EXPECT_TRUE(config.Validate().ok());
}

TEST(RedisFleetStoreTest, StoresWithDifferentPrefixesShareARedisWithoutSeeingEachOther) {
  TempDir dir;
  testing::RedisServer redis(PACE_REDIS_SERVER, dir.path.string());
  ASSERT_EQ(redis.Start(), "");
  RedisStoreConfig a, b;
  a.address = b.address = redis.address();
  a.key_prefix = "fleet-a:";
  b.key_prefix = "fleet-b:";
  auto sa = OpenRedisFleetStore(a);
  auto sb = OpenRedisFleetStore(b);
  ASSERT_TRUE(sa.ok() && sb.ok());
  ASSERT_TRUE((*sa)->SaveNote(Note("n1", NoteState::kAccepted, 1)).ok());
  ASSERT_TRUE((*sa)->Audit({1, "supervisor", "send", "n1", "r1", "DELIVERY_STATE_ACCEPTED", ""}).ok());
  EXPECT_EQ((*sa)->LoadActiveNotes()->size(), 1u);
  EXPECT_TRUE((*sb)->LoadActiveNotes()->empty());
  EXPECT_TRUE((*sb)->ReadAudit()->empty());
  EXPECT_FALSE((*(*sb)->LoadNote("n1", "r1")).has_value());
}

}  // namespace
}  // namespace pace::server
