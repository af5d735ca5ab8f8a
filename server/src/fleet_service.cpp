#include "fleet_service.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <utility>
#include <vector>

#include "auth.h"
#include "instruction_store.h"
#include "pace/core/clock.h"
#include "pace/core/config.h"
#include "pace/core/version.h"
#include "pace/language/parser.h"
#include "pace/proto/convert.h"
#include "pace/server/fleet_instructions.h"
#include "pace/v1/fleet.grpc.pb.h"

// Locks: gRPC may run a reaction (OnWriteDone, OnDone) inline inside StartWrite() or Finish(), so neither is
// ever called with a lock held. FleetCore never calls a stream while holding its registry mutex: it queues
// the calls in a Deferred, which runs them after the lock is released; streams and watchers are held by
// shared_ptr (the registry's copy, the stream's own until OnDone, the batcher item's while it is queued), so
// a deferred call never reaches a deleted reactor.

namespace pace::server {
namespace {

double MsSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

const char* StateName(NoteState s) {
  return v1::DeliveryState_Name(static_cast<v1::DeliveryState>(static_cast<int>(s))).c_str();
}

// Calls to run after the registry lock is released (declare before the lock_guard).
class Deferred {
 public:
  ~Deferred() {
    for (auto& f : fns_) f();
  }
  void Add(std::function<void()> f) { fns_.push_back(std::move(f)); }

 private:
  std::vector<std::function<void()>> fns_;
};

}  // namespace

class ConnectReactor;
class WatchReactor;

struct RobotEntry {
  bool configured = false;  // named in the auth file
  bool connected = false;
  int64_t last_seen_ns = 0;
  Pose2D pose;
  std::optional<double> odometry_m;  // latest reported
  int64_t last_forecast_ns = 0;
  double last_latency_ms = -1.0;
  EstopRecord estop;
  std::shared_ptr<ConnectReactor> stream;
  std::vector<TrackedNote> notes;  // active, in issue order
  // For GetRobotView: shared and immutable, so a view copies them after the registry lock is released.
  std::shared_ptr<const v1::Observation> last_observation;
  std::shared_ptr<const v1::ForecastUpdate> last_forecast;
  Pose2D last_forecast_pose;  // of the observation last_forecast answers
};

// The registry and everything the RPCs share.
class FleetCore {
 public:
  FleetCore(const FleetDeps& deps, AuthTable auth, std::unique_ptr<InstructionStore> store,
            language::InstructionParser parser)
      : deps_(deps), auth_(std::move(auth)), store_(std::move(store)), parser_(std::move(parser)) {}
  ~FleetCore() { StopTimer(); }

  Status Init();
  void StartTimer() {
    timer_ = std::thread([this] { TimerLoop(); });
  }
  void StopTimer() {
    {
      std::lock_guard<std::mutex> lock(timer_mu_);
      stop_timer_ = true;
    }
    timer_cv_.notify_all();
    if (timer_.joinable()) timer_.join();
  }
  void Shutdown();
  bool shutting_down() const { return shutting_down_.load(); }

  const AuthTable& auth() const { return auth_; }
  const ServerConfig& config() const { return deps_.config; }
  Batcher* batcher() const { return deps_.batcher ? deps_.batcher() : nullptr; }
  std::string model_version() const { return deps_.model_version ? deps_.model_version() : ""; }
  Metrics* metrics() const { return deps_.metrics; }

  // Stream events.
  Status Attach(const std::string& robot_id, std::shared_ptr<ConnectReactor> stream);
  void Detach(const std::string& robot_id, ConnectReactor* stream);
  std::vector<Instruction> OnObservation(const std::string& robot_id, const Pose2D& pose, double odometry_m,
                                         std::shared_ptr<const v1::Observation> observation);
  void MarkDelivered(const std::string& robot_id, const std::vector<std::string>& ids);
  void Ack(const std::string& robot_id, const std::string& id);
  void RecordForecast(const std::string& robot_id, double latency_ms,
                      std::shared_ptr<const v1::ForecastUpdate> forecast, const Pose2D& observation_pose);

  // Supervisor RPCs.
  Status SendInstruction(const v1::SendInstructionRequest& req, v1::SendInstructionResponse* resp);
  void ListRobots(v1::ListRobotsResponse* resp);
  Status GetRobotView(const std::string& robot_id, v1::RobotView* view);
  Status EmergencyStop(const v1::EmergencyStopRequest& req, v1::EmergencyStopResponse* resp);
  void AddWatcher(std::shared_ptr<WatchReactor> w);
  void RemoveWatcher(WatchReactor* w);

 private:
  // All with mu_ held.
  RobotEntry* Find(const std::string& robot_id);
  void Publish(Deferred& post, v1::FleetEventType type, const std::string& robot_id,
               const std::string& instruction_id, const std::string& message, double latency_ms = 0.0);
  void AuditLocked(const std::string& actor, const std::string& action, const std::string& id,
                   const std::string& robot, const std::string& outcome, const std::string& detail);
  void Persist(const TrackedNote& note);
  void PushInstructions(Deferred& post, RobotEntry& r);
  void FillActive(const RobotEntry& r, google::protobuf::RepeatedPtrField<v1::ActiveInstruction>* out) const;
  void FillStatus(const std::string& id, const RobotEntry& r, int64_t now, v1::RobotStatus* s) const;
  void DropInactive(RobotEntry& r);
  std::vector<std::string> Targets(bool all, const google::protobuf::RepeatedPtrField<std::string>& ids);
  void TimerLoop();

  const FleetDeps deps_;
  const AuthTable auth_;
  std::unique_ptr<InstructionStore> store_;
  const language::InstructionParser parser_;
  std::mutex mu_;
  std::map<std::string, RobotEntry> robots_;
  std::map<WatchReactor*, std::shared_ptr<WatchReactor>> watchers_;
  uint64_t next_id_ = 1;
  std::atomic<bool> shutting_down_{false};
  std::mutex timer_mu_;
  std::condition_variable timer_cv_;
  bool stop_timer_ = false;
  std::thread timer_;
};

// ---------------------------------------------------------------------------------------------------------
// One robot's stream.

class ConnectReactor final : public grpc::ServerBidiReactor<v1::RobotMessage, v1::FleetMessage> {
 public:
  ConnectReactor(FleetCore* core, grpc::CallbackServerContext* ctx) : core_(core) {
    if (core_->shutting_down()) {
      RequestFinish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "server is shutting down"));
      return;
    }
    StatusOr<Caller> caller = core_->auth().Identify(ctx->client_metadata());
    if (!caller.ok()) {
      RequestFinish(proto::ToGrpcStatus(caller.status()));
      return;
    }
    caller_ = *caller;
    if (caller_.role == Role::kSupervisor) {
      RequestFinish(
          grpc::Status(grpc::StatusCode::PERMISSION_DENIED, "the supervisor token may not call Connect"));
      return;
    }
    StartRead(&in_);
  }

  enum class Kind { kOther, kForecast, kInstructions, kPriority };

  // Queues a message. A waiting forecast or instruction list is replaced by a newer one (each supersedes
  // the previous); kPriority (emergency stop) goes ahead of everything waiting.
  void Enqueue(v1::FleetMessage msg, Kind kind, std::vector<std::string> delivered_ids = {}) {
    std::unique_lock<std::mutex> lock(wmu_);
    if (finish_requested_) return;
    Outgoing out{std::move(msg), kind, std::move(delivered_ids)};
    bool replaced = false;
    if (kind == Kind::kForecast || kind == Kind::kInstructions) {
      for (Outgoing& o : queue_) {
        if (o.kind == kind) {
          o = std::move(out);
          replaced = true;
          break;
        }
      }
    }
    if (!replaced) {
      if (kind == Kind::kPriority) {
        queue_.push_front(std::move(out));
      } else {
        queue_.push_back(std::move(out));
      }
    }
    if (writing_) return;
    TakeNextLocked();
    lock.unlock();
    StartWrite(&current_.msg);  // current_ is ours until OnWriteDone
  }

  void RequestFinish(grpc::Status status) {
    {
      std::lock_guard<std::mutex> lock(wmu_);
      if (finish_requested_) return;
      finish_requested_ = true;
      finish_status_ = std::move(status);
      if (writing_) return;  // OnWriteDone finishes
      finished_ = true;
    }
    Finish(finish_status_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      RequestFinish(grpc::Status::OK);
      return;
    }
    Handle();
    bool again;
    {
      std::lock_guard<std::mutex> lock(wmu_);
      again = !finish_requested_;
    }
    if (again) StartRead(&in_);
  }

  void OnWriteDone(bool ok) override {
    std::vector<std::string> delivered;
    bool finish = false;
    bool start = false;
    {
      std::lock_guard<std::mutex> lock(wmu_);
      writing_ = false;
      if (ok) delivered = std::move(current_.delivered_ids);
      if (!ok && !finish_requested_) {
        finish_requested_ = true;
        finish_status_ = grpc::Status(grpc::StatusCode::UNAVAILABLE, "write to the robot failed");
      }
      if (!finish_requested_ && !queue_.empty()) {
        TakeNextLocked();
        start = true;
      } else if (finish_requested_ && !finished_) {
        finished_ = true;
        finish = true;
      }
    }
    if (!delivered.empty()) core_->MarkDelivered(robot_id_, delivered);
    if (start) StartWrite(&current_.msg);
    if (finish) Finish(finish_status_);
  }

  void OnCancel() override { RequestFinish(grpc::Status::CANCELLED); }

  void OnDone() override {
    if (attached_) core_->Detach(robot_id_, this);
    cancelled_.store(true);
    std::shared_ptr<ConnectReactor> last;
    {
      std::lock_guard<std::mutex> lock(wmu_);
      last = std::move(self_);
    }
    // `last` going out of scope deletes this unless a batcher item or the registry still holds it.
  }

  std::shared_ptr<ConnectReactor> self_;  // set by the Connect handler; dropped in OnDone

 private:
  struct Outgoing {
    v1::FleetMessage msg;
    Kind kind = Kind::kOther;
    std::vector<std::string> delivered_ids;
  };
  struct Pending {
    uint64_t sequence = 0;
    models::ForecastInput input;
    Clock::time_point received;
    Pose2D pose;  // the frame of the forecast that answers it
  };

  void TakeNextLocked() {
    current_ = std::move(queue_.front());
    queue_.pop_front();
    writing_ = true;
  }

  void SendError(uint64_t seq, const Status& s) {
    v1::FleetMessage m;
    m.mutable_error()->set_observation_sequence(seq);
    m.mutable_error()->set_code(static_cast<int>(s.code()));
    m.mutable_error()->set_message(s.message());
    Enqueue(std::move(m), Kind::kOther);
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
          RequestFinish(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "hello.robot_id is empty"));
          return;
        }
        if (caller_.role == Role::kRobot && caller_.robot_id != id) {
          RequestFinish(
              grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                           "this token belongs to robot \"" + caller_.robot_id + "\", not \"" + id + "\""));
          return;
        }
        robot_id_ = id;
        if (Status s = core_->Attach(robot_id_, self_); !s.ok()) {
          RequestFinish(proto::ToGrpcStatus(s));
          return;
        }
        attached_ = true;
        return;
      }
      case v1::RobotMessage::kObservation:
        if (!attached_) {
          RequestFinish(
              grpc::Status(grpc::StatusCode::FAILED_PRECONDITION, "the first message must be hello"));
          return;
        }
        OnObservation(in_.observation());
        return;
      case v1::RobotMessage::kAck:
        if (!attached_) {
          RequestFinish(
              grpc::Status(grpc::StatusCode::FAILED_PRECONDITION, "the first message must be hello"));
          return;
        }
        core_->Ack(robot_id_, in_.ack().instruction_id());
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
    const std::vector<Instruction> supervisor = core_->OnObservation(
        robot_id_, *pose, obs.odometry_m(), std::make_shared<const v1::Observation>(obs));
    input.instructions = MergeInstructions(supervisor, *onboard);
    bool submit;
    {
      std::lock_guard<std::mutex> lock(wmu_);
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
        std::lock_guard<std::mutex> lock(wmu_);
        if (!pending_ || finish_requested_) {
          inflight_ = false;
          return;
        }
        p = std::move(*pending_);
        pending_.reset();
      }
      const double age_ms = MsSince(p.received);
      const double max_age_ms = core_->config().max_observation_age_s * 1000.0;
      if (age_ms > max_age_ms) {
        SendError(p.sequence,
                  DeadlineExceededError("observation skipped: " + std::to_string(static_cast<int>(age_ms)) +
                                        " ms old when inference could start"));
        continue;
      }
      Batcher* batcher = core_->batcher();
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
      auto kept = std::make_shared<const v1::ForecastUpdate>(*u);
      Enqueue(std::move(m), Kind::kForecast);
      core_->RecordForecast(robot_id_, latency, std::move(kept), pose);
    } else if (f.status().code() != StatusCode::kCancelled) {
      SendError(seq, f.status());
    }
    SubmitPending();
  }

  std::shared_ptr<ConnectReactor> SelfRef() {
    std::lock_guard<std::mutex> lock(wmu_);
    return self_;
  }

 public:
  void MarkCancelled() { cancelled_.store(true); }

 private:
  FleetCore* const core_;
  Caller caller_;
  v1::RobotMessage in_;
  std::string robot_id_;
  bool attached_ = false;
  bool have_sequence_ = false;
  uint64_t last_sequence_ = 0;
  std::atomic<bool> cancelled_{false};

  std::mutex wmu_;
  std::deque<Outgoing> queue_;
  Outgoing current_;
  bool writing_ = false;
  bool finish_requested_ = false;
  bool finished_ = false;
  grpc::Status finish_status_;
  std::optional<Pending> pending_;
  bool inflight_ = false;  // an observation is in the batcher (or being submitted)
};

// ---------------------------------------------------------------------------------------------------------
// One supervisor's event stream.

class WatchReactor final : public grpc::ServerWriteReactor<v1::FleetEvent> {
 public:
  static constexpr size_t kMaxQueued = 1024;  // a watcher this far behind loses the oldest events

  WatchReactor(FleetCore* core, std::set<std::string> filter) : core_(core), filter_(std::move(filter)) {}
  std::shared_ptr<WatchReactor> self_;  // set by the handler; the registry holds another until OnDone

  void Push(const v1::FleetEvent& e) {
    if (!filter_.empty() && !filter_.count(e.robot_id())) return;
    std::lock_guard<std::mutex> lock(mu_);
    if (finish_requested_) return;
    if (queue_.size() >= kMaxQueued) queue_.pop_front();
    queue_.push_back(e);
    if (!writing_) NextLocked();
  }

  void RequestFinish(grpc::Status status) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (finish_requested_) return;
      finish_requested_ = true;
      status_ = std::move(status);
      if (writing_) return;
      finished_ = true;
    }
    Finish(status_);
  }

  void OnWriteDone(bool ok) override {
    bool finish = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      writing_ = false;
      if (!ok) finish_requested_ = true;
      if (!finish_requested_ && !queue_.empty()) {
        NextLocked();
      } else if (finish_requested_ && !finished_) {
        finished_ = finish = true;
      }
    }
    if (finish) Finish(status_);
  }
  void OnCancel() override { RequestFinish(grpc::Status::CANCELLED); }
  void OnDone() override {
    core_->RemoveWatcher(this);  // releases the registry's reference after its lock
    std::shared_ptr<WatchReactor> last = std::move(self_);
  }

 private:
  void NextLocked() {
    current_ = std::move(queue_.front());
    queue_.pop_front();
    writing_ = true;
    StartWrite(&current_);
  }
  FleetCore* const core_;
  const std::set<std::string> filter_;
  std::mutex mu_;
  std::deque<v1::FleetEvent> queue_;
  v1::FleetEvent current_;
  bool writing_ = false;
  bool finish_requested_ = false;
  bool finished_ = false;
  grpc::Status status_;
};

// ---------------------------------------------------------------------------------------------------------
// FleetCore

Status FleetCore::Init() {
  std::lock_guard<std::mutex> lock(mu_);
  for (const std::string& id : auth_.robot_ids()) robots_[id].configured = true;
  PACE_ASSIGN_OR_RETURN(std::vector<TrackedNote> notes, store_->LoadActiveNotes());
  for (TrackedNote& n : notes) robots_[n.robot_id].notes.push_back(std::move(n));
  PACE_ASSIGN_OR_RETURN(auto stops, store_->LoadEstops());
  for (auto& [id, rec] : stops) robots_[id].estop = rec;
  size_t resumed = 0;
  for (auto& [id, r] : robots_) resumed += r.notes.size();
  if (resumed > 0) spdlog::info("fleet: resumed {} pending instruction(s) from the database", resumed);
  return Status::Ok();
}

void FleetCore::Shutdown() {
  shutting_down_.store(true);
  StopTimer();
  Deferred post;
  std::lock_guard<std::mutex> lock(mu_);
  for (auto& [id, r] : robots_) {
    if (r.stream) {
      post.Add([s = r.stream] {
        s->MarkCancelled();
        s->RequestFinish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "server is shutting down"));
      });
    }
  }
  for (auto& [raw, w] : watchers_) post.Add([w = w] { w->RequestFinish(grpc::Status::OK); });
}

RobotEntry* FleetCore::Find(const std::string& robot_id) {
  auto it = robots_.find(robot_id);
  return it == robots_.end() ? nullptr : &it->second;
}

void FleetCore::Publish(Deferred& post, v1::FleetEventType type, const std::string& robot_id,
                        const std::string& instruction_id, const std::string& message, double latency_ms) {
  v1::FleetEvent e;
  e.set_type(type);
  e.set_robot_id(robot_id);
  e.set_instruction_id(instruction_id);
  e.set_stamp_unix_ns(UnixNowNs());
  e.set_message(message);
  e.set_latency_ms(latency_ms);
  for (auto& [raw, w] : watchers_) post.Add([w = w, e] { w->Push(e); });
}

void FleetCore::AuditLocked(const std::string& actor, const std::string& action, const std::string& id,
                            const std::string& robot, const std::string& outcome, const std::string& detail) {
  if (Status s = store_->Audit({UnixNowNs(), actor, action, id, robot, outcome, detail}); !s.ok()) {
    spdlog::error("fleet: audit log write failed: {}", s.ToString());
  }
}

void FleetCore::Persist(const TrackedNote& note) {
  if (Status s = store_->SaveNote(note); !s.ok()) spdlog::error("fleet: {}", s.ToString());
}

void FleetCore::FillActive(const RobotEntry& r,
                           google::protobuf::RepeatedPtrField<v1::ActiveInstruction>* out) const {
  for (const TrackedNote& n : r.notes) {
    if (!IsActive(n.state)) continue;
    for (size_t i = 0; i < n.instructions.size(); ++i) {
      const double rem = RemainingM(n, i);
      if (rem < -kPassedMarginM) continue;
      v1::ActiveInstruction* a = out->Add();
      a->set_instruction_id(n.instruction_id);
      Instruction cur = n.instructions[i];
      cur.distance_m = std::max(0.0, rem);
      cur.distance = DistanceBinFromMeters(*cur.distance_m);
      proto::InstructionToProto(cur, a->mutable_instruction());
      a->set_remaining_distance_m(rem);
      a->set_expires_unix_ns(n.expires_unix_ns);
      a->set_state(static_cast<v1::DeliveryState>(static_cast<int>(n.state)));
    }
  }
}

void FleetCore::PushInstructions(Deferred& post, RobotEntry& r) {
  if (r.stream == nullptr) return;
  v1::FleetMessage m;
  FillActive(r, m.mutable_instructions()->mutable_instructions());
  std::vector<std::string> ids;
  for (const TrackedNote& n : r.notes) {
    if (IsActive(n.state)) ids.push_back(n.instruction_id);
  }
  post.Add([s = r.stream, m = std::move(m), ids = std::move(ids)]() mutable {
    s->Enqueue(std::move(m), ConnectReactor::Kind::kInstructions, std::move(ids));
  });
}

void FleetCore::DropInactive(RobotEntry& r) {
  r.notes.erase(
      std::remove_if(r.notes.begin(), r.notes.end(), [](const TrackedNote& n) { return !IsActive(n.state); }),
      r.notes.end());
}

Status FleetCore::Attach(const std::string& robot_id, std::shared_ptr<ConnectReactor> stream) {
  Deferred post;
  std::lock_guard<std::mutex> lock(mu_);
  RobotEntry* r = Find(robot_id);
  if (r == nullptr) {
    if (auth_.enabled()) return PermissionDeniedError("robot \"" + robot_id + "\" is not configured");
    r = &robots_[robot_id];
  }
  if (r->stream != nullptr && r->stream != stream) {
    // A reconnecting robot may arrive before its old stream is known dead: the newest connection wins.
    post.Add([old = r->stream] {
      old->MarkCancelled();
      old->RequestFinish(grpc::Status(grpc::StatusCode::ABORTED, "superseded by a newer connection"));
    });
  }
  r->stream = stream;
  r->connected = true;
  r->last_seen_ns = UnixNowNs();
  if (r->estop.engaged) {
    v1::FleetMessage m;
    m.mutable_emergency_stop()->set_engaged(true);
    m.mutable_emergency_stop()->set_reason(r->estop.reason);
    m.mutable_emergency_stop()->set_issued_by("supervisor");
    post.Add([stream, m = std::move(m)]() mutable {
      stream->Enqueue(std::move(m), ConnectReactor::Kind::kPriority);
    });
  }
  v1::FleetMessage w;
  w.mutable_welcome()->set_server_version(kVersionString);
  w.mutable_welcome()->set_model_version(model_version());
  w.mutable_welcome()->set_max_observation_age_s(deps_.config.max_observation_age_s);
  post.Add(
      [stream, w = std::move(w)]() mutable { stream->Enqueue(std::move(w), ConnectReactor::Kind::kOther); });
  PushInstructions(post, *r);
  Publish(post, v1::FLEET_EVENT_TYPE_CONNECTED, robot_id, "", "connected");
  spdlog::info("fleet: robot {} connected", robot_id);
  return Status::Ok();
}

void FleetCore::Detach(const std::string& robot_id, ConnectReactor* stream) {
  Deferred post;
  std::lock_guard<std::mutex> lock(mu_);
  RobotEntry* r = Find(robot_id);
  if (r == nullptr || r->stream.get() != stream) return;  // already superseded
  post.Add([old = std::move(r->stream)] {});              // released after the lock
  r->stream = nullptr;
  r->connected = false;
  Publish(post, v1::FLEET_EVENT_TYPE_DISCONNECTED, robot_id, "", "disconnected");
  spdlog::info("fleet: robot {} disconnected", robot_id);
}

std::vector<Instruction> FleetCore::OnObservation(const std::string& robot_id, const Pose2D& pose,
                                                  double odometry_m,
                                                  std::shared_ptr<const v1::Observation> observation) {
  Deferred post;
  std::lock_guard<std::mutex> lock(mu_);
  RobotEntry* r = Find(robot_id);
  if (r == nullptr) return {};
  r->last_seen_ns = UnixNowNs();
  r->pose = pose;
  post.Add([old = std::exchange(r->last_observation, std::move(observation))] {});  // freed after the lock
  // Travel since the previous observation; a robot whose odometry restarted (lower value) counts as 0.
  const double delta = r->odometry_m ? std::max(0.0, odometry_m - *r->odometry_m) : 0.0;
  r->odometry_m = odometry_m;
  bool changed = false;
  for (TrackedNote& n : r->notes) {
    if (!AdvanceNote(&n, delta)) continue;
    changed = true;
    Persist(n);
    if (n.state == NoteState::kRetired) {
      AuditLocked("server", "retire", n.instruction_id, robot_id, StateName(n.state),
                  "the robot passed the turn");
      Publish(post, v1::FLEET_EVENT_TYPE_INSTRUCTION_RETIRED, robot_id, n.instruction_id, "passed");
    }
  }
  if (changed) {
    DropInactive(*r);
    PushInstructions(post, *r);
  }
  std::vector<Instruction> out;
  for (const TrackedNote& n : r->notes) {
    for (const Instruction& in : CurrentInstructions(n)) out.push_back(in);
  }
  return out;
}

void FleetCore::MarkDelivered(const std::string& robot_id, const std::vector<std::string>& ids) {
  Deferred post;
  std::lock_guard<std::mutex> lock(mu_);
  RobotEntry* r = Find(robot_id);
  if (r == nullptr) return;
  for (TrackedNote& n : r->notes) {
    if (n.state != NoteState::kAccepted) continue;
    if (std::find(ids.begin(), ids.end(), n.instruction_id) == ids.end()) continue;
    n.state = NoteState::kDelivered;
    Persist(n);
    AuditLocked("server", "deliver", n.instruction_id, robot_id, StateName(n.state), "");
    Publish(post, v1::FLEET_EVENT_TYPE_INSTRUCTION_DELIVERED, robot_id, n.instruction_id, "delivered");
  }
}

void FleetCore::Ack(const std::string& robot_id, const std::string& id) {
  Deferred post;
  std::lock_guard<std::mutex> lock(mu_);
  RobotEntry* r = Find(robot_id);
  if (r == nullptr) return;
  for (TrackedNote& n : r->notes) {
    if (n.instruction_id != id || n.state == NoteState::kAcknowledged || !IsActive(n.state)) continue;
    n.state = NoteState::kAcknowledged;
    Persist(n);
    AuditLocked(robot_id, "ack", id, robot_id, StateName(n.state), "");
    Publish(post, v1::FLEET_EVENT_TYPE_INSTRUCTION_ACKNOWLEDGED, robot_id, id, "acknowledged");
  }
}

void FleetCore::RecordForecast(const std::string& robot_id, double latency_ms,
                               std::shared_ptr<const v1::ForecastUpdate> forecast,
                               const Pose2D& observation_pose) {
  Deferred post;
  std::lock_guard<std::mutex> lock(mu_);
  RobotEntry* r = Find(robot_id);
  if (r == nullptr) return;
  r->last_forecast_ns = UnixNowNs();
  r->last_latency_ms = latency_ms;
  post.Add([old = std::exchange(r->last_forecast, std::move(forecast))] {});  // freed after the lock
  r->last_forecast_pose = observation_pose;
  if (latency_ms > deps_.config.latency_alert_ms) {
    Publish(post, v1::FLEET_EVENT_TYPE_FORECAST_LATENCY_ALERT, robot_id, "",
            "forecast took " + std::to_string(static_cast<int>(latency_ms)) + " ms", latency_ms);
  }
}

std::vector<std::string> FleetCore::Targets(bool all,
                                            const google::protobuf::RepeatedPtrField<std::string>& ids) {
  std::vector<std::string> out;
  if (all) {
    for (const auto& [id, r] : robots_) out.push_back(id);
  } else {
    for (const std::string& id : ids) {
      if (std::find(out.begin(), out.end(), id) == out.end()) out.push_back(id);
    }
  }
  return out;
}

Status FleetCore::SendInstruction(const v1::SendInstructionRequest& req, v1::SendInstructionResponse* resp) {
  if (!(req.ttl_s() > 0.0) || req.ttl_s() > deps_.config.max_instruction_ttl_s) {
    return InvalidArgumentError("ttl_s must be > 0 and at most " +
                                std::to_string(deps_.config.max_instruction_ttl_s) +
                                " (max_instruction_ttl_s); got " + std::to_string(req.ttl_s()));
  }
  std::vector<Instruction> instructions;
  switch (req.content_case()) {
    case v1::SendInstructionRequest::kText: {
      StatusOr<language::ParseResult> r = parser_.Parse(req.text());
      if (!r.ok()) return r.status().WithPrefix("text");
      instructions = r->instructions;
      break;
    }
    case v1::SendInstructionRequest::kSymbolic: {
      StatusOr<std::vector<Instruction>> r =
          proto::InstructionsFromProto(req.symbolic().instructions(), /*require_complete=*/false);
      if (!r.ok()) return r.status().WithPrefix("symbolic");
      instructions = *std::move(r);
      for (size_t i = 0; i < instructions.size(); ++i) {
        if (instructions[i].direction == Direction::kUnspecified) {
          return InvalidArgumentError("symbolic.instructions[" + std::to_string(i) +
                                      "]: direction is unspecified");
        }
      }
      break;
    }
    default:
      return InvalidArgumentError("give text or symbolic instructions");
  }
  if (instructions.empty()) return InvalidArgumentError("no instructions");
  for (const Instruction& in : instructions) proto::InstructionToProto(in, resp->add_parsed());

  Deferred post;
  std::lock_guard<std::mutex> lock(mu_);
  const std::vector<std::string> targets = Targets(req.all_robots(), req.robot_ids());
  if (targets.empty()) return InvalidArgumentError("no robots addressed (robot_ids or all_robots)");
  const int64_t now = UnixNowNs();
  const std::string id = req.instruction_id().empty()
                             ? "i-" + std::to_string(now) + "-" + std::to_string(next_id_++)
                             : req.instruction_id();
  resp->set_instruction_id(id);
  const std::string what = req.has_symbolic() ? "symbolic" : "\"" + req.text() + "\"";
  for (const std::string& robot_id : targets) {
    v1::DeliveryResult* res = resp->add_results();
    res->set_robot_id(robot_id);
    RobotEntry* r = Find(robot_id);
    if (r == nullptr) {
      res->set_state(v1::DELIVERY_STATE_UNKNOWN_ROBOT);
      res->set_message(auth_.enabled() ? "no such robot is configured"
                                       : "no robot with this id has connected");
      AuditLocked("supervisor", "send", id, robot_id, "DELIVERY_STATE_UNKNOWN_ROBOT", what);
      continue;
    }
    // Idempotence: a repeated id answers with the note's current state and changes nothing.
    PACE_ASSIGN_OR_RETURN(std::optional<TrackedNote> existing, store_->LoadNote(id, robot_id));
    if (existing.has_value()) {
      res->set_state(static_cast<v1::DeliveryState>(static_cast<int>(existing->state)));
      res->set_message("instruction_id already used: not applied again");
      continue;
    }
    int active = 0;
    for (const TrackedNote& n : r->notes) active += IsActive(n.state) ? 1 : 0;
    if (active >= deps_.config.max_active_notes_per_robot) {
      const std::string why = "robot already has " + std::to_string(active) +
                              " pending instructions (max_active_notes_per_robot)";
      res->set_state(v1::DELIVERY_STATE_REJECTED);
      res->set_message(why);
      AuditLocked("supervisor", "send", id, robot_id, "DELIVERY_STATE_REJECTED", what + ": " + why);
      continue;
    }
    TrackedNote n;
    n.instruction_id = id;
    n.robot_id = robot_id;
    n.issued_by = "supervisor";
    n.instructions = instructions;
    n.issued_unix_ns = now;
    n.expires_unix_ns = now + static_cast<int64_t>(req.ttl_s() * 1e9);
    n.state = NoteState::kAccepted;
    if (Status s = store_->SaveNote(n); !s.ok()) {
      // Not stored = not accepted: the supervisor must know.
      res->set_state(v1::DELIVERY_STATE_REJECTED);
      res->set_message(s.message());
      continue;
    }
    AuditLocked("supervisor", "send", id, robot_id, "DELIVERY_STATE_ACCEPTED", what);
    r->notes.push_back(std::move(n));
    res->set_state(v1::DELIVERY_STATE_ACCEPTED);
    PushInstructions(post, *r);
  }
  return Status::Ok();
}

void FleetCore::FillStatus(const std::string& id, const RobotEntry& r, int64_t now,
                           v1::RobotStatus* s) const {
  s->set_robot_id(id);
  s->set_connected(r.connected);
  s->set_last_seen_unix_ns(r.last_seen_ns);
  proto::PoseToProto(r.pose, s->mutable_pose());
  FillActive(r, s->mutable_instructions());
  s->set_forecast_age_ms(r.last_forecast_ns > 0 ? (now - r.last_forecast_ns) / 1e6 : -1.0);
  s->set_forecast_latency_ms(r.last_latency_ms);
  s->set_emergency_stopped(r.estop.engaged);
  if (r.last_observation) *s->mutable_velocity() = r.last_observation->velocity();
}

void FleetCore::ListRobots(v1::ListRobotsResponse* resp) {
  std::lock_guard<std::mutex> lock(mu_);
  const int64_t now = UnixNowNs();
  for (const auto& [id, r] : robots_) FillStatus(id, r, now, resp->add_robots());
}

Status FleetCore::GetRobotView(const std::string& robot_id, v1::RobotView* view) {
  if (robot_id.empty()) return InvalidArgumentError("robot_id is empty");
  std::shared_ptr<const v1::Observation> observation;
  std::shared_ptr<const v1::ForecastUpdate> forecast;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const RobotEntry* r = Find(robot_id);
    if (r == nullptr) {
      return NotFoundError(
          "robot \"" + robot_id +
          "\": " + (auth_.enabled() ? "no such robot is configured" : "no robot with this id has connected"));
    }
    FillStatus(robot_id, *r, UnixNowNs(), view->mutable_status());
    observation = r->last_observation;
    forecast = r->last_forecast;
    if (forecast) {
      proto::PoseToProto(r->last_forecast_pose, view->mutable_forecast_pose());
      view->set_forecast_sent_unix_ns(r->last_forecast_ns);
    }
  }
  // The grids are copied outside the registry lock: the shared messages are never modified.
  if (observation) *view->mutable_observation() = *observation;
  if (forecast) *view->mutable_forecast() = *forecast;
  return Status::Ok();
}

Status FleetCore::EmergencyStop(const v1::EmergencyStopRequest& req, v1::EmergencyStopResponse* resp) {
  Deferred post;
  std::lock_guard<std::mutex> lock(mu_);
  const std::vector<std::string> targets = Targets(req.all_robots(), req.robot_ids());
  if (targets.empty()) return InvalidArgumentError("no robots addressed (robot_ids or all_robots)");
  for (const std::string& robot_id : targets) {
    RobotEntry* r = Find(robot_id);
    if (r == nullptr) continue;
    r->estop = EstopRecord{req.engage(), req.reason()};
    if (Status s = store_->SaveEstop(robot_id, r->estop); !s.ok()) spdlog::error("fleet: {}", s.ToString());
    AuditLocked("supervisor", req.engage() ? "estop" : "estop-clear", "", robot_id, "ok", req.reason());
    Publish(post, v1::FLEET_EVENT_TYPE_EMERGENCY_STOP, robot_id, "",
            req.engage() ? "engaged: " + req.reason() : "cleared");
    if (r->stream) {
      v1::FleetMessage m;
      m.mutable_emergency_stop()->set_engaged(req.engage());
      m.mutable_emergency_stop()->set_reason(req.reason());
      m.mutable_emergency_stop()->set_issued_by("supervisor");
      post.Add([s = r->stream, m = std::move(m)]() mutable {
        s->Enqueue(std::move(m), ConnectReactor::Kind::kPriority);
      });
    }
    resp->add_robot_ids(robot_id);
  }
  return Status::Ok();
}

void FleetCore::AddWatcher(std::shared_ptr<WatchReactor> w) {
  Deferred post;
  std::lock_guard<std::mutex> lock(mu_);
  if (shutting_down_.load()) {
    post.Add(
        [w] { w->RequestFinish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "server is shutting down")); });
    return;
  }
  watchers_[w.get()] = w;
}

void FleetCore::RemoveWatcher(WatchReactor* w) {
  Deferred post;
  std::lock_guard<std::mutex> lock(mu_);
  auto it = watchers_.find(w);
  if (it == watchers_.end()) return;
  post.Add([keep = std::move(it->second)] {});
  watchers_.erase(it);
}

void FleetCore::TimerLoop() {
  // Expiry is checked every 100 ms: a note expires at most that long after its ttl.
  std::unique_lock<std::mutex> tl(timer_mu_);
  while (!timer_cv_.wait_for(tl, std::chrono::milliseconds(100), [&] { return stop_timer_; })) {
    Deferred post;
    std::lock_guard<std::mutex> lock(mu_);
    const int64_t now = UnixNowNs();
    for (auto& [id, r] : robots_) {
      bool changed = false;
      for (TrackedNote& n : r.notes) {
        if (!ExpireNote(&n, now)) continue;
        changed = true;
        Persist(n);
        AuditLocked("server", "expire", n.instruction_id, id, StateName(n.state), "time-to-live ran out");
        Publish(post, v1::FLEET_EVENT_TYPE_INSTRUCTION_EXPIRED, id, n.instruction_id, "expired");
      }
      if (changed) {
        DropInactive(r);
        PushInstructions(post, r);
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------------
// The service

namespace {

class FleetServiceImpl final : public v1::Fleet::CallbackService {
 public:
  explicit FleetServiceImpl(FleetCore* core) : core_(core) {}

  grpc::ServerBidiReactor<v1::RobotMessage, v1::FleetMessage>* Connect(
      grpc::CallbackServerContext* ctx) override {
    auto r = std::make_shared<ConnectReactor>(core_, ctx);
    r->self_ = r;  // the reactor owns itself until OnDone (calls before this return are held back by gRPC)
    return r.get();
  }

  grpc::ServerUnaryReactor* ListRobots(grpc::CallbackServerContext* ctx, const v1::ListRobotsRequest*,
                                       v1::ListRobotsResponse* resp) override {
    auto* reactor = ctx->DefaultReactor();
    Status s = Supervisor(ctx);
    if (s.ok()) core_->ListRobots(resp);
    Count("ListRobots", s);
    reactor->Finish(proto::ToGrpcStatus(s));
    return reactor;
  }

  grpc::ServerUnaryReactor* SendInstruction(grpc::CallbackServerContext* ctx,
                                            const v1::SendInstructionRequest* req,
                                            v1::SendInstructionResponse* resp) override {
    auto* reactor = ctx->DefaultReactor();
    Status s = Supervisor(ctx);
    if (s.ok()) s = core_->SendInstruction(*req, resp);
    Count("SendInstruction", s);
    reactor->Finish(proto::ToGrpcStatus(s));
    return reactor;
  }

  grpc::ServerUnaryReactor* GetRobotView(grpc::CallbackServerContext* ctx, const v1::GetRobotViewRequest* req,
                                         v1::RobotView* view) override {
    auto* reactor = ctx->DefaultReactor();
    Status s = Supervisor(ctx);
    if (s.ok()) s = core_->GetRobotView(req->robot_id(), view);
    Count("GetRobotView", s);
    reactor->Finish(proto::ToGrpcStatus(s));
    return reactor;
  }

  grpc::ServerWriteReactor<v1::FleetEvent>* WatchFleet(grpc::CallbackServerContext* ctx,
                                                       const v1::WatchFleetRequest* req) override {
    std::set<std::string> filter(req->robot_ids().begin(), req->robot_ids().end());
    auto w = std::make_shared<WatchReactor>(core_, std::move(filter));
    w->self_ = w;
    Status s = Supervisor(ctx);
    Count("WatchFleet", s);
    if (!s.ok()) {
      w->RequestFinish(proto::ToGrpcStatus(s));
    } else {
      core_->AddWatcher(w);
    }
    return w.get();
  }

  grpc::ServerUnaryReactor* EmergencyStop(grpc::CallbackServerContext* ctx,
                                          const v1::EmergencyStopRequest* req,
                                          v1::EmergencyStopResponse* resp) override {
    auto* reactor = ctx->DefaultReactor();
    Status s = Supervisor(ctx);
    if (s.ok()) s = core_->EmergencyStop(*req, resp);
    Count("EmergencyStop", s);
    reactor->Finish(proto::ToGrpcStatus(s));
    return reactor;
  }

 private:
  Status Supervisor(grpc::CallbackServerContext* ctx) {
    PACE_ASSIGN_OR_RETURN(Caller c, core_->auth().Identify(ctx->client_metadata()));
    return RequireSupervisor(c);
  }
  void Count(const char* method, const Status& s) {
    if (core_->metrics()) core_->metrics()->CountRequest(method, s.code());
  }
  FleetCore* core_;
};

}  // namespace

StatusOr<std::unique_ptr<FleetService>> FleetService::Create(const FleetDeps& deps) {
  PACE_ASSIGN_OR_RETURN(AuthTable auth, AuthTable::Load(deps.config.auth_file));
  PACE_ASSIGN_OR_RETURN(std::unique_ptr<InstructionStore> store,
                        InstructionStore::Open(deps.config.fleet_db_path));
  PACE_ASSIGN_OR_RETURN(language::InstructionParser parser,
                        language::InstructionParser::Create(language::ParserConfig{}));
  std::unique_ptr<FleetService> f(new FleetService());
  f->core_ = std::make_unique<FleetCore>(deps, std::move(auth), std::move(store), std::move(parser));
  PACE_RETURN_IF_ERROR(f->core_->Init());
  f->core_->StartTimer();
  f->service_ = std::make_unique<FleetServiceImpl>(f->core_.get());
  return f;
}

FleetService::~FleetService() {
  if (core_) core_->Shutdown();
}

grpc::Service* FleetService::service() { return service_.get(); }

void FleetService::Shutdown() { core_->Shutdown(); }

}  // namespace pace::server
