// pace/console/console.h — pace-console: the supervisor console in the browser. A small HTTP server that is
// a supervisor client of pace-server's Fleet (and Language) service over gRPC and serves one web page. It
// holds no fleet state: every answer comes from a gRPC call made for that request with the bearer token the
// page sent (client/console/README.md: the HTTP API, the security model).
//
//   pace::console::ConsoleConfig config;
//   config.fleet.server = "127.0.0.1:50051";
//   PACE_ASSIGN_OR_RETURN(std::unique_ptr<pace::console::Console> console,
//   pace::console::Console::Start(config)); std::cout << "http://127.0.0.1:" << console->port() << "/\n";
//   ...
//   console->Stop();  // ends every live event stream, then the HTTP server
//
// Threading: Start and Stop from one thread; requests are served on the console's own thread pool.
#pragma once

#include <memory>
#include <string>

#include "pace/client/fleet_channel.h"
#include "pace/core/status.h"

namespace pace::console {

struct ConsoleConfig {
  std::string listen = "127.0.0.1:8470";  // HTTP HOST:PORT; loopback by default, port 0 = any free port
  client::FleetConnection fleet;          // pace-server address and TLS; its token, if any, is never used
  double max_rate_hz = 10.0;              // the fastest live refresh a page may ask for, per second
  double rpc_timeout_s = 5.0;             // deadline of each gRPC call made for a request
  int http_threads = 32;                  // each open page holds one for its event stream

  // Errors name the setting: listen, max_rate_hz, rpc_timeout_s, http_threads, and the fleet connection's.
  Status Validate() const;
};

class Console {
 public:
  // INVALID_ARGUMENT for a bad setting; UNAVAILABLE when the HTTP address cannot be bound.
  static StatusOr<std::unique_ptr<Console>> Start(const ConsoleConfig& config);
  ~Console();  // Stop()

  int port() const;  // the bound HTTP port
  void Stop();       // idempotent

  struct Impl;

 private:
  explicit Console(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pace::console
