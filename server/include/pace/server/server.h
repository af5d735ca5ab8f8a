// pace/server/server.h — pace-server: Forecaster and Language over gRPC, health, reflection, metrics.
//
// Start() binds the gRPC port (and the metrics port) at once and loads the model in the background:
// grpc.health.v1 answers from the start, with the service "liveness" SERVING while the process runs and
// "" (overall) and "pace.v1.Forecaster" NOT_SERVING until the model is loaded and warmed up (readiness).
// Forecast calls before then fail with UNAVAILABLE.
//
//   pace::server::ServerConfig config;
//   config.listen = "127.0.0.1:0";                       // the OS picks the port
//   auto server = pace::server::PaceServer::Start(config);
//   (*server)->WaitUntilReady(std::chrono::seconds(60));
//   int port = (*server)->port();
//   ...
//   (*server)->Shutdown();                               // stop accepting, drain in-flight work
//
// Threading: all methods are thread-safe. Shutdown() may be called from a signal-watching thread.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "pace/core/status.h"
#include "pace/server/config.h"
#include "pace/server/metrics.h"

namespace pace::server {

// Health-check service names (grpc.health.v1).
inline constexpr const char* kLivenessService = "liveness";
inline constexpr const char* kForecasterService = "pace.v1.Forecaster";

class PaceServer {
 public:
  static StatusOr<std::unique_ptr<PaceServer>> Start(const ServerConfig& config);
  ~PaceServer();

  int port() const;          // the bound gRPC port
  int metrics_port() const;  // the bound metrics port, 0 when metrics are off

  // True once the model is loaded and warmed up. WaitUntilReady returns the load's outcome (or
  // DEADLINE_EXCEEDED when it is still loading after `timeout`).
  bool ready() const;
  Status WaitUntilReady(std::chrono::milliseconds timeout) const;

  // Stops accepting calls, lets in-flight ones finish within config.shutdown_grace_s, drains the batcher,
  // stops the metrics server. Idempotent.
  void Shutdown();
  // Blocks until Shutdown() has completed.
  void Wait();

  const Metrics& metrics() const;

  struct Impl;

 private:
  explicit PaceServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pace::server
