#include "pace/client/fleet_channel.h"

#include "pace/core/config.h"
#include "pace/core/file.h"

namespace pace::client {

StatusOr<FleetChannel> FleetChannel::Open(const FleetConnection& c) {
  PACE_RETURN_IF_ERROR(ParseHostPort("server", c.server).status());
  if (!c.token.empty() && !c.token_file.empty()) {
    return InvalidArgumentError("give the token or the token file, not both");
  }
  FleetChannel out;
  out.server_ = c.server;
  out.token_ = c.token;
  if (!c.token_file.empty()) {
    StatusOr<std::string> token = ReadSecretFile("token file", c.token_file);
    if (!token.ok()) return InvalidArgumentError(token.status().message());
    out.token_ = *std::move(token);
  }
  PACE_ASSIGN_OR_RETURN(std::shared_ptr<grpc::ChannelCredentials> credentials, MakeChannelCredentials(c.tls));
  out.channel_ = grpc::CreateChannel(c.server, credentials);
  out.stub_ = v1::Fleet::NewStub(out.channel_);
  return out;
}

void FleetChannel::Authorize(grpc::ClientContext* ctx) const {
  if (!token_.empty()) ctx->AddMetadata("authorization", "Bearer " + token_);
}

}  // namespace pace::client
