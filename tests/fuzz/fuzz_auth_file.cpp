// libFuzzer target: arbitrary bytes as the Fleet service's auth file, read by the real entry point
// AuthTable::Load (from a scratch file, as FleetService::Create reads ServerConfig::auth_file), then
// callers identified against it as every Fleet call is (AuthTable::Identify on the call's metadata).
// Input: the auth file, then optionally a line "%%metadata%%" and "key: value" lines (the call's metadata).
// Contract: Load rejects with INVALID_ARGUMENT and a message; Identify answers UNAUTHENTICATED, or a
// caller whose robot is one the file names (robot_ids). Built and run by tests/fuzz/run_fuzz.sh auth_file;
// seeds are the auth files of tests/server/ and tests/client/.
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "auth.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pace;
  const auto [file, metadata_text] = fuzz::SplitAt(fuzz::AsText(data, size), "\n%%metadata%%\n");
  StatusOr<server::AuthTable> auth = server::AuthTable::Load(fuzz::WriteScratch("auth.json", file));
  if (!auth.ok()) {
    fuzz::ExpectRejected(auth.status(), "AuthTable::Load");
    return 0;
  }
  if (!auth->enabled()) fuzz::Fail("an auth file was read, but auth is not enabled");
  std::vector<std::string> strings;  // the metadata's storage; grpc::string_ref does not own
  strings.reserve(2 * (std::count(metadata_text.begin(), metadata_text.end(), '\n') + 1));
  std::multimap<grpc::string_ref, grpc::string_ref> metadata;
  size_t pos = 0;
  while (pos <= metadata_text.size() && !metadata_text.empty()) {
    size_t end = metadata_text.find('\n', pos);
    if (end == std::string_view::npos) end = metadata_text.size();
    const std::string_view line = metadata_text.substr(pos, end - pos);
    const size_t colon = line.find(": ");
    if (colon != std::string_view::npos) {
      strings.emplace_back(line.substr(0, colon));
      const std::string& key = strings.back();
      strings.emplace_back(line.substr(colon + 2));
      metadata.emplace(grpc::string_ref(key), grpc::string_ref(strings.back()));
    }
    pos = end + 1;
  }
  StatusOr<server::Caller> caller = auth->Identify(metadata);
  if (!caller.ok()) {
    if (caller.status().code() != StatusCode::kUnauthenticated) {
      fuzz::Fail("Identify: unexpected code: " + caller.status().ToString());
    }
    return 0;
  }
  const std::vector<std::string> robots = auth->robot_ids();
  switch (caller->role) {
    case server::Role::kRobot:
      if (!std::binary_search(robots.begin(), robots.end(), caller->robot_id)) {
        fuzz::Fail("Identify: robot \"" + caller->robot_id + "\" is not in the file");
      }
      if (server::RequireSupervisor(*caller).code() != StatusCode::kPermissionDenied) {
        fuzz::Fail("a robot token passes RequireSupervisor");
      }
      break;
    case server::Role::kSupervisor:
      if (!server::RequireSupervisor(*caller).ok())
        fuzz::Fail("the supervisor token fails RequireSupervisor");
      break;
    case server::Role::kAny:
      fuzz::Fail("Identify: an open caller although the file enables auth");
  }
  return 0;
}
