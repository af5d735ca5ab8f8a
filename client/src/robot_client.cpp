#include "pace/client/robot_client.h"

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <set>
#include <thread>

#include "pace/client/channel.h"
#include "pace/core/version.h"
#include "pace/proto/convert.h"
#include "pace/v1/fleet.grpc.pb.h"

namespace pace::client {

namespace {

// Observations kept after sending, so a forecast can be paired with the grid and pose it answers. A
// forecast answering an older one is dropped (64 at 5 Hz is 13 s: stale long before).
constexpr size_t kSentHistory = 64;

void ToProto(const RobotObservation& o, uint64_t seq, v1::Observation* m) {
  m->set_sequence(seq);
  m->set_stamp_unix_ns(o.stamp_unix_ns);
  proto::GridToProto(o.level1, m->mutable_level1());
  proto::PointToProto(o.g1, m->mutable_level1_subgoal());
  proto::PoseToProto(o.pose, m->mutable_pose());
  m->mutable_velocity()->set_v(o.velocity.v);
  m->mutable_velocity()->set_omega(o.velocity.omega);
  m->set_odometry_m(o.odometry_m);
  for (const Instruction& in : o.onboard) proto::InstructionToProto(in, m->add_onboard_instructions());
}

}  // namespace

struct RobotClient::Impl {
  ClientConfig config;
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  std::vector<std::string> targets;                      // ClientConfig::servers()
  std::vector<std::shared_ptr<grpc::Channel>> channels;  // one per target, made on first use

  mutable std::mutex mu;
  std::condition_variable cv;
  bool stopping = false;
  std::optional<RobotObservation> unsent;
  std::deque<std::string> acks;
  std::set<std::string> acked;
  std::deque<std::pair<uint64_t, RobotObservation>> sent;
  uint64_t next_sequence = 1;
  std::optional<ReceivedForecast> forecast;
  std::vector<ClientInstruction> instructions;
  ClientStatus status;
  grpc::ClientContext* live_ctx = nullptr;  // the current stream's context, for Stop()
  std::thread worker;

  Status BuildCredentials() {
    PACE_ASSIGN_OR_RETURN(credentials, MakeChannelCredentials(config.tls()));
    return Status::Ok();
  }

  std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target) {
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, static_cast<int>(config.keepalive_s * 1000));
    args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 5000);
    args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
    args.SetInt(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);
    // Reconnection pacing is ours (below); keep gRPC's own short so a returning server is found quickly.
    args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS,
                static_cast<int>(config.reconnect_initial_backoff_s * 1000));
    args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, static_cast<int>(config.reconnect_max_backoff_s * 1000));
    args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS,
                static_cast<int>(config.reconnect_initial_backoff_s * 1000));
    args.SetMaxReceiveMessageSize(16 * 1024 * 1024);
    if (!config.tls_server_name.empty()) args.SetSslTargetNameOverride(config.tls_server_name);
    return grpc::CreateCustomChannel(target, credentials, args);
  }

  void Handle(const v1::FleetMessage& m) {
    std::lock_guard<std::mutex> lock(mu);
    switch (m.kind_case()) {
      case v1::FleetMessage::kWelcome:
        status.connected = true;
        status.connects++;
        status.model_version = m.welcome().model_version();
        break;
      case v1::FleetMessage::kForecast: {
        const v1::ForecastUpdate& u = m.forecast();
        StatusOr<Forecast> f = proto::ForecastFromProto(u.forecast());
        if (!f.ok()) {
          status.last_observation_error = "bad forecast: " + f.status().message();
          break;
        }
        auto it = std::find_if(sent.begin(), sent.end(),
                               [&](const auto& p) { return p.first == u.observation_sequence(); });
        if (it == sent.end()) break;  // answers an observation too old to keep
        if (forecast && forecast->sequence >= u.observation_sequence())
          break;  // out of order: keep the newer
        ReceivedForecast rf;
        rf.sequence = u.observation_sequence();
        rf.forecast = *std::move(f);
        rf.observation = it->second;
        rf.server_latency_ms = u.latency_ms();
        rf.received_unix_ns = UnixNowNs();
        forecast = std::move(rf);
        status.forecasts_received++;
        break;
      }
      case v1::FleetMessage::kInstructions: {
        instructions.clear();
        for (const v1::ActiveInstruction& a : m.instructions().instructions()) {
          StatusOr<Instruction> in = proto::InstructionFromProto(a.instruction(), /*require_complete=*/false);
          if (!in.ok()) continue;
          instructions.push_back({a.instruction_id(), *in, a.remaining_distance_m(), a.expires_unix_ns()});
          if (!acked.count(a.instruction_id())) {
            acked.insert(a.instruction_id());
            acks.push_back(a.instruction_id());
            status.instruction_ids_seen.push_back(a.instruction_id());
          }
        }
        status.instruction_updates++;
        cv.notify_all();
        break;
      }
      case v1::FleetMessage::kEmergencyStop:
        status.emergency_stopped = m.emergency_stop().engaged();
        break;
      case v1::FleetMessage::kError:
        status.observation_errors++;
        status.last_observation_error = m.error().message();
        break;
      default:
        break;
    }
  }

  // One stream, until it breaks or Stop(). Returns why it ended.
  std::string RunStream(const std::shared_ptr<grpc::Channel>& channel) {
    auto stub = v1::Fleet::NewStub(channel);
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", "Bearer " + config.token);
    {
      std::lock_guard<std::mutex> lock(mu);
      if (stopping) return "stopped";
      live_ctx = &ctx;
      // Acks from a previous stream were for the server's previous push; the server pushes again.
      acks.clear();
      acked.clear();
    }
    std::unique_ptr<grpc::ClientReaderWriter<v1::RobotMessage, v1::FleetMessage>> stream =
        stub->Connect(&ctx);
    std::atomic<bool> broken{false};
    v1::RobotMessage hello;
    hello.mutable_hello()->set_robot_id(config.robot_id);
    hello.mutable_hello()->set_client_version(kVersionString);
    if (!stream->Write(hello)) broken = true;
    std::thread reader([&] {
      v1::FleetMessage m;
      while (stream->Read(&m)) Handle(m);
      broken = true;
      cv.notify_all();
    });
    const auto min_gap = std::chrono::duration<double>(1.0 / config.observation_rate_hz);
    auto last_sent = std::chrono::steady_clock::now() - std::chrono::hours(1);
    // A server that accepts the connection but never welcomes (hung, or not a pace-server) is given up.
    const auto welcome_by =
        std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                               std::chrono::duration<double>(config.welcome_timeout_s));
    bool unwelcome = false;
    while (!broken) {
      std::unique_lock<std::mutex> lock(mu);
      cv.wait_for(lock, std::chrono::milliseconds(50), [&] {
        return stopping || broken || !acks.empty() ||
               (unsent && std::chrono::steady_clock::now() - last_sent >= min_gap);
      });
      if (stopping) break;
      if (!status.connected && std::chrono::steady_clock::now() >= welcome_by) {
        unwelcome = true;
        break;
      }
      std::vector<v1::RobotMessage> out;
      while (!acks.empty()) {
        v1::RobotMessage a;
        a.mutable_ack()->set_instruction_id(acks.front());
        acks.pop_front();
        out.push_back(std::move(a));
      }
      if (unsent && std::chrono::steady_clock::now() - last_sent >= min_gap) {
        const uint64_t seq = next_sequence++;
        v1::RobotMessage o;
        ToProto(*unsent, seq, o.mutable_observation());
        sent.emplace_back(seq, std::move(*unsent));
        while (sent.size() > kSentHistory) sent.pop_front();
        unsent.reset();
        out.push_back(std::move(o));
        last_sent = std::chrono::steady_clock::now();
        status.observations_sent++;
      }
      lock.unlock();
      for (const v1::RobotMessage& m : out) {
        if (!stream->Write(m)) {
          broken = true;
          break;
        }
      }
    }
    ctx.TryCancel();
    reader.join();
    grpc::Status st = stream->Finish();
    std::lock_guard<std::mutex> lock(mu);
    live_ctx = nullptr;
    status.connected = false;
    if (stopping) return "stopped";
    if (unwelcome) {
      char why[64];
      std::snprintf(why, sizeof why, "no welcome within %g s", config.welcome_timeout_s);
      return why;
    }
    return st.ok() ? "stream closed by the server"
                   : st.error_message() + " (code " + std::to_string(st.error_code()) + ")";
  }

  // Several servers (robot_client.h): after a stream that was welcomed, the same server is tried again
  // first (a dropped connection, a restart); after an attempt that failed, the next one in the list. The
  // wait before each attempt starts at reconnect_initial_backoff_s and doubles, up to
  // reconnect_max_backoff_s, each time every server has failed in a row, so a live replica is reached
  // within one round of short waits.
  void Loop() {
    const size_t n = targets.size();
    size_t at = 0;
    size_t failed_in_a_row = 0;
    double backoff = config.reconnect_initial_backoff_s;
    for (;;) {
      if (!channels[at]) channels[at] = MakeChannel(targets[at]);
      {
        std::lock_guard<std::mutex> lock(mu);
        status.server = targets[at];
      }
      const int connects_before = status_connects();
      const std::string why = RunStream(channels[at]);
      std::unique_lock<std::mutex> lock(mu);
      if (stopping) return;
      status.last_error = n > 1 ? targets[at] + ": " + why : why;
      if (status.connects > connects_before) {  // it had worked
        backoff = config.reconnect_initial_backoff_s;
        failed_in_a_row = 0;
      } else {
        at = (at + 1) % n;
        if (++failed_in_a_row % n == 0) backoff = std::min(backoff * 2.0, config.reconnect_max_backoff_s);
      }
      cv.wait_for(lock, std::chrono::duration<double>(backoff), [&] { return stopping; });
      if (stopping) return;
    }
  }

  int status_connects() {
    std::lock_guard<std::mutex> lock(mu);
    return status.connects;
  }
};

RobotClient::RobotClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

RobotClient::~RobotClient() { Stop(); }

StatusOr<std::unique_ptr<RobotClient>> RobotClient::Create(const ClientConfig& config) {
  PACE_RETURN_IF_ERROR(config.Validate());
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  impl->targets = config.servers();
  impl->channels.resize(impl->targets.size());
  PACE_RETURN_IF_ERROR(impl->BuildCredentials());
  return std::unique_ptr<RobotClient>(new RobotClient(std::move(impl)));
}

void RobotClient::Start() {
  std::lock_guard<std::mutex> lock(impl_->mu);
  if (impl_->worker.joinable() || impl_->stopping) return;
  Impl* impl = impl_.get();
  impl_->worker = std::thread([impl] { impl->Loop(); });
}

void RobotClient::Stop() {
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->stopping = true;
    if (impl_->live_ctx) impl_->live_ctx->TryCancel();
  }
  impl_->cv.notify_all();
  if (impl_->worker.joinable()) impl_->worker.join();
}

void RobotClient::SubmitObservation(RobotObservation obs) {
  if (obs.stamp_unix_ns == 0) obs.stamp_unix_ns = UnixNowNs();
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->unsent = std::move(obs);
  }
  impl_->cv.notify_all();
}

std::optional<ReceivedForecast> RobotClient::FreshForecast() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  if (!impl_->forecast || !impl_->status.connected) return std::nullopt;
  if (impl_->forecast->age_ms(UnixNowNs()) > impl_->config.forecast_stale_s * 1000.0) return std::nullopt;
  return impl_->forecast;
}

std::optional<ReceivedForecast> RobotClient::LatestForecast() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->forecast;
}

std::vector<ClientInstruction> RobotClient::instructions() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->instructions;
}

bool RobotClient::emergency_stopped() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->status.emergency_stopped;
}

ClientStatus RobotClient::status() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->status;
}

}  // namespace pace::client
