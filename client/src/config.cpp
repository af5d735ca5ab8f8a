#include "pace/client/config.h"

#include "pace/client/channel.h"
#include "pace/core/config.h"
#include "pace/core/text.h"

namespace pace::client {

std::vector<std::string> ClientConfig::servers() const {
  std::vector<std::string> out = SplitFields(server, ',');
  for (std::string& entry : out) {
    const size_t b = entry.find_first_not_of(" \t"), e = entry.find_last_not_of(" \t");
    entry = b == std::string::npos ? "" : entry.substr(b, e - b + 1);
  }
  return out;
}

Status ClientConfig::Validate() const {
  const std::vector<std::string> targets = servers();
  for (size_t i = 0; i < targets.size(); ++i) {
    const std::string name = targets.size() == 1 ? "server" : "server (entry " + std::to_string(i + 1) + ")";
    PACE_RETURN_IF_ERROR(ParseHostPort(name, targets[i]).status());
  }
  if (robot_id.empty()) return InvalidArgumentError("robot_id is empty");
  PACE_RETURN_IF_ERROR(CheckInRange("observation_rate_hz", observation_rate_hz, 0.1, 100.0));
  PACE_RETURN_IF_ERROR(CheckInRange("control_rate_hz", control_rate_hz, 1.0, 1000.0));
  PACE_RETURN_IF_ERROR(CheckPositive("forecast_stale_s", forecast_stale_s));
  PACE_RETURN_IF_ERROR(CheckPositive("reconnect_initial_backoff_s", reconnect_initial_backoff_s));
  PACE_RETURN_IF_ERROR(CheckPositive("reconnect_max_backoff_s", reconnect_max_backoff_s));
  if (reconnect_max_backoff_s < reconnect_initial_backoff_s) {
    return InvalidArgumentError("reconnect_max_backoff_s must be >= reconnect_initial_backoff_s");
  }
  PACE_RETURN_IF_ERROR(CheckInRange("keepalive_s", keepalive_s, 5.0, 3600.0));
  PACE_RETURN_IF_ERROR(CheckInRange("welcome_timeout_s", welcome_timeout_s, 0.1, 3600.0));
  return tls().Validate();
}

}  // namespace pace::client
