// pace/core/signals.h — SIGINT and SIGTERM for the long-running tools (pace-server, pace-console).
//
// Construct it first in main(), before any thread starts: the two signals are then blocked in every thread,
// so none of them is interrupted and only main's Wait() or Poll() receives them, and the tool shuts down in
// order instead of dying mid-write.
//
//   pace::TerminationSignals signals;          // before any thread
//   auto server = ...Start(config);
//   const int sig = signals.Wait();            // blocks until SIGINT or SIGTERM
//   spdlog::info("received {}", pace::TerminationSignals::Name(sig));
//
// Threading: construct once on the main thread; Wait and Poll from that thread.
#pragma once

#include <pthread.h>

#include <csignal>
#include <ctime>

namespace pace {

class TerminationSignals {
 public:
  TerminationSignals() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set_, nullptr);
  }
  TerminationSignals(const TerminationSignals&) = delete;
  TerminationSignals& operator=(const TerminationSignals&) = delete;

  // The next SIGINT or SIGTERM, waiting for it.
  int Wait() const {
    int sig = 0;
    sigwait(&set_, &sig);
    return sig;
  }
  // A pending SIGINT or SIGTERM, or 0 when none is pending (does not wait).
  int Poll() const {
    const timespec no_wait{0, 0};
    const int sig = sigtimedwait(&set_, nullptr, &no_wait);
    return sig == SIGINT || sig == SIGTERM ? sig : 0;
  }
  static const char* Name(int sig) { return sig == SIGTERM ? "SIGTERM" : "SIGINT"; }

 private:
  sigset_t set_;
};

}  // namespace pace
