// pace-console's HTTP API against a real pace-server (test model, auth file) on loopback ports the OS picks,
// with a real robot (pace::client::RobotClient) streaming observations. An HTTP client (cpp-httplib) plays
// the page: notes reach the robot, emergency stops engage and release on it, the live stream carries the
// fleet and the robot's view, and bad input (no or wrong token, unknown robot, malformed JSON, bad rate) is
// refused with a status and a message that names the problem. Waits poll a condition, never a fixed delay.
#include "pace/console/console.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "pace/client/robot_client.h"
#include "pace/server/server.h"

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks headers included after it.
#include <httplib.h>

namespace pace::console {
namespace {

using json = nlohmann::json;

struct Env {
  std::string dir;
  std::unique_ptr<server::PaceServer> server;
  std::unique_ptr<Console> console;
  std::unique_ptr<client::RobotClient> robot;

  Env() {
    dir = (std::filesystem::temp_directory_path() /
           ("console-test-" + std::to_string(::getpid()) + "-" +
            std::to_string(std::chrono::steady_clock::now().time_since_epoch().count())))
              .string();
    std::filesystem::create_directories(dir);
    std::ofstream(dir + "/auth.json") << R"({"supervisor_token": "sup", "robots": {"r1": "t1", "r2": "t2"}})";
  }
  ~Env() {
    if (robot) robot->Stop();
    if (console) console->Stop();
    if (server) server->Shutdown();
    std::filesystem::remove_all(dir);
  }

  void StartServer() {
    server::ServerConfig c;
    c.listen = "127.0.0.1:0";
    c.metrics_listen = "";
    c.model_path = std::string(PACE_BINARY_DIR) + "/test_model/model";
    c.intra_op_threads = 1;
    c.auth_file = dir + "/auth.json";
    c.fleet_db_path = ":memory:";
    c.shutdown_grace_s = 0.5;
    auto s = server::PaceServer::Start(c);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    ASSERT_TRUE((*s)->WaitUntilReady(std::chrono::seconds(120)).ok());
    server = *std::move(s);
  }

  void StartConsole(const std::string& target) {
    ConsoleConfig c;
    c.listen = "127.0.0.1:0";
    c.fleet.server = target;
    c.rpc_timeout_s = 2.0;
    auto con = Console::Start(c);
    ASSERT_TRUE(con.ok()) << con.status().ToString();
    console = *std::move(con);
  }

  // Robot r1 streaming a free corridor ahead at 20 Hz from a thread of its own.
  void StartRobot() {
    client::ClientConfig cfg;
    cfg.server = "127.0.0.1:" + std::to_string(server->port());
    cfg.robot_id = "r1";
    cfg.token = "t1";
    cfg.observation_rate_hz = 20.0;
    auto r = client::RobotClient::Create(cfg);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    robot = *std::move(r);
    robot->Start();
  }

  httplib::Client Http() const {
    httplib::Client c("127.0.0.1", console->port());
    c.set_read_timeout(10, 0);
    return c;
  }
};

client::RobotObservation Corridor() {
  client::RobotObservation o;
  o.level1 = OccupancyGrid::Filled(240, 240, 0.1f, kUnknown);
  for (int r = 110; r < 130; ++r) {
    for (int c = 100; c < 200; ++c) o.level1.Set(r, c, kFree);
  }
  o.g1 = {5.0, 0.0};
  return o;
}

// Submits observations every 20 ms until `done()` or 30 s.
template <typename Pred>
bool DriveUntil(client::RobotClient& robot, Pred done) {
  for (int i = 0; i < 1500; ++i) {
    if (done()) return true;
    robot.SubmitObservation(Corridor());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

httplib::Headers Bearer(const std::string& token) { return {{"Authorization", "Bearer " + token}}; }

// The response's {"error", "code"} body, checked to name `fragment`.
void ExpectError(const httplib::Result& r, int status, const std::string& code, const std::string& fragment) {
  ASSERT_TRUE(r) << "no response";
  EXPECT_EQ(r->status, status) << r->body;
  json j = json::parse(r->body, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r->body;
  EXPECT_EQ(j.value("code", ""), code) << r->body;
  EXPECT_NE(j.value("error", "").find(fragment), std::string::npos) << r->body;
}

TEST(ConsoleTest, ServesThePageWithoutCredentialsAndTheApiOnlyWithTheSupervisorToken) {
  Env env;
  ASSERT_NO_FATAL_FAILURE(env.StartServer());
  ASSERT_NO_FATAL_FAILURE(env.StartConsole("127.0.0.1:" + std::to_string(env.server->port())));
  httplib::Client http = env.Http();
  auto page = http.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<canvas id=\"map\""), std::string::npos);
  EXPECT_EQ(page->get_header_value("X-Frame-Options"), "DENY");
  EXPECT_NE(page->get_header_value("Content-Security-Policy").find("frame-ancestors 'none'"),
            std::string::npos);
  auto js = http.Get("/console.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  EXPECT_NE(js->get_header_value("Content-Type").find("javascript"), std::string::npos);

  ExpectError(http.Get("/api/robots"), 401, "UNAUTHENTICATED", "no supervisor token");
  ExpectError(http.Get("/api/robots", Bearer("wrong")), 401, "UNAUTHENTICATED",
              "pace-server refused the supervisor token");
  ExpectError(http.Get("/api/robots", Bearer("t1")), 403, "PERMISSION_DENIED", "may not supervise");
  ExpectError(http.Get("/api/robots", Bearer("caf\xc3\xa9")), 401, "UNAUTHENTICATED", "printable ASCII");
  ExpectError(http.Get("/api/nothing", Bearer("sup")), 404, "NOT_FOUND", "GET /api/nothing");

  auto list = http.Get("/api/robots", Bearer("sup"));
  ASSERT_TRUE(list);
  ASSERT_EQ(list->status, 200) << list->body;
  json j = json::parse(list->body);
  ASSERT_EQ(j["robots"].size(), 2u);  // the configured robots, none connected
  EXPECT_EQ(j["robots"][0]["robot_id"], "r1");
  EXPECT_EQ(j["robots"][0]["connected"], false);  // printed although false: every field is explicit

  ExpectError(http.Get("/api/robots/nobody", Bearer("sup")), 404, "NOT_FOUND", "\"nobody\"");
}

TEST(ConsoleTest, ParsesNotesAndRefusesMalformedBodies) {
  Env env;
  ASSERT_NO_FATAL_FAILURE(env.StartServer());
  ASSERT_NO_FATAL_FAILURE(env.StartConsole("127.0.0.1:" + std::to_string(env.server->port())));
  httplib::Client http = env.Http();
  auto ok = http.Post("/api/parse", Bearer("sup"), R"({"text": "sharp right in 5 m"})", "application/json");
  ASSERT_TRUE(ok);
  ASSERT_EQ(ok->status, 200) << ok->body;
  json j = json::parse(ok->body);
  ASSERT_EQ(j["instructions"].size(), 1u);
  EXPECT_EQ(j["instructions"][0]["direction"], "DIRECTION_RIGHT");
  EXPECT_EQ(j["instructions"][0]["severity"], 2);  // "sharp" = 2 (language/README.md)
  ASSERT_EQ(j["readable"].size(), 1u);

  // The parser's own message comes back, so the page can show why.
  ExpectError(http.Post("/api/parse", Bearer("sup"), R"({"text": "flibber wobble"})", "application/json"),
              400, "INVALID_ARGUMENT", "flibber");
  ExpectError(http.Post("/api/parse", Bearer("sup"), "{\"text\": ", "application/json"), 400,
              "INVALID_ARGUMENT", "body: malformed JSON");
  ExpectError(http.Post("/api/parse", Bearer("sup"), "[1, 2]", "application/json"), 400, "INVALID_ARGUMENT",
              "expected a JSON object");
  // 64 KiB is the most a body may hold (notes are short).
  ExpectError(http.Post("/api/parse", Bearer("sup"), std::string(70 * 1024, ' '), "application/json"), 413,
              "INVALID_ARGUMENT", "larger than 65536 bytes");
  ExpectError(http.Post("/api/parse", Bearer("sup"), R"({"txt": "left"})", "application/json"), 400,
              "INVALID_ARGUMENT", "body.text");
  ExpectError(http.Post("/api/robots/r1/notes", Bearer("sup"), R"({"text": "left", "ttl_s": "soon"})",
                        "application/json"),
              400, "INVALID_ARGUMENT", "body.ttl_s");
  // A ttl the server refuses: its message names the field and the limit.
  ExpectError(http.Post("/api/robots/r1/notes", Bearer("sup"), R"({"text": "left", "ttl_s": -1})",
                        "application/json"),
              400, "INVALID_ARGUMENT", "ttl_s");
  ExpectError(
      http.Post("/api/robots/ghost/notes", Bearer("sup"), R"({"text": "left in 5 m"})", "application/json"),
      404, "NOT_FOUND", "robot \"ghost\"");
  ExpectError(http.Post("/api/estop", Bearer("sup"), R"({"robot_ids": ["r1"]})", "application/json"), 400,
              "INVALID_ARGUMENT", "body.engage");
  ExpectError(http.Post("/api/estop", Bearer("sup"), R"({"engage": true})", "application/json"), 400,
              "INVALID_ARGUMENT", "exactly one");
  ExpectError(http.Post("/api/estop", Bearer("sup"), R"({"engage": true, "robot_ids": ["ghost"]})",
                        "application/json"),
              404, "NOT_FOUND", "\"ghost\"");
}

TEST(ConsoleTest, NotesAndEmergencyStopsReachTheRobotAndTheStreamCarriesItsView) {
  Env env;
  ASSERT_NO_FATAL_FAILURE(env.StartServer());
  ASSERT_NO_FATAL_FAILURE(env.StartConsole("127.0.0.1:" + std::to_string(env.server->port())));
  ASSERT_NO_FATAL_FAILURE(env.StartRobot());
  client::RobotClient& robot = *env.robot;
  ASSERT_TRUE(DriveUntil(robot, [&] { return robot.LatestForecast().has_value(); }));
  httplib::Client http = env.Http();

  auto sent =
      http.Post("/api/robots/r1/notes", Bearer("sup"),
                R"({"text": "square left in 8 m", "instruction_id": "console-1"})", "application/json");
  ASSERT_TRUE(sent);
  ASSERT_EQ(sent->status, 200) << sent->body;
  EXPECT_EQ(json::parse(sent->body)["results"][0]["state"], "DELIVERY_STATE_ACCEPTED");
  ASSERT_TRUE(DriveUntil(robot, [&] {
    for (const auto& in : robot.instructions()) {
      if (in.instruction_id == "console-1") return true;
    }
    return false;
  }));

  auto stop =
      http.Post("/api/estop", Bearer("sup"), R"({"engage": true, "robot_ids": ["r1"]})", "application/json");
  ASSERT_TRUE(stop);
  ASSERT_EQ(stop->status, 200) << stop->body;
  ASSERT_TRUE(DriveUntil(robot, [&] { return robot.emergency_stopped(); }));
  auto release =
      http.Post("/api/estop", Bearer("sup"), R"({"engage": false, "robot_ids": ["r1"]})", "application/json");
  ASSERT_TRUE(release);
  ASSERT_EQ(release->status, 200) << release->body;
  ASSERT_TRUE(DriveUntil(robot, [&] { return !robot.emergency_stopped(); }));

  // The live stream: a fleet event first, then the robot's view with its Level-1 and forecast.
  std::string events;
  std::atomic<bool> got_view{false};
  std::thread feeder([&] { DriveUntil(robot, [&] { return got_view.load(); }); });
  auto stream = http.Get(
      "/api/stream?robot=r1&hz=10", Bearer("sup"), [](const httplib::Response&) { return true; },
      [&](const char* data, size_t n) {
        events.append(data, n);
        const size_t view = events.find("event: view");
        got_view = view != std::string::npos && events.find("\n\n", view) != std::string::npos;
        return !got_view.load();  // stop reading once a whole view came
      });
  got_view = true;  // also when the stream ended without one: the checks below say so
  feeder.join();
  ASSERT_NE(events.find("event: fleet"), std::string::npos) << events.substr(0, 200);
  const size_t at = events.find("event: view\ndata: ");
  ASSERT_NE(at, std::string::npos);
  const size_t begin = at + std::string("event: view\ndata: ").size();
  json view = json::parse(events.substr(begin, events.find("\n\n", begin) - begin));
  EXPECT_EQ(view["status"]["robot_id"], "r1");
  EXPECT_EQ(view["observation"]["level1"]["width"], 240);
  EXPECT_FALSE(view["observation"]["level1"]["cells"].get<std::string>().empty());  // base64 of the cells

  ExpectError(http.Get("/api/stream?hz=fast", Bearer("sup")), 400, "INVALID_ARGUMENT", "hz");
  ExpectError(http.Get("/api/stream?hz=100", Bearer("sup")), 400, "INVALID_ARGUMENT", "max_rate_hz");
  ExpectError(http.Get("/api/stream?robot=ghost", Bearer("sup")), 404, "NOT_FOUND", "\"ghost\"");
  ExpectError(http.Get("/api/stream", Bearer("wrong")), 401, "UNAUTHENTICATED",
              "refused the supervisor token");
}

// pace-console to a pace-server that requires mutual TLS, with certificates make_test_certs.sh makes now:
// with the CA and a client certificate the page's calls go through; without TLS they are refused, and the
// answer says the server is unreachable rather than that the token is wrong.
TEST(ConsoleTest, SpeaksMutualTlsToTheServerLikeTheSupervisorTools) {
  Env env;
  const std::string certs = env.dir + "/certs";
  const std::string cmd =
      "sh " + std::string(PACE_SOURCE_DIR) + "/tests/client/make_test_certs.sh " + certs + " >/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  server::ServerConfig c;
  c.listen = "127.0.0.1:0";
  c.metrics_listen = "";
  c.model_path = std::string(PACE_BINARY_DIR) + "/test_model/model";
  c.intra_op_threads = 1;
  c.auth_file = env.dir + "/auth.json";
  c.fleet_db_path = ":memory:";
  c.shutdown_grace_s = 0.5;
  c.tls_cert_file = certs + "/server.crt";
  c.tls_key_file = certs + "/server.key";
  c.tls_client_ca_file = certs + "/ca.crt";
  auto s = server::PaceServer::Start(c);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  env.server = *std::move(s);
  const std::string target = "127.0.0.1:" + std::to_string(env.server->port());

  ConsoleConfig tls;
  tls.listen = "127.0.0.1:0";
  tls.fleet.server = target;
  tls.fleet.tls = {certs + "/ca.crt", certs + "/client.crt", certs + "/client.key"};
  tls.rpc_timeout_s = 5.0;
  auto secure = Console::Start(tls);
  ASSERT_TRUE(secure.ok()) << secure.status().ToString();
  httplib::Client http("127.0.0.1", (*secure)->port());
  auto list = http.Get("/api/robots", Bearer("sup"));
  ASSERT_TRUE(list);
  EXPECT_EQ(list->status, 200) << list->body;
  (*secure)->Stop();

  ASSERT_NO_FATAL_FAILURE(env.StartConsole(target));  // plaintext to a TLS server
  ExpectError(env.Http().Get("/api/robots", Bearer("sup")), 503, "UNAVAILABLE", "is unreachable");
}

TEST(ConsoleTest, AnUnreachableServerIsNamedAndBadSettingsAreRefused) {
  Env env;
  // A port nothing listens on: one the OS hands out for a socket that is then closed without listening.
  int port = 0;
  {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof(addr);
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
    ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len), 0);
    port = ntohs(addr.sin_port);
    ::close(fd);
  }
  ASSERT_GT(port, 0);
  ASSERT_NO_FATAL_FAILURE(env.StartConsole("127.0.0.1:" + std::to_string(port)));
  httplib::Client http = env.Http();
  ExpectError(http.Get("/api/robots", Bearer("sup")), 503, "UNAVAILABLE",
              "pace-server at 127.0.0.1:" + std::to_string(port) + " is unreachable");

  ConsoleConfig bad;
  bad.listen = "nowhere";
  EXPECT_NE(Console::Start(bad).status().message().find("listen"), std::string::npos);
  bad = ConsoleConfig{};
  bad.max_rate_hz = 0;
  EXPECT_NE(Console::Start(bad).status().message().find("max_rate_hz"), std::string::npos);
  bad = ConsoleConfig{};
  bad.fleet.tls.ca_file = env.dir + "/missing.pem";
  EXPECT_NE(Console::Start(bad).status().message().find("missing.pem"), std::string::npos);
}

}  // namespace
}  // namespace pace::console
