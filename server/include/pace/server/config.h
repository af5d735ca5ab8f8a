// pace/server/config.h — pace-server's settings.
//
// One plain struct with defaults; filled from command-line flags and an optional config file by the
// server's loader, then checked once at start by Validate(), whose message names the bad setting.
//
//   pace::server::ServerConfig config;          // defaults: loopback, the shipped model
//   config.listen = "0.0.0.0:50051";
//   PACE_RETURN_IF_ERROR(config.Validate());
//
// Threading: a value type; read-only once the server starts.
#pragma once

#include <cstdint>
#include <string>

#include "pace/core/status.h"
#include "pace/language/llm_interpreter.h"

namespace pace::server {

inline constexpr int kDefaultPort = 50051;        // gRPC: Forecaster, Language, Fleet, health, reflection
inline constexpr int kDefaultMetricsPort = 9464;  // Prometheus text format over HTTP

struct ServerConfig {
  std::string listen = "127.0.0.1:50051";             // gRPC address, HOST:PORT (port 0 = OS chooses)
  std::string metrics_listen = "127.0.0.1:9464";      // metrics address, HOST:PORT; empty = no metrics
  std::string model_path = "models/weights/compact";  // directory of the exported model
  // In one forward pass the per-sample cost falls up to batch 4 and not beyond
  // (bench/results/models-bench/README.md, pace_models_bench); the default 2 goes with the two inference
  // workers below.
  int max_batch_size = 2;  // most requests run in one forward pass
  // 0 = greedy: a free worker takes whatever is queued at once; batches form from what arrives while the
  // previous batch computes, so a lone caller never waits for company.
  double max_queue_delay_ms = 0.0;  // longest a request waits for its batch to fill
  int queue_capacity = 64;          // queued requests beyond this get RESOURCE_EXHAUSTED
  int intra_op_threads = 1;         // libtorch intra-op threads per inference worker
  int inference_workers = 2;        // batches computed at once (each with intra_op_threads)
  // Before readiness, every worker runs every batch size 1..max_batch_size this many times (BatcherOptions).
  int warmup_rounds = 3;
  // Defaults chosen by measurement on 2 cores (bench/results/server-load/README.md): 2 workers x 1 thread at
  // max batch 2 serve more requests/s than one 2-thread worker at batch 1; one 2-thread worker has the lowest
  // latency for one caller.
  int64_t max_message_bytes = 4 * 1024 * 1024;  // larger requests are refused by gRPC
  double shutdown_grace_s = 5.0;                // time allowed for in-flight work on SIGTERM

  // The Fleet service (server/README.md, "Fleet").
  std::string auth_file;  // JSON robot + supervisor tokens; empty = no auth (loopback use)
  std::string fleet_db_path =
      "pace-fleet.db";             // SQLite file for instructions and audit; ":memory:" = not kept
  int64_t fleet_db_max_bytes = 0;  // the SQLite file's largest size; 0 = no limit (sqlite_fleet_store.h)
  double max_instruction_ttl_s = 600.0;  // SendInstruction ttl_s above this is refused
  double max_observation_age_s = 1.0;    // observations older than this when inference starts are skipped
  // A robot stream whose write has waited this long (the robot stopped reading, so it would not hear an
  // emergency stop either) is dropped; the supervisor sees it disconnected with the reason.
  double robot_write_timeout_s = 5.0;
  // Messages per second the server reads from one robot stream (token bucket, one second of burst); above
  // it the next read waits, so HTTP/2 flow control slows the robot's writes. Nothing is dropped.
  double max_robot_message_hz = 50.0;
  double latency_alert_ms = 250.0;     // a Fleet forecast slower than this raises a WatchFleet alert
  int max_active_notes_per_robot = 8;  // more pending SendInstruction notes for one robot are rejected
  std::string tls_cert_file;           // PEM server certificate; empty = plaintext
  std::string tls_key_file;            // PEM private key of tls_cert_file
  std::string tls_client_ca_file;      // PEM CA: when set, clients must present a certificate it signed
  // HOST:PORT of a Redis server that keeps the fleet's notes, audit log and stops instead of
  // fleet_db_path; empty = SQLite. One pace-server per prefix for now (server/README.md, "Several replicas").
  std::string fleet_redis;
  // Every Redis key of this fleet starts with it.
  std::string fleet_redis_prefix = "pace:";
  // This replica's name among those sharing fleet_redis (robot presence, server/README.md "Several
  // replicas"); empty = "<hostname>-<pid>". Unused with SQLite.
  std::string replica_id;

  // The Language service's optional language-model backend (pace/language/llm_interpreter.h): off by
  // default, then the deterministic parser alone answers ParseInstruction. Fleet.SendInstruction always
  // uses the deterministic parser: a note that reaches a robot must mean the same every time it is sent.
  language::LlmConfig llm;

  Status Validate() const;
};

}  // namespace pace::server
