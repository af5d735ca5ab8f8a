// pace-server as its own process, with faults a test cannot inject in-process (bench/results/reliability.md,
// "Faults injected"):
// - killed with SIGKILL while instructions are being sent and a robot's forecasts are in the batcher, then
//   started again on the same database. Every note SendInstruction answered ACCEPTED must reach the robot
//   after it reconnects, once each; a note whose answer was lost with the server is asked about again by
//   its id, and its answer must match what the robot gets.
// - started on a database the operating system will not let it write.
// - two replicas sharing one Redis, one of them SIGKILLed.
// Every wait has a deadline.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "../support/child_process.h"
#include "../support/fleet_fixture.h"
#include "../support/redis_server.h"
#include "pace/v1/fleet.grpc.pb.h"

namespace pace::server {
namespace {

using namespace fleet_test;  // NOLINT(build/namespaces): the fixture is this file's vocabulary

// pace-server as its own process, on a fixed port so that robots can come back to the same address.
class ServerProcess {
 public:
  // `extra`: more command-line arguments; `log`: the log's name in env.dir.
  ServerProcess(const Env& env, int port, std::vector<std::string> extra = {}, std::string log = "server.log")
      : env_(env), port_(port), extra_(std::move(extra)), log_(std::move(log)) {}
  // Starts it (as user `uid` when > 0; see ChildProcess::Start) and waits until the Fleet service answers
  // the supervisor. "" or why not.
  std::string Start(uid_t uid = 0) {
    std::vector<std::string> args = {PACE_SERVER_BIN,
                                     "--listen",
                                     "127.0.0.1:" + std::to_string(port_),
                                     "--metrics-listen",
                                     "",
                                     "--model",
                                     env_.config.model_path,
                                     "--auth-file",
                                     env_.config.auth_file,
                                     "--fleet-db",
                                     env_.config.fleet_db_path,
                                     "--threads",
                                     "1"};
    if (std::find(extra_.begin(), extra_.end(), "--max-active-notes") == extra_.end()) {
      args.insert(args.end(), {"--max-active-notes", "1000"});
    }
    args.insert(args.end(), extra_.begin(), extra_.end());
    std::string why = process_.Start(args, env_.dir + "/" + log_, uid);
    if (!why.empty()) return why;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (std::chrono::steady_clock::now() < deadline) {
      if (!process_.Running()) return "pace-server exited at start (see " + env_.dir + "/" + log_ + ")";
      v1::ListRobotsResponse list;
      if (SupervisorListRobots(port_, &list).ok()) return "";
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return "pace-server did not answer within 120 s";
  }
  void Kill() { process_.Kill(); }

 private:
  const Env& env_;
  const int port_;
  const std::vector<std::string> extra_;
  const std::string log_;
  testing::ChildProcess process_;
};

// SendInstruction with a caller-chosen id and a short deadline. The state, or UNAVAILABLE /
// DEADLINE_EXCEEDED as DELIVERY_STATE_UNSPECIFIED when the server did not answer; `*message` gets the
// result's message.
v1::DeliveryState SendNote(int port, const std::string& id, std::string* message = nullptr) {
  auto stub = Stub(port);
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer sup");
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  v1::SendInstructionRequest req;
  req.add_robot_ids("r1");
  req.set_text("left in 40 m");
  req.set_instruction_id(id);
  req.set_ttl_s(600);
  v1::SendInstructionResponse resp;
  if (!stub->SendInstruction(&ctx, req, &resp).ok() || resp.results_size() != 1) {
    return v1::DELIVERY_STATE_UNSPECIFIED;
  }
  if (message != nullptr) *message = resp.results(0).message();
  return resp.results(0).state();
}

// Whether the robot gets a forecast within 120 s, observing every 200 ms: a restarted server answers
// observations UNAVAILABLE until its model has loaded. False too when a write fails.
bool ForecastsFlow(TestRobot* robot) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  for (uint64_t s = 1; std::chrono::steady_clock::now() < deadline; ++s) {
    if (!robot->Write(Observation(s, 0.0))) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    if (robot->Count([](const v1::FleetMessage& m) { return m.has_forecast(); }) > 0) return true;
  }
  return false;
}

// The ids in the robot's newest instruction list, with their repeat count.
std::map<std::string, int> LatestList(TestRobot* robot) {
  std::map<std::string, int> ids;
  robot->Count([&](const v1::FleetMessage& m) {
    if (!m.has_instructions()) return false;
    ids.clear();
    for (const auto& a : m.instructions().instructions()) ++ids[a.instruction_id()];
    return false;
  });
  return ids;
}

TEST(ServerKillTest, AcceptedNotesSurviveASigkillDuringDeliveryAndABatchAndArriveOnceEach) {
  Env env;
  const int port = testing::FreeLoopbackPort();
  ASSERT_NE(port, 0);
  ServerProcess server(env, port);
  ASSERT_EQ(server.Start(), "");

  std::set<std::string> accepted;  // answered ACCEPTED
  std::vector<std::string> unanswered;
  {
    TestRobot r1(port, "r1", "t1", /*send_hello=*/true, /*own_connection=*/true);
    ASSERT_TRUE(r1.WaitFor(IsWelcome()));
    // Forecasts in flight: the robot streams at 20 Hz while the notes go out.
    std::atomic<bool> stop{false};
    std::thread stream([&] {
      for (uint64_t s = 1; !stop.load(); ++s) {
        if (!r1.Write(Observation(s, 0.0))) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    });
    EXPECT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) { return m.has_forecast(); }));
    // Notes one after another; the server is killed after the 40th answer, while later ones are on the way.
    std::thread killer;
    for (int i = 0; i < 200; ++i) {
      const std::string id = "n-" + std::to_string(i);
      if (i == 40) {
        killer = std::thread([&] {
          std::this_thread::sleep_for(std::chrono::milliseconds(30));
          server.Kill();
        });
      }
      const v1::DeliveryState s = SendNote(port, id);
      if (s == v1::DELIVERY_STATE_ACCEPTED) {
        accepted.insert(id);
      } else {
        EXPECT_EQ(s, v1::DELIVERY_STATE_UNSPECIFIED) << id;
        unanswered.push_back(id);
        if (unanswered.size() >= 5) break;  // the server is gone
      }
    }
    if (killer.joinable()) killer.join();
    stop.store(true);
    stream.join();
  }
  ASSERT_GE(accepted.size(), 40u);
  ASSERT_FALSE(unanswered.empty()) << "the kill came after every note: nothing was in flight";

  ASSERT_EQ(server.Start(), "");
  // A note whose answer was lost: asking again by its id gives its state (stored before the kill: ACCEPTED
  // or DELIVERED; not stored: accepted now), never a second copy.
  for (const std::string& id : unanswered) {
    const v1::DeliveryState s = SendNote(port, id);
    EXPECT_TRUE(s == v1::DELIVERY_STATE_ACCEPTED || s == v1::DELIVERY_STATE_DELIVERED) << id << ": " << s;
    accepted.insert(id);
  }
  TestRobot back(port, "r1", "t1", /*send_hello=*/true, /*own_connection=*/true);
  ASSERT_TRUE(back.WaitFor(IsWelcome()));
  // The robot's list: every accepted note, each once, nothing else.
  const auto has_all = [&](const v1::FleetMessage& m) {
    if (!m.has_instructions()) return false;
    std::set<std::string> ids;
    for (const auto& a : m.instructions().instructions()) ids.insert(a.instruction_id());
    return ids == accepted;
  };
  EXPECT_TRUE(back.WaitFor(has_all)) << "the reconnected robot never got exactly the accepted notes";
  for (const auto& [id, n] : LatestList(&back)) {
    EXPECT_EQ(n, 1) << id << " is in the list " << n << " times";
    EXPECT_TRUE(accepted.count(id)) << id << " was never accepted";
  }
  std::printf(
      "server kill: %zu notes accepted before the kill, %zu unanswered and asked again; all %zu "
      "reached the robot after the restart, once each\n",
      accepted.size() - unanswered.size(), unanswered.size(), accepted.size());
  // Forecasts work again once the model has loaded (until then observations are answered UNAVAILABLE).
  EXPECT_TRUE(ForecastsFlow(&back));
}

// The database file and its directory made read-only between two runs (as a disk remounted read-only, or a
// volume mounted without write access, would be). pace-server still starts: it reads the ledger, and the
// robot gets the note stored before. Then the one store-failure policy (fleet_hub.h), as with a full disk:
// a new note is REJECTED with SQLite's own message ("attempt to write a readonly database"), an emergency
// stop reaches the robot at once and its answer's store_error says it was not recorded, forecasts go on.
TEST(ServerKillTest, OnAReadOnlyDatabaseNotesAreRejectedAndEmergencyStopsStillReachTheRobots) {
  Env env;
  const int port = testing::FreeLoopbackPort();
  ASSERT_NE(port, 0);
  ServerProcess server(env, port);
  ASSERT_EQ(server.Start(), "");
  ASSERT_EQ(SendNote(port, "before"), v1::DELIVERY_STATE_ACCEPTED);
  server.Kill();  // leaves the -wal and -shm files, as a crash would

  // Root writes whatever the mode says, so as root the server runs as nobody (65534), for whom the modes
  // hold; the directory and files stay readable.
  const uid_t uid = ::geteuid() == 0 ? 65534 : 0;
  for (const char* suffix : {"", "-wal", "-shm"}) ::chmod((env.config.fleet_db_path + suffix).c_str(), 0444);
  ASSERT_EQ(::chmod(env.dir.c_str(), 0555), 0);
  struct RestoreMode {  // so that Env can remove the directory, whatever fails below
    std::string dir;
    ~RestoreMode() { ::chmod(dir.c_str(), 0755); }
  } restore{env.dir};
  ASSERT_EQ(server.Start(uid), "");

  TestRobot r1(port, "r1", "t1", /*send_hello=*/true, /*own_connection=*/true);
  ASSERT_TRUE(r1.WaitFor(IsWelcome()));
  EXPECT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) {
    return m.has_instructions() && m.instructions().instructions_size() == 1 &&
           m.instructions().instructions(0).instruction_id() == "before";
  })) << "the note stored before was not read back";

  std::string why;
  EXPECT_EQ(SendNote(port, "after", &why), v1::DELIVERY_STATE_REJECTED);
  EXPECT_NE(why.find("readonly"), std::string::npos) << "rejected with \"" << why << "\"";

  auto stub = Stub(port);
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer sup");
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  v1::EmergencyStopRequest req;
  req.set_engage(true);
  req.add_robot_ids("r1");
  req.set_reason("read-only disk");
  v1::EmergencyStopResponse stop;
  ASSERT_TRUE(stub->EmergencyStop(&ctx, req, &stop).ok());
  EXPECT_EQ(stop.robot_ids_size(), 1);
  EXPECT_NE(stop.store_error().find("readonly"), std::string::npos)
      << "store_error \"" << stop.store_error() << "\"";
  EXPECT_TRUE(r1.WaitFor(
      [](const v1::FleetMessage& m) { return m.has_emergency_stop() && m.emergency_stop().engaged(); }));
  EXPECT_FALSE(r1.SawInstruction("after"));

  // Forecasts go on (once the model has loaded; until then observations are answered UNAVAILABLE).
  EXPECT_TRUE(ForecastsFlow(&r1));
}

// `robot`'s status in `port`'s ListRobots, or nullopt when it is not listed or the call fails.
std::optional<v1::RobotStatus> StatusOn(int port, const std::string& robot) {
  v1::ListRobotsResponse list;
  if (!SupervisorListRobots(port, &list).ok()) return std::nullopt;
  for (const v1::RobotStatus& r : list.robots()) {
    if (r.robot_id() == robot) return r;
  }
  return std::nullopt;
}

// Two replicas, A and B, of one fleet on a redis-server of their own (server/README.md, "Several replicas").
struct TwoReplicas {
  Env env;
  testing::RedisServer redis{PACE_REDIS_SERVER, env.dir};
  const int port_a = testing::FreeLoopbackPort(), port_b = testing::FreeLoopbackPort();
  std::unique_ptr<ServerProcess> a, b;  // made once Redis has its port
  // Empty when Redis and both replicas run, else why not. `extra`: more flags for both.
  std::string Start(const std::vector<std::string>& extra = {}) {
    if (port_a == 0 || port_b == 0 || port_a == port_b) return "no two free loopback ports";
    if (std::string why = redis.Start(); !why.empty()) return why;
    std::vector<std::string> flags_a{"--fleet-redis", redis.address(), "--replica-id", "A"};
    std::vector<std::string> flags_b{"--fleet-redis", redis.address(), "--replica-id", "B"};
    flags_a.insert(flags_a.end(), extra.begin(), extra.end());
    flags_b.insert(flags_b.end(), extra.begin(), extra.end());
    a = std::make_unique<ServerProcess>(env, port_a, flags_a, "a.log");
    b = std::make_unique<ServerProcess>(env, port_b, flags_b, "b.log");
    if (std::string why = a->Start(); !why.empty()) return why;
    return b->Start();
  }
};

// The ids of the robot's newest instruction list, with repeats.
std::vector<std::string> NewestListIds(TestRobot& robot) {
  std::vector<std::string> ids;
  robot.Count([&](const v1::FleetMessage& m) {
    if (!m.has_instructions()) return false;
    ids.clear();
    for (const auto& i : m.instructions().instructions()) ids.push_back(i.instruction_id());
    return true;
  });
  return ids;
}

// Whether `m` is an instruction list of `count` notes, each with `remaining_m` to go.
bool HasRemaining(const v1::FleetMessage& m, int count, double remaining_m) {
  if (!m.has_instructions() || m.instructions().instructions_size() != count) return false;
  for (const auto& i : m.instructions().instructions()) {
    if (std::abs(i.remaining_distance_m() - remaining_m) > 1e-9) return false;
  }
  return true;
}

// Two replicas on one Redis (server/README.md, "Several replicas"). Each replica writes which robots it
// holds about once a second (5 s expiry): ListRobots on either shows the robot connected and names the
// holder. A note sent through the replica that does not hold the robot is stored there and announced; the
// holder reads it from the ledger and the robot gets it. An emergency stop through it reaches the robot
// the same way, and a supervisor watching one replica sees the events of the other. When the holder is
// SIGKILLed, the robot reconnects to the other replica and gets every accepted note it has not acknowledged,
// each once, aged by the odometry it drove since the holder last stored them, and its latched stop.
TEST(ServerKillTest, ReplicasSharingRedisDeliverNotesAndStopsWhereverTheRobotIs) {
  TwoReplicas two;
  ASSERT_EQ(two.Start(), "");
  ServerProcess& a = *two.a;
  const int port_a = two.port_a, port_b = two.port_b;

  {
    // A supervisor watching B sees the robot that connects to A.
    auto watch_stub = Stub(port_b);
    grpc::ClientContext wctx;
    wctx.AddMetadata("authorization", "Bearer sup");
    wctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    auto watch = watch_stub->WatchFleet(&wctx, {});
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the watch is registered on B
    TestRobot r1(port_a, "r1", "t1", /*send_hello=*/true, /*own_connection=*/true);
    ASSERT_TRUE(r1.WaitFor(IsWelcome()));
    v1::FleetEvent e;
    bool seen = false;
    while (!seen && watch->Read(&e)) {
      seen = e.type() == v1::FLEET_EVENT_TYPE_CONNECTED && e.robot_id() == "r1";
    }
    EXPECT_TRUE(seen) << "a watcher of B never saw r1 connect to A";
    wctx.TryCancel();
    watch->Finish();
    ASSERT_TRUE(r1.Write(Observation(1, 2.5)));
    EXPECT_TRUE(WaitForRobot(port_b, "r1", [](const v1::RobotStatus& s) {
      return s.connected() && s.replica() == "A";
    })) << "replica B never showed r1 connected to A";
    std::optional<v1::RobotStatus> on_a = StatusOn(port_a, "r1");
    ASSERT_TRUE(on_a);
    EXPECT_TRUE(on_a->connected());
    EXPECT_EQ(on_a->replica(), "") << "A holds it itself";
    std::optional<v1::RobotStatus> r2_on_b = StatusOn(port_b, "r2");
    ASSERT_TRUE(r2_on_b);
    EXPECT_FALSE(r2_on_b->connected()) << "r2 is connected nowhere";

    std::string why;
    EXPECT_EQ(SendNote(port_b, "through-b", &why), v1::DELIVERY_STATE_ACCEPTED) << why;
    EXPECT_NE(why.find("replica \"A\""), std::string::npos) << why;
    EXPECT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) {
      return m.has_instructions() && m.instructions().instructions_size() == 1 &&
             m.instructions().instructions(0).instruction_id() == "through-b";
    })) << "the note sent through B never reached r1 on A";
    EXPECT_EQ(SendNote(port_a, "through-a", &why), v1::DELIVERY_STATE_ACCEPTED) << why;
    EXPECT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) {
      return m.has_instructions() && m.instructions().instructions_size() == 2;
    }));
    // Both notes say "left in 40 m" from odometry 2.5 m. At 34.5 m, 8 m remain: the bin changes to medium,
    // so A stores the travel (32 m) with the odometry mark 34.5. At 36.5 m, 6 m remain: nothing stored.
    ASSERT_TRUE(r1.Write(Observation(2, 34.5)));
    EXPECT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) { return HasRemaining(m, 2, 8.0); }));
    ASSERT_TRUE(r1.Write(Observation(3, 36.5)));

    auto stub = Stub(port_b);
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", "Bearer sup");
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    v1::EmergencyStopRequest req;
    req.set_engage(true);
    req.add_robot_ids("r1");
    req.set_reason("through the other replica");
    v1::EmergencyStopResponse stop;
    ASSERT_TRUE(stub->EmergencyStop(&ctx, req, &stop).ok());
    ASSERT_EQ(stop.held_elsewhere().count("r1"), 1u);
    EXPECT_EQ(stop.held_elsewhere().at("r1"), "A");
    EXPECT_EQ(stop.relay_error(), "");
    EXPECT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) {
      return m.has_emergency_stop() && m.emergency_stop().engaged() &&
             m.emergency_stop().reason() == "through the other replica";
    })) << "the stop sent through B never reached r1 on A";

    a.Kill();
    // A's entry expires within its 5 s (no one clears it).
    EXPECT_TRUE(WaitForRobot(port_b, "r1", [](const v1::RobotStatus& s) { return !s.connected(); }))
        << "r1 still shows connected to a dead replica";
  }
  TestRobot back(port_b, "r1", "t1", /*send_hello=*/true, /*own_connection=*/true);
  ASSERT_TRUE(back.WaitFor(IsWelcome()));
  EXPECT_TRUE(back.WaitFor([](const v1::FleetMessage& m) {
    return m.has_emergency_stop() && m.emergency_stop().engaged();
  })) << "the latched stop did not follow r1 to B";
  EXPECT_TRUE(back.WaitFor([](const v1::FleetMessage& m) {
    return m.has_instructions() && m.instructions().instructions_size() == 2;
  })) << "the unacknowledged notes did not follow r1 to B";
  std::vector<std::string> ids = NewestListIds(back);
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<std::string>{"through-a", "through-b"})) << "each note once";
  // Aged by the robot's odometry across the failover: 40 - 32 - (38.5 - 34.5) = 4 m remain (short), not
  // the 8 m A last stored. Were the kill to cut A's write of the travel short, the mark A stored before
  // delivering gives the same: 40 - 0 - (38.5 - 2.5) = 4 m.
  ASSERT_TRUE(back.Write(Observation(1, 38.5)));
  EXPECT_TRUE(back.WaitFor([](const v1::FleetMessage& m) { return HasRemaining(m, 2, 4.0); }))
      << "the notes did not age by the odometry driven since A stored them; lists seen: " << [&] {
           std::string seen;
           back.Count([&](const v1::FleetMessage& m) {
             if (!m.has_instructions()) return false;
             seen += "[";
             for (const auto& i : m.instructions().instructions())
               seen += i.instruction_id() + " " + std::to_string(i.remaining_distance_m()) + "; ";
             seen += "] ";
             return true;
           });
           return seen;
         }();
  EXPECT_TRUE(WaitForRobot(port_b, "r1",
                           [](const v1::RobotStatus& s) { return s.connected() && s.replica().empty(); }));
  std::string why;
  EXPECT_EQ(SendNote(port_b, "after-failover", &why), v1::DELIVERY_STATE_ACCEPTED) << why;
}

// The newest connection wins across replicas as within one: r1 connected to A connects again, to B (a
// robot that moved on before its old stream was known dead). B tells A, and A ends the old stream
// ABORTED, naming B.
TEST(ServerKillTest, TheNewestConnectionWinsAcrossReplicas) {
  TwoReplicas two;
  ASSERT_EQ(two.Start(), "");
  TestRobot old_stream(two.port_a, "r1", "t1", /*send_hello=*/true, /*own_connection=*/true);
  ASSERT_TRUE(old_stream.WaitFor(IsWelcome()));
  ASSERT_TRUE(WaitForRobot(two.port_b, "r1", [](const v1::RobotStatus& s) { return s.replica() == "A"; }));
  TestRobot new_stream(two.port_b, "r1", "t1", /*send_hello=*/true, /*own_connection=*/true);
  ASSERT_TRUE(new_stream.WaitFor(IsWelcome()));
  const grpc::Status ended = old_stream.WaitEnd();
  EXPECT_EQ(ended.error_code(), grpc::StatusCode::ABORTED) << ended.error_message();
  EXPECT_NE(ended.error_message().find("replica \"B\""), std::string::npos) << ended.error_message();
  EXPECT_TRUE(WaitForRobot(two.port_a, "r1", [](const v1::RobotStatus& s) { return s.replica() == "B"; }))
      << "A never showed r1 held by B";
}

// The pending-note limit (here 2) counts a robot's notes wherever they were sent: r1 on A has one note sent
// through A and one through B; a third is REJECTED through either replica. Without the ledger's count, B
// would see only the one note it stored itself and accept the third.
TEST(ServerKillTest, ThePendingLimitCountsNotesSentThroughEveryReplica) {
  TwoReplicas two;
  ASSERT_EQ(two.Start({"--max-active-notes", "2"}), "");
  TestRobot r1(two.port_a, "r1", "t1", /*send_hello=*/true, /*own_connection=*/true);
  ASSERT_TRUE(r1.WaitFor(IsWelcome()));
  ASSERT_TRUE(WaitForRobot(two.port_b, "r1", [](const v1::RobotStatus& s) { return s.replica() == "A"; }));
  std::string why;
  ASSERT_EQ(SendNote(two.port_a, "one", &why), v1::DELIVERY_STATE_ACCEPTED) << why;
  ASSERT_EQ(SendNote(two.port_b, "two", &why), v1::DELIVERY_STATE_ACCEPTED) << why;
  ASSERT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) {
    return m.has_instructions() && m.instructions().instructions_size() == 2;
  })) << "r1 never had both notes";
  EXPECT_EQ(SendNote(two.port_b, "three", &why), v1::DELIVERY_STATE_REJECTED) << why;
  EXPECT_NE(why.find("2 pending"), std::string::npos) << why;
  EXPECT_EQ(SendNote(two.port_a, "three", &why), v1::DELIVERY_STATE_REJECTED) << why;
  EXPECT_NE(why.find("2 pending"), std::string::npos) << why;
}

// Redis killed (SIGKILL) and restarted on its append-only file under two running replicas. While it is
// down a note through B is REJECTED with the store's error (not stored, not accepted) and the robot on A
// keeps its stream. After the restart both replicas reconnect by themselves (store commands, presence,
// A's subscription with backoff): a note through B reaches the robot on A again, and the note accepted
// before the kill is still in the robot's list, once.
TEST(ServerKillTest, ReplicasCarryOnWhenRedisIsRestartedUnderThem) {
  TwoReplicas two;
  ASSERT_EQ(two.Start(), "");
  testing::RedisServer& redis = two.redis;
  const int port_a = two.port_a, port_b = two.port_b;
  TestRobot r1(port_a, "r1", "t1", /*send_hello=*/true, /*own_connection=*/true);
  ASSERT_TRUE(r1.WaitFor(IsWelcome()));
  const auto held_by_a = [](const v1::RobotStatus& s) { return s.connected() && s.replica() == "A"; };
  ASSERT_TRUE(WaitForRobot(port_b, "r1", held_by_a));
  std::string why;
  ASSERT_EQ(SendNote(port_b, "before", &why), v1::DELIVERY_STATE_ACCEPTED) << why;
  ASSERT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) {
    return m.has_instructions() && m.instructions().instructions_size() == 1;
  }));

  redis.Kill();
  EXPECT_EQ(SendNote(port_b, "while-down", &why), v1::DELIVERY_STATE_REJECTED);
  EXPECT_NE(why.find(redis.address()), std::string::npos) << why;
  ASSERT_EQ(redis.Start(), "");  // the same port and data directory

  EXPECT_TRUE(WaitForRobot(port_b, "r1", held_by_a)) << "A's presence never came back";
  // A's subscription reconnects within its 2 s backoff; a note announced before that still arrives, as A
  // rereads its robots from the ledger once subscribed again.
  EXPECT_EQ(SendNote(port_b, "after", &why), v1::DELIVERY_STATE_ACCEPTED) << why;
  EXPECT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) {
    return m.has_instructions() && m.instructions().instructions_size() == 2;
  })) << "the note sent after the restart never reached r1";
  std::vector<std::string> ids = NewestListIds(r1);
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<std::string>{"after", "before"}));
}

}  // namespace
}  // namespace pace::server
