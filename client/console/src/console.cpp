#include "pace/console/console.h"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>
#include <vector>

#include "assets.h"
#include "pace/core/config.h"
#include "pace/core/instruction.h"
#include "pace/proto/convert.h"
#include "pace/v1/fleet.grpc.pb.h"
#include "pace/v1/language.grpc.pb.h"

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks headers included after it.
#include <httplib.h>

namespace pace::console {

Status ConsoleConfig::Validate() const {
  PACE_RETURN_IF_ERROR(ParseHostPort("listen", listen).status());
  PACE_RETURN_IF_ERROR(ParseHostPort("server", fleet.server).status());
  PACE_RETURN_IF_ERROR(CheckInRange("max_rate_hz", max_rate_hz, 0.2, 50.0));
  PACE_RETURN_IF_ERROR(CheckPositive("rpc_timeout_s", rpc_timeout_s));
  PACE_RETURN_IF_ERROR(CheckCount("http_threads", http_threads, 2, 1024));
  return fleet.tls.Validate();
}

namespace {

using json = nlohmann::json;

constexpr double kMinRateHz = 0.2;
constexpr size_t kMaxBodyBytes = 64 * 1024;  // notes are short; nothing else is posted

const char* CodeName(grpc::StatusCode c) {
  switch (c) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    default:
      return "INTERNAL";
  }
}

int HttpStatusFor(grpc::StatusCode c) {
  switch (c) {
    case grpc::StatusCode::INVALID_ARGUMENT:
      return 400;
    case grpc::StatusCode::UNAUTHENTICATED:
      return 401;
    case grpc::StatusCode::PERMISSION_DENIED:
      return 403;
    case grpc::StatusCode::NOT_FOUND:
      return 404;
    case grpc::StatusCode::FAILED_PRECONDITION:
      return 409;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return 429;
    case grpc::StatusCode::UNAVAILABLE:
      return 503;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return 504;
    default:
      return 502;
  }
}

std::string ErrorJson(const std::string& code, const std::string& message) {
  return json{{"error", message}, {"code", code}}.dump();
}

void ReplyError(httplib::Response& res, int http_status, const std::string& code,
                const std::string& message) {
  res.status = http_status;
  res.set_content(ErrorJson(code, message), "application/json");
}

// The message a person can act on: which side refused, and why.
std::string RpcMessage(const grpc::Status& s, const std::string& server) {
  switch (s.error_code()) {
    case grpc::StatusCode::UNAUTHENTICATED:
      return "pace-server refused the supervisor token: " + s.error_message();
    case grpc::StatusCode::PERMISSION_DENIED:
      return "this token may not supervise the fleet: " + s.error_message();
    case grpc::StatusCode::UNAVAILABLE:
      return "pace-server at " + server + " is unreachable: " + s.error_message();
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "pace-server at " + server + " did not answer in time";
    default:
      return s.error_message();
  }
}

void ReplyRpcError(httplib::Response& res, const grpc::Status& s, const std::string& server) {
  ReplyError(res, HttpStatusFor(s.error_code()), CodeName(s.error_code()), RpcMessage(s, server));
}

// The proto3 JSON mapping with the .proto's field names; every field printed, so `false` and 0 are explicit.
std::string ToJson(const google::protobuf::Message& m) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string out;
  if (!google::protobuf::util::MessageToJsonString(m, &out, options).ok()) return "{}";
  return out;
}

// Each instruction as the project writes it ("right 2 short (5 m)"), for people to read.
json Readable(const google::protobuf::RepeatedPtrField<v1::Instruction>& instructions) {
  json out = json::array();
  for (const v1::Instruction& p : instructions) {
    StatusOr<Instruction> in = proto::InstructionFromProto(p, /*require_complete=*/false);
    out.push_back(in.ok() ? ToString(*in) : "?");
  }
  return out;
}

// The bearer token of the request, or empty after answering 401.
std::string Token(const httplib::Request& req, httplib::Response& res) {
  const std::string header = req.get_header_value("Authorization");
  const std::string prefix = "Bearer ";
  if (header.compare(0, prefix.size(), prefix) != 0 || header.size() == prefix.size()) {
    ReplyError(
        res, 401, "UNAUTHENTICATED",
        "no supervisor token: send the header \"Authorization: Bearer <token>\" (the page asks for it)");
    return "";
  }
  std::string token = header.substr(prefix.size());
  // gRPC refuses other bytes in metadata (and would fail the call without saying why).
  for (const char c : token) {
    if (c < 0x20 || c > 0x7e) {
      ReplyError(res, 401, "UNAUTHENTICATED",
                 "the supervisor token may contain printable ASCII characters only");
      return "";
    }
  }
  return token;
}

// The request's JSON object body, or nullopt after answering 400 naming the problem.
std::optional<json> Body(const httplib::Request& req, httplib::Response& res) {
  json body;
  try {
    body = json::parse(req.body);
  } catch (const json::parse_error& e) {
    ReplyError(res, 400, "INVALID_ARGUMENT", std::string("body: malformed JSON (") + e.what() + ")");
    return std::nullopt;
  }
  if (!body.is_object()) {
    ReplyError(res, 400, "INVALID_ARGUMENT", "body: expected a JSON object");
    return std::nullopt;
  }
  return body;
}

// One open event stream's own bookkeeping (what it last sent), not fleet state.
struct StreamState {
  std::string token;
  std::string robot_id;  // empty = the fleet list only
  std::chrono::steady_clock::duration period;
  std::chrono::steady_clock::time_point next;
  std::string last_view_key;  // observation and forecast sequence of the last view sent
  bool first = true;
};

std::string Event(const std::string& name, const std::string& data) {
  return "event: " + name + "\ndata: " + data + "\n\n";
}

}  // namespace

struct Console::Impl {
  ConsoleConfig config;
  client::FleetChannel fleet;
  std::unique_ptr<v1::Language::Stub> language;
  httplib::Server http;
  std::thread thread;
  int port = 0;
  std::mutex mu;
  std::condition_variable cv;
  bool stopping = false;
  bool stopped = false;

  Impl(ConsoleConfig c, client::FleetChannel f) : config(std::move(c)), fleet(std::move(f)) {
    language = v1::Language::NewStub(fleet.channel());
  }

  void Context(grpc::ClientContext* ctx, const std::string& token) const {
    ctx->AddMetadata("authorization", "Bearer " + token);
    ctx->set_deadline(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(static_cast<int64_t>(config.rpc_timeout_s * 1000)));
  }

  grpc::Status List(const std::string& token, v1::ListRobotsResponse* resp) const {
    grpc::ClientContext ctx;
    Context(&ctx, token);
    return fleet.stub().ListRobots(&ctx, {}, resp);
  }

  grpc::Status View(const std::string& token, const std::string& robot_id, v1::RobotView* view) const {
    grpc::ClientContext ctx;
    Context(&ctx, token);
    v1::GetRobotViewRequest req;
    req.set_robot_id(robot_id);
    return fleet.stub().GetRobotView(&ctx, req, view);
  }

  void Routes();
  void Robots(const httplib::Request& req, httplib::Response& res);
  void RobotView(const httplib::Request& req, httplib::Response& res);
  void Parse(const httplib::Request& req, httplib::Response& res);
  void Note(const httplib::Request& req, httplib::Response& res);
  void Estop(const httplib::Request& req, httplib::Response& res);
  void Stream(const httplib::Request& req, httplib::Response& res);
  bool StreamTick(StreamState& state, httplib::DataSink& sink);
};

void Console::Impl::Routes() {
  for (size_t i = 0; i < internal::kAssetCount; ++i) {
    const internal::Asset& a = internal::kAssets[i];
    http.Get(a.path, [&a](const httplib::Request&, httplib::Response& res) {
      // The page runs its own script only, cannot be framed (the stop buttons), and is never cached stale.
      res.set_header("Content-Security-Policy",
                     "default-src 'self'; img-src 'self' data:; frame-ancestors 'none'; base-uri 'none'");
      res.set_header("X-Frame-Options", "DENY");
      res.set_header("X-Content-Type-Options", "nosniff");
      res.set_header("Cache-Control", "no-store");
      res.set_content(a.body, a.content_type);
    });
  }
  http.Get("/api/robots", [this](const httplib::Request& q, httplib::Response& r) { Robots(q, r); });
  http.Get(R"(/api/robots/([^/]+))",
           [this](const httplib::Request& q, httplib::Response& r) { RobotView(q, r); });
  http.Post("/api/parse", [this](const httplib::Request& q, httplib::Response& r) { Parse(q, r); });
  http.Post(R"(/api/robots/([^/]+)/notes)",
            [this](const httplib::Request& q, httplib::Response& r) { Note(q, r); });
  http.Post("/api/estop", [this](const httplib::Request& q, httplib::Response& r) { Estop(q, r); });
  http.Get("/api/stream", [this](const httplib::Request& q, httplib::Response& r) { Stream(q, r); });
  http.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 404) {
      ReplyError(res, 404, "NOT_FOUND", "no such page or API: " + req.method + " " + req.path);
    } else if (res.status == 413) {
      ReplyError(res, 413, "INVALID_ARGUMENT",
                 "body: larger than " + std::to_string(kMaxBodyBytes) + " bytes");
    } else {
      ReplyError(res, res.status, "INVALID_ARGUMENT", "HTTP " + std::to_string(res.status));
    }
  });
  http.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "unknown error";
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    ReplyError(res, 500, "INTERNAL", "pace-console: " + what);
  });
  http.set_payload_max_length(kMaxBodyBytes);
  // Headers and body go out in separate writes: without this, Nagle's algorithm holds the body until the
  // browser's delayed ACK (about 40 ms on Linux) on every answer.
  http.set_tcp_nodelay(true);
}

void Console::Impl::Robots(const httplib::Request& req, httplib::Response& res) {
  const std::string token = Token(req, res);
  if (token.empty()) return;
  v1::ListRobotsResponse resp;
  grpc::Status s = List(token, &resp);
  if (!s.ok()) return ReplyRpcError(res, s, fleet.server());
  res.set_content(ToJson(resp), "application/json");
}

void Console::Impl::RobotView(const httplib::Request& req, httplib::Response& res) {
  const std::string token = Token(req, res);
  if (token.empty()) return;
  v1::RobotView view;
  grpc::Status s = View(token, req.matches[1], &view);
  if (!s.ok()) return ReplyRpcError(res, s, fleet.server());
  res.set_content(ToJson(view), "application/json");
}

void Console::Impl::Parse(const httplib::Request& req, httplib::Response& res) {
  const std::string token = Token(req, res);
  if (token.empty()) return;
  std::optional<json> body = Body(req, res);
  if (!body) return;
  if (!body->contains("text") || !(*body)["text"].is_string()) {
    return ReplyError(res, 400, "INVALID_ARGUMENT", "body.text: missing or not a string");
  }
  grpc::ClientContext ctx;
  Context(&ctx, token);
  v1::ParseInstructionRequest preq;
  preq.set_text((*body)["text"].get<std::string>());
  v1::ParseInstructionResponse presp;
  grpc::Status s = language->ParseInstruction(&ctx, preq, &presp);
  if (!s.ok()) return ReplyRpcError(res, s, fleet.server());
  json out = json::parse(ToJson(presp));
  out["readable"] = Readable(presp.instructions());
  res.set_content(out.dump(), "application/json");
}

void Console::Impl::Note(const httplib::Request& req, httplib::Response& res) {
  const std::string token = Token(req, res);
  if (token.empty()) return;
  std::optional<json> body = Body(req, res);
  if (!body) return;
  const json& b = *body;
  if (!b.contains("text") || !b["text"].is_string()) {
    return ReplyError(res, 400, "INVALID_ARGUMENT", "body.text: missing or not a string");
  }
  double ttl_s = 60.0;
  if (b.contains("ttl_s")) {
    if (!b["ttl_s"].is_number()) return ReplyError(res, 400, "INVALID_ARGUMENT", "body.ttl_s: not a number");
    ttl_s = b["ttl_s"].get<double>();
  }
  const std::string robot_id = req.matches[1];
  v1::SendInstructionRequest sreq;
  sreq.add_robot_ids(robot_id);
  sreq.set_text(b["text"].get<std::string>());
  sreq.set_ttl_s(ttl_s);
  if (b.contains("instruction_id")) {
    if (!b["instruction_id"].is_string()) {
      return ReplyError(res, 400, "INVALID_ARGUMENT", "body.instruction_id: not a string");
    }
    sreq.set_instruction_id(b["instruction_id"].get<std::string>());
  }
  grpc::ClientContext ctx;
  Context(&ctx, token);
  v1::SendInstructionResponse sresp;
  grpc::Status s = fleet.stub().SendInstruction(&ctx, sreq, &sresp);
  if (!s.ok()) return ReplyRpcError(res, s, fleet.server());
  for (const v1::DeliveryResult& r : sresp.results()) {
    if (r.state() == v1::DELIVERY_STATE_UNKNOWN_ROBOT) {
      return ReplyError(res, 404, "NOT_FOUND", "robot \"" + r.robot_id() + "\": " + r.message());
    }
  }
  json out = json::parse(ToJson(sresp));
  out["readable"] = Readable(sresp.parsed());
  res.set_content(out.dump(), "application/json");
}

void Console::Impl::Estop(const httplib::Request& req, httplib::Response& res) {
  const std::string token = Token(req, res);
  if (token.empty()) return;
  std::optional<json> body = Body(req, res);
  if (!body) return;
  const json& b = *body;
  if (!b.contains("engage") || !b["engage"].is_boolean()) {
    return ReplyError(res, 400, "INVALID_ARGUMENT", "body.engage: must be true (engage) or false (release)");
  }
  const bool all = b.contains("all") && b["all"].is_boolean() && b["all"].get<bool>();
  std::vector<std::string> ids;
  if (b.contains("robot_ids")) {
    if (!b["robot_ids"].is_array())
      return ReplyError(res, 400, "INVALID_ARGUMENT", "body.robot_ids: not a list");
    for (const json& id : b["robot_ids"]) {
      if (!id.is_string() || id.get<std::string>().empty()) {
        return ReplyError(res, 400, "INVALID_ARGUMENT", "body.robot_ids: every entry must be a robot id");
      }
      ids.push_back(id.get<std::string>());
    }
  }
  if (all == !ids.empty()) {
    return ReplyError(res, 400, "INVALID_ARGUMENT", "body: give robot_ids or \"all\": true (exactly one)");
  }
  v1::EmergencyStopRequest ereq;
  ereq.set_engage(b["engage"].get<bool>());
  ereq.set_all_robots(all);
  for (const std::string& id : ids) ereq.add_robot_ids(id);
  if (b.contains("reason") && b["reason"].is_string()) ereq.set_reason(b["reason"].get<std::string>());
  if (ereq.reason().empty()) ereq.set_reason("pace-console");
  grpc::ClientContext ctx;
  Context(&ctx, token);
  v1::EmergencyStopResponse eresp;
  grpc::Status s = fleet.stub().EmergencyStop(&ctx, ereq, &eresp);
  if (!s.ok()) return ReplyRpcError(res, s, fleet.server());
  // The server sets the stop for the robots it knows and skips the others: name those.
  std::set<std::string> done(eresp.robot_ids().begin(), eresp.robot_ids().end());
  std::string unknown;
  for (const std::string& id : ids) {
    if (!done.count(id)) unknown += (unknown.empty() ? "" : ", ") + ("\"" + id + "\"");
  }
  if (!unknown.empty()) {
    return ReplyError(res, 404, "NOT_FOUND",
                      "unknown robot " + unknown + ": no such robot is configured or has connected" +
                          (done.empty() ? "" : " (the stop was set for the others)"));
  }
  res.set_content(ToJson(eresp), "application/json");
}

void Console::Impl::Stream(const httplib::Request& req, httplib::Response& res) {
  auto state = std::make_shared<StreamState>();
  state->token = Token(req, res);
  if (state->token.empty()) return;
  state->robot_id = req.get_param_value("robot");
  double hz = 5.0;
  if (req.has_param("hz")) {
    const std::string text = req.get_param_value("hz");
    char* end = nullptr;
    hz = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size()) {
      return ReplyError(res, 400, "INVALID_ARGUMENT", "hz: \"" + text + "\" is not a number");
    }
  }
  if (Status s = CheckInRange("hz", hz, kMinRateHz, config.max_rate_hz); !s.ok()) {
    return ReplyError(res, 400, "INVALID_ARGUMENT", s.message() + " (max_rate_hz)");
  }
  // Refusals (token, unknown robot, server down) are answered as a plain HTTP error before the stream opens.
  v1::ListRobotsResponse list;
  if (grpc::Status s = List(state->token, &list); !s.ok()) return ReplyRpcError(res, s, fleet.server());
  if (!state->robot_id.empty()) {
    v1::RobotView view;
    if (grpc::Status s = View(state->token, state->robot_id, &view); !s.ok()) {
      return ReplyRpcError(res, s, fleet.server());
    }
  }
  state->period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / hz));
  state->next = std::chrono::steady_clock::now();
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Accel-Buffering", "no");
  res.set_chunked_content_provider("text/event-stream", [this, state](size_t, httplib::DataSink& sink) {
    return StreamTick(*state, sink);
  });
}

// One refresh of an event stream: event "fleet" (ListRobotsResponse) every period, event "view"
// (RobotView) when the robot's observation or forecast changed, event "error" ({error, code}) when a call
// fails; a refused token ends the stream.
bool Console::Impl::StreamTick(StreamState& st, httplib::DataSink& sink) {
  {
    std::unique_lock<std::mutex> lock(mu);
    if (!st.first) {
      st.next += st.period;
      const auto now = std::chrono::steady_clock::now();
      if (st.next < now) st.next = now;  // fell behind: skip, never burst
      cv.wait_until(lock, st.next, [&] { return stopping; });
    }
    st.first = false;
    if (stopping) {
      sink.done();
      return true;
    }
  }
  std::string out;
  bool end = false;
  auto fail = [&](const grpc::Status& s) {
    out += Event("error", ErrorJson(CodeName(s.error_code()), RpcMessage(s, fleet.server())));
    end = s.error_code() == grpc::StatusCode::UNAUTHENTICATED ||
          s.error_code() == grpc::StatusCode::PERMISSION_DENIED;
  };
  v1::ListRobotsResponse list;
  if (grpc::Status s = List(st.token, &list); s.ok()) {
    out += Event("fleet", ToJson(list));
  } else {
    fail(s);
  }
  if (!end && !st.robot_id.empty()) {
    v1::RobotView view;
    if (grpc::Status s = View(st.token, st.robot_id, &view); s.ok()) {
      const std::string key = std::to_string(view.observation().sequence()) + "/" +
                              std::to_string(view.forecast().observation_sequence());
      if (key != st.last_view_key) {
        st.last_view_key = key;
        out += Event("view", ToJson(view));
      }
    } else {
      fail(s);
    }
  }
  if (!sink.write(out.data(), out.size())) return false;  // the page went away
  if (end) sink.done();
  return true;
}

Console::Console(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Console::~Console() { Stop(); }

int Console::port() const { return impl_->port; }

StatusOr<std::unique_ptr<Console>> Console::Start(const ConsoleConfig& config) {
  PACE_RETURN_IF_ERROR(config.Validate());
  client::FleetConnection connection = config.fleet;
  connection.token.clear();  // every call carries the page's token instead
  connection.token_file.clear();
  PACE_ASSIGN_OR_RETURN(client::FleetChannel fleet, client::FleetChannel::Open(connection));
  PACE_ASSIGN_OR_RETURN(HostPort listen, ParseHostPort("listen", config.listen));
  auto impl = std::make_unique<Impl>(config, std::move(fleet));
  const int threads = config.http_threads;
  impl->http.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  impl->Routes();
  if (listen.port == 0) {
    impl->port = impl->http.bind_to_any_port(listen.host);
    if (impl->port <= 0) return UnavailableError("listen \"" + config.listen + "\": cannot bind");
  } else {
    if (!impl->http.bind_to_port(listen.host, listen.port)) {
      return UnavailableError("listen \"" + config.listen +
                              "\": cannot bind (in use, or not an address here)");
    }
    impl->port = listen.port;
  }
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->http.listen_after_bind(); });
  return std::unique_ptr<Console>(new Console(std::move(impl)));
}

void Console::Stop() {
  if (!impl_ || impl_->stopped) return;
  impl_->stopped = true;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->stopping = true;
  }
  impl_->cv.notify_all();
  impl_->http.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace pace::console
