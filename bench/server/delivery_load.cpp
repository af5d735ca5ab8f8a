#include "delivery_load.h"

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "load_common.h"
#include "pace/core/version.h"
#include "pace/v1/fleet.grpc.pb.h"

namespace pace::load {
namespace {

using Clock = std::chrono::steady_clock;

// What every robot's reader records, under one lock: when each note id and each stop was first seen.
struct Arrivals {
  std::mutex mu;
  std::condition_variable cv;
  std::map<std::string, Clock::time_point> notes;  // instruction id -> first list holding it
  std::map<std::string, std::map<std::string, Clock::time_point>> stops;  // reason -> robot -> engaged
  std::map<std::string, bool> stopped;                                    // robot -> engaged now
  int welcomed = 0;
};

class Robot {
 public:
  Robot(const std::string& target, const std::string& id, int index, Arrivals* arrivals)
      : id_(id), arrivals_(arrivals) {
    grpc::ChannelArguments args;
    args.SetInt("pace.load.robot", index);  // each robot on its own connection
    stub_ = v1::Fleet::NewStub(grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args));
    stream_ = stub_->Connect(&ctx_);
    v1::RobotMessage hello;
    hello.mutable_hello()->set_robot_id(id_);
    hello.mutable_hello()->set_client_version(std::string("pace-load ") + kVersionString);
    {
      std::lock_guard<std::mutex> lock(write_mu_);
      stream_->Write(hello);
    }
    reader_ = std::thread([this] { Read(); });
  }
  ~Robot() {
    ctx_.TryCancel();
    reader_.join();
  }

 private:
  void Read() {
    v1::FleetMessage m;
    while (stream_->Read(&m)) {
      const Clock::time_point now = Clock::now();
      if (m.has_welcome()) {
        std::lock_guard<std::mutex> lock(arrivals_->mu);
        ++arrivals_->welcomed;
        arrivals_->cv.notify_all();
      } else if (m.has_instructions()) {
        {
          std::lock_guard<std::mutex> lock(arrivals_->mu);
          for (const v1::ActiveInstruction& a : m.instructions().instructions()) {
            arrivals_->notes.emplace(a.instruction_id(), now);
          }
          arrivals_->cv.notify_all();
        }
        std::lock_guard<std::mutex> lock(write_mu_);
        for (const v1::ActiveInstruction& a : m.instructions().instructions()) {
          v1::RobotMessage ack;
          ack.mutable_ack()->set_instruction_id(a.instruction_id());
          stream_->Write(ack);
        }
      } else if (m.has_emergency_stop()) {
        std::lock_guard<std::mutex> lock(arrivals_->mu);
        arrivals_->stopped[id_] = m.emergency_stop().engaged();
        if (m.emergency_stop().engaged()) arrivals_->stops[m.emergency_stop().reason()].emplace(id_, now);
        arrivals_->cv.notify_all();
      }
    }
  }

  const std::string id_;
  Arrivals* const arrivals_;
  std::unique_ptr<v1::Fleet::Stub> stub_;
  grpc::ClientContext ctx_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::RobotMessage, v1::FleetMessage>> stream_;
  std::mutex write_mu_;
  std::thread reader_;
};

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

}  // namespace

int RunDeliveryLoad(const DeliveryLoadOptions& o) {
  Arrivals arrivals;
  const std::vector<std::string> targets = Targets(o.target);  // robot i connects to i mod n
  if (targets.empty()) {
    std::fprintf(stderr, "pace-load: --target is empty\n");
    return 2;
  }
  std::vector<std::string> ids;
  std::vector<std::unique_ptr<Robot>> robots;
  for (int i = 0; i < o.robots; ++i) {
    ids.push_back("delivery-robot-" + std::to_string(i + 1));
    robots.push_back(
        std::make_unique<Robot>(targets[static_cast<size_t>(i) % targets.size()], ids.back(), i, &arrivals));
  }
  {
    std::unique_lock<std::mutex> lock(arrivals.mu);
    if (!arrivals.cv.wait_for(lock, std::chrono::seconds(30),
                              [&] { return arrivals.welcomed == o.robots; })) {
      std::fprintf(stderr, "pace-load: %d of %d robots welcomed by %s\n", arrivals.welcomed, o.robots,
                   o.target.c_str());
      return 2;
    }
  }
  // The supervisor's view must show every robot before the clock starts (presence is written about once a
  // second on the other replica).
  auto supervisor =
      v1::Fleet::NewStub(grpc::CreateChannel(o.send_through, grpc::InsecureChannelCredentials()));
  const auto listed_by = Clock::now() + std::chrono::seconds(30);
  for (;;) {
    grpc::ClientContext ctx;
    v1::ListRobotsRequest req;
    v1::ListRobotsResponse resp;
    int connected = 0;
    if (supervisor->ListRobots(&ctx, req, &resp).ok()) {
      for (const v1::RobotStatus& r : resp.robots()) connected += r.connected() ? 1 : 0;
    }
    if (connected >= o.robots) break;
    if (Clock::now() > listed_by) {
      std::fprintf(stderr, "pace-load: %s lists %d of %d robots connected\n", o.send_through.c_str(),
                   connected, o.robots);
      return 2;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }

  const std::string run = std::to_string(std::chrono::system_clock::now().time_since_epoch().count());
  std::vector<double> note_ms;
  int notes_lost = 0;
  for (int i = 0; i < o.notes; ++i) {
    const std::string id = "delivery-" + run + "-" + std::to_string(i);
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    v1::SendInstructionRequest req;
    req.set_instruction_id(id);
    req.add_robot_ids(ids[static_cast<size_t>(i % o.robots)]);
    req.set_text("left in 40 m");
    req.set_ttl_s(2.0);  // expires soon, so no robot reaches its limit of pending notes
    v1::SendInstructionResponse resp;
    const Clock::time_point t0 = Clock::now();
    const grpc::Status s = supervisor->SendInstruction(&ctx, req, &resp);
    if (!s.ok() || resp.results_size() != 1 || resp.results(0).state() != v1::DELIVERY_STATE_ACCEPTED) {
      ++notes_lost;
      continue;
    }
    std::unique_lock<std::mutex> lock(arrivals.mu);
    if (arrivals.cv.wait_for(lock, std::chrono::seconds(5), [&] { return arrivals.notes.count(id) > 0; })) {
      note_ms.push_back(Ms(arrivals.notes[id] - t0));
    } else {
      ++notes_lost;
    }
  }

  std::vector<double> stop_ms, round_max_ms;
  int stops_lost = 0;
  for (int k = 0; k < o.stops; ++k) {
    const std::string reason = "delivery " + run + " " + std::to_string(k);
    for (bool engage : {true, false}) {
      grpc::ClientContext ctx;
      ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
      v1::EmergencyStopRequest req;
      req.set_engage(engage);
      req.set_reason(engage ? reason : "");
      for (const std::string& id : ids) req.add_robot_ids(id);
      v1::EmergencyStopResponse resp;
      const Clock::time_point t0 = Clock::now();
      if (!supervisor->EmergencyStop(&ctx, req, &resp).ok()) {
        ++stops_lost;
        break;
      }
      std::unique_lock<std::mutex> lock(arrivals.mu);
      const bool all = arrivals.cv.wait_for(lock, std::chrono::seconds(5), [&] {
        if (engage) return static_cast<int>(arrivals.stops[reason].size()) == o.robots;
        for (const std::string& id : ids) {
          if (arrivals.stopped[id]) return false;
        }
        return true;
      });
      if (!engage) continue;
      if (!all) ++stops_lost;
      double worst = 0.0;
      for (const auto& [robot, at] : arrivals.stops[reason]) {
        stop_ms.push_back(Ms(at - t0));
        worst = std::max(worst, stop_ms.back());
      }
      round_max_ms.push_back(worst);
    }
  }
  robots.clear();

  std::printf(
      "\n| run | robots | notes | note p50 ms | note p99 ms | lost | stops | stop p50 ms | stop p99 ms | "
      "slowest robot per stop p50 ms | lost |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::printf("| %s | %d | %zu | %.2f | %.2f | %d | %zu | %.2f | %.2f | %.2f | %d |\n",
              o.label.empty() ? "-" : o.label.c_str(), o.robots, note_ms.size(), Percentile(note_ms, 50),
              Percentile(note_ms, 99), notes_lost, round_max_ms.size(), Percentile(stop_ms, 50),
              Percentile(stop_ms, 99), Percentile(round_max_ms, 50), stops_lost);
  return notes_lost == 0 && stops_lost == 0 ? 0 : 1;
}

}  // namespace pace::load
