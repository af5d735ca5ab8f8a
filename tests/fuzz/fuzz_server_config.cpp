// libFuzzer target: arbitrary bytes as pace-server's config file (--config FILE, TOML/INI whose keys are the
// long flag names), read by pace-server's own main() (server/tools/pace_server_main.cpp, compiled with main
// renamed to PaceServerMain by tests/fuzz/run_fuzz.sh), so the flags, the CLI11 config reader, the LLM
// options' checks and ServerConfig::Validate run exactly as at start. PaceServer::Start is defined here:
// it validates the config and never starts a server. Contract: no crash, hang or sanitizer report, and
// Validate rejects with INVALID_ARGUMENT and a message. Built and run by
// tests/fuzz/run_fuzz.sh server_config; seeds are the settings of server/README.md and tests/server/.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "fuzz_support.h"
#include "pace/server/server.h"

int PaceServerMain(int argc, char** argv);

namespace pace::server {

struct PaceServer::Impl {};

PaceServer::PaceServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PaceServer::~PaceServer() = default;
void PaceServer::Shutdown() {}
Status PaceServer::WaitUntilReady(std::chrono::milliseconds) const {
  return UnavailableError("never started");
}

StatusOr<std::unique_ptr<PaceServer>> PaceServer::Start(const ServerConfig& config) {
  const Status valid = config.Validate();
  if (valid.ok()) return UnavailableError("the config is valid; the fuzz target starts no server");
  fuzz::ExpectRejected(valid, "ServerConfig::Validate");
  return valid;
}

}  // namespace pace::server

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string path = pace::fuzz::WriteScratch("server.toml", pace::fuzz::AsText(data, size));
  std::string name = "pace-server", flag = "--config";
  char* argv[] = {name.data(), flag.data(), path.data(), nullptr};
  (void)PaceServerMain(3, argv);
  return 0;
}
