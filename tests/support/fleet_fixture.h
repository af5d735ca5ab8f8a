// tests/support/fleet_fixture.h — a real pace-server with the test model for the Fleet tests, and a robot
// that records every message it receives. Used by fleet_service_test and hostile_client_test.
//
//   Env env;                                          // auth file (r1..r3, supervisor "sup"), SQLite file
//   auto server = StartReady(env.config);             // waits for health SERVING
//   TestRobot r1(server->port(), "r1", "t1");
//   ASSERT_TRUE(r1.WaitFor(IsWelcome()));
//
// Waits are on received messages with a deadline (kWait), never fixed sleeps.
#pragma once

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "pace/proto/convert.h"
#include "pace/server/server.h"
#include "pace/v1/fleet.grpc.pb.h"

namespace pace::server::fleet_test {

inline constexpr auto kWait = std::chrono::seconds(30);

inline std::string TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   (name + "-" + std::to_string(::getpid()) + "-" +
                    std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  std::filesystem::create_directories(dir);
  return dir.string();
}

struct Env {
  std::string dir = TempDir("fleet-test");
  ServerConfig config;
  Env() {
    std::ofstream(dir + "/auth.json")
        << R"({"supervisor_token": "sup", "robots": {"r1": "t1", "r2": "t2", "r3": "t3"}})";
    config.listen = "127.0.0.1:0";
    config.metrics_listen = "";
    config.model_path = std::string(PACE_BINARY_DIR) + "/test_model/model";
    config.intra_op_threads = 1;
    config.max_queue_delay_ms = 2;
    config.auth_file = dir + "/auth.json";
    config.fleet_db_path = dir + "/fleet.db";
    config.shutdown_grace_s = 1.0;
  }
  ~Env() { std::filesystem::remove_all(dir); }
};

inline std::unique_ptr<PaceServer> StartReady(const ServerConfig& c) {
  auto s = PaceServer::Start(c);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  if (!s.ok()) return nullptr;
  Status ready = (*s)->WaitUntilReady(std::chrono::seconds(120));
  EXPECT_TRUE(ready.ok()) << ready.ToString();
  return *std::move(s);
}

inline std::unique_ptr<v1::Fleet::Stub> Stub(int port) {
  return v1::Fleet::NewStub(
      grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
}

// A channel with a connection of its own (channels otherwise share one per address).
inline std::shared_ptr<grpc::Channel> OwnChannel(int port) {
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials(),
                                   args);
}

inline OccupancyGrid Corridor() {
  OccupancyGrid g = OccupancyGrid::Filled(240, 240, 0.1f, kUnknown);
  for (int r = 110; r < 130; ++r) {
    for (int c = 100; c < 170; ++c) g.Set(r, c, kFree);
  }
  return g;
}

inline v1::RobotMessage Observation(uint64_t seq, double odometry_m, bool bad_grid = false) {
  v1::RobotMessage m;
  v1::Observation* o = m.mutable_observation();
  o->set_sequence(seq);
  o->set_stamp_unix_ns(1);
  proto::GridToProto(Corridor(), o->mutable_level1());
  if (bad_grid) o->mutable_level1()->set_width(17);  // cells no longer match width x height
  o->mutable_level1_subgoal()->set_x(3.0);
  o->mutable_pose()->set_x(odometry_m);
  o->set_odometry_m(odometry_m);
  return m;
}

// A robot: one Connect stream and a reader thread recording every message.
class TestRobot {
 public:
  // `own_connection`: a TCP connection of its own, as a robot has, rather than the one the test's channels
  // share (a robot that floods its stream must not hold the others' flow control in a test either).
  TestRobot(int port, const std::string& id, const std::string& token, bool send_hello = true,
            bool own_connection = false)
      : stub_(own_connection ? v1::Fleet::NewStub(OwnChannel(port)) : Stub(port)) {
    if (!token.empty()) ctx_.AddMetadata("authorization", "Bearer " + token);
    stream_ = stub_->Connect(&ctx_);
    if (send_hello) {
      v1::RobotMessage h;
      h.mutable_hello()->set_robot_id(id);
      stream_->Write(h);
    }
    reader_ = std::thread([this] {
      v1::FleetMessage m;
      while (stream_->Read(&m)) {
        std::lock_guard<std::mutex> lock(mu_);
        msgs_.push_back(m);
        cv_.notify_all();
      }
      std::lock_guard<std::mutex> lock(mu_);
      ended_ = true;
      cv_.notify_all();
    });
  }
  ~TestRobot() { Close(); }

  bool Write(const v1::RobotMessage& m) { return stream_->Write(m); }
  grpc::Status Close() {
    if (closed_) return status_;
    closed_ = true;
    ctx_.TryCancel();
    reader_.join();
    status_ = stream_->Finish();
    return status_;
  }
  // Waits until the stream ends; returns its status.
  grpc::Status WaitEnd() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait_for(lock, kWait, [&] { return ended_; });
    lock.unlock();
    closed_ = true;
    reader_.join();
    status_ = stream_->Finish();
    return status_;
  }
  // Waits for a message satisfying `pred`; returns it (or nullopt on timeout / end of stream).
  std::optional<v1::FleetMessage> WaitFor(const std::function<bool(const v1::FleetMessage&)>& pred) {
    std::unique_lock<std::mutex> lock(mu_);
    std::optional<v1::FleetMessage> found;
    cv_.wait_for(lock, kWait, [&] {
      for (const auto& m : msgs_) {
        if (pred(m)) {
          found = m;
          return true;
        }
      }
      return ended_;
    });
    return found;
  }
  // How many messages received so far satisfy `pred`.
  int Count(const std::function<bool(const v1::FleetMessage&)>& pred) {
    std::lock_guard<std::mutex> lock(mu_);
    return static_cast<int>(std::count_if(msgs_.begin(), msgs_.end(), pred));
  }
  bool SawInstruction(const std::string& id) {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& m : msgs_) {
      if (!m.has_instructions()) continue;
      for (const auto& a : m.instructions().instructions()) {
        if (a.instruction_id() == id) return true;
      }
    }
    return false;
  }

 private:
  std::unique_ptr<v1::Fleet::Stub> stub_;
  grpc::ClientContext ctx_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::RobotMessage, v1::FleetMessage>> stream_;
  std::thread reader_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<v1::FleetMessage> msgs_;
  bool ended_ = false;
  bool closed_ = false;
  grpc::Status status_;
};

inline auto HasInstruction(const std::string& id) {
  return [id](const v1::FleetMessage& m) {
    if (!m.has_instructions()) return false;
    for (const auto& a : m.instructions().instructions()) {
      if (a.instruction_id() == id) return true;
    }
    return false;
  };
}
inline auto IsWelcome() {
  return [](const v1::FleetMessage& m) { return m.has_welcome(); };
}

// ListRobots as the supervisor (token "sup"), with a 5 s deadline.
inline grpc::Status SupervisorListRobots(int port, v1::ListRobotsResponse* list) {
  auto stub = Stub(port);
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer sup");
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  return stub->ListRobots(&ctx, {}, list);
}

// Polls ListRobots until `robot_id`'s status satisfies `pred`, or kWait passes; returns whether it did.
inline bool WaitForRobot(int port, const std::string& robot_id,
                         const std::function<bool(const v1::RobotStatus&)>& pred) {
  const auto deadline = std::chrono::steady_clock::now() + kWait;
  while (std::chrono::steady_clock::now() < deadline) {
    v1::ListRobotsResponse list;
    if (SupervisorListRobots(port, &list).ok()) {
      for (const auto& r : list.robots()) {
        if (r.robot_id() == robot_id && pred(r)) return true;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling an RPC, not a timing
  }
  return false;
}

inline grpc::Status Send(int port, const std::string& token, std::vector<std::string> robots,
                         const std::string& text, const std::string& id, v1::SendInstructionResponse* resp,
                         double ttl = 60.0) {
  auto stub = Stub(port);
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer " + token);
  v1::SendInstructionRequest req;
  for (const auto& r : robots) req.add_robot_ids(r);
  req.set_text(text);
  req.set_instruction_id(id);
  req.set_ttl_s(ttl);
  return stub->SendInstruction(&ctx, req, resp);
}

}  // namespace pace::server::fleet_test
