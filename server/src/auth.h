// auth.h (server-internal) — bearer tokens for the Fleet service: who is calling, robot or supervisor.
//
// The auth file (ServerConfig::auth_file) is JSON:
//   {"supervisor_token": "s3cret", "robots": {"rover-1": "t1", "rover-2": "t2"}}
// Every Fleet call carries "authorization: Bearer <token>". A robot token names exactly one robot; the
// supervisor token names the supervisor. Without an auth file the service is open (meant for loopback
// demos): any caller is accepted in any role and robots are known once they connect.
//
//   StatusOr<AuthTable> auth = AuthTable::Load(config.auth_file);
//   StatusOr<Caller> who = auth->Identify(ctx->client_metadata());
//
// Tokens are kept and looked up as SHA-256 digests, and the supervisor's is compared in constant time: how
// long a wrong token takes to refuse depends on its digest, which says nothing about a valid token's prefix.
// Failed attempts are not rate-limited per peer: tokens are meant to be long and random (a guess cannot
// succeed), and robots behind one NAT address must not lock each other out. Each refusal is counted in
// pace_requests_total{code="UNAUTHENTICATED"} (server/README.md, "Hostile clients").
//
// Threading: immutable after Load(); concurrent const use is safe.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "pace/core/status.h"

namespace pace::server {

enum class Role { kRobot, kSupervisor, kAny };

struct Caller {
  Role role = Role::kAny;  // kAny: no auth file, the caller may act in any role
  std::string robot_id;    // for kRobot
};

class AuthTable {
 public:
  AuthTable() = default;  // open: no auth
  // Empty path = open. Errors name the file and the problem (missing tokens, duplicate tokens).
  static StatusOr<AuthTable> Load(const std::string& path);
  static StatusOr<AuthTable> FromJson(const std::string& text, const std::string& source);

  bool enabled() const { return enabled_; }
  // UNAUTHENTICATED for a missing, malformed or unknown token.
  StatusOr<Caller> Identify(const std::multimap<grpc::string_ref, grpc::string_ref>& metadata) const;
  // The robots named in the file, sorted (empty when open).
  std::vector<std::string> robot_ids() const;

 private:
  bool enabled_ = false;
  std::string supervisor_digest_;                       // SHA-256 of the supervisor token
  std::map<std::string, std::string> robot_by_digest_;  // SHA-256 of a robot token -> robot id
};

// PERMISSION_DENIED unless `caller` may use supervisor RPCs.
Status RequireSupervisor(const Caller& caller);

}  // namespace pace::server
