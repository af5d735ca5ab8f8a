// pace/client/fleet_channel.h — a supervisor-side connection to pace-server's Fleet service: address, bearer
// token (given or read from a file) and TLS, checked and opened in one place for every supervisor tool.
//
//   pace::client::FleetConnection c;
//   c.server = "fleet.example:50051";
//   c.token_file = "supervisor.token";
//   PACE_ASSIGN_OR_RETURN(pace::client::FleetChannel fleet, pace::client::FleetChannel::Open(c));
//   grpc::ClientContext ctx;
//   fleet.Authorize(&ctx);
//   fleet.stub().ListRobots(&ctx, {}, &response);
//
// Threading: a FleetChannel may be shared; gRPC stubs are thread-safe.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "pace/client/channel.h"
#include "pace/core/status.h"
#include "pace/v1/fleet.grpc.pb.h"

namespace pace::client {

struct FleetConnection {
  std::string server = "127.0.0.1:50051";  // pace-server HOST:PORT
  std::string token;                       // bearer token; empty = read token_file, or send none
  std::string token_file;                  // file whose first line is the token (ReadSecretFile)
  TlsFiles tls;
};

class FleetChannel {
 public:
  // INVALID_ARGUMENT for a bad address, both token and token_file, TLS files that do not pair or cannot be
  // read, an unreadable or empty token file. Connecting is lazy: an unreachable server fails the first call.
  static StatusOr<FleetChannel> Open(const FleetConnection& connection);

  v1::Fleet::Stub& stub() const { return *stub_; }
  // The channel itself, for the other services of the same server (e.g. Language), with the same TLS.
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }
  const std::string& server() const { return server_; }
  // Adds "authorization: Bearer <token>" to `ctx` when there is a token.
  void Authorize(grpc::ClientContext* ctx) const;

 private:
  std::string server_;
  std::string token_;
  std::shared_ptr<grpc::Channel> channel_;
  std::shared_ptr<v1::Fleet::Stub> stub_;
};

}  // namespace pace::client
