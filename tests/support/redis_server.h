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
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

namespace pace::testing {

class RedisServer {
 public:
  RedisServer(std::string binary, std::string dir) : binary_(std::move(binary)), dir_(std::move(dir)) {}
  ~RedisServer() { Kill(); }

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }

  // Starts the server and waits until it answers PING. Returns "" or what went wrong.
  std::string Start() {
    if (binary_.empty())
      return "redis-server was not found at configure time (scripts/setup-deps.sh installs it)";
    if (port_ == 0) port_ = FreePort();
    if (port_ == 0) return "no free loopback port";
    const std::string port = std::to_string(port_);
    std::vector<std::string> args = {
        binary_, "--port",       port,  "--bind",        "127.0.0.1",        "--dir",
        dir_,    "--appendonly", "yes", "--appendfsync", "everysec",         "--save",
        "",      "--daemonize",  "no",  "--logfile",     dir_ + "/redis.log"};
    pid_ = ::fork();
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    if (pid_ < 0) return "fork failed";
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      if (Pong()) return "";
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return "redis-server exited at start (see " + dir_ + "/redis.log)";
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling for the server to listen
    }
    return "redis-server did not answer PING within 20 s";
  }

  void Kill() { Signal(SIGKILL); }
  void Stop() { Signal(SIGTERM); }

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
  void Signal(int sig) {
    if (pid_ <= 0) return;
    ::kill(pid_, sig);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
  }

  static int FreePort() {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) return 0;
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    int port = 0;
    if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0) {
      port = ntohs(a.sin_port);
    }
    ::close(fd);
    return port;
  }

  std::string binary_;
  std::string dir_;
  int port_ = 0;
  pid_t pid_ = -1;
};

}  // namespace pace::testing
