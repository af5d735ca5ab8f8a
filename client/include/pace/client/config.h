// pace/client/config.h — the robot client's settings.
//
//   pace::client::ClientConfig config;
//   config.robot_id = "rover-1";
//   config.token = ReadTokenFile(...);
//   PACE_RETURN_IF_ERROR(config.Validate());
//
// Threading: a value type.
#pragma once

#include <string>

#include "pace/core/status.h"

namespace pace::client {

struct ClientConfig {
  std::string server = "127.0.0.1:50051";  // pace-server address, HOST:PORT
  std::string robot_id;                    // this robot's id, as configured on the server
  std::string token;                       // this robot's bearer token
  double observation_rate_hz = 5.0;        // Level-1 observations sent per second
  double control_rate_hz = 10.0;           // planner iterations per second
  double forecast_stale_s = 0.5;           // older forecasts are ignored: plan on Level-1 alone
  double reconnect_initial_backoff_s = 0.1;  // first wait after a failed connection, doubled each time
  double reconnect_max_backoff_s = 2.0;    // cap on the wait between reconnection attempts

  Status Validate() const;
};

}  // namespace pace::client
