// pace-server end to end: a real server on a loopback port the OS picks, real gRPC clients.
#include "pace/server/server.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "../support/fleet_fixture.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "pace/models/runtime.h"
#include "pace/proto/convert.h"
#include "pace/v1/forecaster.grpc.pb.h"
#include "pace/v1/language.grpc.pb.h"

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

#include "../support/fake_chat_server.h"

namespace pace::server {
namespace {

std::string ModelDir() { return std::string(PACE_BINARY_DIR) + "/test_model/model"; }

ServerConfig TestConfig() {
  ServerConfig c;
  c.listen = "127.0.0.1:0";
  c.metrics_listen = "127.0.0.1:0";
  c.model_path = ModelDir();
  c.intra_op_threads = 1;
  c.max_batch_size = 8;
  c.max_queue_delay_ms = 5;
  return c;
}

std::unique_ptr<PaceServer> StartReady(ServerConfig c = TestConfig()) { return fleet_test::StartReady(c); }

std::shared_ptr<grpc::Channel> Channel(int port) {
  return grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
}

OccupancyGrid Corridor(int shift) {
  OccupancyGrid g = OccupancyGrid::Filled(240, 240, 0.1f, kUnknown);
  for (int r = 110; r < 130; ++r) {
    for (int c = 100; c < 170 + shift; ++c) g.Set(r, c, kFree);
  }
  for (int c = 100; c < 170 + shift; ++c) {
    g.Set(109, c, kOccupied);
    g.Set(130, c, kOccupied);
  }
  return g;
}

v1::ForecastRequest Request(int shift, Direction dir) {
  v1::ForecastRequest req;
  proto::GridToProto(Corridor(shift), req.mutable_level1());
  v1::Instruction* in = req.add_instructions();
  in->set_direction(static_cast<v1::Direction>(dir));
  in->set_severity(3);
  in->set_distance(v1::DISTANCE_BIN_SHORT);
  req.set_request_id("req-" + std::to_string(shift));
  return req;
}

grpc::Status CallForecast(int port, const v1::ForecastRequest& req, v1::ForecastResponse* resp,
                          std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
  auto stub = v1::Forecaster::NewStub(Channel(port));
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + timeout);
  return stub->Forecast(&ctx, req, resp);
}

grpc::health::v1::HealthCheckResponse::ServingStatus Health(int port, const std::string& service) {
  auto stub = grpc::health::v1::Health::NewStub(Channel(port));
  grpc::ClientContext ctx;
  grpc::health::v1::HealthCheckRequest req;
  req.set_service(service);
  grpc::health::v1::HealthCheckResponse resp;
  grpc::Status s = stub->Check(&ctx, req, &resp);
  EXPECT_TRUE(s.ok()) << s.error_message();
  return resp.status();
}

TEST(ServerTest, HealthServingAfterLoadAndForecastMatchesTheRuntime) {
  auto server = StartReady();
  ASSERT_NE(server, nullptr);
  EXPECT_EQ(Health(server->port(), ""), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(Health(server->port(), kForecasterService), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(Health(server->port(), kLivenessService), grpc::health::v1::HealthCheckResponse::SERVING);

  v1::ForecastRequest req = Request(0, Direction::kRight);
  v1::ForecastResponse resp;
  grpc::Status s = CallForecast(server->port(), req, &resp);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(resp.request_id(), "req-0");
  EXPECT_EQ(resp.model_version(), "compact/test");
  EXPECT_GE(resp.queue_ms(), 0.0);
  EXPECT_GT(resp.compute_ms(), 0.0);

  // The same input straight through the runtime (same model file, same precision the server chose).
  models::RuntimeOptions o;
  o.model_dir = ModelDir();
  o.intra_op_threads = 1;
  auto rt = models::ForecasterRuntime::Load(o);
  ASSERT_TRUE(rt.ok());
  models::ForecastInput in;
  in.level1 = Corridor(0);
  Instruction right;
  right.direction = Direction::kRight;
  right.severity = 3;
  right.distance = DistanceBin::kShort;
  in.instructions = {right};
  auto direct = (*rt)->Run({in});
  ASSERT_TRUE(direct.ok());
  auto got = proto::ForecastFromProto(resp);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  EXPECT_EQ(got->level2, (*direct)[0].level2);
  EXPECT_NEAR(got->subgoal.x(), (*direct)[0].subgoal.x(), 1e-4);
  EXPECT_NEAR(got->subgoal.y(), (*direct)[0].subgoal.y(), 1e-4);
}

TEST(ServerTest, NotServingWhileTheModelCannotLoad) {
  ServerConfig c = TestConfig();
  c.model_path = std::string(PACE_BINARY_DIR) + "/no-such-model";
  auto s = PaceServer::Start(c);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ((*s)->WaitUntilReady(std::chrono::seconds(30)).code(), StatusCode::kNotFound);
  EXPECT_EQ(Health((*s)->port(), ""), grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  EXPECT_EQ(Health((*s)->port(), kLivenessService), grpc::health::v1::HealthCheckResponse::SERVING);
  v1::ForecastResponse resp;
  grpc::Status st = CallForecast((*s)->port(), Request(0, Direction::kLeft), &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE);
}

void ExpectOwnAnswers(ServerConfig config) {
  auto server = StartReady(config);
  ASSERT_NE(server, nullptr);
  // Reference answers, one caller at a time.
  constexpr int kCallers = 8;
  std::vector<v1::ForecastResponse> expected(kCallers);
  for (int i = 0; i < kCallers; ++i) {
    ASSERT_TRUE(CallForecast(server->port(), Request(i * 7, i % 2 ? Direction::kLeft : Direction::kRight),
                             &expected[i])
                    .ok());
  }
  // All at once, several rounds: answers must match the caller's own input, whatever batch it ran in.
  std::atomic<int> mismatches{0}, failures{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kCallers; ++i) {
    threads.emplace_back([&, i] {
      for (int round = 0; round < 3; ++round) {
        v1::ForecastResponse resp;
        grpc::Status s =
            CallForecast(server->port(), Request(i * 7, i % 2 ? Direction::kLeft : Direction::kRight), &resp);
        if (!s.ok()) {
          ++failures;
          continue;
        }
        if (resp.request_id() != expected[i].request_id() ||
            resp.level2().cells() != expected[i].level2().cells() ||
            std::abs(resp.subgoal().x() - expected[i].subgoal().x()) > 1e-3) {
          ++mismatches;
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(mismatches.load(), 0);
}

TEST(ServerTest, ConcurrentCallersGetTheirOwnAnswers) { ExpectOwnAnswers(TestConfig()); }

// Two batcher workers run forward passes at the same time: still no cross-talk.
TEST(ServerTest, ConcurrentCallersGetTheirOwnAnswersWithTwoInferenceWorkers) {
  ServerConfig c = TestConfig();
  c.inference_workers = 2;
  ExpectOwnAnswers(c);
}

TEST(ServerTest, BadInputsGetInvalidArgumentAndTheServerKeepsServing) {
  auto server = StartReady();
  ASSERT_NE(server, nullptr);
  const int port = server->port();
  struct Case {
    std::string name;
    std::function<void(v1::ForecastRequest*)> spoil;
    std::string message_part;
  };
  const std::vector<Case> cases = {
      {"grid size", [](auto* r) { r->mutable_level1()->set_width(200); },
       "level1: grid: 57600 cell bytes, expected 200 x 240"},
      {"resolution", [](auto* r) { r->mutable_level1()->set_resolution_m(0.05f); },
       "level1: grid: resolution_m 0.05, expected 0.1"},
      {"cell value", [](auto* r) { (*r->mutable_level1()->mutable_cells())[3] = 9; }, "has value 9"},
      {"severity", [](auto* r) { r->mutable_instructions(0)->set_severity(7); },
       "severity 7 is outside 1..6"},
      {"direction", [](auto* r) { r->mutable_instructions(0)->set_direction(v1::DIRECTION_UNSPECIFIED); },
       "direction is unspecified"},
      {"too many",
       [](auto* r) {
         for (int i = 0; i < 3; ++i) *r->add_instructions() = r->instructions(0);
       },
       "4 given, at most 3"},
      {"oversized", [](auto* r) { r->set_request_id(std::string(5 * 1024 * 1024, 'x')); },
       "bytes; the limit is"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    v1::ForecastRequest req = Request(0, Direction::kRight);
    c.spoil(&req);
    v1::ForecastResponse resp;
    grpc::Status s = CallForecast(port, req, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
    EXPECT_NE(s.error_message().find(c.message_part), std::string::npos) << s.error_message();
  }
  v1::ForecastResponse resp;
  EXPECT_TRUE(CallForecast(port, Request(0, Direction::kRight), &resp).ok());
  EXPECT_EQ(server->metrics().RequestCount("Forecast", StatusCode::kInvalidArgument),
            static_cast<long long>(cases.size()));
}

// The server, not only the client library, honours the caller's deadline: the request sits in a batch that
// waits 1 s to fill, its 200 ms deadline passes there, and the batcher answers it without computing it.
// (A 0 ms deadline would be answered by the client library alone and prove nothing about the server.)
TEST(ServerTest, DeadlineExceededInTheQueueIsAnsweredWithoutComputing) {
  ServerConfig c = TestConfig();
  c.max_queue_delay_ms = 1000;
  auto server = StartReady(c);
  ASSERT_NE(server, nullptr);
  v1::ForecastResponse resp;
  grpc::Status s =
      CallForecast(server->port(), Request(0, Direction::kRight), &resp, std::chrono::milliseconds(200));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  // The server's own answer follows when the batch fires (by 1 s): counted as expired, never computed.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (server->metrics().RequestCount("Forecast", StatusCode::kDeadlineExceeded) == 0 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(server->metrics().RequestCount("Forecast", StatusCode::kDeadlineExceeded), 1);
  EXPECT_EQ(server->metrics().RequestCount("Forecast", StatusCode::kOk), 0);
  const std::string text = server->metrics().RenderPrometheus();
  EXPECT_NE(text.find("pace_rejected_total{reason=\"deadline_exceeded\"} 1"), std::string::npos) << text;
}

// "Quickly" means before any computation could have answered it: the one queue slot and the worker are held
// by requests whose batch cannot run (the first batch waits on a 1 s fill delay with max batch 8), so a
// refusal can only be the queue's own immediate answer.
TEST(ServerTest, OverloadGivesResourceExhaustedWithoutWaitingForTheQueue) {
  ServerConfig c = TestConfig();
  c.max_batch_size = 8;
  c.queue_capacity = 1;
  c.max_queue_delay_ms = 1000;
  c.inference_workers = 1;
  auto server = StartReady(c);
  ASSERT_NE(server, nullptr);
  // 24 concurrent callers against a queue of one: most must be refused, each well inside the 1 s that the
  // first batch waits to fill (a refusal that waited for the queue would take at least that).
  std::atomic<int> ok{0}, exhausted{0}, other{0};
  std::atomic<int> slow_refusals{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < 24; ++i) {
    threads.emplace_back([&] {
      v1::ForecastResponse resp;
      const auto t0 = std::chrono::steady_clock::now();
      grpc::Status s = CallForecast(server->port(), Request(0, Direction::kRight), &resp);
      const auto waited = std::chrono::steady_clock::now() - t0;
      if (s.ok()) {
        ++ok;
      } else if (s.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED &&
                 s.error_message().find("server overloaded") != std::string::npos) {
        ++exhausted;
        if (waited >= std::chrono::milliseconds(900)) ++slow_refusals;
      } else {
        ++other;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_GE(ok.load(), 1);
  EXPECT_GE(exhausted.load(), 1);
  EXPECT_EQ(other.load(), 0);
  EXPECT_EQ(slow_refusals.load(), 0) << "a refusal waited as long as the batch fill delay";
  v1::ForecastResponse resp;
  EXPECT_TRUE(CallForecast(server->port(), Request(0, Direction::kRight), &resp).ok());  // still serving
}

TEST(ServerTest, ShutdownDrainsInFlightCalls) {
  // The calls sit in a batch that waits 1 s to fill when the server is told to shut down. Every call it had
  // accepted must end with its forecast, not with a cancellation or a connection reset. The grace is long
  // (30 s) so that a slow, loaded machine computing the batch cannot fail this; that the drain fires the
  // batch without waiting out the fill delay is pinned, without a model, by
  // BatcherTest.DrainRunsWhatIsQueuedWithoutWaitingForTheBatchToFill.
  ServerConfig c = TestConfig();
  c.max_queue_delay_ms = 1000;
  c.shutdown_grace_s = 30;
  auto server = StartReady(c);
  ASSERT_NE(server, nullptr);
  const int port = server->port();
  std::atomic<int> ok{0}, failed{0};
  std::atomic<int> started{0};
  std::mutex mu;
  std::vector<std::string> errors;
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&] {
      ++started;
      v1::ForecastResponse resp;
      grpc::Status s = CallForecast(port, Request(0, Direction::kRight), &resp);
      (s.ok() ? ok : failed)++;
      if (!s.ok()) {
        std::lock_guard<std::mutex> lock(mu);
        errors.push_back(std::to_string(s.error_code()) + ": " + s.error_message());
      }
    });
  }
  // Wait (with a deadline) until all four are queued in the server, then shut down while they wait.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  bool queued = false;
  while (!(queued = server->metrics().RenderPrometheus().find("pace_queue_depth 4") != std::string::npos) &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_TRUE(queued) << "the four calls never reached the queue";  // shut down anyway: the calls end
  server->Shutdown();
  for (auto& t : threads) t.join();
  EXPECT_EQ(ok.load(), 4);
  EXPECT_EQ(failed.load(), 0);
  for (const std::string& e : errors) ADD_FAILURE() << "call failed: " << e;
}

TEST(ServerTest, LanguageParsesAndRefusesClearly) {
  auto server = StartReady();
  ASSERT_NE(server, nullptr);
  auto stub = v1::Language::NewStub(Channel(server->port()));
  {
    grpc::ClientContext ctx;
    v1::ParseInstructionRequest req;
    req.set_text("sharp right in 5 m");
    v1::ParseInstructionResponse resp;
    grpc::Status s = stub->ParseInstruction(&ctx, req, &resp);
    ASSERT_TRUE(s.ok()) << s.error_message();
    ASSERT_EQ(resp.instructions_size(), 1);
    // "sharp" = severity 2; 5 m is in the medium bin (short is under 5 m).
    EXPECT_EQ(resp.instructions(0).direction(), v1::DIRECTION_RIGHT);
    EXPECT_EQ(resp.instructions(0).severity(), 2u);
    EXPECT_EQ(resp.instructions(0).distance(), v1::DISTANCE_BIN_MEDIUM);
    EXPECT_DOUBLE_EQ(resp.instructions(0).distance_m(), 5.0);
  }
  {
    grpc::ClientContext ctx;
    v1::ParseInstructionRequest req;
    req.set_text("rigth 3 bananas");
    v1::ParseInstructionResponse resp;
    grpc::Status s = stub->ParseInstruction(&ctx, req, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find("rigth"), std::string::npos) << s.error_message();
  }
}

// With --llm-endpoint the Language service asks the model for text the parser rejects and keeps the parser
// for the rest; without it the same text is refused. The scripted model answers right, severity 2, 8 m.
TEST(ServerTest, LanguageAsksTheConfiguredModelForWhatTheParserRejects) {
  pace::testing::FakeModel model(
      R"({"instructions":[{"direction":"right","severity":2,"distance_m":8}],"ignored_words":["tree"],)"
      R"("unplaced_words":[]})");
  ASSERT_GT(model.port(), 0);
  auto ask = [](int port, const std::string& text, v1::ParseInstructionResponse* resp) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    v1::ParseInstructionRequest req;
    req.set_text(text);
    return v1::Language::NewStub(Channel(port))->ParseInstruction(&ctx, req, resp);
  };
  ServerConfig c = TestConfig();
  c.warmup_rounds = 0;  // only the Language service is exercised
  {
    auto plain = StartReady(c);
    ASSERT_NE(plain, nullptr);
    v1::ParseInstructionResponse resp;
    EXPECT_EQ(ask(plain->port(), "swing wide round the tree", &resp).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(model.calls(), 0);  // off by default: never asked
  }
  c.llm.enabled = true;
  c.llm.host = "127.0.0.1";
  c.llm.port = model.port();
  auto server = StartReady(c);
  ASSERT_NE(server, nullptr);
  v1::ParseInstructionResponse resp;
  grpc::Status s = ask(server->port(), "swing wide round the tree", &resp);
  ASSERT_TRUE(s.ok()) << s.error_message();
  ASSERT_EQ(resp.instructions_size(), 1);
  EXPECT_EQ(resp.instructions(0).direction(), v1::DIRECTION_RIGHT);
  EXPECT_EQ(resp.instructions(0).severity(), 2u);
  EXPECT_DOUBLE_EQ(resp.instructions(0).distance_m(), 8.0);
  EXPECT_EQ(model.calls(), 1);
  // The parser answers what it understands; the model is not asked.
  v1::ParseInstructionResponse exact;
  ASSERT_TRUE(ask(server->port(), "hairpin left in 3 m", &exact).ok());
  ASSERT_EQ(exact.instructions_size(), 1);
  EXPECT_EQ(exact.instructions(0).severity(), 1u);
  EXPECT_EQ(model.calls(), 1);
}

TEST(ServerTest, MetricsArePrometheusText) {
  auto server = StartReady();
  ASSERT_NE(server, nullptr);
  v1::ForecastResponse resp;
  ASSERT_TRUE(CallForecast(server->port(), Request(0, Direction::kRight), &resp).ok());
  httplib::Client http("127.0.0.1", server->metrics_port());
  auto res = http.Get("/metrics");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_NE(res->body.find("pace_requests_total{method=\"Forecast\",code=\"OK\"} 1"), std::string::npos)
      << res->body;
  EXPECT_NE(res->body.find("pace_batch_size_count 1"), std::string::npos);
  EXPECT_NE(res->body.find("pace_model_info{model_version=\"compact/test\""), std::string::npos);
}

}  // namespace
}  // namespace pace::server
