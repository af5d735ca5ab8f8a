// pace-server: the forecasting service. See server/README.md for flags and the config file.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <cstdlib>
#include <iostream>

#include "pace/core/config.h"
#include "pace/core/file.h"
#include "pace/core/signals.h"
#include "pace/core/version.h"
#include "pace/server/server.h"

int main(int argc, char** argv) {
  pace::server::ServerConfig config;
  if (const char* env = std::getenv("PACE_MODEL_DIR")) config.model_path = env;
#ifdef PACE_DEFAULT_MODEL_DIR
  else
    config.model_path = PACE_DEFAULT_MODEL_DIR;
#endif
  CLI::App app{"pace-server: Level-2 map and subgoal forecasts for robots, over gRPC"};
  app.set_version_flag("--version", pace::kVersionString);
  app.set_config("--config", "", "optional config file (TOML/INI: the long flag names as keys)");
  app.allow_config_extras(false);
  std::string log_level = "info";
  app.add_option("--listen", config.listen, "gRPC address HOST:PORT (port 0: the OS chooses)")
      ->capture_default_str();
  app.add_option("--metrics-listen", config.metrics_listen, "Prometheus metrics HOST:PORT; empty disables")
      ->capture_default_str();
  app.add_option("--model", config.model_path, "exported model directory (model.json, forecaster.ts)")
      ->capture_default_str();
  app.add_option("--max-batch-size", config.max_batch_size, "most requests per forward pass")
      ->capture_default_str();
  app.add_option("--max-queue-delay-ms", config.max_queue_delay_ms, "longest wait for a batch to fill")
      ->capture_default_str();
  app.add_option("--queue-capacity", config.queue_capacity, "queued requests beyond this: RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--threads", config.intra_op_threads, "libtorch intra-op threads")->capture_default_str();
  app.add_option("--inference-workers", config.inference_workers,
                 "batches computed at once, each with --threads threads (2 workers x 1 thread suits 2 cores)")
      ->capture_default_str();
  app.add_option("--warmup-rounds", config.warmup_rounds,
                 "before readiness, each worker runs every batch size 1..--max-batch-size this many times")
      ->capture_default_str();
  app.add_option("--max-message-bytes", config.max_message_bytes, "largest request accepted")
      ->capture_default_str();
  app.add_option("--shutdown-grace-s", config.shutdown_grace_s, "time for in-flight work on SIGTERM")
      ->capture_default_str();
  // Fleet (server/README.md, "Fleet").
  app.add_option("--auth-file", config.auth_file, "JSON robot and supervisor tokens; empty: no auth")
      ->capture_default_str();
  app.add_option("--fleet-db", config.fleet_db_path,
                 "SQLite file for instructions and the audit log (:memory: = none)")
      ->capture_default_str();
  app.add_option("--fleet-db-max-bytes", config.fleet_db_max_bytes,
                 "largest size of the --fleet-db file (writes beyond fail as on a full disk); 0 = no limit")
      ->capture_default_str();
  app.add_option("--fleet-redis", config.fleet_redis,
                 "Redis HOST:PORT for the fleet's notes, audit and stops instead of --fleet-db");
  app.add_option("--replica-id", config.replica_id,
                 "this replica's name among those sharing --fleet-redis (empty: HOSTNAME-PID)");
  app.add_option("--fleet-redis-prefix", config.fleet_redis_prefix, "prefix of every Redis key")
      ->capture_default_str();
  app.add_option("--max-instruction-ttl-s", config.max_instruction_ttl_s, "largest SendInstruction ttl_s")
      ->capture_default_str();
  app.add_option("--max-observation-age-s", config.max_observation_age_s, "older observations are skipped")
      ->capture_default_str();
  app.add_option("--robot-write-timeout-s", config.robot_write_timeout_s,
                 "drop a robot whose stream write waits this long (it stopped reading)")
      ->capture_default_str();
  app.add_option("--max-robot-message-hz", config.max_robot_message_hz,
                 "messages read per second from one robot stream; a faster robot is slowed by flow control")
      ->capture_default_str();
  app.add_option("--latency-alert-ms", config.latency_alert_ms, "Fleet forecast latency that raises an alert")
      ->capture_default_str();
  app.add_option("--max-active-notes", config.max_active_notes_per_robot, "pending instructions per robot")
      ->capture_default_str();
  app.add_option("--tls-cert", config.tls_cert_file, "PEM server certificate (enables TLS)");
  app.add_option("--tls-key", config.tls_key_file, "PEM private key of --tls-cert");
  app.add_option("--tls-client-ca", config.tls_client_ca_file,
                 "PEM CA; clients must present a certificate it signed");
  // The Language service's optional language-model backend (language/README.md, "Language-model backend").
  std::string llm_endpoint, llm_api_key_file;
  bool llm_model_first = false;
  app.add_option(
      "--llm-endpoint", llm_endpoint,
      "HOST:PORT of an OpenAI-compatible chat-completions server (plain HTTP) that ParseInstruction "
      "asks for text the parser rejects; empty (default): the parser alone");
  app.add_option("--llm-path", config.llm.path, "chat-completions route")->capture_default_str();
  app.add_option("--llm-model", config.llm.model, "the request's model name")->capture_default_str();
  app.add_option("--llm-timeout-ms", config.llm.timeout_ms, "connect, write and read timeout each")
      ->capture_default_str();
  app.add_option("--llm-api-key-file", llm_api_key_file, "file whose first line is the endpoint's API key");
  app.add_option("--llm-prompt", config.llm.prompt_path, "system prompt file; empty: the built-in prompt");
  app.add_flag("--llm-model-first", llm_model_first,
               "ask the model first and fall back to the parser (default: the parser first)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (!llm_endpoint.empty()) {
    pace::StatusOr<pace::HostPort> hp = pace::ParseHostPort("llm_endpoint", llm_endpoint);
    if (!hp.ok()) {
      std::cerr << "pace-server: " << hp.status().message() << "\n";
      return 2;
    }
    config.llm.enabled = true;
    config.llm.host = hp->host;
    config.llm.port = hp->port;
    config.llm.parser_first = !llm_model_first;
    if (!llm_api_key_file.empty()) {
      pace::StatusOr<std::string> key = pace::ReadSecretFile("llm_api_key_file", llm_api_key_file);
      if (!key.ok()) {
        std::cerr << "pace-server: " << key.status().message() << "\n";
        return 2;
      }
      config.llm.api_key = *std::move(key);
    }
  } else if (!llm_api_key_file.empty() || llm_model_first) {
    std::cerr << "pace-server: --llm-api-key-file and --llm-model-first need --llm-endpoint\n";
    return 2;
  }
  spdlog::set_level(spdlog::level::from_str(log_level));

  // Before any thread starts, so only the waits below receive them.
  const pace::TerminationSignals signals;

  auto server = pace::server::PaceServer::Start(config);
  if (!server.ok()) {
    std::cerr << "pace-server: " << server.status().ToString() << "\n";
    return 2;
  }
  const auto stop = [&](int sig) {
    spdlog::info("received {}", pace::TerminationSignals::Name(sig));
    (*server)->Shutdown();
    return 0;
  };
  // While the model loads, wait for its outcome (waking as soon as it is known) and look for a signal
  // between waits. A model that cannot be loaded (missing, corrupt, wrong layout) stops the process with
  // exit status 3: health has never been SERVING, and a process supervisor sees the failure at once
  // instead of a server that is up and useless. Once it is loaded, only a signal ends the process.
  for (;;) {
    const pace::Status loaded = (*server)->WaitUntilReady(std::chrono::milliseconds(200));
    if (loaded.code() != pace::StatusCode::kDeadlineExceeded) {
      if (loaded.ok()) break;
      std::cerr << "pace-server: the model cannot be loaded: " << loaded.ToString() << "\n";
      (*server)->Shutdown();
      return 3;
    }
    if (const int sig = signals.Poll(); sig != 0) return stop(sig);
  }
  return stop(signals.Wait());
}
