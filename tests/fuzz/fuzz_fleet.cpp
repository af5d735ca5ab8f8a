// libFuzzer target: arbitrary bytes as the requests of the Fleet service, sent to a real FleetService
// (server/src/fleet_service.cpp) on an in-process gRPC channel, so every conversion and check runs exactly
// as in pace-server: the robot stream's hello, observations (GridFromProto, PoseFromProto, odometry,
// InstructionsFromProto, ValidateForecastInput, MergeInstructions) and acks; SendInstruction (ttl, text
// through the parser or symbolic instructions), EmergencyStop, ListRobots, WatchFleet and GetRobotView;
// every bearer token role. The model is a stand-in behind the real Batcher that applies the runtime's
// checks (models::ValidateForecastInput) to whatever the stream submits and answers with Level-1 as
// Level-2.
//
// Input: records [kind: 1 byte][length: 2 bytes, little-endian][payload: length bytes]; the kind's low 3 bits
// pick the request (see Kind), bits 3-4 the caller's token. A payload that is not a valid message of its
// type is skipped (gRPC refuses it before the service). Robot messages go, in order, on one Connect stream,
// opened at the first one and closed by kEndStream or at the end of the input; supervisor calls run in
// between. The service lives for the whole run (as a server does): notes, stops and the audit log carry
// over from input to input.
//
// The contract: no crash, hang or sanitizer report; every status is one the Fleet API documents
// (proto/pace/v1/fleet.proto), every accepted observation reaches the model valid, a robot's view holds
// only grids that convert. Built and run by tests/fuzz/run_fuzz.sh fleet.
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "fleet_service.h"
#include "fuzz_proto_support.h"
#include "pace/models/input.h"
#include "pace/proto/convert.h"
#include "pace/server/batcher.h"
#include "pace/server/metrics.h"
#include "pace/v1/fleet.grpc.pb.h"

namespace {

using pace::fuzz::Fail;

enum Kind : uint8_t {
  kRobotMessage = 0,
  kSendInstruction = 1,
  kEmergencyStop = 2,
  kListRobots = 3,
  kWatchFleet = 4,
  kGetRobotView = 5,
  kEndStream = 6,
  kRobotMessageAgain = 7,  // a second robot message kind, so that streams get most of the records
};

constexpr const char* kAuthJson =
    R"({"supervisor_token": "sup-token", "robots": {"robot-1": "token-1", "robot-2": "token-2"}})";
const char* const kTokens[4] = {"sup-token", "token-1", "token-2", "wrong-token"};
constexpr auto kCallDeadline = std::chrono::seconds(5);  // nothing the service does takes this long

struct Harness {
  pace::server::Metrics metrics;
  std::unique_ptr<pace::server::Batcher> batcher;
  std::unique_ptr<pace::server::FleetService> fleet;
  std::unique_ptr<grpc::Server> server;
  std::unique_ptr<pace::v1::Fleet::Stub> stub;
};

Harness& TheHarness() {
  static Harness* h = [] {
    auto* h = new Harness();  // lives for the whole run, like a server
    pace::server::BatcherOptions bo;
    bo.max_batch_size = 2;
    auto batcher = pace::server::Batcher::Create(
        bo,
        [](const std::vector<pace::models::ForecastInput>& inputs)
            -> pace::StatusOr<std::vector<pace::Forecast>> {
          std::vector<pace::Forecast> out;
          for (const pace::models::ForecastInput& in : inputs) {
            // ForecasterRuntime::Run applies these checks: an observation the stream accepted must pass.
            if (pace::Status s = pace::models::ValidateForecastInput(in); !s.ok()) {
              Fail("an accepted observation reaches the model invalid: " + s.ToString());
            }
            pace::Forecast f;
            f.level2 = in.level1;
            f.subgoal = Eigen::Vector2d(1.0, 0.0);
            f.model_version = "fuzz/1";
            out.push_back(std::move(f));
          }
          return out;
        },
        &h->metrics);
    if (!batcher.ok()) Fail("batcher: " + batcher.status().ToString());
    h->batcher = *std::move(batcher);
    pace::server::FleetDeps deps;
    deps.config.auth_file = pace::fuzz::WriteScratch("auth.json", kAuthJson);
    deps.config.fleet_db_path = ":memory:";
    pace::server::Batcher* b = h->batcher.get();
    deps.batcher = [b] { return b; };
    deps.model_version = [] { return std::string("fuzz/1"); };
    deps.metrics = &h->metrics;
    auto fleet = pace::server::FleetService::Create(deps);
    if (!fleet.ok()) Fail("fleet: " + fleet.status().ToString());
    h->fleet = *std::move(fleet);
    grpc::ServerBuilder builder;
    builder.RegisterService(h->fleet->service());
    h->server = builder.BuildAndStart();
    if (!h->server) Fail("in-process server did not start");
    h->stub = pace::v1::Fleet::NewStub(h->server->InProcessChannel(grpc::ChannelArguments()));
    return h;
  }();
  return *h;
}

void Prepare(grpc::ClientContext* ctx, int token) {
  ctx->set_deadline(std::chrono::system_clock::now() + kCallDeadline);
  ctx->AddMetadata("authorization", std::string("Bearer ") + kTokens[token & 3]);
}

// The codes a supervisor RPC may answer with (fleet.proto); DEADLINE_EXCEEDED would be a hang.
void CheckUnary(const char* method, const grpc::Status& s) {
  switch (s.error_code()) {
    case grpc::StatusCode::OK:
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::PERMISSION_DENIED:
    case grpc::StatusCode::NOT_FOUND:
      if (!s.ok() && s.error_message().empty()) Fail(std::string(method) + ": error without a message");
      return;
    default:
      Fail(std::string(method) + ": unexpected status " + std::to_string(s.error_code()) + " " +
           s.error_message());
  }
}

void CheckGridConverts(const pace::v1::OccupancyGrid& g, const char* what) {
  if (pace::StatusOr<pace::OccupancyGrid> grid = pace::proto::GridFromProto(g); !grid.ok()) {
    Fail(std::string(what) + " does not convert: " + grid.status().ToString());
  }
}

// One Connect stream: messages written as they come, the server's answers read at the end.
class RobotStream {
 public:
  RobotStream(pace::v1::Fleet::Stub* stub, int token) {
    Prepare(&ctx_, token);
    stream_ = stub->Connect(&ctx_);
  }
  void Write(const pace::v1::RobotMessage& m) {
    if (open_) open_ = stream_->Write(m);  // false once the server finished the stream
  }
  void Close() {
    if (open_) stream_->WritesDone();
    pace::v1::FleetMessage m;
    while (stream_->Read(&m)) {
      if (m.has_error()) {
        const int code = m.error().code();
        if (code != static_cast<int>(pace::StatusCode::kInvalidArgument) &&
            code != static_cast<int>(pace::StatusCode::kDeadlineExceeded) &&
            code != static_cast<int>(pace::StatusCode::kResourceExhausted) &&
            code != static_cast<int>(pace::StatusCode::kUnavailable)) {
          Fail("ObservationError with code " + std::to_string(code) + ": " + m.error().message());
        }
      } else if (m.has_forecast()) {
        CheckGridConverts(m.forecast().forecast().level2(), "forecast level2");
      } else if (m.has_instructions()) {
        for (const auto& a : m.instructions().instructions()) {
          if (!pace::proto::InstructionFromProto(a.instruction(), /*require_complete=*/false).ok()) {
            Fail("an InstructionUpdate holds an instruction that does not convert");
          }
        }
      }
    }
    const grpc::Status s = stream_->Finish();
    switch (s.error_code()) {
      case grpc::StatusCode::OK:
      case grpc::StatusCode::INVALID_ARGUMENT:
      case grpc::StatusCode::UNAUTHENTICATED:
      case grpc::StatusCode::PERMISSION_DENIED:
      case grpc::StatusCode::FAILED_PRECONDITION:
      case grpc::StatusCode::ABORTED:  // superseded by a newer stream of the same robot
        return;
      default:
        Fail("Connect: unexpected status " + std::to_string(s.error_code()) + " " + s.error_message());
    }
  }

 private:
  grpc::ClientContext ctx_;
  std::unique_ptr<grpc::ClientReaderWriter<pace::v1::RobotMessage, pace::v1::FleetMessage>> stream_;
  bool open_ = true;
};

template <typename Message>
bool ParsePayload(const std::string& bytes, Message* m) {
  return m->ParseFromString(bytes);
}

std::string Record(Kind kind, int token, const std::string& payload) {
  std::string r;
  r.push_back(static_cast<char>(kind | (token << 3)));
  r.push_back(static_cast<char>(payload.size() & 0xff));
  r.push_back(static_cast<char>((payload.size() >> 8) & 0xff));
  return r + payload;
}

// Seeds from the tests' inputs (tests/server/fleet_service_test.cpp): a robot that says hello, streams
// standard observations with an on-board instruction and acks; a supervisor sending text and symbolic
// notes, stops, a watch and views.
void WriteSeeds() {
  using namespace pace;
  v1::RobotMessage hello;
  hello.mutable_hello()->set_robot_id("robot-1");
  hello.mutable_hello()->set_client_version("pace 0.1.0");
  std::string obs_records;
  for (int seq = 1; seq <= 2; ++seq) {
    v1::RobotMessage obs;
    v1::Observation* o = obs.mutable_observation();
    o->set_sequence(seq);
    o->set_stamp_unix_ns(1700000000000000000LL + seq);
    OccupancyGrid g = OccupancyGrid::Filled(kStandardGridSize, kStandardGridSize, kStandardResolutionM, -1);
    for (int c = 100; c < 140; ++c) g.Set(120, c, 0);
    proto::GridToProto(g, o->mutable_level1());
    o->mutable_level1_subgoal()->set_x(2.0);
    o->mutable_pose()->set_x(0.5 * seq);
    o->mutable_velocity()->set_v(1.0);
    o->set_odometry_m(0.5 * seq);
    proto::InstructionToProto(Instruction{Direction::kLeft, 4, DistanceBin::kMedium, 7.0},
                              o->add_onboard_instructions());
    obs_records += Record(kRobotMessage, 1, obs.SerializeAsString());
  }
  v1::RobotMessage ack;
  ack.mutable_ack()->set_instruction_id("note-1");
  v1::SendInstructionRequest text;
  text.set_instruction_id("note-1");
  text.add_robot_ids("robot-1");
  text.set_text("sharp right in 5 m");
  text.set_ttl_s(60);
  v1::SendInstructionRequest symbolic;
  symbolic.set_all_robots(true);
  proto::InstructionToProto(Instruction{Direction::kRight, 2, DistanceBin::kShort, 4.0},
                            symbolic.mutable_symbolic()->add_instructions());
  symbolic.set_ttl_s(30);
  v1::EmergencyStopRequest stop;
  stop.set_engage(true);
  stop.add_robot_ids("robot-2");
  stop.set_reason("person in the aisle");
  v1::EmergencyStopRequest clear;
  clear.set_all_robots(true);
  v1::WatchFleetRequest watch;
  watch.add_robot_ids("robot-1");
  v1::GetRobotViewRequest view;
  view.set_robot_id("robot-1");
  const std::string hello_r = Record(kRobotMessage, 1, hello.SerializeAsString());
  fuzz::WriteSeed("robot-stream", hello_r + obs_records + Record(kRobotMessage, 1, ack.SerializeAsString()));
  fuzz::WriteSeed("supervisor", Record(kSendInstruction, 0, text.SerializeAsString()) +
                                    Record(kSendInstruction, 0, symbolic.SerializeAsString()) +
                                    Record(kEmergencyStop, 0, stop.SerializeAsString()) +
                                    Record(kListRobots, 0, "") +
                                    Record(kWatchFleet, 0, watch.SerializeAsString()) +
                                    Record(kGetRobotView, 0, view.SerializeAsString()) +
                                    Record(kEmergencyStop, 0, clear.SerializeAsString()));
  fuzz::WriteSeed("note-then-stream", Record(kSendInstruction, 0, text.SerializeAsString()) + hello_r +
                                          obs_records + Record(kRobotMessage, 1, ack.SerializeAsString()) +
                                          Record(kEndStream, 0, "") +
                                          Record(kGetRobotView, 0, view.SerializeAsString()));
  fuzz::WriteSeed("wrong-roles",
                  Record(kListRobots, 1, "") + Record(kRobotMessage, 0, hello.SerializeAsString()) +
                      Record(kEndStream, 0, "") + Record(kRobotMessage, 2, hello.SerializeAsString()) +
                      Record(kGetRobotView, 3, view.SerializeAsString()));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) { return pace::fuzz::InitializeMessageTarget(WriteSeeds); }

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pace;
  Harness& h = TheHarness();
  std::unique_ptr<RobotStream> stream;
  size_t pos = 0;
  while (pos + 3 <= size) {
    const uint8_t head = data[pos];
    const size_t len = std::min<size_t>(data[pos + 1] | (data[pos + 2] << 8), size - pos - 3);
    const std::string payload(reinterpret_cast<const char*>(data + pos + 3), len);
    pos += 3 + len;
    const int token = (head >> 3) & 3;
    switch (static_cast<Kind>(head & 7)) {
      case kRobotMessage:
      case kRobotMessageAgain: {
        v1::RobotMessage m;
        if (!ParsePayload(payload, &m)) break;
        if (!stream) stream = std::make_unique<RobotStream>(h.stub.get(), token);
        stream->Write(m);
        break;
      }
      case kEndStream:
        if (stream) stream->Close();
        stream.reset();
        break;
      case kSendInstruction: {
        v1::SendInstructionRequest req;
        if (!ParsePayload(payload, &req)) break;
        grpc::ClientContext ctx;
        Prepare(&ctx, token);
        v1::SendInstructionResponse resp;
        const grpc::Status s = h.stub->SendInstruction(&ctx, req, &resp);
        CheckUnary("SendInstruction", s);
        if (s.ok()) {
          if (resp.results_size() == 0) Fail("SendInstruction: OK without a result per robot");
          for (const auto& p : resp.parsed()) {
            if (!proto::InstructionFromProto(p, /*require_complete=*/false).ok()) {
              Fail("SendInstruction: a parsed instruction does not convert");
            }
          }
        }
        break;
      }
      case kEmergencyStop: {
        v1::EmergencyStopRequest req;
        if (!ParsePayload(payload, &req)) break;
        grpc::ClientContext ctx;
        Prepare(&ctx, token);
        v1::EmergencyStopResponse resp;
        CheckUnary("EmergencyStop", h.stub->EmergencyStop(&ctx, req, &resp));
        break;
      }
      case kListRobots: {
        v1::ListRobotsRequest req;
        if (!ParsePayload(payload, &req)) break;
        grpc::ClientContext ctx;
        Prepare(&ctx, token);
        v1::ListRobotsResponse resp;
        CheckUnary("ListRobots", h.stub->ListRobots(&ctx, req, &resp));
        break;
      }
      case kWatchFleet: {
        v1::WatchFleetRequest req;
        if (!ParsePayload(payload, &req)) break;
        grpc::ClientContext ctx;
        Prepare(&ctx, token);
        auto reader = h.stub->WatchFleet(&ctx, req);
        ctx.TryCancel();  // the stream runs until the caller cancels
        v1::FleetEvent e;
        while (reader->Read(&e)) {
        }
        const grpc::Status s = reader->Finish();
        if (s.error_code() != grpc::StatusCode::CANCELLED) CheckUnary("WatchFleet", s);
        break;
      }
      case kGetRobotView: {
        v1::GetRobotViewRequest req;
        if (!ParsePayload(payload, &req)) break;
        grpc::ClientContext ctx;
        Prepare(&ctx, token);
        v1::RobotView view;
        const grpc::Status s = h.stub->GetRobotView(&ctx, req, &view);
        CheckUnary("GetRobotView", s);
        if (s.ok() && view.has_observation()) CheckGridConverts(view.observation().level1(), "view level1");
        if (s.ok() && view.has_forecast())
          CheckGridConverts(view.forecast().forecast().level2(), "view level2");
        break;
      }
    }
  }
  if (stream) stream->Close();
  return 0;
}
