#include "auth.h"

#include <algorithm>

#include <openssl/crypto.h>
#include <openssl/sha.h>
#include <nlohmann/json.hpp>

#include "pace/core/config.h"

namespace pace::server {
namespace {

std::string Digest(const char* data, size_t size) {
  unsigned char out[SHA256_DIGEST_LENGTH];
  SHA256(reinterpret_cast<const unsigned char*>(data), size, out);
  return std::string(reinterpret_cast<const char*>(out), sizeof out);
}
std::string Digest(const std::string& s) { return Digest(s.data(), s.size()); }

}  // namespace

StatusOr<AuthTable> AuthTable::Load(const std::string& path) {
  if (path.empty()) return AuthTable();
  PACE_ASSIGN_OR_RETURN(std::string text, ReadSettingFile("auth_file", path));
  return FromJson(text, path);
}

StatusOr<AuthTable> AuthTable::FromJson(const std::string& text, const std::string& source) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return InvalidArgumentError(source + ": not a JSON object");
  AuthTable t;
  t.enabled_ = true;
  if (!j.contains("supervisor_token") || !j["supervisor_token"].is_string() ||
      j["supervisor_token"].get<std::string>().empty()) {
    return InvalidArgumentError(source + ": supervisor_token: missing or empty");
  }
  t.supervisor_digest_ = Digest(j["supervisor_token"].get<std::string>());
  if (!j.contains("robots") || !j["robots"].is_object()) {
    return InvalidArgumentError(source + ": robots: missing (an object robot id -> token)");
  }
  for (auto it = j["robots"].begin(); it != j["robots"].end(); ++it) {
    if (it.key().empty()) return InvalidArgumentError(source + ": robots: empty robot id");
    if (!it.value().is_string() || it.value().get<std::string>().empty()) {
      return InvalidArgumentError(source + ": robots." + it.key() + ": token missing or empty");
    }
    const std::string digest = Digest(it.value().get<std::string>());
    // A shared token would let one robot speak as another.
    if (digest == t.supervisor_digest_ || t.robot_by_digest_.count(digest)) {
      return InvalidArgumentError(source + ": robots." + it.key() + ": token is used twice");
    }
    t.robot_by_digest_[digest] = it.key();
  }
  return t;
}

StatusOr<Caller> AuthTable::Identify(
    const std::multimap<grpc::string_ref, grpc::string_ref>& metadata) const {
  if (!enabled_) return Caller{};
  auto it = metadata.find("authorization");
  if (it == metadata.end()) {
    return UnauthenticatedError("missing \"authorization: Bearer <token>\" metadata");
  }
  const grpc::string_ref value = it->second;
  static constexpr char kPrefix[] = "Bearer ";
  static constexpr size_t kPrefixSize = sizeof kPrefix - 1;
  if (value.size() < kPrefixSize || value.substr(0, kPrefixSize) != grpc::string_ref(kPrefix, kPrefixSize)) {
    return UnauthenticatedError("authorization metadata must be \"Bearer <token>\"");
  }
  const std::string digest = Digest(value.data() + kPrefixSize, value.size() - kPrefixSize);
  if (CRYPTO_memcmp(digest.data(), supervisor_digest_.data(), digest.size()) == 0) {
    return Caller{Role::kSupervisor, ""};
  }
  auto r = robot_by_digest_.find(digest);
  if (r == robot_by_digest_.end()) return UnauthenticatedError("unknown token");
  return Caller{Role::kRobot, r->second};
}

std::vector<std::string> AuthTable::robot_ids() const {
  std::vector<std::string> ids;
  for (const auto& [digest, id] : robot_by_digest_) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

Status RequireSupervisor(const Caller& caller) {
  if (caller.role == Role::kRobot) {
    return PermissionDeniedError("robot \"" + caller.robot_id + "\" may not call supervisor RPCs");
  }
  return Status::Ok();
}

}  // namespace pace::server
