#include "pace/server/config.h"

#include "pace/core/config.h"

namespace pace::server {

Status ServerConfig::Validate() const {
  PACE_RETURN_IF_ERROR(ParseHostPort("listen", listen).status());
  if (!metrics_listen.empty()) {
    PACE_RETURN_IF_ERROR(ParseHostPort("metrics_listen", metrics_listen).status());
  }
  if (model_path.empty()) return InvalidArgumentError("model_path is empty");
  PACE_RETURN_IF_ERROR(CheckCount("max_batch_size", max_batch_size, 1, 256));
  PACE_RETURN_IF_ERROR(CheckInRange("max_queue_delay_ms", max_queue_delay_ms, 0.0, 1000.0));
  PACE_RETURN_IF_ERROR(CheckCount("queue_capacity", queue_capacity, 1, 1 << 20));
  PACE_RETURN_IF_ERROR(CheckCount("intra_op_threads", intra_op_threads, 1, 256));
  PACE_RETURN_IF_ERROR(CheckCount("inference_workers", inference_workers, 1, 64));
  PACE_RETURN_IF_ERROR(CheckCount("warmup_rounds", warmup_rounds, 0, 100));
  // A standard forecast request is about 58 KB; 64 KB is the smallest limit that admits one.
  PACE_RETURN_IF_ERROR(CheckCount("max_message_bytes", max_message_bytes, 64 * 1024, 1LL << 30));
  PACE_RETURN_IF_ERROR(CheckInRange("shutdown_grace_s", shutdown_grace_s, 0.0, 600.0));
  if (fleet_db_path.empty())
    return InvalidArgumentError("fleet_db_path is empty (use \":memory:\" for none)");
  if (fleet_db_max_bytes != 0) {
    PACE_RETURN_IF_ERROR(CheckCount("fleet_db_max_bytes", fleet_db_max_bytes, 64 * 1024, 1LL << 50));
  }
  if (!fleet_redis.empty()) {
    PACE_RETURN_IF_ERROR(ParseHostPort("fleet_redis", fleet_redis).status());
    if (fleet_redis_prefix.empty()) return InvalidArgumentError("fleet_redis_prefix is empty");
  }
  PACE_RETURN_IF_ERROR(CheckInRange("max_instruction_ttl_s", max_instruction_ttl_s, 0.001, 86400.0 * 7));
  PACE_RETURN_IF_ERROR(CheckInRange("max_observation_age_s", max_observation_age_s, 0.001, 3600.0));
  PACE_RETURN_IF_ERROR(CheckInRange("robot_write_timeout_s", robot_write_timeout_s, 0.05, 3600.0));
  PACE_RETURN_IF_ERROR(CheckInRange("max_robot_message_hz", max_robot_message_hz, 0.1, 10000.0));
  PACE_RETURN_IF_ERROR(CheckPositive("latency_alert_ms", latency_alert_ms));
  PACE_RETURN_IF_ERROR(CheckCount("max_active_notes_per_robot", max_active_notes_per_robot, 1, 1000));
  if (tls_cert_file.empty() != tls_key_file.empty()) {
    return InvalidArgumentError("tls_cert_file and tls_key_file must be given together");
  }
  if (!tls_client_ca_file.empty() && tls_cert_file.empty()) {
    return InvalidArgumentError("tls_client_ca_file needs tls_cert_file and tls_key_file");
  }
  if (llm.enabled) PACE_RETURN_IF_ERROR(llm.Validate().WithPrefix("llm"));
  return Status::Ok();
}

}  // namespace pace::server
