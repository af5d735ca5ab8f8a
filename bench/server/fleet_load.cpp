#include "fleet_load.h"

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "load_common.h"
#include "pace/core/clock.h"
#include "pace/core/config.h"
#include "pace/core/version.h"
#include "pace/proto/convert.h"
#include "pace/v1/fleet.grpc.pb.h"

namespace pace::load {
namespace {

using Clock = std::chrono::steady_clock;

struct Robot {
  std::string id, token;
  std::vector<double> ages_ms;    // per forecast received
  std::vector<double> server_ms;  // the server's own receipt-to-send latency
  long long sent = 0, forecasts = 0, observation_errors = 0;
  long long acks = 0;  // written by the reader under the write lock
  std::string stream_status = "OK";
};

// Robot ids and tokens: from the auth file (first n by id) or, without one, load-robot-1..n, no token.
bool PickRobots(const FleetLoadOptions& o, std::vector<Robot>& robots) {
  robots.resize(static_cast<size_t>(o.robots));
  if (o.auth_file.empty()) {
    for (int i = 0; i < o.robots; ++i) robots[i].id = "load-robot-" + std::to_string(i + 1);
    return true;
  }
  StatusOr<std::string> text = ReadSettingFile("auth_file", o.auth_file);
  if (!text.ok()) {
    std::fprintf(stderr, "pace-load: %s\n", text.status().ToString().c_str());
    return false;
  }
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, false);
  if (j.is_discarded() || !j.contains("robots") || !j["robots"].is_object()) {
    std::fprintf(stderr, "pace-load: %s: expected {\"robots\": {id: token, ...}}\n", o.auth_file.c_str());
    return false;
  }
  std::map<std::string, std::string> table;  // sorted by id
  for (auto it = j["robots"].begin(); it != j["robots"].end(); ++it) {
    if (it.value().is_string()) table[it.key()] = it.value().get<std::string>();
  }
  if (static_cast<int>(table.size()) < o.robots) {
    std::fprintf(stderr, "pace-load: %s names %zu robots, --robots asks for %d\n", o.auth_file.c_str(),
                 table.size(), o.robots);
    return false;
  }
  auto it = table.begin();
  for (int i = 0; i < o.robots; ++i, ++it) {
    robots[i].id = it->first;
    robots[i].token = it->second;
  }
  return true;
}

void DriveRobot(const FleetLoadOptions& o, const std::string& target, int index, Clock::time_point start,
                Clock::time_point stop, Robot& robot) {
  grpc::ChannelArguments args;
  args.SetInt("pace.load.robot", index);  // a distinct argument: each robot gets its own connection
  auto channel = grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args);
  auto stub = v1::Fleet::NewStub(channel);
  grpc::ClientContext ctx;
  if (!robot.token.empty()) ctx.AddMetadata("authorization", "Bearer " + robot.token);
  std::unique_ptr<grpc::ClientReaderWriter<v1::RobotMessage, v1::FleetMessage>> stream = stub->Connect(&ctx);

  std::mutex mu;        // guards stamps and robot's counters
  std::mutex write_mu;  // one writer at a time: observations here, acknowledgements in the reader
  std::map<uint64_t, int64_t> stamps;  // sequence -> stamp, pruned as forecasts arrive
  std::atomic<bool> writing{true};
  std::thread reader([&] {
    v1::FleetMessage m;
    while (stream->Read(&m)) {
      const int64_t now = UnixNowNs();
      if (m.has_forecast()) {
        std::lock_guard<std::mutex> lock(mu);
        auto it = stamps.find(m.forecast().observation_sequence());
        if (it != stamps.end()) {
          robot.ages_ms.push_back(static_cast<double>(now - it->second) / 1e6);
          robot.server_ms.push_back(m.forecast().latency_ms());
          ++robot.forecasts;
          stamps.erase(stamps.begin(), std::next(it));  // older ones were superseded
        }
      } else if (m.has_error()) {
        std::lock_guard<std::mutex> lock(mu);
        ++robot.observation_errors;
      } else if (m.has_instructions()) {
        std::lock_guard<std::mutex> lock(write_mu);
        for (const v1::ActiveInstruction& a : m.instructions().instructions()) {
          if (!writing) break;
          v1::RobotMessage ack;
          ack.mutable_ack()->set_instruction_id(a.instruction_id());
          if (stream->Write(ack)) ++robot.acks;
        }
      }
    }
  });

  v1::RobotMessage hello;
  hello.mutable_hello()->set_robot_id(robot.id);
  hello.mutable_hello()->set_client_version(std::string("pace-load ") + kVersionString);
  bool ok;
  {
    // Under write_mu too: the reader may acknowledge an instruction list before this write has completed.
    std::lock_guard<std::mutex> lock(write_mu);
    ok = stream->Write(hello);
  }
  v1::RobotMessage obs;
  proto::GridToProto(SyntheticLevel1(index), obs.mutable_observation()->mutable_level1());
  const double period_s = 1.0 / o.rate_hz;
  // Robots start spread over one period, as independent robots would.
  auto next = start + std::chrono::duration_cast<Clock::duration>(
                          std::chrono::duration<double>(period_s * index / o.robots));
  for (uint64_t seq = 1; ok; ++seq) {
    std::this_thread::sleep_until(next);
    if (Clock::now() >= stop) break;
    v1::Observation* ob = obs.mutable_observation();
    ob->set_sequence(seq);
    const double x = 0.5 * static_cast<double>(seq) * period_s;  // driving at 0.5 m/s along +x
    ob->mutable_level1_subgoal()->set_x(3.0);
    ob->mutable_level1_subgoal()->set_y(0.0);
    ob->mutable_pose()->set_x(x);
    ob->mutable_velocity()->set_v(0.5);
    ob->set_odometry_m(x);
    const int64_t stamp = UnixNowNs();
    ob->set_stamp_unix_ns(stamp);
    {
      std::lock_guard<std::mutex> lock(mu);
      stamps[seq] = stamp;
    }
    {
      std::lock_guard<std::mutex> lock(write_mu);
      ok = stream->Write(obs);
    }
    if (ok) ++robot.sent;
    next += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_s));
  }
  {
    std::lock_guard<std::mutex> lock(write_mu);
    writing = false;
    stream->WritesDone();
  }
  if (ok) {
    // Forecasts for the last observations may still be in flight: give them a moment, then hang up.
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    ctx.TryCancel();
  }  // else the server ended the stream (its status is read below)
  reader.join();
  const grpc::Status s = stream->Finish();
  std::lock_guard<std::mutex> lock(mu);
  if (!s.ok() && s.error_code() != grpc::StatusCode::CANCELLED) {
    robot.stream_status =
        std::string(StatusCodeName(static_cast<StatusCode>(s.error_code()))) + ": " + s.error_message();
  }
}

}  // namespace

int RunFleetLoad(const FleetLoadOptions& o) {
  const std::vector<std::string> targets = Targets(o.target);  // robot i connects to i mod n
  if (targets.empty()) {
    std::fprintf(stderr, "pace-load: --target is empty\n");
    return 2;
  }
  std::vector<Robot> robots;
  if (!PickRobots(o, robots)) return 2;
  const auto start = Clock::now() + std::chrono::milliseconds(200);
  const auto stop =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds));
  std::vector<std::thread> threads;
  for (int i = 0; i < o.robots; ++i) {
    threads.emplace_back([&, i] {
      DriveRobot(o, targets[static_cast<size_t>(i) % targets.size()], i, start, stop, robots[i]);
    });
  }
  for (auto& t : threads) t.join();

  std::printf(
      "\n| robot | sent | forecasts | no forecast | age p50 ms | age p95 ms | age p99 ms | server p99 ms | "
      "errors | stream |\n|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<double> all_ages;
  long long sent = 0, got = 0, errors = 0;
  double worst_p99 = 0.0;
  bool every_robot_served = true;
  for (const Robot& r : robots) {
    const double p99 = Percentile(r.ages_ms, 99);
    std::printf("| %s | %lld | %lld | %.1f%% | %.1f | %.1f | %.1f | %.1f | %lld | %s |\n", r.id.c_str(),
                r.sent, r.forecasts,
                r.sent ? 100.0 * static_cast<double>(r.sent - r.forecasts) / r.sent : 0.0,
                Percentile(r.ages_ms, 50), Percentile(r.ages_ms, 95), p99, Percentile(r.server_ms, 99),
                r.observation_errors, r.stream_status.c_str());
    all_ages.insert(all_ages.end(), r.ages_ms.begin(), r.ages_ms.end());
    sent += r.sent;
    got += r.forecasts;
    errors += r.observation_errors;
    worst_p99 = std::max(worst_p99, p99);
    every_robot_served &= r.forecasts > 0;
  }
  std::printf(
      "\n| run | robots | Hz each | observations/s | forecasts/s | age p50 ms | age p99 ms | worst robot p99 "
      "ms | "
      "errors |\n|---|---|---|---|---|---|---|---|---|\n");
  std::printf("| %s | %d | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %lld |\n",
              o.label.empty() ? "-" : o.label.c_str(), o.robots, o.rate_hz, sent / o.seconds, got / o.seconds,
              Percentile(all_ages, 50), Percentile(all_ages, 99), worst_p99, errors);
  return every_robot_served ? 0 : 1;
}

}  // namespace pace::load
