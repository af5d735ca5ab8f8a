// tls.h (server-internal) — the server's transport credentials and stream keepalive settings.
//
// Plaintext unless ServerConfig::tls_cert_file / tls_key_file are set; with tls_client_ca_file clients must
// present a certificate signed by that CA (mutual TLS). Keepalive: clients ping every 10 s on idle streams
// (pace::client does); the server accepts pings that far apart and drops a connection that stops answering.
//
// Threading: pure functions.
#pragma once

#include <memory>

#include <grpcpp/grpcpp.h>

#include "pace/core/status.h"
#include "pace/server/config.h"

namespace pace::server {

StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(const ServerConfig& config);
void ApplyKeepalive(grpc::ServerBuilder* builder);

}  // namespace pace::server
