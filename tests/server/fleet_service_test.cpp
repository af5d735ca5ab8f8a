// The Fleet service end to end: a real pace-server on a loopback port the OS picks (the test model), real
// gRPC robot streams and supervisor calls, an auth file and a SQLite database in a temporary directory.
// Waits are on received messages (with a generous timeout), never fixed sleeps.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "../support/fleet_fixture.h"
#include "../support/redis_server.h"
#include "pace/proto/convert.h"
#include "pace/server/redis_fleet_store.h"
#include "pace/server/server.h"
#include "pace/v1/fleet.grpc.pb.h"

namespace pace::server {
namespace {

using namespace fleet_test;  // NOLINT(build/namespaces): the fixture is this file's vocabulary

TEST(FleetServiceTest, InstructionsReachExactlyTheAddressedRobots) {
  Env env;
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  TestRobot r1(server->port(), "r1", "t1"), r2(server->port(), "r2", "t2"), r3(server->port(), "r3", "t3");
  for (TestRobot* r : {&r1, &r2, &r3}) ASSERT_TRUE(r->WaitFor(IsWelcome()));
  v1::SendInstructionResponse resp;
  ASSERT_TRUE(Send(server->port(), "sup", {"r1", "r2", "nobody"}, "sharp right in 5 m", "to-12", &resp).ok());
  ASSERT_EQ(resp.results_size(), 3);
  EXPECT_EQ(resp.results(0).state(), v1::DELIVERY_STATE_ACCEPTED);
  EXPECT_EQ(resp.results(1).state(), v1::DELIVERY_STATE_ACCEPTED);
  EXPECT_EQ(resp.results(2).state(), v1::DELIVERY_STATE_UNKNOWN_ROBOT);
  ASSERT_EQ(resp.parsed_size(), 1);  // "sharp" = severity 2, 5 m = medium (short is < 5 m)
  EXPECT_EQ(resp.parsed(0).severity(), 2);
  EXPECT_EQ(resp.parsed(0).direction(), v1::DIRECTION_RIGHT);
  auto got1 = r1.WaitFor(HasInstruction("to-12"));
  ASSERT_TRUE(got1);
  EXPECT_DOUBLE_EQ(got1->instructions().instructions(0).remaining_distance_m(), 5.0);
  ASSERT_TRUE(r2.WaitFor(HasInstruction("to-12")));
  // r3 gets a later instruction of its own; by then it has not seen the first one (one stream, in order).
  ASSERT_TRUE(Send(server->port(), "sup", {"r3"}, "left in 3 m", "to-3", &resp).ok());
  ASSERT_TRUE(r3.WaitFor(HasInstruction("to-3")));
  EXPECT_FALSE(r3.SawInstruction("to-12"));
  // The same for r1: a note sent to it after to-3 arrives first, so to-3 would have come before it.
  ASSERT_TRUE(Send(server->port(), "sup", {"r1"}, "right in 4 m", "to-1-later", &resp).ok());
  ASSERT_TRUE(r1.WaitFor(HasInstruction("to-1-later")));
  EXPECT_FALSE(r1.SawInstruction("to-3"));
}

TEST(FleetServiceTest, RobotsCannotActAsAnotherRobotOrAsTheSupervisor) {
  Env env;
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  {
    TestRobot imposter(server->port(), "r2", "t1");  // r1's token, r2's name
    EXPECT_EQ(imposter.WaitEnd().error_code(), grpc::StatusCode::PERMISSION_DENIED);
  }
  {
    TestRobot anonymous(server->port(), "r1", "");
    EXPECT_EQ(anonymous.WaitEnd().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    TestRobot wrong(server->port(), "r1", "not-a-token");
    EXPECT_EQ(wrong.WaitEnd().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    TestRobot supervisor_as_robot(server->port(), "r1", "sup");
    EXPECT_EQ(supervisor_as_robot.WaitEnd().error_code(), grpc::StatusCode::PERMISSION_DENIED);
  }
  v1::SendInstructionResponse resp;
  EXPECT_EQ(Send(server->port(), "t1", {"r2"}, "left in 3 m", "x", &resp).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(Send(server->port(), "", {"r2"}, "left in 3 m", "x", &resp).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  auto stub = Stub(server->port());
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer t2");
  v1::ListRobotsResponse list;
  EXPECT_EQ(stub->ListRobots(&ctx, {}, &list).error_code(), grpc::StatusCode::PERMISSION_DENIED);
}

TEST(FleetServiceTest, BadObservationsGetErrorsWhileTheStreamAndOtherRobotsGoOn) {
  Env env;
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  TestRobot r1(server->port(), "r1", "t1"), r2(server->port(), "r2", "t2");
  ASSERT_TRUE(r1.WaitFor(IsWelcome()));
  ASSERT_TRUE(r2.WaitFor(IsWelcome()));
  ASSERT_TRUE(r1.Write(Observation(1, 0.0, /*bad_grid=*/true)));
  ASSERT_TRUE(r2.Write(Observation(1, 0.0)));
  auto err = r1.WaitFor([](const v1::FleetMessage& m) { return m.has_error(); });
  ASSERT_TRUE(err);
  EXPECT_EQ(err->error().observation_sequence(), 1u);
  EXPECT_EQ(err->error().code(), 3);  // INVALID_ARGUMENT
  EXPECT_NE(err->error().message().find("level1"), std::string::npos) << err->error().message();
  // The same stream goes on: a good observation gets a forecast stamped with its sequence; r2 unaffected.
  ASSERT_TRUE(r1.Write(Observation(2, 0.1)));
  auto f1 = r1.WaitFor([](const v1::FleetMessage& m) { return m.has_forecast(); });
  ASSERT_TRUE(f1);
  EXPECT_EQ(f1->forecast().observation_sequence(), 2u);
  EXPECT_EQ(f1->forecast().forecast().level2().width(), 240u);
  auto f2 = r2.WaitFor([](const v1::FleetMessage& m) { return m.has_forecast(); });
  ASSERT_TRUE(f2);
  EXPECT_EQ(f2->forecast().observation_sequence(), 1u);
  // A sequence that does not increase is refused, naming both numbers.
  ASSERT_TRUE(r1.Write(Observation(2, 0.2)));
  auto err2 = r1.WaitFor(
      [](const v1::FleetMessage& m) { return m.has_error() && m.error().observation_sequence() == 2; });
  ASSERT_TRUE(err2);
  EXPECT_NE(err2->error().message().find("not above"), std::string::npos);
}

TEST(FleetServiceTest, InstructionDistanceFollowsOdometryAndRetiresWhenPassed) {
  Env env;
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  TestRobot r1(server->port(), "r1", "t1");
  ASSERT_TRUE(r1.WaitFor(IsWelcome()));
  ASSERT_TRUE(r1.Write(Observation(1, 10.0)));  // odometry 10 m when the note is issued
  ASSERT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) { return m.has_forecast(); }));
  v1::SendInstructionResponse resp;
  ASSERT_TRUE(Send(server->port(), "sup", {"r1"}, "square left in 12 m", "n1", &resp).ok());
  ASSERT_TRUE(r1.WaitFor(HasInstruction("n1")));
  // 4 m driven: 12 - 4 = 8 m left, medium.
  ASSERT_TRUE(r1.Write(Observation(2, 14.0)));
  auto upd = r1.WaitFor([](const v1::FleetMessage& m) {
    return m.has_instructions() && m.instructions().instructions_size() == 1 &&
           m.instructions().instructions(0).remaining_distance_m() == 8.0;
  });
  ASSERT_TRUE(upd);
  EXPECT_EQ(upd->instructions().instructions(0).instruction().distance(), v1::DISTANCE_BIN_MEDIUM);
  // 13.5 m driven: 1.5 m past the turn (margin 1 m): retired, the list is empty.
  ASSERT_TRUE(r1.Write(Observation(3, 23.5)));
  ASSERT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) {
    return m.has_instructions() && m.instructions().instructions_size() == 0;
  }));
}

TEST(FleetServiceTest, DisconnectedRobotGetsPendingInstructionsOnReconnect) {
  Env env;
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  {
    TestRobot r1(server->port(), "r1", "t1");
    ASSERT_TRUE(r1.WaitFor(IsWelcome()));
  }
  v1::SendInstructionResponse resp;
  ASSERT_TRUE(Send(server->port(), "sup", {"r1"}, "hairpin right in 7 m", "pending-1", &resp).ok());
  ASSERT_EQ(resp.results(0).state(), v1::DELIVERY_STATE_ACCEPTED);
  TestRobot again(server->port(), "r1", "t1");
  auto got = again.WaitFor(HasInstruction("pending-1"));
  ASSERT_TRUE(got);
  EXPECT_EQ(got->instructions().instructions(0).instruction().severity(), 1);  // hairpin = 1
  // Acknowledge; ListRobots then reports ACKNOWLEDGED.
  v1::RobotMessage ack;
  ack.mutable_ack()->set_instruction_id("pending-1");
  ASSERT_TRUE(again.Write(ack));
  EXPECT_TRUE(WaitForRobot(server->port(), "r1", [](const v1::RobotStatus& r) {
    return r.instructions_size() == 1 && r.instructions(0).state() == v1::DELIVERY_STATE_ACKNOWLEDGED;
  }));
}

TEST(FleetServiceTest, ServerRestartKeepsAcceptedInstructionsAndTheAuditLog) {
  Env env;
  {
    auto server = StartReady(env.config);
    ASSERT_TRUE(server);
    v1::SendInstructionResponse resp;
    ASSERT_TRUE(Send(server->port(), "sup", {"r2"}, "easy left in 20 m", "survives", &resp).ok());
    ASSERT_EQ(resp.results(0).state(), v1::DELIVERY_STATE_ACCEPTED);
    server->Shutdown();
  }
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  TestRobot r2(server->port(), "r2", "t2");
  auto got = r2.WaitFor(HasInstruction("survives"));
  ASSERT_TRUE(got);
  EXPECT_EQ(got->instructions().instructions(0).instruction().severity(), 5);  // easy = 5
  // The audit log in the database has the send (written by the first server).
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(env.config.fleet_db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  ASSERT_EQ(
      sqlite3_prepare_v2(db,
                         "SELECT COUNT(*) FROM audit WHERE action = 'send' AND instruction_id = 'survives' "
                         "AND robot_id = 'r2' AND outcome = 'DELIVERY_STATE_ACCEPTED'",
                         -1, &q, nullptr),
      SQLITE_OK);
  ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(q, 0), 1);
  sqlite3_finalize(q);
  sqlite3_close(db);
}

TEST(FleetServiceTest, ExpiredInstructionsAreReportedNotLost) {
  Env env;
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  auto stub = Stub(server->port());
  grpc::ClientContext wctx;
  wctx.AddMetadata("authorization", "Bearer sup");
  wctx.set_deadline(std::chrono::system_clock::now() + kWait);  // Read returns false at the latest then
  auto watch = stub->WatchFleet(&wctx, {});
  v1::SendInstructionResponse resp;
  ASSERT_TRUE(Send(server->port(), "sup", {"r3"}, "left in 30 m", "short-lived", &resp, /*ttl=*/0.2).ok());
  v1::FleetEvent e;
  bool expired = false;
  while (!expired && watch->Read(&e)) {
    expired = e.type() == v1::FLEET_EVENT_TYPE_INSTRUCTION_EXPIRED && e.instruction_id() == "short-lived";
  }
  EXPECT_TRUE(expired);
  wctx.TryCancel();
  watch->Finish();
}

// A robot clock an hour ahead or behind changes nothing: the server ages observations and expires notes
// by its own clock (an observation's stamp_unix_ns is the robot's, and only the robot reads it back). Each
// robot gets its forecasts, and a 1 s note expires for both, neither at once nor never.
TEST(FleetServiceTest, RobotClocksAheadOrBehindChangeNothing) {
  Env env;
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  TestRobot ahead(server->port(), "r1", "t1"), behind(server->port(), "r2", "t2");
  ASSERT_TRUE(ahead.WaitFor(IsWelcome()));
  ASSERT_TRUE(behind.WaitFor(IsWelcome()));
  const int64_t now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                             std::chrono::system_clock::now().time_since_epoch())
                             .count();
  const int64_t hour_ns = 3600LL * 1000 * 1000 * 1000;
  for (auto [robot, stamp] : {std::pair{&ahead, now_ns + hour_ns}, std::pair{&behind, now_ns - hour_ns}}) {
    v1::RobotMessage m = Observation(1, 0.0);
    m.mutable_observation()->set_stamp_unix_ns(stamp);
    ASSERT_TRUE(robot->Write(m));
    EXPECT_TRUE(robot->WaitFor([](const v1::FleetMessage& f) {
      return f.has_forecast() && f.forecast().observation_sequence() == 1u;
    }));
  }
  auto stub = Stub(server->port());
  grpc::ClientContext wctx;
  wctx.AddMetadata("authorization", "Bearer sup");
  wctx.set_deadline(std::chrono::system_clock::now() + kWait);
  auto watch = stub->WatchFleet(&wctx, {});
  v1::SendInstructionResponse resp;
  const auto sent = std::chrono::steady_clock::now();
  ASSERT_TRUE(Send(server->port(), "sup", {"r1", "r2"}, "left in 30 m", "skewed", &resp, /*ttl=*/1.0).ok());
  EXPECT_TRUE(ahead.WaitFor(HasInstruction("skewed")));
  EXPECT_TRUE(behind.WaitFor(HasInstruction("skewed")));
  std::set<std::string> expired;
  v1::FleetEvent e;
  while (expired.size() < 2 && watch->Read(&e)) {
    if (e.type() == v1::FLEET_EVENT_TYPE_INSTRUCTION_EXPIRED && e.instruction_id() == "skewed") {
      expired.insert(e.robot_id());
    }
  }
  EXPECT_EQ(expired, (std::set<std::string>{"r1", "r2"}));
  EXPECT_GE(std::chrono::steady_clock::now() - sent, std::chrono::milliseconds(1000)) << "expired early";
  wctx.TryCancel();
  watch->Finish();
}

TEST(FleetServiceTest, EmergencyStopReachesEveryRobotAndIsLatched) {
  Env env;
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  TestRobot r1(server->port(), "r1", "t1"), r2(server->port(), "r2", "t2");
  ASSERT_TRUE(r1.WaitFor(IsWelcome()));
  ASSERT_TRUE(r2.WaitFor(IsWelcome()));
  auto stub = Stub(server->port());
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer sup");
  v1::EmergencyStopRequest req;
  req.set_engage(true);
  req.set_all_robots(true);
  req.set_reason("test");
  v1::EmergencyStopResponse resp;
  ASSERT_TRUE(stub->EmergencyStop(&ctx, req, &resp).ok());
  EXPECT_EQ(resp.robot_ids_size(), 3);  // every configured robot, connected or not
  const auto engaged = [](const v1::FleetMessage& m) {
    return m.has_emergency_stop() && m.emergency_stop().engaged();
  };
  ASSERT_TRUE(r1.WaitFor(engaged));
  ASSERT_TRUE(r2.WaitFor(engaged));
  // r3 was offline: it gets the latched stop as soon as it connects.
  TestRobot r3(server->port(), "r3", "t3");
  ASSERT_TRUE(r3.WaitFor(engaged));
}

grpc::Status View(int port, const std::string& token, const std::string& robot_id, v1::RobotView* view) {
  auto stub = Stub(port);
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer " + token);
  v1::GetRobotViewRequest req;
  req.set_robot_id(robot_id);
  return stub->GetRobotView(&ctx, req, view);
}

TEST(FleetServiceTest, RobotViewHasTheLatestObservationAndTheForecastWithItsFrame) {
  Env env;
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  v1::RobotView view;
  // Before anything arrived: a configured robot has a view with neither observation nor forecast.
  ASSERT_TRUE(View(server->port(), "sup", "r1", &view).ok());
  EXPECT_EQ(view.status().robot_id(), "r1");
  EXPECT_FALSE(view.has_observation());
  EXPECT_FALSE(view.has_forecast());
  EXPECT_EQ(view.forecast_sent_unix_ns(), 0);

  TestRobot r1(server->port(), "r1", "t1");
  ASSERT_TRUE(r1.WaitFor(IsWelcome()));
  v1::RobotMessage first = Observation(1, 2.0);  // pose x = odometry = 2 m
  first.mutable_observation()->mutable_velocity()->set_v(0.75);
  ASSERT_TRUE(r1.Write(first));
  auto f1 = r1.WaitFor([](const v1::FleetMessage& m) { return m.has_forecast(); });
  ASSERT_TRUE(f1);
  // The forecast answers observation 1, so its frame is that observation's pose (2, 0).
  ASSERT_TRUE(View(server->port(), "sup", "r1", &view).ok());
  ASSERT_TRUE(view.has_forecast());
  EXPECT_EQ(view.forecast().observation_sequence(), 1u);
  EXPECT_EQ(view.forecast().forecast().level2().cells(), f1->forecast().forecast().level2().cells());
  EXPECT_EQ(view.forecast_pose().x(), 2.0);
  EXPECT_GT(view.forecast_sent_unix_ns(), 0);
  EXPECT_EQ(view.status().velocity().v(), 0.75);

  // A second observation at 3 m replaces the first in the view, grid and G1 as the robot sent them.
  v1::RobotMessage second = Observation(2, 3.0);
  ASSERT_TRUE(r1.Write(second));
  ASSERT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) {
    return m.has_forecast() && m.forecast().observation_sequence() == 2;
  }));
  ASSERT_TRUE(View(server->port(), "sup", "r1", &view).ok());
  EXPECT_EQ(view.observation().sequence(), 2u);
  EXPECT_EQ(view.observation().pose().x(), 3.0);
  EXPECT_EQ(view.observation().level1_subgoal().x(), 3.0);
  EXPECT_EQ(view.observation().level1().cells(), second.observation().level1().cells());
  EXPECT_EQ(view.status().pose().x(), 3.0);
}

TEST(FleetServiceTest, RobotViewRefusesUnknownRobotsAndNonSupervisors) {
  Env env;
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  v1::RobotView view;
  grpc::Status s = View(server->port(), "sup", "nobody", &view);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(s.error_message().find("\"nobody\""), std::string::npos) << s.error_message();
  EXPECT_EQ(View(server->port(), "sup", "", &view).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(View(server->port(), "t1", "r1", &view).error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(View(server->port(), "wrong", "r1", &view).error_code(), grpc::StatusCode::UNAUTHENTICATED);
}

// --- The Redis store (--fleet-redis): the same service with its state outside the process.

TEST(FleetServiceTest, WithRedisAcceptedInstructionsSurviveAServerRestartAndARedisKill) {
  Env env;
  testing::RedisServer redis(PACE_REDIS_SERVER, env.dir);
  ASSERT_EQ(redis.Start(), "");
  env.config.fleet_redis = redis.address();
  {
    auto server = StartReady(env.config);
    ASSERT_TRUE(server);
    v1::SendInstructionResponse resp;
    ASSERT_TRUE(Send(server->port(), "sup", {"r2"}, "easy left in 20 m", "survives", &resp).ok());
    ASSERT_EQ(resp.results(0).state(), v1::DELIVERY_STATE_ACCEPTED);
    server->Shutdown();
  }
  redis.Kill();  // SIGKILL: only the append-only file keeps the note
  ASSERT_EQ(redis.Start(), "");
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  TestRobot r2(server->port(), "r2", "t2");
  auto got = r2.WaitFor(HasInstruction("survives"));
  ASSERT_TRUE(got);
  EXPECT_EQ(got->instructions().instructions(0).instruction().severity(), 5);  // easy = 5
  // The audit log is in Redis: the send, written by the first server.
  RedisStoreConfig rc;
  rc.address = redis.address();
  auto store = OpenRedisFleetStore(rc);
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  auto audit = (*store)->ReadAudit();
  ASSERT_TRUE(audit.ok());
  int sends = 0;
  for (const AuditEntry& e : *audit) {
    sends += e.action == "send" && e.instruction_id == "survives" && e.outcome == "DELIVERY_STATE_ACCEPTED";
  }
  EXPECT_EQ(sends, 1);
}

// The SQLite store on a full disk, made real by a size limit (SQLite answers "database or disk is full"
// exactly as when the disk is): the same policy as with Redis down. Notes are accepted until the file is
// full, then REJECTED with the store's message; an emergency stop still reaches the robot at once and the
// answer says it was not recorded; forecasts go on.
TEST(FleetServiceTest, WithAFullDatabaseNotesAreRejectedAndEmergencyStopsStillReachTheRobots) {
  Env env;
  env.config.fleet_db_max_bytes = 64 * 1024;
  env.config.max_active_notes_per_robot = 1000;
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  TestRobot r1(server->port(), "r1", "t1");
  ASSERT_TRUE(r1.WaitFor(IsWelcome()));
  v1::SendInstructionResponse resp;
  int accepted = 0;
  std::string rejected;
  for (int i = 0; i < 1000 && rejected.empty(); ++i) {
    resp.Clear();
    ASSERT_TRUE(Send(server->port(), "sup", {"r1"}, "sharp left in 40 m then right in 60 m", "", &resp).ok());
    ASSERT_EQ(resp.results_size(), 1);
    if (resp.results(0).state() == v1::DELIVERY_STATE_ACCEPTED) {
      ++accepted;
    } else {
      EXPECT_EQ(resp.results(0).state(), v1::DELIVERY_STATE_REJECTED);
      rejected = resp.results(0).message();
    }
  }
  EXPECT_GT(accepted, 10) << "the limit leaves room for some notes";
  EXPECT_NE(rejected.find("full"), std::string::npos) << "rejected with \"" << rejected << "\"";
  const std::string rejected_id = resp.instruction_id();
  auto stub = Stub(server->port());
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer sup");
  v1::EmergencyStopRequest req;
  req.set_engage(true);
  req.set_all_robots(true);
  // A reason long enough to need new pages (a short row could still fit in a page the rejected notes left
  // free, and would be recorded).
  req.set_reason("disk full " + std::string(20000, '.'));
  v1::EmergencyStopResponse stop;
  ASSERT_TRUE(stub->EmergencyStop(&ctx, req, &stop).ok());
  ASSERT_TRUE(r1.WaitFor(
      [](const v1::FleetMessage& m) { return m.has_emergency_stop() && m.emergency_stop().engaged(); }));
  auto error = ctx.GetServerTrailingMetadata().find("pace-store-error");
  ASSERT_NE(error, ctx.GetServerTrailingMetadata().end());
  EXPECT_NE(std::string(error->second.data(), error->second.size()).find("full"), std::string::npos);
  EXPECT_NE(stop.store_error().find("full"), std::string::npos)
      << "store_error \"" << stop.store_error() << "\"";
  ASSERT_TRUE(r1.Write(Observation(1, 0.0)));
  ASSERT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) { return m.has_forecast(); }));
  // The rejected note never reached the robot: an instruction list carrying it would have been queued when
  // it was sent, before this forecast was even asked for, and the stream delivers in order.
  EXPECT_FALSE(r1.SawInstruction(rejected_id));
}

TEST(FleetServiceTest, WithRedisDownInstructionsAreRejectedAndEmergencyStopsStillReachTheRobots) {
  Env env;
  testing::RedisServer redis(PACE_REDIS_SERVER, env.dir);
  ASSERT_EQ(redis.Start(), "");
  env.config.fleet_redis = redis.address();
  auto server = StartReady(env.config);
  ASSERT_TRUE(server);
  TestRobot r1(server->port(), "r1", "t1");
  ASSERT_TRUE(r1.WaitFor(IsWelcome()));
  redis.Kill();
  // Not stored = not accepted, and the supervisor is told why, naming the store.
  v1::SendInstructionResponse resp;
  ASSERT_TRUE(Send(server->port(), "sup", {"r1"}, "left in 3 m", "", &resp).ok());
  ASSERT_EQ(resp.results_size(), 1);
  EXPECT_EQ(resp.results(0).state(), v1::DELIVERY_STATE_REJECTED);
  EXPECT_NE(resp.results(0).message().find(redis.address()), std::string::npos) << resp.results(0).message();
  // An emergency stop that cannot be recorded still reaches the robot, and the answer says what failed.
  auto stub = Stub(server->port());
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer sup");
  v1::EmergencyStopRequest req;
  req.set_engage(true);
  req.add_robot_ids("r1");
  req.set_reason("store down");
  v1::EmergencyStopResponse stop;
  ASSERT_TRUE(stub->EmergencyStop(&ctx, req, &stop).ok());
  ASSERT_EQ(stop.robot_ids_size(), 1);
  ASSERT_TRUE(r1.WaitFor(
      [](const v1::FleetMessage& m) { return m.has_emergency_stop() && m.emergency_stop().engaged(); }));
  auto error = ctx.GetServerTrailingMetadata().find("pace-store-error");
  ASSERT_NE(error, ctx.GetServerTrailingMetadata().end());
  EXPECT_NE(std::string(error->second.data(), error->second.size()).find("not recorded"), std::string::npos);
  // The other robots' streams and the server go on: r1 still gets forecasts.
  ASSERT_TRUE(r1.Write(Observation(1, 0.0)));
  ASSERT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) { return m.has_forecast(); }));
}

}  // namespace
}  // namespace pace::server
