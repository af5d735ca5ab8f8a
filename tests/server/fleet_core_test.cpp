// The fleet core (pace/server/fleet_core.h) and hub (pace/server/fleet_hub.h) without gRPC, a model or a
// database: transitions are checked by the effects they return, the hub with a store and robot links that
// record what reaches them (and a store that can be told to fail).
#include "pace/server/fleet_core.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "pace/server/fleet_hub.h"

#include "../support/instructions.h"

namespace pace::server {
namespace {

using pace::testing::Turn;

TrackedNote Note(const std::string& id, double meters, int64_t expires_ns = 1'000'000'000) {
  TrackedNote n;
  n.instruction_id = id;
  n.robot_id = "r1";
  n.issued_by = "supervisor";
  n.instructions = {Turn(Direction::kLeft, 3, meters)};
  n.expires_unix_ns = expires_ns;
  n.revision = 1;
  return n;
}

// Everything that reaches it, as lines of one log shared with the store (to check the order).
struct Log {
  std::mutex mu;
  std::vector<std::string> lines;
  void Add(const std::string& s) {
    std::lock_guard<std::mutex> lock(mu);
    lines.push_back(s);
  }
};

class FakeLink final : public RobotLink {
 public:
  FakeLink(std::string name, Log* log) : name_(std::move(name)), log_(log) {}
  void SendWelcome() override { log_->Add(name_ + " welcome"); }
  void SendInstructions(const std::vector<ActiveInstruction>& list, std::vector<std::string> ids) override {
    std::string line = name_ + " list";
    for (const ActiveInstruction& a : list) line += " " + a.instruction_id;
    log_->Add(line);
    last_ids = std::move(ids);
  }
  void SendEmergencyStop(const EstopRecord& e) override {
    log_->Add(name_ + (e.engaged ? " stop " : " release ") + e.reason);
  }
  void Close(StatusCode code, const std::string& why) override {
    log_->Add(name_ + " close " + std::to_string(static_cast<int>(code)) + " " + why);
  }
  std::vector<std::string> last_ids;

 private:
  std::string name_;
  Log* log_;
};

class FakeStore final : public FleetStore {
 public:
  explicit FakeStore(Log* log) : log_(log) {}
  Status fail = Status::Ok();        // returned by every write when set
  Status fail_reads = Status::Ok();  // returned by LoadNote when set

  // While blocked, note writes wait (a store that hangs).
  void Block(bool blocked) {
    std::lock_guard<std::mutex> lock(gate_mu_);
    blocked_ = blocked;
    gate_cv_.notify_all();
  }

  Status SaveNote(const TrackedNote& n) override {
    {
      std::unique_lock<std::mutex> lock(gate_mu_);
      gate_cv_.wait(lock, [&] { return !blocked_; });
    }
    log_->Add("store note " + n.instruction_id + " " + NoteStateName(n.state));
    if (!fail.ok()) return fail;
    auto& slot = notes[{n.instruction_id, n.robot_id}];
    if (n.revision >= slot.revision) slot = n;
    return Status::Ok();
  }
  StatusOr<std::optional<TrackedNote>> LoadNote(const std::string& id, const std::string& robot) override {
    if (!fail_reads.ok()) return fail_reads;
    auto it = notes.find({id, robot});
    if (it == notes.end()) return std::optional<TrackedNote>();
    return std::optional<TrackedNote>(it->second);
  }
  StatusOr<std::vector<TrackedNote>> LoadActiveNotes() override {
    std::vector<TrackedNote> out;
    for (const auto& [key, n] : notes) {
      if (IsActive(n.state)) out.push_back(n);
    }
    return out;
  }
  Status Audit(const AuditEntry& e) override {
    audit.push_back(e);
    return fail;
  }
  StatusOr<std::vector<AuditEntry>> ReadAudit() override { return audit; }
  Status SaveEstop(const std::string& robot, const EstopRecord& e) override {
    log_->Add("store estop " + robot);
    if (!fail.ok()) return fail;
    if (e.revision >= estops[robot].revision) estops[robot] = e;
    return Status::Ok();
  }
  StatusOr<std::map<std::string, EstopRecord>> LoadEstops() override { return estops; }

  std::map<std::pair<std::string, std::string>, TrackedNote> notes;
  std::vector<AuditEntry> audit;
  std::map<std::string, EstopRecord> estops;

 private:
  Log* log_;
  std::mutex gate_mu_;
  std::condition_variable gate_cv_;
  bool blocked_ = false;
};

class FakeSink final : public FleetEventSink {
 public:
  void Publish(const FleetEvent& e) override { events.push_back(e); }
  std::vector<FleetEvent> events;
};

// --- StepNote: the one transition.

TEST(FleetStepNoteTest, DeliverAckAndExpireEachStoreAuditAndPublishOnce) {
  TrackedNote n = Note("n1", 12.0, /*expires_ns=*/500);
  FleetEffects fx;
  EXPECT_FALSE(StepNote(&n, {NoteInput::Kind::kDeliver, 10, 0.0, ""}, &fx));  // no new list needed
  EXPECT_EQ(n.state, NoteState::kDelivered);
  EXPECT_FALSE(StepNote(&n, {NoteInput::Kind::kDeliver, 11, 0.0, ""}, &fx));  // already delivered: nothing
  EXPECT_FALSE(StepNote(&n, {NoteInput::Kind::kAck, 20, 0.0, ""}, &fx));
  EXPECT_EQ(n.state, NoteState::kAcknowledged);
  EXPECT_FALSE(StepNote(&n, {NoteInput::Kind::kAck, 21, 0.0, ""}, &fx));      // a repeated ack: nothing
  EXPECT_FALSE(StepNote(&n, {NoteInput::Kind::kExpire, 499, 0.0, ""}, &fx));  // ttl not yet over
  EXPECT_TRUE(StepNote(&n, {NoteInput::Kind::kExpire, 500, 0.0, ""}, &fx));   // the robot needs a new list
  EXPECT_EQ(n.state, NoteState::kExpired);
  // Three changes: three writes with revisions 2, 3, 4 (1 was the accepted note), three rows, three events.
  ASSERT_EQ(fx.notes.size(), 3u);
  EXPECT_EQ(fx.notes[0].state, NoteState::kDelivered);
  EXPECT_EQ(fx.notes[0].revision, 2u);
  EXPECT_EQ(fx.notes[2].state, NoteState::kExpired);
  EXPECT_EQ(fx.notes[2].revision, 4u);
  ASSERT_EQ(fx.audit.size(), 3u);
  EXPECT_EQ(fx.audit[0].action, "deliver");
  EXPECT_EQ(fx.audit[0].actor, "server");
  EXPECT_EQ(fx.audit[1].action, "ack");
  EXPECT_EQ(fx.audit[1].actor, "r1");  // the robot acknowledged
  EXPECT_EQ(fx.audit[2].outcome, "DELIVERY_STATE_EXPIRED");
  EXPECT_EQ(fx.audit[2].detail, "time-to-live ran out");
  ASSERT_EQ(fx.events.size(), 3u);
  EXPECT_EQ(fx.events[1].type, FleetEventType::kInstructionAcknowledged);
  EXPECT_EQ(fx.events[2].type, FleetEventType::kInstructionExpired);
  EXPECT_EQ(fx.events[2].stamp_unix_ns, 500);
  // An expired note takes no more input.
  FleetEffects after;
  EXPECT_FALSE(StepNote(&n, {NoteInput::Kind::kTravel, 600, 50.0, ""}, &after));
  EXPECT_TRUE(after.empty());
}

TEST(FleetStepNoteTest, TravelStoresOnlyWhenABinChangesAndRetiresPastTheTurn) {
  // "left in 12 m": long. 1.5 m: 10.5 m, still long (nothing stored). 1 m more: 9.5 m, medium (stored).
  // 10.6 m more: 12 + 1 = 13 m is the retirement point (1 m margin), 13.1 m driven: retired.
  TrackedNote n = Note("n1", 12.0);
  FleetEffects fx;
  EXPECT_FALSE(StepNote(&n, {NoteInput::Kind::kTravel, 1, 1.5, ""}, &fx));
  EXPECT_TRUE(fx.notes.empty());
  EXPECT_DOUBLE_EQ(n.travelled_m, 1.5);
  EXPECT_TRUE(StepNote(&n, {NoteInput::Kind::kTravel, 2, 1.0, ""}, &fx));
  ASSERT_EQ(fx.notes.size(), 1u);
  EXPECT_DOUBLE_EQ(fx.notes[0].travelled_m, 2.5);
  EXPECT_TRUE(fx.audit.empty());  // a bin change is not an audit event
  EXPECT_TRUE(StepNote(&n, {NoteInput::Kind::kTravel, 3, 10.6, ""}, &fx));
  EXPECT_EQ(n.state, NoteState::kRetired);
  ASSERT_EQ(fx.audit.size(), 1u);
  EXPECT_EQ(fx.audit[0].action, "retire");
  ASSERT_EQ(fx.events.size(), 1u);
  EXPECT_EQ(fx.events[0].type, FleetEventType::kInstructionRetired);
}

// --- FleetCore: registry and ledger.

TEST(FleetCoreTest, ClosedMembershipRefusesUnknownRobotsAndTheNewestConnectionWins) {
  Log log;
  FleetCore core({/*closed_membership=*/true, 8, 250.0}, {"r1"});
  auto stranger = std::make_shared<FakeLink>("x", &log);
  StatusOr<FleetEffects> refused = core.Attach("intruder", stranger, 1);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kPermissionDenied);
  EXPECT_NE(refused.status().message().find("\"intruder\""), std::string::npos);

  auto first = std::make_shared<FakeLink>("a", &log);
  auto second = std::make_shared<FakeLink>("b", &log);
  ASSERT_TRUE(core.Attach("r1", first, 1).ok());
  StatusOr<FleetEffects> fx = core.Attach("r1", second, 2);
  ASSERT_TRUE(fx.ok());
  ASSERT_EQ(fx->calls.size(), 3u);  // close the old one, welcome, the (empty) list
  EXPECT_EQ(fx->calls[0].kind, LinkCall::Kind::kClose);
  EXPECT_EQ(fx->calls[0].link, first);
  EXPECT_EQ(fx->calls[0].close.code(), StatusCode::kAborted);
  EXPECT_EQ(fx->calls[1].kind, LinkCall::Kind::kWelcome);
  EXPECT_EQ(fx->calls[2].kind, LinkCall::Kind::kInstructions);
  // The superseded stream ending changes nothing; the current one ending disconnects the robot.
  EXPECT_TRUE(core.Detach("r1", first.get()).empty());
  EXPECT_TRUE(core.Find("r1")->connected);
  FleetEffects gone = core.Detach("r1", second.get());
  ASSERT_EQ(gone.events.size(), 1u);
  EXPECT_EQ(gone.events[0].type, FleetEventType::kDisconnected);
  EXPECT_FALSE(core.Find("r1")->connected);
}

TEST(FleetCoreTest, AReservedNoteReachesNoOneUntilCommittedAndIsDroppedWhenNotStored) {
  Log log;
  FleetCore core({false, /*max_active_notes_per_robot=*/2, 250.0}, {});
  auto link = std::make_shared<FakeLink>("r1", &log);
  ASSERT_TRUE(core.Attach("r1", link, 0).ok());
  FleetEffects fx;
  std::vector<NoteResult> res =
      core.Reserve("n1", {"r1", "ghost"}, {Turn(Direction::kRight, 2, 5.0)}, 100, 1000, {}, "\"x\"", &fx);
  ASSERT_EQ(res.size(), 2u);
  ASSERT_TRUE(res[0].reserved);
  EXPECT_EQ(res[0].reserved->revision, 1u);
  EXPECT_EQ(res[0].reserved->expires_unix_ns, 1100);  // issued 100 + ttl 1000
  EXPECT_EQ(res[1].state, NoteState::kUnknownRobot);
  EXPECT_EQ(res[1].message, "no robot with this id has connected");  // open membership
  ASSERT_EQ(fx.audit.size(), 1u);  // the refusal; the acceptance is audited at Commit
  EXPECT_TRUE(fx.calls.empty());
  EXPECT_TRUE(core.Find("r1")->instructions.empty());  // not visible yet
  // Travel before the commit does not count: distances start when the note is accepted.
  std::vector<Instruction> current;
  core.Observe("r1", {{}, {}, 0.0}, 101, &current);
  core.Observe("r1", {{}, {}, 3.0}, 102, &current);
  EXPECT_TRUE(current.empty());

  FleetEffects ok = core.Commit("n1", "r1", Status::Ok(), "\"x\"", 103);
  ASSERT_EQ(ok.audit.size(), 1u);
  EXPECT_EQ(ok.audit[0].outcome, "DELIVERY_STATE_ACCEPTED");
  EXPECT_EQ(ok.audit[0].detail, "\"x\"");
  ASSERT_EQ(ok.calls.size(), 1u);
  EXPECT_EQ(ok.calls[0].note_ids, std::vector<std::string>{"n1"});
  ASSERT_EQ(ok.calls[0].instructions.size(), 1u);
  EXPECT_DOUBLE_EQ(ok.calls[0].instructions[0].remaining_m, 5.0);

  // A second reservation fills the limit of 2; a third is rejected; a failed store drops the second.
  FleetEffects more;
  EXPECT_TRUE(
      core.Reserve("n2", {"r1"}, {Turn(Direction::kLeft, 3, 8.0)}, 200, 1000, {}, "", &more)[0].reserved);
  std::vector<NoteResult> third =
      core.Reserve("n3", {"r1"}, {Turn(Direction::kLeft, 3, 8.0)}, 201, 1000, {}, "", &more);
  EXPECT_EQ(third[0].state, NoteState::kRejected);
  EXPECT_NE(third[0].message.find("robot already has 2 pending instructions"), std::string::npos);
  EXPECT_TRUE(core.Commit("n2", "r1", InternalError("disk full"), "", 202).empty());
  // n2 is gone, so n3 fits now; an id already used answers with that note's state (here: n1, ACCEPTED).
  EXPECT_TRUE(
      core.Reserve("n3", {"r1"}, {Turn(Direction::kLeft, 3, 8.0)}, 203, 1000, {}, "", &more)[0].reserved);
  std::vector<NoteResult> again =
      core.Reserve("n1", {"r1"}, {Turn(Direction::kLeft, 3, 8.0)}, 204, 1000, {}, "", &more);
  EXPECT_FALSE(again[0].reserved);
  EXPECT_EQ(again[0].state, NoteState::kAccepted);
  EXPECT_EQ(again[0].message, "instruction_id already used: not applied again");
  // One the store knew from before (e.g. retired before a restart) is not applied either.
  std::vector<NoteResult> stored = core.Reserve("old", {"r1"}, {Turn(Direction::kLeft, 3, 8.0)}, 205, 1000,
                                                {{"r1", NoteState::kRetired}}, "", &more);
  EXPECT_EQ(stored[0].state, NoteState::kRetired);
}

TEST(FleetCoreTest, ObservationsAdvanceNotesAndGiveTheForecasterTheCurrentInstructions) {
  Log log;
  FleetCore core({}, {});
  auto link = std::make_shared<FakeLink>("r1", &log);
  ASSERT_TRUE(core.Attach("r1", link, 0).ok());
  core.Restore({Note("n1", 12.0)}, {});
  std::vector<Instruction> current;
  // The first observation sets the odometry reference (10 m): no travel yet.
  FleetEffects first = core.Observe("r1", {{10.0, 0.0, 0.0}, {0.5, 0.0}, 10.0}, 1, &current);
  EXPECT_TRUE(first.calls.empty());
  ASSERT_EQ(current.size(), 1u);
  EXPECT_DOUBLE_EQ(*current[0].distance_m, 12.0);
  // 4 m on: 8 m left, medium: stored and pushed.
  FleetEffects moved = core.Observe("r1", {{14.0, 0.0, 0.0}, {0.5, 0.0}, 14.0}, 2, &current);
  ASSERT_EQ(moved.notes.size(), 1u);
  ASSERT_EQ(moved.calls.size(), 1u);
  EXPECT_DOUBLE_EQ(moved.calls[0].instructions[0].remaining_m, 8.0);
  EXPECT_EQ(moved.calls[0].instructions[0].instruction.distance, DistanceBin::kMedium);
  // Odometry restarting at 0 counts as no travel (not -14 m).
  core.Observe("r1", {{0.0, 0.0, 0.0}, {}, 0.0}, 3, &current);
  EXPECT_DOUBLE_EQ(*current[0].distance_m, 8.0);
  std::optional<RobotSnapshot> s = core.Find("r1");
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->observed);
  EXPECT_EQ(s->last_seen_unix_ns, 3);
  ASSERT_EQ(s->instructions.size(), 1u);
  EXPECT_DOUBLE_EQ(s->instructions[0].remaining_m, 8.0);
}

TEST(FleetCoreTest, EmergencyStopReachesConnectedRobotsAndLatchesForTheOthers) {
  Log log;
  FleetCore core({true, 8, 250.0}, {"r1", "r2"});
  auto link = std::make_shared<FakeLink>("r1", &log);
  ASSERT_TRUE(core.Attach("r1", link, 0).ok());
  std::vector<std::string> stopped;
  FleetEffects fx = core.EmergencyStop(true, "test", core.Targets(true, {}), 5, &stopped);
  EXPECT_EQ(stopped, (std::vector<std::string>{"r1", "r2"}));
  ASSERT_EQ(fx.calls.size(), 1u);  // r2 is offline
  EXPECT_EQ(fx.calls[0].kind, LinkCall::Kind::kEmergencyStop);
  ASSERT_EQ(fx.estops.size(), 2u);
  EXPECT_EQ(fx.estops[1].second.revision, 1u);
  ASSERT_EQ(fx.audit.size(), 2u);
  EXPECT_EQ(fx.audit[0].action, "estop");
  EXPECT_EQ(fx.events[0].message, "engaged: test");
  // r2 connecting gets the latched stop before its welcome.
  StatusOr<FleetEffects> attach = core.Attach("r2", std::make_shared<FakeLink>("r2", &log), 6);
  ASSERT_TRUE(attach.ok());
  ASSERT_GE(attach->calls.size(), 2u);
  EXPECT_EQ(attach->calls[0].kind, LinkCall::Kind::kEmergencyStop);
  EXPECT_EQ(attach->calls[1].kind, LinkCall::Kind::kWelcome);
  // Clearing bumps the revision, so a late write of the engaged stop cannot win in the store.
  FleetEffects clear = core.EmergencyStop(false, "", {"r2", "nobody"}, 7, &stopped);
  ASSERT_EQ(clear.estops.size(), 1u);
  EXPECT_FALSE(clear.estops[0].second.engaged);
  EXPECT_EQ(clear.estops[0].second.revision, 2u);
}

// Replicas sharing a store. A stop's revision is max(previous + 1, now in us): set at 5 000 000 ns it is
// 5000, so a stop another replica set later (6000) wins and an older one (4000) changes nothing. Adopt takes
// a note the core lacks or holds at a lower revision and pushes the attached robot its list; the same
// revision again changes nothing. A detached robot's notes are left to the ledger (ReleaseIfDetached).
TEST(FleetCoreTest, StopsOrderByTimeAndAdoptTakesOnlyWhatIsNewer) {
  Log log;
  FleetCore core({true, 8, 250.0}, {"r1"});
  auto link = std::make_shared<FakeLink>("r1", &log);
  ASSERT_TRUE(core.Attach("r1", link, 0).ok());
  std::vector<std::string> stopped;
  FleetEffects fx = core.EmergencyStop(true, "here", {"r1"}, 5'000'000, &stopped);
  ASSERT_EQ(fx.estops.size(), 1u);
  EXPECT_EQ(fx.estops[0].second.revision, 5000u);
  EXPECT_TRUE(core.Adopt("r1", {}, EstopRecord{false, "", 4000}).calls.empty()) << "an older stop";
  FleetEffects newer = core.Adopt("r1", {}, EstopRecord{false, "", 6000});
  ASSERT_EQ(newer.calls.size(), 1u);
  EXPECT_EQ(newer.calls[0].kind, LinkCall::Kind::kEmergencyStop);
  EXPECT_FALSE(newer.calls[0].estop.engaged);
  EXPECT_TRUE(newer.events.empty()) << "the replica that set it announced it";
  // Set again here after that: max(6000 + 1, 5000) = 6001.
  EXPECT_EQ(core.EmergencyStop(true, "again", {"r1"}, 5'000'000, &stopped).estops[0].second.revision, 6001u);

  TrackedNote n = Note("n1", 20.0);
  n.revision = 3;
  FleetEffects adopted = core.Adopt("r1", {n}, std::nullopt);
  ASSERT_EQ(adopted.calls.size(), 1u);
  EXPECT_EQ(adopted.calls[0].kind, LinkCall::Kind::kInstructions);
  EXPECT_EQ(adopted.calls[0].note_ids, (std::vector<std::string>{"n1"}));
  EXPECT_TRUE(core.Adopt("r1", {n}, std::nullopt).calls.empty()) << "the same revision";
  n.revision = 4;
  n.state = NoteState::kAcknowledged;
  EXPECT_EQ(core.Adopt("r1", {n}, std::nullopt).calls.size(), 1u) << "a newer revision";
  EXPECT_TRUE(core.Adopt("nobody", {n}, std::nullopt).calls.empty());

  EXPECT_FALSE(core.ReleaseIfDetached("r1")) << "attached here: it keeps its notes";
  core.Detach("r1", link.get());
  EXPECT_TRUE(core.ReleaseIfDetached("r1"));
  EXPECT_TRUE(core.Find("r1")->instructions.empty());

  core.Learn("r9");  // closed membership: an unconfigured robot stays unknown
  EXPECT_FALSE(core.Find("r9").has_value());
  FleetCore open({false, 8, 250.0}, {});
  open.Learn("x");
  EXPECT_TRUE(open.Find("x").has_value());
}

// With replicas, the pending limit counts the ledger's notes of the robot with the core's own, each id once.
// Limit 2: the ledger holds "a" (sent elsewhere) and "b" (also here): 2 distinct, so "c" is REJECTED; with
// only "b" in the ledger, "c" is the second and is reserved.
TEST(FleetCoreTest, ThePendingLimitCountsTheLedgersNotesOnce) {
  FleetCore core({true, 2, 250.0}, {"r1"});
  FleetEffects fx;
  ASSERT_TRUE(core.Reserve("b", {"r1"}, {Turn(Direction::kLeft, 3, 8.0)}, 1, 1000, {}, "", &fx)[0].reserved);
  core.Commit("b", "r1", Status::Ok(), "", 2);
  const std::map<std::string, std::vector<std::string>> both{{"r1", {"a", "b"}}};
  std::vector<NoteResult> full =
      core.Reserve("c", {"r1"}, {Turn(Direction::kLeft, 3, 8.0)}, 3, 1000, {}, "", &fx, &both);
  EXPECT_EQ(full[0].state, NoteState::kRejected);
  EXPECT_NE(full[0].message.find("2 pending"), std::string::npos) << full[0].message;
  const std::map<std::string, std::vector<std::string>> mine{{"r1", {"b"}}};
  EXPECT_TRUE(
      core.Reserve("c", {"r1"}, {Turn(Direction::kLeft, 3, 8.0)}, 4, 1000, {}, "", &fx, &mine)[0].reserved);
}

// A note taken over from the store (a failover, or a restart) ages by the robot's odometry since the mark
// stored with its travel, however far the robot drove meanwhile. By hand: "left in 20 m" stored with 6 m
// travelled at the robot's odometry 106 m; the robot, connected here for the first time, reports 110 m: it
// drove 4 m since, so 20 - 6 - 4 = 10 m remain. Then 2 m more: 8 m. A note issued here starts at the odometry
// of its issue: reserved at 112 m (after an observation at 112), observed at 115 m: 3 m travelled.
// A note sent through a replica that does not hold the robot is reserved without an odometry mark (that
// replica has no telemetry). The holder marks it with the odometry it knows when it adopts the note, or at
// the robot's first observation, and stores that mark before the robot is told more (store_before_calls:
// FleetHub writes it synchronously, not through its write-behind queue): a later failover ages the note from
// it even when the holder's newer travel was not yet written.
TEST(FleetCoreTest, ANoteAdoptedWithoutAMarkIsMarkedAndStoredByItsHolder) {
  Log log;
  FleetCore core({true, 8, 250.0}, {"r1", "r2"});
  ASSERT_TRUE(core.Attach("r1", std::make_shared<FakeLink>("r1", &log), 0).ok());
  ASSERT_TRUE(core.Attach("r2", std::make_shared<FakeLink>("r2", &log), 0).ok());
  std::vector<Instruction> supervisor;
  RobotTelemetry t;
  t.odometry_m = 7.0;
  core.Observe("r1", t, 1, &supervisor);

  TrackedNote n = Note("n1", 20.0);
  ASSERT_FALSE(n.odometry_mark_m);
  const uint64_t revision = n.revision;
  FleetEffects fx = core.Adopt("r1", {n}, std::nullopt);
  ASSERT_EQ(fx.notes.size(), 1u) << "the mark is stored";
  EXPECT_EQ(fx.notes[0].odometry_mark_m, 7.0);
  EXPECT_EQ(fx.notes[0].revision, revision + 1);
  EXPECT_TRUE(fx.store_before_calls);
  t.odometry_m = 10.0;
  EXPECT_FALSE(core.Observe("r1", t, 2, &supervisor).store_before_calls) << "already marked";
  EXPECT_DOUBLE_EQ(core.Find("r1")->instructions[0].remaining_m, 17.0);  // 20 - (10 - 7)

  // r2 has not reported yet: no mark to give; its first observation gives it, credits no travel, and
  // stores it.
  TrackedNote m = Note("n2", 20.0);
  m.robot_id = "r2";
  EXPECT_TRUE(core.Adopt("r2", {m}, std::nullopt).notes.empty());
  t.odometry_m = 50.0;
  fx = core.Observe("r2", t, 3, &supervisor);
  ASSERT_EQ(fx.notes.size(), 1u);
  EXPECT_EQ(fx.notes[0].odometry_mark_m, 50.0);
  EXPECT_TRUE(fx.store_before_calls);
  EXPECT_DOUBLE_EQ(core.Find("r2")->instructions[0].remaining_m, 20.0);
  // A marked note is not stored again for travel that changes nothing.
  t.odometry_m = 50.5;
  fx = core.Observe("r2", t, 4, &supervisor);
  EXPECT_TRUE(fx.notes.empty());
  EXPECT_FALSE(fx.store_before_calls);
}

// A robot's odometry is forgotten when its stream goes: it may drive elsewhere (another replica, offline)
// before it comes back, so a note issued or adopted meanwhile is marked at its next report, not with the
// stale value (which would credit all the driving in between, 200 m here, and retire a 20 m note at once).
TEST(FleetCoreTest, ANoteIssuedWhileTheRobotIsAwayIsMarkedAtItsNextReport) {
  Log log;
  FleetCore core({true, 8, 250.0}, {"r1"});
  auto first = std::make_shared<FakeLink>("r1", &log);
  ASSERT_TRUE(core.Attach("r1", first, 0).ok());
  std::vector<Instruction> supervisor;
  RobotTelemetry t;
  t.odometry_m = 100.0;
  core.Observe("r1", t, 1, &supervisor);
  core.Detach("r1", first.get(), "gone");

  FleetEffects fx;
  std::vector<NoteResult> res =
      core.Reserve("n1", {"r1"}, {Turn(Direction::kRight, 2, 20.0)}, 2, 1'000'000'000, {}, "", &fx);
  ASSERT_TRUE(res[0].reserved);
  EXPECT_FALSE(res[0].reserved->odometry_mark_m) << "the robot's odometry is not known while it is away";
  core.Commit("n1", "r1", Status::Ok(), "", 3);

  ASSERT_TRUE(core.Attach("r1", std::make_shared<FakeLink>("r1", &log), 4).ok());
  EXPECT_TRUE(core.Adopt("r1", {Note("n2", 20.0)}, std::nullopt).notes.empty()) << "nothing to mark yet";
  t.odometry_m = 300.0;
  core.Observe("r1", t, 5, &supervisor);
  const std::vector<ActiveInstruction> all = core.Find("r1")->instructions;
  ASSERT_EQ(all.size(), 2u);
  EXPECT_DOUBLE_EQ(all[0].remaining_m, 20.0);
  EXPECT_DOUBLE_EQ(all[1].remaining_m, 20.0);
  t.odometry_m = 303.0;
  core.Observe("r1", t, 6, &supervisor);
  EXPECT_DOUBLE_EQ(core.Find("r1")->instructions[0].remaining_m, 17.0);
}

TEST(FleetCoreTest, ATakenOverNoteAgesByTheOdometrySinceItsMark) {
  Log log;
  FleetCore core({true, 8, 250.0}, {"r1"});
  auto link = std::make_shared<FakeLink>("r1", &log);
  ASSERT_TRUE(core.Attach("r1", link, 0).ok());
  TrackedNote n = Note("n1", 20.0);
  n.travelled_m = 6.0;
  n.odometry_mark_m = 106.0;
  core.Adopt("r1", {n}, std::nullopt);
  std::vector<Instruction> supervisor;
  RobotTelemetry t;
  t.odometry_m = 110.0;
  core.Observe("r1", t, 1, &supervisor);
  ASSERT_EQ(core.Find("r1")->instructions.size(), 1u);
  EXPECT_DOUBLE_EQ(core.Find("r1")->instructions[0].remaining_m, 10.0);
  t.odometry_m = 112.0;
  core.Observe("r1", t, 2, &supervisor);
  EXPECT_DOUBLE_EQ(core.Find("r1")->instructions[0].remaining_m, 8.0);

  FleetEffects fx;
  std::vector<NoteResult> res =
      core.Reserve("n2", {"r1"}, {Turn(Direction::kRight, 2, 9.0)}, 3, 1'000'000'000, {}, "", &fx);
  ASSERT_TRUE(res[0].reserved);
  EXPECT_EQ(res[0].reserved->odometry_mark_m, 112.0) << "stored with the odometry of its issue";
  core.Commit("n2", "r1", Status::Ok(), "", 4);
  t.odometry_m = 115.0;
  core.Observe("r1", t, 5, &supervisor);
  ASSERT_EQ(core.Find("r1")->instructions.size(), 2u);
  EXPECT_DOUBLE_EQ(core.Find("r1")->instructions[0].remaining_m, 5.0);  // 20 - 15
  EXPECT_DOUBLE_EQ(core.Find("r1")->instructions[1].remaining_m, 6.0);  // 9 - 3

  // A robot whose odometry restarted (it reports less than the mark) is credited with no travel, as within
  // one connection.
  TrackedNote again = Note("n3", 20.0);
  again.travelled_m = 6.0;
  again.odometry_mark_m = 500.0;
  core.Adopt("r1", {again}, std::nullopt);
  t.odometry_m = 116.0;
  core.Observe("r1", t, 6, &supervisor);
  const std::vector<ActiveInstruction> all = core.Find("r1")->instructions;
  auto n3 = std::find_if(all.begin(), all.end(),
                         [](const ActiveInstruction& a) { return a.instruction_id == "n3"; });
  ASSERT_NE(n3, all.end());
  EXPECT_DOUBLE_EQ(n3->remaining_m, 14.0);
}

// --- FleetHub: effects made in order, the store in the middle of SendInstruction, one failure policy.

struct HubEnv {
  Log log;
  FakeStore* store = nullptr;
  FakeSink sink;
  std::unique_ptr<FleetHub> hub;
  explicit HubEnv(std::vector<TrackedNote> stored = {}) {
    auto s = std::make_unique<FakeStore>(&log);
    store = s.get();
    for (TrackedNote& n : stored) s->notes[{n.instruction_id, n.robot_id}] = n;
    FleetHubOptions o;
    o.core.closed_membership = true;
    StatusOr<std::unique_ptr<FleetHub>> h = FleetHub::Create(o, {"r1", "r2"}, std::move(s), &sink);
    EXPECT_TRUE(h.ok()) << h.status().ToString();
    hub = *std::move(h);
  }
};

NoteRequest Request(const std::string& id, std::vector<std::string> robots) {
  NoteRequest r;
  r.instruction_id = id;
  r.robot_ids = std::move(robots);
  r.instructions = {Turn(Direction::kRight, 2, 5.0)};
  r.ttl_s = 60.0;
  r.what = "\"sharp right in 5 m\"";
  return r;
}

TEST(FleetHubTest, SendStoresTheNoteBeforeTheRobotHearsOfIt) {
  HubEnv env;
  auto link = std::make_shared<FakeLink>("r1", &env.log);
  StatusOr<FleetEffects> attach = env.hub->core().Attach("r1", link, 0);
  ASSERT_TRUE(attach.ok());
  env.hub->Run(*std::move(attach));
  env.log.lines.clear();
  StatusOr<NoteOutcome> out = env.hub->Send(Request("n1", {"r1", "r9"}));
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(out->instruction_id, "n1");
  ASSERT_EQ(out->results.size(), 2u);
  EXPECT_EQ(out->results[0].state, NoteState::kAccepted);
  EXPECT_EQ(out->results[1].state, NoteState::kUnknownRobot);
  EXPECT_EQ(out->results[1].message, "no such robot is configured");
  EXPECT_EQ(env.log.lines, (std::vector<std::string>{"store note n1 DELIVERY_STATE_ACCEPTED", "r1 list n1"}));
  // Delivered once written: the store gets the new state, watchers the event.
  env.hub->Run(env.hub->core().Delivered("r1", link->last_ids, 10));
  env.hub->Flush();  // later states are written by the hub's writer thread
  EXPECT_EQ(env.store->notes[std::make_pair(std::string("n1"), std::string("r1"))].state,
            NoteState::kDelivered);
  ASSERT_FALSE(env.sink.events.empty());
  EXPECT_EQ(env.sink.events.back().type, FleetEventType::kInstructionDelivered);
  // The audit log: unknown robot, then accepted, then delivered.
  ASSERT_EQ(env.store->audit.size(), 3u);
  EXPECT_EQ(env.store->audit[0].outcome, "DELIVERY_STATE_UNKNOWN_ROBOT");
  EXPECT_EQ(env.store->audit[1].outcome, "DELIVERY_STATE_ACCEPTED");
  EXPECT_EQ(env.store->audit[2].action, "deliver");
}

TEST(FleetHubTest, AStoreThatHangsHoldsUpNoOneButTheWriterAndOnlyTheNewestStateIsKept) {
  HubEnv env;
  auto link = std::make_shared<FakeLink>("r1", &env.log);
  env.hub->Run(*env.hub->core().Attach("r1", link, 0));
  ASSERT_TRUE(env.hub->Send(Request("n1", {"r1"})).ok());
  env.hub->Flush();
  env.store->Block(true);
  // Delivered and acknowledged while the store hangs: both return at once (else this test never ends).
  env.hub->Run(env.hub->core().Delivered("r1", link->last_ids, 10));
  env.hub->Run(env.hub->core().Acknowledged("r1", "n1", 11));
  EXPECT_EQ(env.hub->core().Find("r1")->instructions[0].state, NoteState::kAcknowledged);
  env.store->Block(false);
  env.hub->Flush();
  EXPECT_EQ(env.store->notes[std::make_pair(std::string("n1"), std::string("r1"))].state,
            NoteState::kAcknowledged);
  EXPECT_EQ(env.store->notes[std::make_pair(std::string("n1"), std::string("r1"))].revision, 3u);
}

TEST(FleetHubTest, BadRequestsNameTheProblem) {
  HubEnv env;
  NoteRequest r = Request("n1", {"r1"});
  r.ttl_s = 0.0;
  StatusOr<NoteOutcome> ttl = env.hub->Send(r);
  ASSERT_FALSE(ttl.ok());
  EXPECT_EQ(ttl.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(ttl.status().message().find("max_instruction_ttl_s"), std::string::npos);
  StatusOr<NoteOutcome> none = env.hub->Send(Request("n1", {}));
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().message(), "no robots addressed (robot_ids or all_robots)");
  StatusOr<EstopOutcome> stop = env.hub->EmergencyStop(true, "x", false, {});
  ASSERT_FALSE(stop.ok());
  EXPECT_EQ(stop.status().code(), StatusCode::kInvalidArgument);
}

TEST(FleetHubTest, AStoreFailureRejectsTheNoteButNeverHoldsBackAnEmergencyStop) {
  HubEnv env;
  auto link = std::make_shared<FakeLink>("r1", &env.log);
  env.hub->Run(*env.hub->core().Attach("r1", link, 0));
  env.hub->Flush();
  env.log.lines.clear();
  env.store->fail = UnavailableError("fleet store: connection refused");
  StatusOr<NoteOutcome> out = env.hub->Send(Request("n1", {"r1"}));
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->results[0].state, NoteState::kRejected);
  EXPECT_EQ(out->results[0].message, "fleet store: connection refused");
  EXPECT_TRUE(env.hub->core().Find("r1")->instructions.empty());  // not stored = not accepted
  for (const std::string& line : env.log.lines) EXPECT_EQ(line.find("r1 list"), std::string::npos) << line;

  env.log.lines.clear();
  StatusOr<EstopOutcome> stop = env.hub->EmergencyStop(true, "fire", true, {});
  ASSERT_TRUE(stop.ok());
  EXPECT_EQ(stop->robot_ids, (std::vector<std::string>{"r1", "r2"}));
  ASSERT_FALSE(env.log.lines.empty());
  EXPECT_EQ(env.log.lines[0], "r1 stop fire");  // the robot first, then the (failing) store
  EXPECT_FALSE(stop->stored.ok());
  EXPECT_NE(stop->stored.message().find("connection refused"), std::string::npos);
  EXPECT_NE(stop->stored.message().find("not recorded"), std::string::npos);
  EXPECT_TRUE(env.hub->core().Find("r2")->emergency_stopped);  // latched in memory all the same
}

TEST(FleetHubTest, AnIdTheStoreCannotLookUpIsRejectedLikeAFailedWrite) {
  HubEnv env;
  env.hub->Flush();
  env.store->fail_reads = UnavailableError("fleet store: timed out");
  StatusOr<NoteOutcome> out = env.hub->Send(Request("n1", {"r2", "r1"}));
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  ASSERT_EQ(out->results.size(), 2u);  // in the order addressed
  EXPECT_EQ(out->results[0].robot_id, "r2");
  EXPECT_EQ(out->results[0].state, NoteState::kRejected);
  EXPECT_EQ(out->results[0].message, "fleet store: timed out");
  EXPECT_EQ(out->results[1].robot_id, "r1");
  // Without a caller-chosen id there is nothing to look up: accepted.
  StatusOr<NoteOutcome> fresh = env.hub->Send(Request("", {"r1"}));
  ASSERT_TRUE(fresh.ok());
  EXPECT_EQ(fresh->results[0].state, NoteState::kAccepted);
  EXPECT_EQ(fresh->instruction_id.rfind("i-", 0), 0u);
}

TEST(FleetHubTest, CreateResumesActiveNotesAndIdsUsedBeforeAreNotAppliedAgain) {
  TrackedNote active = Note("kept", 20.0, /*expires_ns=*/INT64_MAX);
  TrackedNote retired = Note("done", 2.0);
  retired.state = NoteState::kRetired;
  HubEnv env({active, retired});
  ASSERT_EQ(env.hub->core().Find("r1")->instructions.size(), 1u);
  EXPECT_EQ(env.hub->core().Find("r1")->instructions[0].instruction_id, "kept");
  StatusOr<NoteOutcome> out = env.hub->Send(Request("done", {"r1"}));
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->results[0].state, NoteState::kRetired);
  EXPECT_EQ(out->results[0].message, "instruction_id already used: not applied again");
}

}  // namespace
}  // namespace pace::server
