// fleet_service.h (server-internal) — the pace.v1.Fleet service: the gRPC layer over the fleet hub.
//
// The fleet's state and rules live without gRPC in FleetCore (pace/server/fleet_core.h: registry and
// instruction ledger, transitions that return their effects) and FleetHub (pace/server/fleet_hub.h: the
// store, the expiry clock, running the effects). This layer only translates: one ConnectReactor per robot
// stream (a RobotLink for the core; it owns that stream's write queue and its latest observation), one
// WatchReactor per watcher (both queues are pace/server/write_queue.h), and the supervisor RPCs, which
// convert messages and call the hub. Forecasts go through the server's Batcher: a stream has at most one
// observation in the batcher and one waiting (a newer one replaces the waiting one), so nothing queues
// without bound and no inference runs on a gRPC thread.
//
//   FleetDeps deps{config, [&] { return batcher_if_ready(); }, [&] { return model_version; }};
//   auto fleet = FleetService::Create(deps);
//   builder.RegisterService((*fleet)->service());
//   ...
//   (*fleet)->Shutdown();   // before grpc::Server::Shutdown: ends every stream at once
//
// Threading: everything is thread-safe. No stream is written to, and no store is called, while a fleet
// lock is held (fleet_service.cpp has the rules).
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "pace/core/status.h"
#include "pace/server/batcher.h"
#include "pace/server/config.h"
#include "pace/server/metrics.h"

namespace pace::server {

struct FleetDeps {
  ServerConfig config;
  std::function<Batcher*()> batcher;           // nullptr until the model is ready
  std::function<std::string()> model_version;  // "" until the model is ready
  Metrics* metrics = nullptr;
};

struct FleetContext;

class FleetService {
 public:
  static StatusOr<std::unique_ptr<FleetService>> Create(const FleetDeps& deps);
  ~FleetService();
  grpc::Service* service();
  // Ends every robot stream (UNAVAILABLE) and watch stream, stops the expiry clock. Idempotent.
  void Shutdown();

 private:
  FleetService() = default;
  std::unique_ptr<FleetContext> context_;
  std::unique_ptr<grpc::Service> service_;
};

}  // namespace pace::server
