// A throwaway redis-server for tests: its own process on a free loopback port, its data (append-only
// file, fsync every second) in a directory the test owns, started, killed with SIGKILL and started again
// on the same port and data, as a crash and restart would.
//
//   RedisServer redis(PACE_REDIS_SERVER, dir);
//   ASSERT_EQ(redis.Start(), "");          // "" or why not
//   store = OpenRedisFleetStore({redis.address()});
//   redis.Kill();                          // SIGKILL
//   ASSERT_EQ(redis.Start(), "");          // the same port and data
//
// Threading: one test thread.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "child_process.h"

namespace pace::testing {

class RedisServer {
 public:
  RedisServer(std::string binary, std::string dir) : binary_(std::move(binary)), dir_(std::move(dir)) {}

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }

  // Starts the server and waits until it answers PING. Returns "" or what went wrong.
  std::string Start() {
    if (binary_.empty())
      return "redis-server was not found at configure time (scripts/setup-deps.sh installs it)";
    if (port_ == 0) port_ = FreeLoopbackPort();
    if (port_ == 0) return "no free loopback port";
    const std::string port = std::to_string(port_);
    std::vector<std::string> args = {
        binary_, "--port",       port,  "--bind",        "127.0.0.1",        "--dir",
        dir_,    "--appendonly", "yes", "--appendfsync", "everysec",         "--save",
        "",      "--daemonize",  "no",  "--logfile",     dir_ + "/redis.log"};
    if (std::string why = process_.Start(args); !why.empty()) return why;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      if (Pong()) return "";
      if (!process_.Running()) return "redis-server exited at start (see " + dir_ + "/redis.log)";
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling for the server to listen
    }
    return "redis-server did not answer PING within 20 s";
  }

  void Kill() { process_.Kill(); }
  void Stop() { process_.Stop(); }

  // True when the server answers PING on its port.
  bool Pong() const {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) return false;
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port_));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bool ok = false;
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
      const char ping[] = "PING\r\n";
      char buf[16] = {};
      ok = ::write(fd, ping, sizeof ping - 1) == static_cast<ssize_t>(sizeof ping - 1) &&
           ::read(fd, buf, sizeof buf - 1) > 0 && std::string(buf).rfind("+PONG", 0) == 0;
    }
    ::close(fd);
    return ok;
  }

 private:
  std::string binary_;
  std::string dir_;
  int port_ = 0;
  ChildProcess process_;
};

}  // namespace pace::testing
