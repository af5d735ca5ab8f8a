// The robot client against a real pace-server (test model) on loopback: forecasts arrive and are paired
// with their observation; when the server goes away the controller plans on Level-1 alone and keeps
// commanding motion; when the server returns on the same port the client reconnects and forecasts resume.
#include "pace/client/robot_client.h"

#include <gtest/gtest.h>

#include <grpcpp/generic/async_generic_service.h>
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <filesystem>
#include <thread>

#include "pace/client/local_controller.h"
#include "pace/server/server.h"

namespace pace::client {
namespace {

server::ServerConfig ServerConfigOn(const std::string& listen, const std::string& db) {
  server::ServerConfig c;
  c.listen = listen;
  c.metrics_listen = "";
  c.model_path = std::string(PACE_BINARY_DIR) + "/test_model/model";
  c.intra_op_threads = 1;
  c.fleet_db_path = db;
  c.shutdown_grace_s = 0.5;
  return c;
}

RobotObservation Obs() {
  RobotObservation o;
  o.level1 = OccupancyGrid::Filled(240, 240, 0.1f, kUnknown);
  for (int r = 100; r < 140; ++r) {
    for (int c = 100; c < 200; ++c) o.level1.Set(r, c, kFree);
  }
  o.g1 = {5.0, 0.0};  // 5 m ahead, inside the free corridor
  return o;
}

// Submits observations every 20 ms until `done()` or 30 s; returns whether `done()` became true.
template <typename Pred>
bool DriveUntil(RobotClient& client, Pred done) {
  for (int i = 0; i < 1500; ++i) {
    if (done()) return true;
    client.SubmitObservation(Obs());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

TEST(RobotClientTest, FallsBackToLevel1WhenTheServerDiesAndRecovers) {
  const std::string db =
      (std::filesystem::temp_directory_path() / ("client-test-" + std::to_string(::getpid()) + ".db"))
          .string();
  auto s1 = server::PaceServer::Start(ServerConfigOn("127.0.0.1:0", db));
  ASSERT_TRUE(s1.ok()) << s1.status().ToString();
  ASSERT_TRUE((*s1)->WaitUntilReady(std::chrono::seconds(120)).ok());
  const int port = (*s1)->port();

  ClientConfig cfg;
  cfg.server = "127.0.0.1:" + std::to_string(port);
  cfg.robot_id = "rover";
  cfg.observation_rate_hz = 20.0;
  cfg.forecast_stale_s = 5.0;  // generous: this test is about availability, not latency
  cfg.reconnect_initial_backoff_s = 0.05;
  cfg.reconnect_max_backoff_s = 0.2;
  auto client = RobotClient::Create(cfg);
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  (*client)->Start();
  LocalControllerConfig lc;
  lc.planner.num_rollouts = 128;
  auto ctl = LocalController::Create(lc);
  ASSERT_TRUE(ctl.ok());

  ASSERT_TRUE(DriveUntil(**client, [&] { return (*client)->FreshForecast().has_value(); }));
  auto f = (*client)->FreshForecast();
  EXPECT_EQ(f->forecast.level2.width(), 240u);
  EXPECT_GT(f->sequence, 0u);
  auto with = (*ctl)->Step(Obs(), Pose2D{}, Twist2D{}, f, false);
  ASSERT_TRUE(with.ok()) << with.status().ToString();
  EXPECT_TRUE(with->used_forecast);

  (*s1)->Shutdown();
  s1->reset();
  // The stream ends: no fresh forecast; the controller plans on Level-1 alone and still moves toward G1
  // (5 m straight ahead in free space: a positive forward speed).
  ASSERT_TRUE(DriveUntil(**client, [&] { return !(*client)->status().connected; }));
  EXPECT_FALSE((*client)->FreshForecast().has_value());
  Twist2D cmd;
  for (int i = 0; i < 5; ++i) {
    auto without = (*ctl)->Step(Obs(), Pose2D{}, cmd, (*client)->FreshForecast(), false);
    ASSERT_TRUE(without.ok()) << without.status().ToString();
    EXPECT_FALSE(without->used_forecast);
    cmd = without->command;
  }
  EXPECT_GT(cmd.v, 0.1);
  EXPECT_FALSE((*client)->status().last_error.empty());

  auto s2 = server::PaceServer::Start(ServerConfigOn("127.0.0.1:" + std::to_string(port), db));
  ASSERT_TRUE(s2.ok()) << s2.status().ToString();
  ASSERT_TRUE((*s2)->WaitUntilReady(std::chrono::seconds(120)).ok());
  const uint64_t before = (*client)->status().forecasts_received;
  ASSERT_TRUE(DriveUntil(**client, [&] {
    return (*client)->status().forecasts_received > before && (*client)->FreshForecast().has_value();
  }));
  EXPECT_GE((*client)->status().connects, 2);
  auto again = (*ctl)->Step(Obs(), Pose2D{}, cmd, (*client)->FreshForecast(), false);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->used_forecast);
  (*client)->Stop();
  (*s2)->Shutdown();
  std::filesystem::remove(db);
}

// A gRPC server that takes every call and never answers it: the client's stream opens and no welcome ever
// comes, as from a hung server process.
class HungServer {
 public:
  HungServer() {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    builder.RegisterAsyncGenericService(&service_);
    cq_ = builder.AddCompletionQueue();
    server_ = builder.BuildAndStart();
    if (server_ == nullptr) port_ = 0;
  }
  ~HungServer() {
    if (server_) server_->Shutdown(std::chrono::system_clock::now());
    cq_->Shutdown();
    void* tag = nullptr;
    bool ok = false;
    while (cq_->Next(&tag, &ok)) {
    }
  }
  int port() const { return port_; }

 private:
  grpc::AsyncGenericService service_;
  std::unique_ptr<grpc::ServerCompletionQueue> cq_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

// Several servers: the first entry takes the stream and never answers (a hung replica), the second serves.
// The client gives the first up after welcome_timeout_s and is served by the second; when that one goes away
// it tries the second once more (it had served), then the third, which serves.
TEST(RobotClientTest, WithSeveralServersTheRobotMovesToOneThatServes) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("client-failover-" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  HungServer hung;
  ASSERT_NE(hung.port(), 0);
  auto b = server::PaceServer::Start(ServerConfigOn("127.0.0.1:0", dir + "/b.db"));
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  ASSERT_TRUE((*b)->WaitUntilReady(std::chrono::seconds(120)).ok());
  auto c = server::PaceServer::Start(ServerConfigOn("127.0.0.1:0", dir + "/c.db"));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  ASSERT_TRUE((*c)->WaitUntilReady(std::chrono::seconds(120)).ok());
  const std::string hung_at = "127.0.0.1:" + std::to_string(hung.port());
  const std::string b_at = "127.0.0.1:" + std::to_string((*b)->port());
  const std::string c_at = "127.0.0.1:" + std::to_string((*c)->port());

  ClientConfig cfg;
  cfg.server = hung_at + "," + b_at + "," + c_at;
  cfg.robot_id = "rover";
  cfg.observation_rate_hz = 20.0;
  cfg.forecast_stale_s = 5.0;
  cfg.reconnect_initial_backoff_s = 0.05;
  cfg.reconnect_max_backoff_s = 0.2;
  cfg.welcome_timeout_s = 0.5;
  auto client = RobotClient::Create(cfg);
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  const auto t0 = std::chrono::steady_clock::now();
  (*client)->Start();
  ASSERT_TRUE(DriveUntil(**client, [&] { return (*client)->FreshForecast().has_value(); }));
  const double first_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ((*client)->status().server, b_at);
  EXPECT_EQ((*client)->status().connects, 1);
  EXPECT_EQ((*client)->status().last_error, hung_at + ": no welcome within 0.5 s");
  // It gave the silent one up after its welcome timeout, not gRPC's 20 s connect timeout.
  EXPECT_GE(first_s, cfg.welcome_timeout_s);
  EXPECT_LT(first_s, 10.0);

  (*b)->Shutdown();
  b->reset();
  const uint64_t before = (*client)->status().forecasts_received;
  ASSERT_TRUE(DriveUntil(**client, [&] {
    return (*client)->status().forecasts_received > before && (*client)->FreshForecast().has_value();
  }));
  // b once more (it had served), then the next entry, c; the silent one is not reached in between.
  EXPECT_EQ((*client)->status().server, c_at);
  EXPECT_EQ((*client)->status().connects, 2);
  (*client)->Stop();
  (*c)->Shutdown();
  std::filesystem::remove_all(dir);
}

TEST(RobotClientTest, EmergencyStopGivesAZeroCommand) {
  LocalControllerConfig lc;
  lc.planner.num_rollouts = 64;
  auto ctl = LocalController::Create(lc);
  ASSERT_TRUE(ctl.ok());
  auto out = (*ctl)->Step(Obs(), Pose2D{}, Twist2D{1.0, 0.0}, std::nullopt, /*emergency_stopped=*/true);
  ASSERT_TRUE(out.ok());
  EXPECT_TRUE(out->stopped);
  EXPECT_EQ(out->command.v, 0.0);
  EXPECT_EQ(out->command.omega, 0.0);
}

}  // namespace
}  // namespace pace::client
