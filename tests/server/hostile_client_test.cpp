// Hostile clients against a real pace-server (server/README.md, "Hostile clients"): a robot that stops
// reading its stream, a robot flooding observations, hundreds of idle streams, messages just under and far
// over the size limit, many wrong tokens. Each test checks the defined outcome for the attacker and that a
// well-behaved robot keeps getting its forecasts; it prints that robot's forecast round-trip p50/p99 during
// the attack and in a "normal" phase with the same legitimate load (a robot streaming at the attacker's
// rate and reading), so the difference is the attack's own cost (bench/results/reliability.md quotes them).
// Timings are printed, never asserted.
// Every wait has a deadline.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "../support/fleet_fixture.h"
#include "pace/proto/convert.h"
#include "pace/v1/fleet.grpc.pb.h"

namespace pace::server {
namespace {

using namespace fleet_test;  // NOLINT(build/namespaces): the fixture is this file's vocabulary
using SteadyClock = std::chrono::steady_clock;

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return -1.0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  return v[i];
}

// A well-behaved robot: one observation, then wait for its forecast; `n` round trips in milliseconds.
// Fails the test (and returns what it has) when a forecast does not come within kWait.
std::vector<double> RoundTrips(TestRobot* robot, uint64_t* seq, int n) {
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    const uint64_t s = ++*seq;
    const auto t0 = SteadyClock::now();
    EXPECT_TRUE(robot->Write(Observation(s, 0.01 * static_cast<double>(s))));
    auto f = robot->WaitFor([s](const v1::FleetMessage& m) {
      return m.has_forecast() && m.forecast().observation_sequence() == s;
    });
    EXPECT_TRUE(f) << "no forecast for observation " << s;
    if (!f) return ms;
    ms.push_back(std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count());
  }
  return ms;
}

// Writes observations to `robot` at `hz` from a thread of its own until destroyed: the same load as an
// attacker's, from a robot that behaves, for the "normal" figures.
class PacedRobot {
 public:
  PacedRobot(TestRobot* robot, double hz)
      : thread_([this, robot, hz] {
          for (uint64_t s = 1; !stop_.load(); ++s) {
            if (!robot->Write(Observation(s, 0.01 * static_cast<double>(s)))) return;
            std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / hz));
          }
        }) {}
  ~PacedRobot() {
    stop_.store(true);
    thread_.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

void Report(const std::string& scenario, const std::vector<double>& normal,
            const std::vector<double>& attack) {
  std::printf(
      "hostile: %-28s good robot forecast round trip p50 %.1f ms p99 %.1f ms; normal p50 %.1f p99 %.1f"
      " (n=%zu, %zu)\n",
      scenario.c_str(), Percentile(attack, 0.5), Percentile(attack, 0.99), Percentile(normal, 0.5),
      Percentile(normal, 0.99), attack.size(), normal.size());
  ::testing::Test::RecordProperty("attack_p99_ms", std::to_string(Percentile(attack, 0.99)));
  ::testing::Test::RecordProperty("normal_p99_ms", std::to_string(Percentile(normal, 0.99)));
}

bool WaitConnected(int port, const std::string& robot, bool connected) {
  return WaitForRobot(port, robot,
                      [connected](const v1::RobotStatus& r) { return r.connected() == connected; });
}

// Each test: a pace-server (its config set by the test first), the well-behaved robot r2 on it, and its
// round trips before the attack.
class HostileClientTest : public ::testing::Test {
 protected:
  // Starts the server with env.config and connects r2. Call with ASSERT_NO_FATAL_FAILURE.
  void StartServerAndGoodRobot() {
    server = StartReady(env.config);
    ASSERT_TRUE(server);
    good = std::make_unique<TestRobot>(port(), "r2", "t2");
    ASSERT_TRUE(good->WaitFor(IsWelcome()));
  }
  int port() const { return server->port(); }
  std::vector<double> GoodRoundTrips(int n) { return RoundTrips(good.get(), &seq_, n); }

  Env env;
  std::unique_ptr<PaceServer> server;
  std::unique_ptr<TestRobot> good;

 private:
  uint64_t seq_ = 0;
};

TEST_F(HostileClientTest, ARobotThatStopsReadingIsDroppedVisiblyAndTheOthersGoOn) {
  env.config.robot_write_timeout_s = 1.0;
  ASSERT_NO_FATAL_FAILURE(StartServerAndGoodRobot());
  std::vector<double> normal;
  {
    // Normal: r1 streams at 10 Hz and reads.
    TestRobot r1(port(), "r1", "t1", /*send_hello=*/true, /*own_connection=*/true);
    ASSERT_TRUE(r1.WaitFor(IsWelcome()));
    PacedRobot paced(&r1, 10.0);
    normal = GoodRoundTrips(30);
  }
  ASSERT_TRUE(WaitConnected(port(), "r1", false));

  // The supervisor watches, with a deadline on the whole watch.
  auto watch_stub = Stub(port());
  grpc::ClientContext wctx;
  wctx.AddMetadata("authorization", "Bearer sup");
  wctx.set_deadline(std::chrono::system_clock::now() + kWait);
  auto watch = watch_stub->WatchFleet(&wctx, {});

  // r1 says hello and streams observations (within the rate limit) but never reads: forecasts fill its
  // flow-control window and the server's write waits.
  auto stub = v1::Fleet::NewStub(OwnChannel(port()));
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer t1");
  auto stream = stub->Connect(&ctx);
  v1::RobotMessage hello;
  hello.mutable_hello()->set_robot_id("r1");
  ASSERT_TRUE(stream->Write(hello));
  ASSERT_TRUE(WaitConnected(port(), "r1", true));
  std::atomic<bool> stop{false};
  std::thread flood([&] {
    for (uint64_t s = 1; !stop.load(); ++s) {
      if (!stream->Write(Observation(s, 0.01 * static_cast<double>(s)))) return;  // the server dropped it
      std::this_thread::sleep_for(std::chrono::milliseconds(100));                // 10 Hz
    }
  });
  const std::vector<double> attack = GoodRoundTrips(30);

  // The supervisor sees r1 disconnected, with the reason.
  v1::FleetEvent e;
  std::string why;
  while (why.empty() && watch->Read(&e)) {
    if (e.type() == v1::FLEET_EVENT_TYPE_DISCONNECTED && e.robot_id() == "r1") why = e.message();
  }
  EXPECT_NE(why.find("not reading its stream"), std::string::npos) << "disconnect event: \"" << why << "\"";
  EXPECT_TRUE(WaitConnected(port(), "r1", false));
  stop.store(true);
  ctx.TryCancel();
  flood.join();
  stream->Finish();
  wctx.TryCancel();
  watch->Finish();
  // The rest of the fleet went on, and r1 can come back.
  EXPECT_EQ(GoodRoundTrips(5).size(), 5u);
  TestRobot back(port(), "r1", "t1");
  EXPECT_TRUE(back.WaitFor(IsWelcome()));
  Report("robot not reading", normal, attack);
}

TEST_F(HostileClientTest, AnObservationFloodIsReadAtTheRateLimitAndNothingIsRefused) {
  env.config.max_robot_message_hz = 20.0;
  ASSERT_NO_FATAL_FAILURE(StartServerAndGoodRobot());
  TestRobot flooder(port(), "r1", "t1", /*send_hello=*/true, /*own_connection=*/true);
  ASSERT_TRUE(flooder.WaitFor(IsWelcome()));
  // Normal: r2 alone (r1 connected and quiet) and, below, another robot at the limit of 20 Hz.
  const std::vector<double> normal = GoodRoundTrips(30);
  std::vector<double> at_limit;
  {
    TestRobot paced_r1(port(), "r3", "t3", /*send_hello=*/true, /*own_connection=*/true);
    ASSERT_TRUE(paced_r1.WaitFor(IsWelcome()));
    PacedRobot paced(&paced_r1, 20.0);
    at_limit = GoodRoundTrips(30);
  }

  // Observations written as fast as the stream takes them, while the good robot makes 30 round trips.
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> sent{0};
  const auto t0 = SteadyClock::now();
  std::thread flood([&] {
    const v1::RobotMessage obs = Observation(1, 0.0);
    v1::RobotMessage m = obs;
    for (uint64_t s = 1; !stop.load(); ++s) {
      m.mutable_observation()->set_sequence(s);
      if (!flooder.Write(m)) return;
      sent.store(s);
    }
  });
  const std::vector<double> attack = GoodRoundTrips(30);
  stop.store(true);
  flood.join();
  const double seconds = std::chrono::duration<double>(SteadyClock::now() - t0).count();
  const uint64_t written = sent.load();
  // The server reads in order, so the newest observation it has answered says how far it has read.
  uint64_t read_up_to = 0;
  flooder.Count([&](const v1::FleetMessage& m) {
    if (m.has_forecast()) read_up_to = std::max<uint64_t>(read_up_to, m.forecast().observation_sequence());
    return false;
  });
  std::printf(
      "hostile: flood wrote %llu observations in %.1f s (%.0f/s); the server had read %llu (%.0f/s)"
      " against max_robot_message_hz 20\n",
      static_cast<unsigned long long>(written), seconds, static_cast<double>(written) / seconds,
      static_cast<unsigned long long>(read_up_to), static_cast<double>(read_up_to) / seconds);
  // At most 20/s plus one second of burst (and a forecast can lag the read by one observation). What the
  // flooder wrote beyond that waits in its own and the transports' HTTP/2 buffers: flow control holds it.
  EXPECT_GT(read_up_to, 0u);
  EXPECT_LE(static_cast<double>(read_up_to), 20.0 * seconds + 20.0 + 2.0);
  EXPECT_GT(written, read_up_to + 10) << "the flood did not exceed the limit: the test proves nothing";
  // Nothing was refused and the stream is open: the flooder is still connected and still answered.
  EXPECT_EQ(flooder.Count([](const v1::FleetMessage& m) { return m.has_error(); }), 0);
  EXPECT_TRUE(WaitConnected(port(), "r1", true));
  EXPECT_TRUE(flooder.WaitFor([&](const v1::FleetMessage& m) {
    return m.has_forecast() && m.forecast().observation_sequence() > read_up_to;
  }));
  Report("robot at its 20 Hz limit", normal, at_limit);
  Report("observation flood", at_limit, attack);
}

TEST_F(HostileClientTest, HundredsOfIdleStreamsCostTheOthersNothing) {
  ASSERT_NO_FATAL_FAILURE(StartServerAndGoodRobot());
  const std::vector<double> normal = GoodRoundTrips(30);

  // 300 connections, each with an open Connect stream carrying a valid token and nothing else (no hello).
  constexpr int kIdle = 300;
  struct Idle {
    std::unique_ptr<v1::Fleet::Stub> stub;
    grpc::ClientContext ctx;
    std::unique_ptr<grpc::ClientReaderWriter<v1::RobotMessage, v1::FleetMessage>> stream;
  };
  std::vector<std::unique_ptr<Idle>> idle;
  for (int i = 0; i < kIdle; ++i) {
    auto c = std::make_unique<Idle>();
    c->stub = v1::Fleet::NewStub(OwnChannel(port()));
    c->ctx.AddMetadata("authorization", "Bearer t3");
    c->stream = c->stub->Connect(&c->ctx);
    idle.push_back(std::move(c));
  }
  const std::vector<double> attack = GoodRoundTrips(30);
  // The server still answers supervisors and new robots.
  EXPECT_TRUE(WaitConnected(port(), "r2", true));
  TestRobot another(port(), "r1", "t1");
  EXPECT_TRUE(another.WaitFor(IsWelcome()));
  for (auto& c : idle) c->ctx.TryCancel();
  for (auto& c : idle) c->stream->Finish();
  Report("300 idle streams", normal, attack);
}

TEST_F(HostileClientTest, MessagesJustUnderTheLimitGetAnErrorAndFarOverItEndOnlyThatStream) {
  env.config.max_message_bytes = 1 << 20;
  ASSERT_NO_FATAL_FAILURE(StartServerAndGoodRobot());
  const std::vector<double> normal = GoodRoundTrips(20);

  // Just under 1 MiB: a 1000 x 1000 grid. gRPC takes it; the forecaster's shape check refuses it by name and
  // the stream goes on.
  {
    TestRobot r1(port(), "r1", "t1");
    ASSERT_TRUE(r1.WaitFor(IsWelcome()));
    v1::RobotMessage big = Observation(1, 0.0);
    proto::GridToProto(OccupancyGrid::Filled(1000, 1000, 0.1f, kUnknown),
                       big.mutable_observation()->mutable_level1());
    ASSERT_LT(big.ByteSizeLong(), static_cast<size_t>(env.config.max_message_bytes));
    ASSERT_TRUE(r1.Write(big));
    auto err = r1.WaitFor([](const v1::FleetMessage& m) { return m.has_error(); });
    ASSERT_TRUE(err);
    EXPECT_EQ(err->error().code(), static_cast<int>(StatusCode::kInvalidArgument));
    EXPECT_NE(err->error().message().find("level1"), std::string::npos) << err->error().message();
    ASSERT_TRUE(r1.Write(Observation(2, 0.1)));
    EXPECT_TRUE(r1.WaitFor([](const v1::FleetMessage& m) {
      return m.has_forecast() && m.forecast().observation_sequence() == 2u;
    }));
  }
  // Eight times the limit: gRPC ends that stream with RESOURCE_EXHAUSTED; the others are untouched.
  std::vector<double> attack;
  {
    TestRobot r1(port(), "r1", "t1");
    ASSERT_TRUE(r1.WaitFor(IsWelcome()));
    v1::RobotMessage huge = Observation(1, 0.0);
    proto::GridToProto(OccupancyGrid::Filled(2900, 2900, 0.1f, kUnknown),
                       huge.mutable_observation()->mutable_level1());
    ASSERT_GT(huge.ByteSizeLong(), 8u * static_cast<size_t>(env.config.max_message_bytes));
    r1.Write(huge);
    attack = GoodRoundTrips(20);
    EXPECT_EQ(r1.WaitEnd().error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  }
  TestRobot again(port(), "r1", "t1");
  EXPECT_TRUE(again.WaitFor(IsWelcome()));
  Report("message 8x over the limit", normal, attack);
}

TEST_F(HostileClientTest, ManyWrongTokensAreRefusedAndTheRightOnesStillWork) {
  ASSERT_NO_FATAL_FAILURE(StartServerAndGoodRobot());
  const std::vector<double> normal = GoodRoundTrips(30);

  // 2000 supervisor calls with wrong tokens (the right one's prefixes and extensions among them) from two
  // threads, while the good robot streams.
  std::atomic<int> refused{0}, other{0};
  auto guess = [&](int from) {
    auto stub = Stub(port());
    const std::vector<std::string> wrong = {"su",  "s", "supx", "sup ",
                                            "t1x", "",  "Sup",  std::string(4096, 'x')};
    for (int i = from; i < 2000; i += 2) {
      grpc::ClientContext ctx;
      ctx.AddMetadata("authorization", "Bearer " + wrong[i % wrong.size()]);
      ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
      v1::ListRobotsResponse list;
      const grpc::Status s = stub->ListRobots(&ctx, {}, &list);
      (s.error_code() == grpc::StatusCode::UNAUTHENTICATED ? refused : other).fetch_add(1);
    }
  };
  std::thread a(guess, 0), b(guess, 1);
  const std::vector<double> attack = GoodRoundTrips(30);
  a.join();
  b.join();
  EXPECT_EQ(refused.load(), 2000);
  EXPECT_EQ(other.load(), 0);
  EXPECT_TRUE(WaitConnected(port(), "r2", true));  // the supervisor token still works
  Report("2000 wrong tokens", normal, attack);
}

}  // namespace
}  // namespace pace::server
