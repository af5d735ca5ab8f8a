// tests/support/child_process.h — a process a test starts, signals and waits for (a redis-server, a
// pace-server), and a free loopback port to give it.
//
//   ChildProcess p;
//   ASSERT_EQ(p.Start({"/usr/bin/redis-server", "--port", "6390"}, dir + "/redis.log"), "");
//   p.Kill();                      // SIGKILL, then waits
//   int port = FreeLoopbackPort(); // 0 when none could be had
//
// Threading: one test thread.
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <grp.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <vector>

namespace pace::testing {

// A port nothing listens on now (the OS's choice for a socket bound to port 0, then closed).
inline int FreeLoopbackPort() {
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

class ChildProcess {
 public:
  ChildProcess() = default;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() { Kill(); }

  // Starts args[0] with args, stdout and stderr to `log` (empty: inherited). With `run_as_uid` > 0 (the
  // caller must be root) the program runs as that user and group id, with no supplementary groups: how a
  // test makes file modes bind a process when the test itself runs as root. Returns "" or why not.
  std::string Start(std::vector<std::string> args, const std::string& log = "", uid_t run_as_uid = 0) {
    if (args.empty()) return "no program";
    pid_ = ::fork();
    if (pid_ == 0) {
      if (!log.empty()) {
        const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
        if (fd >= 0) {
          ::dup2(fd, 1);
          ::dup2(fd, 2);
          ::close(fd);
        }
      }
      if (run_as_uid > 0 &&
          (::setgroups(0, nullptr) != 0 || ::setgid(run_as_uid) != 0 || ::setuid(run_as_uid) != 0)) {
        ::_exit(126);
      }
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    if (pid_ < 0) return "fork failed";
    return "";
  }

  // True while the process runs; false once it has exited (and reaps it).
  bool Running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return false;
    }
    return true;
  }

  void Kill() { Signal(SIGKILL); }
  void Stop() { Signal(SIGTERM); }

 private:
  void Signal(int sig) {
    if (pid_ <= 0) return;
    ::kill(pid_, sig);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
  }

  pid_t pid_ = -1;
};

}  // namespace pace::testing
