#include "fleet_service.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include "auth.h"
#include "pace/core/clock.h"
#include "pace/core/version.h"
#include "pace/language/parser.h"
#include "pace/proto/convert.h"
#include "pace/server/fleet_core.h"
#include "pace/server/fleet_hub.h"
#include "pace/server/redis_fleet_store.h"
#include "pace/server/sqlite_fleet_store.h"
#include "pace/server/write_queue.h"
#include "pace/v1/fleet.grpc.pb.h"

// Locks: gRPC may run a reaction (OnWriteDone, OnDone) inline inside StartWrite() or Finish(), so neither is
// ever called with a lock held. The fleet core never calls out while holding its registry mutex: it returns
// FleetEffects, which FleetHub::Run makes after the lock is released. Streams and watchers are held by
// shared_ptr (the registry's copy, the stream's own until OnDone, the batcher item's while it is queued), so
// an effect never reaches a deleted reactor.

namespace pace::server {
namespace {

double MsSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

grpc::Status ToGrpc(StatusCode code, const std::string& message) {
  return proto::ToGrpcStatus(Status(code, message));
}

v1::DeliveryState ToProto(NoteState s) { return static_cast<v1::DeliveryState>(static_cast<int>(s)); }

void ToProto(const std::vector<ActiveInstruction>& list,
             google::protobuf::RepeatedPtrField<v1::ActiveInstruction>* out) {
  for (const ActiveInstruction& a : list) {
    v1::ActiveInstruction* m = out->Add();
    m->set_instruction_id(a.instruction_id);
    proto::InstructionToProto(a.instruction, m->mutable_instruction());
    m->set_remaining_distance_m(a.remaining_m);
    m->set_expires_unix_ns(a.expires_unix_ns);
    m->set_state(ToProto(a.state));
  }
}

void ToProto(const RobotSnapshot& r, int64_t now, v1::RobotStatus* s) {
  s->set_robot_id(r.robot_id);
  s->set_connected(r.connected);
  s->set_last_seen_unix_ns(r.last_seen_unix_ns);
  proto::PoseToProto(r.pose, s->mutable_pose());
  ToProto(r.instructions, s->mutable_instructions());
  s->set_forecast_age_ms(r.last_forecast_unix_ns > 0 ? (now - r.last_forecast_unix_ns) / 1e6 : -1.0);
  s->set_forecast_latency_ms(r.forecast_latency_ms);
  s->set_emergency_stopped(r.emergency_stopped);
  if (r.observed) {
    s->mutable_velocity()->set_v(r.velocity.v);
    s->mutable_velocity()->set_omega(r.velocity.omega);
  }
}

v1::FleetEvent ToProto(const FleetEvent& e) {
  v1::FleetEvent m;
  m.set_type(static_cast<v1::FleetEventType>(static_cast<int>(e.type)));
  m.set_robot_id(e.robot_id);
  m.set_instruction_id(e.instruction_id);
  m.set_stamp_unix_ns(e.stamp_unix_ns);
  m.set_message(e.message);
  m.set_latency_ms(e.latency_ms);
  return m;
}

}  // namespace

class WatchReactor;

// Every watcher of this process; the hub publishes fleet events here.
class Watchers final : public FleetEventSink {
 public:
  void Publish(const FleetEvent& event) override;
  bool Add(std::shared_ptr<WatchReactor> w);  // false once closed (shutting down)
  void Remove(WatchReactor* w);
  void CloseAll();

 private:
  std::mutex mu_;
  bool closed_ = false;
  std::map<WatchReactor*, std::shared_ptr<WatchReactor>> watchers_;
};

// Each robot's latest accepted observation and latest forecast, for GetRobotView: shared immutable
// messages, so a view copies the grids after releasing the lock.
class RobotViews {
 public:
  struct Forecast {
    std::shared_ptr<const v1::ForecastUpdate> update;
    Pose2D pose;  // of the observation it answers: the forecast's frame
    int64_t sent_unix_ns = 0;
  };
  void SetObservation(const std::string& robot_id, std::shared_ptr<const v1::Observation> obs) {
    std::shared_ptr<const v1::Observation> old;  // freed after the lock
    std::lock_guard<std::mutex> lock(mu_);
    old = std::exchange(views_[robot_id].observation, std::move(obs));
  }
  void SetForecast(const std::string& robot_id, Forecast f) {
    Forecast old;
    std::lock_guard<std::mutex> lock(mu_);
    old = std::exchange(views_[robot_id].forecast, std::move(f));
  }
  std::pair<std::shared_ptr<const v1::Observation>, Forecast> Get(const std::string& robot_id) {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = views_.find(robot_id);
    if (it == views_.end()) return {};
    return {it->second.observation, it->second.forecast};
  }

 private:
  struct View {
    std::shared_ptr<const v1::Observation> observation;
    Forecast forecast;
  };
  std::mutex mu_;
  std::map<std::string, View> views_;
};

// What the reactors share. Members are destroyed in reverse order: the hub before the watchers it publishes
// to.
struct FleetContext {
  FleetContext(const FleetDeps& d, AuthTable a, language::InstructionParser p)
      : deps(d), auth(std::move(a)), parser(std::move(p)) {}

  Batcher* batcher() const { return deps.batcher ? deps.batcher() : nullptr; }
  std::string model_version() const { return deps.model_version ? deps.model_version() : ""; }
  const ServerConfig& config() const { return deps.config; }
  FleetCore& core() { return hub->core(); }
  void Run(FleetEffects fx) { hub->Run(std::move(fx)); }

  const FleetDeps deps;
  const AuthTable auth;
  const language::InstructionParser parser;
  Watchers watchers;
  RobotViews views;
  std::unique_ptr<FleetHub> hub;
  std::atomic<bool> shutting_down{false};
};

// ---------------------------------------------------------------------------------------------------------
// One robot's stream.

class ConnectReactor final : public grpc::ServerBidiReactor<v1::RobotMessage, v1::FleetMessage>,
                             public RobotLink {
 public:
  ConnectReactor(FleetContext* fleet, grpc::CallbackServerContext* ctx)
      : fleet_(fleet),
        ctx_(ctx),
        queue_(Queue::Options{kMaxWaiting, Queue::WhenFull::kRefuse}),
        read_tokens_(fleet->config().max_robot_message_hz) {
    if (fleet_->shutting_down.load()) {
      RequestFinish(ToGrpc(StatusCode::kUnavailable, "server is shutting down"));
      return;
    }
    StatusOr<Caller> caller = fleet_->auth.Identify(ctx->client_metadata());
    if (!caller.ok()) {
      RequestFinish(proto::ToGrpcStatus(caller.status()));
      return;
    }
    caller_ = *caller;
    if (caller_.role == Role::kSupervisor) {
      RequestFinish(ToGrpc(StatusCode::kPermissionDenied, "the supervisor token may not call Connect"));
      return;
    }
    StartRead(&in_);
  }

  std::shared_ptr<ConnectReactor> self_;  // set by the Connect handler; dropped in OnDone

  // RobotLink: called by FleetHub::Run, never with a fleet lock held.
  void SendWelcome() override {
    v1::FleetMessage w;
    w.mutable_welcome()->set_server_version(kVersionString);
    w.mutable_welcome()->set_model_version(fleet_->model_version());
    w.mutable_welcome()->set_max_observation_age_s(fleet_->config().max_observation_age_s);
    Enqueue(std::move(w));
  }
  void SendInstructions(const std::vector<ActiveInstruction>& list, std::vector<std::string> ids) override {
    v1::FleetMessage m;
    ToProto(list, m.mutable_instructions()->mutable_instructions());
    Enqueue(std::move(m), kInstructions, /*priority=*/false, std::move(ids));
  }
  void SendEmergencyStop(const EstopRecord& estop) override {
    v1::FleetMessage m;
    m.mutable_emergency_stop()->set_engaged(estop.engaged);
    m.mutable_emergency_stop()->set_reason(estop.reason);
    m.mutable_emergency_stop()->set_issued_by("supervisor");
    Enqueue(std::move(m), kEmergencyStop, /*priority=*/true);  // the latest stop state replaces a waiting one
  }
  void Close(StatusCode code, const std::string& why) override {
    cancelled_.store(true);
    RequestFinish(ToGrpc(code, why));
  }
  // A write that waits longer than robot_write_timeout_s means the robot stopped reading (its flow-control
  // window is full): it would not hear an emergency stop either, so it is dropped, visibly.
  void Tick() override {
    const std::optional<Clock::time_point> started = queue_.write_started();
    const double waited_s = started ? std::chrono::duration<double>(Clock::now() - *started).count() : 0.0;
    if (waited_s > fleet_->config().robot_write_timeout_s) {
      char why[128];
      std::snprintf(why, sizeof why,
                    "not reading its stream (a write waited %.1f s, robot_write_timeout_s %g)", waited_s,
                    fleet_->config().robot_write_timeout_s);
      Drop(why);
      return;
    }
    // A read held back by the rate limit resumes once a token is there.
    bool resume = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (read_paused_ && !queue_.finish_requested() && read_tokens_.Take(Clock::now())) {
        read_paused_ = false;
        resume = true;
      }
    }
    if (resume) StartRead(&in_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      RequestFinish(grpc::Status::OK);
      return;
    }
    Handle();
    if (!queue_.finish_requested()) ReadNextWhenAllowed();
  }

  void OnWriteDone(bool ok) override {
    Queue::Done d = queue_.WriteDone(ok, ToGrpc(StatusCode::kUnavailable, "write to the robot failed"));
    if (!d.written_tag.empty()) fleet_->Run(fleet_->core().Delivered(robot_id_, d.written_tag, UnixNowNs()));
    if (d.next) StartWrite(d.next);
    if (d.finish) Finish(*d.finish);
  }

  void OnCancel() override { RequestFinish(grpc::Status::CANCELLED); }

  void OnDone() override {
    if (attached_) {
      std::string why;
      {
        std::lock_guard<std::mutex> lock(mu_);
        why = drop_reason_;
      }
      FleetEffects fx = fleet_->hub->Detach(robot_id_, this, why);
      if (!fx.events.empty())
        spdlog::info("fleet: robot {} disconnected{}", robot_id_, why.empty() ? "" : ": " + why);
      fleet_->Run(std::move(fx));
    }
    cancelled_.store(true);
    std::shared_ptr<ConnectReactor> last;
    {
      std::lock_guard<std::mutex> lock(mu_);
      last = std::move(self_);
    }
    // `last` going out of scope deletes this unless a batcher item or the registry still holds it.
  }

 private:
  using Queue = WriteQueue<v1::FleetMessage, grpc::Status>;
  // Coalescing keys: a waiting forecast or instruction list is replaced by a newer one.
  static constexpr int kForecast = 1;
  static constexpr int kInstructions = 2;
  static constexpr int kEmergencyStop = 3;
  // Most messages waiting for the robot. Forecasts, instruction lists and stops replace their waiting
  // predecessor, so only observation errors accumulate, and only while the robot sends and does not read.
  static constexpr size_t kMaxWaiting = 256;

  // Ends the stream now, even with a write stuck in flight (Finish would queue behind it): the robot's
  // client sees CANCELLED; the supervisor sees the disconnect event with `why`, and the log has it.
  void Drop(const std::string& why) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (!drop_reason_.empty()) return;
      drop_reason_ = why;
    }
    spdlog::warn("fleet: dropping robot {}: {}", robot_id_.empty() ? "(before hello)" : robot_id_, why);
    cancelled_.store(true);
    RequestFinish(ToGrpc(StatusCode::kResourceExhausted, why));
    ctx_->TryCancel();
  }

  struct Pending {
    uint64_t sequence = 0;
    models::ForecastInput input;
    Clock::time_point received;
    Pose2D pose;  // the frame of the forecast that answers it
  };

  void Enqueue(v1::FleetMessage msg, int coalesce = 0, bool priority = false,
               std::vector<std::string> tag = {}) {
    if (const v1::FleetMessage* m = queue_.Push(std::move(msg), coalesce, priority, std::move(tag))) {
      StartWrite(m);
    } else if (queue_.counts().refused > 0) {
      Drop("not reading its stream (" + std::to_string(kMaxWaiting) + " messages waiting)");
    }
  }

  void RequestFinish(grpc::Status status) {
    if (std::optional<grpc::Status> now = queue_.RequestFinish(std::move(status))) Finish(*now);
  }

  // Reads the robot's next message now, or, above max_robot_message_hz, leaves it unread until Tick finds a
  // token: HTTP/2 flow control then holds the robot's writes, so a flooding robot costs the server nothing.
  void ReadNextWhenAllowed() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (!read_tokens_.Take(Clock::now())) {
        read_paused_ = true;
        return;
      }
    }
    StartRead(&in_);
  }

  void SendError(uint64_t seq, const Status& s) {
    v1::FleetMessage m;
    m.mutable_error()->set_observation_sequence(seq);
    m.mutable_error()->set_code(static_cast<int>(s.code()));
    m.mutable_error()->set_message(s.message());
    Enqueue(std::move(m));
  }

  void Handle() {
    switch (in_.kind_case()) {
      case v1::RobotMessage::kHello: {
        if (attached_) {
          SendError(0, InvalidArgumentError("hello: sent twice on one stream"));
          return;
        }
        const std::string& id = in_.hello().robot_id();
        if (id.empty()) {
          RequestFinish(ToGrpc(StatusCode::kInvalidArgument, "hello.robot_id is empty"));
          return;
        }
        if (caller_.role == Role::kRobot && caller_.robot_id != id) {
          RequestFinish(
              ToGrpc(StatusCode::kPermissionDenied,
                     "this token belongs to robot \"" + caller_.robot_id + "\", not \"" + id + "\""));
          return;
        }
        robot_id_ = id;
        // The welcome, latched stop and list are made inside Attach (OnDone never runs during this read).
        const Status attached = fleet_->hub->Attach(robot_id_, SelfRef(), UnixNowNs());
        if (!attached.ok()) {
          RequestFinish(proto::ToGrpcStatus(attached));
          return;
        }
        attached_ = true;
        spdlog::info("fleet: robot {} connected", robot_id_);
        return;
      }
      case v1::RobotMessage::kObservation:
        if (!attached_) {
          RequestFinish(ToGrpc(StatusCode::kFailedPrecondition, "the first message must be hello"));
          return;
        }
        OnObservation(in_.observation());
        return;
      case v1::RobotMessage::kAck:
        if (!attached_) {
          RequestFinish(ToGrpc(StatusCode::kFailedPrecondition, "the first message must be hello"));
          return;
        }
        fleet_->Run(fleet_->core().Acknowledged(robot_id_, in_.ack().instruction_id(), UnixNowNs()));
        return;
      default:
        SendError(0, InvalidArgumentError("empty RobotMessage"));
        return;
    }
  }

  void OnObservation(const v1::Observation& obs) {
    const uint64_t seq = obs.sequence();
    const Clock::time_point received = Clock::now();
    if (have_sequence_ && seq <= last_sequence_) {
      SendError(seq, InvalidArgumentError("sequence " + std::to_string(seq) + " is not above the previous " +
                                          std::to_string(last_sequence_)));
      return;
    }
    StatusOr<OccupancyGrid> grid = proto::GridFromProto(obs.level1());
    if (!grid.ok()) return SendError(seq, grid.status().WithPrefix("level1"));
    StatusOr<Pose2D> pose = proto::PoseFromProto(obs.pose());
    if (!pose.ok()) return SendError(seq, pose.status().WithPrefix("pose"));
    if (!std::isfinite(obs.odometry_m()) || obs.odometry_m() < 0.0) {
      return SendError(seq, InvalidArgumentError("odometry_m must be finite and >= 0"));
    }
    StatusOr<std::vector<Instruction>> onboard =
        proto::InstructionsFromProto(obs.onboard_instructions(), /*require_complete=*/false);
    if (!onboard.ok()) return SendError(seq, onboard.status().WithPrefix("onboard_instructions"));
    models::ForecastInput input{*std::move(grid), {}};
    if (Status s = models::ValidateForecastInput(input); !s.ok()) return SendError(seq, s);
    have_sequence_ = true;
    last_sequence_ = seq;
    fleet_->views.SetObservation(robot_id_, std::make_shared<const v1::Observation>(obs));
    RobotTelemetry telemetry;
    telemetry.pose = *pose;
    telemetry.velocity = Twist2D{obs.velocity().v(), obs.velocity().omega()};
    telemetry.odometry_m = obs.odometry_m();
    std::vector<Instruction> supervisor;
    fleet_->Run(fleet_->core().Observe(robot_id_, telemetry, UnixNowNs(), &supervisor));
    input.instructions = MergeInstructions(supervisor, *onboard);
    bool submit;
    {
      std::lock_guard<std::mutex> lock(mu_);
      pending_ = Pending{seq, std::move(input), received, *pose};  // supersedes a waiting older one
      submit = !inflight_;
      if (submit) inflight_ = true;
    }
    if (submit) SubmitPending();
  }

  // Called with inflight_ set by the caller; clears it when nothing could be submitted.
  void SubmitPending() {
    for (;;) {
      Pending p;
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (!pending_ || queue_.finish_requested()) {
          inflight_ = false;
          return;
        }
        p = std::move(*pending_);
        pending_.reset();
      }
      const double age_ms = MsSince(p.received);
      const double max_age_ms = fleet_->config().max_observation_age_s * 1000.0;
      if (age_ms > max_age_ms) {
        SendError(p.sequence,
                  DeadlineExceededError("observation skipped: " + std::to_string(static_cast<int>(age_ms)) +
                                        " ms old when inference could start"));
        continue;
      }
      Batcher* batcher = fleet_->batcher();
      if (batcher == nullptr) {
        SendError(p.sequence, UnavailableError("model is loading; forecasts start when health is SERVING"));
        continue;
      }
      BatchItem item;
      item.input = std::move(p.input);
      item.deadline = p.received + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double, std::milli>(max_age_ms));
      item.cancelled = [this] { return cancelled_.load(); };  // `done` keeps this alive
      const uint64_t seq = p.sequence;
      const Clock::time_point received = p.received;
      const Pose2D pose = p.pose;
      std::shared_ptr<ConnectReactor> self = SelfRef();
      item.done = [self, seq, received, pose](StatusOr<Forecast> f) {
        self->OnForecast(seq, received, pose, std::move(f));
      };
      Status s = batcher->Submit(std::move(item));
      if (s.ok()) return;  // OnForecast continues
      SendError(seq, s);
    }
  }

  // Batcher thread.
  void OnForecast(uint64_t seq, Clock::time_point received, const Pose2D& pose, StatusOr<Forecast> f) {
    if (f.ok()) {
      v1::FleetMessage m;
      v1::ForecastUpdate* u = m.mutable_forecast();
      u->set_observation_sequence(seq);
      proto::ForecastToProto(*f, /*with_confidence=*/false, u->mutable_forecast());
      const double latency = MsSince(received);
      u->set_latency_ms(latency);
      // Recorded before it is queued, so a supervisor who sees the robot receive it also sees it in the view.
      const int64_t now = UnixNowNs();
      fleet_->views.SetForecast(robot_id_, {std::make_shared<const v1::ForecastUpdate>(*u), pose, now});
      fleet_->Run(fleet_->core().RecordForecast(robot_id_, latency, pose, now));
      Enqueue(std::move(m), kForecast);
    } else if (f.status().code() != StatusCode::kCancelled) {
      SendError(seq, f.status());
    }
    SubmitPending();
  }

  std::shared_ptr<ConnectReactor> SelfRef() {
    std::lock_guard<std::mutex> lock(mu_);
    return self_;
  }

  // Messages per second with one second of burst (at least one message).
  class TokenBucket {
   public:
    explicit TokenBucket(double rate_hz)
        : rate_(rate_hz), burst_(std::max(1.0, rate_hz)), tokens_(burst_), last_(Clock::now()) {}
    bool Take(Clock::time_point now) {
      tokens_ = std::min(burst_, tokens_ + rate_ * std::chrono::duration<double>(now - last_).count());
      last_ = now;
      if (tokens_ < 1.0) return false;
      tokens_ -= 1.0;
      return true;
    }

   private:
    const double rate_;
    const double burst_;
    double tokens_;
    Clock::time_point last_;
  };

  FleetContext* const fleet_;
  grpc::CallbackServerContext* const ctx_;  // valid until OnDone
  Caller caller_;
  v1::RobotMessage in_;
  std::string robot_id_;
  bool attached_ = false;
  bool have_sequence_ = false;
  uint64_t last_sequence_ = 0;
  std::atomic<bool> cancelled_{false};

  Queue queue_;
  std::mutex mu_;  // self_, pending_, inflight_, drop_reason_, read_tokens_, read_paused_
  std::string drop_reason_;
  TokenBucket read_tokens_;
  bool read_paused_ = false;  // the next read waits for Tick
  std::optional<Pending> pending_;
  bool inflight_ = false;  // an observation is in the batcher (or being submitted)
};

// ---------------------------------------------------------------------------------------------------------
// One supervisor's event stream.

class WatchReactor final : public grpc::ServerWriteReactor<v1::FleetEvent> {
 public:
  static constexpr size_t kMaxQueued = 1024;  // a watcher this far behind loses the oldest events

  WatchReactor(FleetContext* fleet, std::set<std::string> filter)
      : fleet_(fleet), filter_(std::move(filter)), queue_(Queue::Options{kMaxQueued}) {}
  std::shared_ptr<WatchReactor> self_;  // set by the handler; Watchers holds another until OnDone

  void Push(const v1::FleetEvent& e) {
    if (!filter_.empty() && !filter_.count(e.robot_id())) return;
    if (const v1::FleetEvent* m = queue_.Push(e)) StartWrite(m);
  }

  void RequestFinish(grpc::Status status) {
    if (std::optional<grpc::Status> now = queue_.RequestFinish(std::move(status))) Finish(*now);
  }

  void OnWriteDone(bool ok) override {
    Queue::Done d = queue_.WriteDone(ok, grpc::Status::OK);
    if (d.next) StartWrite(d.next);
    if (d.finish) Finish(*d.finish);
  }
  void OnCancel() override { RequestFinish(grpc::Status::CANCELLED); }
  void OnDone() override {
    fleet_->watchers.Remove(this);  // releases the set's reference after its lock
    std::shared_ptr<WatchReactor> last = std::move(self_);
  }

 private:
  using Queue = WriteQueue<v1::FleetEvent, grpc::Status>;
  FleetContext* const fleet_;
  const std::set<std::string> filter_;
  Queue queue_;
};

void Watchers::Publish(const FleetEvent& event) {
  std::vector<std::shared_ptr<WatchReactor>> to;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& [raw, w] : watchers_) to.push_back(w);
  }
  if (to.empty()) return;
  const v1::FleetEvent m = ToProto(event);
  for (auto& w : to) w->Push(m);
}

bool Watchers::Add(std::shared_ptr<WatchReactor> w) {
  std::lock_guard<std::mutex> lock(mu_);
  if (closed_) return false;
  watchers_[w.get()] = std::move(w);
  return true;
}

void Watchers::Remove(WatchReactor* w) {
  std::shared_ptr<WatchReactor> keep;  // released after the lock
  std::lock_guard<std::mutex> lock(mu_);
  auto it = watchers_.find(w);
  if (it == watchers_.end()) return;
  keep = std::move(it->second);
  watchers_.erase(it);
}

void Watchers::CloseAll() {
  std::vector<std::shared_ptr<WatchReactor>> to;
  {
    std::lock_guard<std::mutex> lock(mu_);
    closed_ = true;
    for (auto& [raw, w] : watchers_) to.push_back(w);
  }
  for (auto& w : to) w->RequestFinish(grpc::Status::OK);
}

// ---------------------------------------------------------------------------------------------------------
// The service: supervisor RPCs translate, check the caller and call the hub.

namespace {

class FleetServiceImpl final : public v1::Fleet::CallbackService {
 public:
  explicit FleetServiceImpl(FleetContext* fleet) : fleet_(fleet) {}

  grpc::ServerBidiReactor<v1::RobotMessage, v1::FleetMessage>* Connect(
      grpc::CallbackServerContext* ctx) override {
    auto r = std::make_shared<ConnectReactor>(fleet_, ctx);
    r->self_ = r;  // the reactor owns itself until OnDone (calls before this return are held back by gRPC)
    return r.get();
  }

  grpc::ServerUnaryReactor* ListRobots(grpc::CallbackServerContext* ctx, const v1::ListRobotsRequest*,
                                       v1::ListRobotsResponse* resp) override {
    return Unary(ctx, "ListRobots", [&] {
      const int64_t now = UnixNowNs();
      fleet_->hub->LearnPresent();
      std::vector<RobotSnapshot> robots = fleet_->core().List();
      std::vector<std::string> ids;
      for (const RobotSnapshot& r : robots) ids.push_back(r.robot_id);
      const std::map<std::string, RobotPresence> elsewhere = fleet_->hub->HeldElsewhere(ids);
      for (RobotSnapshot& r : robots) {
        auto e = elsewhere.find(r.robot_id);
        if (e != elsewhere.end()) {  // its stream is on another replica: that one's telemetry
          r.connected = true;
          r.last_seen_unix_ns = e->second.last_seen_unix_ns;
          r.observed = e->second.observed;
          r.pose = e->second.pose;
          r.velocity = e->second.velocity;
        }
        v1::RobotStatus* out = resp->add_robots();
        ToProto(r, now, out);
        if (e != elsewhere.end()) out->set_replica(e->second.replica);
      }
      return Status::Ok();
    });
  }

  grpc::ServerUnaryReactor* SendInstruction(grpc::CallbackServerContext* ctx,
                                            const v1::SendInstructionRequest* req,
                                            v1::SendInstructionResponse* resp) override {
    return Unary(ctx, "SendInstruction", [&] { return Send(*req, resp); });
  }

  grpc::ServerUnaryReactor* GetRobotView(grpc::CallbackServerContext* ctx, const v1::GetRobotViewRequest* req,
                                         v1::RobotView* view) override {
    return Unary(ctx, "GetRobotView", [&] { return View(req->robot_id(), view); });
  }

  grpc::ServerWriteReactor<v1::FleetEvent>* WatchFleet(grpc::CallbackServerContext* ctx,
                                                       const v1::WatchFleetRequest* req) override {
    std::set<std::string> filter(req->robot_ids().begin(), req->robot_ids().end());
    auto w = std::make_shared<WatchReactor>(fleet_, std::move(filter));
    w->self_ = w;
    Status s = Supervisor(ctx);
    Count("WatchFleet", s);
    if (!s.ok()) {
      w->RequestFinish(proto::ToGrpcStatus(s));
    } else if (fleet_->shutting_down.load() || !fleet_->watchers.Add(w)) {
      w->RequestFinish(ToGrpc(StatusCode::kUnavailable, "server is shutting down"));
    }
    return w.get();
  }

  grpc::ServerUnaryReactor* EmergencyStop(grpc::CallbackServerContext* ctx,
                                          const v1::EmergencyStopRequest* req,
                                          v1::EmergencyStopResponse* resp) override {
    return Unary(ctx, "EmergencyStop", [&]() -> Status {
      const std::vector<std::string> ids(req->robot_ids().begin(), req->robot_ids().end());
      PACE_ASSIGN_OR_RETURN(EstopOutcome out,
                            fleet_->hub->EmergencyStop(req->engage(), req->reason(), req->all_robots(), ids));
      for (const std::string& id : out.robot_ids) resp->add_robot_ids(id);
      // The stop reached the robots; the supervisor learns that it could not be recorded.
      for (const auto& [robot, replica] : out.elsewhere) (*resp->mutable_held_elsewhere())[robot] = replica;
      if (!out.announced.ok()) resp->set_relay_error(out.announced.message());
      if (!out.stored.ok()) {
        resp->set_store_error(out.stored.message());
        ctx->AddTrailingMetadata("pace-store-error", out.stored.message());
      }
      return Status::Ok();
    });
  }

 private:
  template <typename F>
  grpc::ServerUnaryReactor* Unary(grpc::CallbackServerContext* ctx, const char* method, F&& body) {
    auto* reactor = ctx->DefaultReactor();
    Status s = Supervisor(ctx);
    if (s.ok()) s = body();
    Count(method, s);
    reactor->Finish(proto::ToGrpcStatus(s));
    return reactor;
  }

  Status Send(const v1::SendInstructionRequest& req, v1::SendInstructionResponse* resp) {
    PACE_RETURN_IF_ERROR(fleet_->hub->CheckTtl(req.ttl_s()));
    NoteRequest note;
    switch (req.content_case()) {
      case v1::SendInstructionRequest::kText: {
        StatusOr<language::ParseResult> r = fleet_->parser.Parse(req.text());
        if (!r.ok()) return r.status().WithPrefix("text");
        note.instructions = r->instructions;
        note.what = "\"" + req.text() + "\"";
        break;
      }
      case v1::SendInstructionRequest::kSymbolic: {
        StatusOr<std::vector<Instruction>> r =
            proto::InstructionsFromProto(req.symbolic().instructions(), /*require_complete=*/false);
        if (!r.ok()) return r.status().WithPrefix("symbolic");
        note.instructions = *std::move(r);
        for (size_t i = 0; i < note.instructions.size(); ++i) {
          if (note.instructions[i].direction == Direction::kUnspecified) {
            return InvalidArgumentError("symbolic.instructions[" + std::to_string(i) +
                                        "]: direction is unspecified");
          }
        }
        note.what = "symbolic";
        break;
      }
      default:
        return InvalidArgumentError("give text or symbolic instructions");
    }
    if (note.instructions.empty()) return InvalidArgumentError("no instructions");
    for (const Instruction& in : note.instructions) proto::InstructionToProto(in, resp->add_parsed());
    note.instruction_id = req.instruction_id();
    note.all_robots = req.all_robots();
    note.robot_ids.assign(req.robot_ids().begin(), req.robot_ids().end());
    note.ttl_s = req.ttl_s();
    PACE_ASSIGN_OR_RETURN(NoteOutcome out, fleet_->hub->Send(note));
    resp->set_instruction_id(out.instruction_id);
    for (const NoteResult& r : out.results) {
      v1::DeliveryResult* res = resp->add_results();
      res->set_robot_id(r.robot_id);
      res->set_state(ToProto(r.state));
      res->set_message(r.message);
    }
    return Status::Ok();
  }

  Status View(const std::string& robot_id, v1::RobotView* view) {
    if (robot_id.empty()) return InvalidArgumentError("robot_id is empty");
    std::optional<RobotSnapshot> snap = fleet_->core().Find(robot_id);
    if (!snap) {
      return NotFoundError(
          "robot \"" + robot_id + "\": " +
          (fleet_->auth.enabled() ? "no such robot is configured" : "no robot with this id has connected"));
    }
    ToProto(*snap, UnixNowNs(), view->mutable_status());
    auto [observation, forecast] = fleet_->views.Get(robot_id);
    // The grids are copied outside every lock: the shared messages are never modified.
    if (observation) *view->mutable_observation() = *observation;
    if (forecast.update) {
      *view->mutable_forecast() = *forecast.update;
      proto::PoseToProto(forecast.pose, view->mutable_forecast_pose());
      view->set_forecast_sent_unix_ns(forecast.sent_unix_ns);
    }
    return Status::Ok();
  }

  Status Supervisor(grpc::CallbackServerContext* ctx) {
    PACE_ASSIGN_OR_RETURN(Caller c, fleet_->auth.Identify(ctx->client_metadata()));
    return RequireSupervisor(c);
  }
  void Count(const char* method, const Status& s) {
    if (fleet_->deps.metrics) fleet_->deps.metrics->CountRequest(method, s.code());
  }
  FleetContext* fleet_;
};

}  // namespace

StatusOr<std::unique_ptr<FleetService>> FleetService::Create(const FleetDeps& deps) {
  PACE_ASSIGN_OR_RETURN(AuthTable auth, AuthTable::Load(deps.config.auth_file));
  std::unique_ptr<FleetStore> store;
  if (deps.config.fleet_redis.empty()) {
    PACE_ASSIGN_OR_RETURN(store, OpenSqliteFleetStore(deps.config.fleet_db_path,
                                                      SqliteStoreOptions{deps.config.fleet_db_max_bytes}));
  } else {
    RedisStoreConfig rc;
    rc.address = deps.config.fleet_redis;
    rc.key_prefix = deps.config.fleet_redis_prefix;
    PACE_ASSIGN_OR_RETURN(store, OpenRedisFleetStore(rc));
    spdlog::info("fleet: store is redis {} (prefix \"{}\")", rc.address, rc.key_prefix);
  }
  PACE_ASSIGN_OR_RETURN(language::InstructionParser parser,
                        language::InstructionParser::Create(language::ParserConfig{}));
  std::unique_ptr<FleetService> f(new FleetService());
  f->context_ = std::make_unique<FleetContext>(deps, std::move(auth), std::move(parser));
  FleetContext* fleet = f->context_.get();
  FleetHubOptions options;
  options.core.closed_membership = fleet->auth.enabled();
  options.core.max_active_notes_per_robot = deps.config.max_active_notes_per_robot;
  options.core.latency_alert_ms = deps.config.latency_alert_ms;
  options.max_instruction_ttl_s = deps.config.max_instruction_ttl_s;
  options.replica_id = deps.config.replica_id;
  if (options.replica_id.empty() && !deps.config.fleet_redis.empty()) {
    char host[256] = "pace-server";
    ::gethostname(host, sizeof host - 1);
    options.replica_id = std::string(host) + "-" + std::to_string(::getpid());
  }
  if (!deps.config.fleet_redis.empty()) spdlog::info("fleet: replica \"{}\"", options.replica_id);
  PACE_ASSIGN_OR_RETURN(
      fleet->hub, FleetHub::Create(options, fleet->auth.robot_ids(), std::move(store), &fleet->watchers));
  fleet->hub->StartExpiryClock();
  f->service_ = std::make_unique<FleetServiceImpl>(fleet);
  return f;
}

FleetService::~FleetService() {
  if (context_) Shutdown();
}

grpc::Service* FleetService::service() { return service_.get(); }

void FleetService::Shutdown() {
  if (context_->shutting_down.exchange(true)) return;
  context_->hub->Shutdown();
  context_->watchers.CloseAll();
}

}  // namespace pace::server
