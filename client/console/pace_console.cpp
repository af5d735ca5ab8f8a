// pace-console: the supervisor console in the browser. Serves one page on a loopback HTTP port and answers
// its calls through pace-server's Fleet and Language services, with the supervisor token the page sends on
// every request. See client/console/README.md.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "pace/console/console.h"
#include "pace/core/signals.h"
#include "pace/core/version.h"

int main(int argc, char** argv) {
  pace::console::ConsoleConfig config;
  CLI::App app{"pace-console: the fleet supervisor's web page (a Fleet client of pace-server)"};
  app.set_version_flag("--version", pace::kVersionString);
  app.add_option("--listen", config.listen, "HTTP HOST:PORT of the page (port 0: the OS chooses)")
      ->capture_default_str();
  app.add_option("--server", config.fleet.server, "pace-server HOST:PORT")->capture_default_str();
  app.add_option("--tls-ca", config.fleet.tls.ca_file, "PEM CA of the server (enables TLS)");
  app.add_option("--tls-cert", config.fleet.tls.cert_file, "PEM client certificate (mutual TLS)");
  app.add_option("--tls-key", config.fleet.tls.key_file, "PEM client key");
  app.add_option("--max-rate-hz", config.max_rate_hz, "fastest live refresh a page may ask for")
      ->capture_default_str();
  app.add_option("--rpc-timeout-s", config.rpc_timeout_s, "deadline of each call to pace-server")
      ->capture_default_str();
  app.add_option("--http-threads", config.http_threads, "HTTP worker threads (each open page holds one)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  // Before any thread starts, so only the wait below receives them.
  const pace::TerminationSignals signals;

  auto console = pace::console::Console::Start(config);
  if (!console.ok()) {
    std::cerr << "pace-console: " << console.status().message() << "\n";
    return 2;
  }
  const std::string host = config.listen.substr(0, config.listen.rfind(':'));
  // The line scripts and tests wait for: the address a person opens.
  spdlog::info("{} console on http://{}:{}/ for pace-server {}", pace::kVersionString, host,
               (*console)->port(), config.fleet.server);
  spdlog::info("received {}", pace::TerminationSignals::Name(signals.Wait()));
  (*console)->Stop();
  return 0;
}
