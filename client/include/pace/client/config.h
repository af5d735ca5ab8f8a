// pace/client/config.h — the robot client's settings.
//
//   pace::client::ClientConfig config;
//   config.robot_id = "rover-1";
//   PACE_ASSIGN_OR_RETURN(config.token, pace::ReadSecretFile("token file", path));  // pace/core/file.h
//   PACE_RETURN_IF_ERROR(config.Validate());
//
// Threading: a value type.
#pragma once

#include <string>
#include <vector>

#include "pace/client/channel.h"
#include "pace/core/status.h"

namespace pace::client {

struct ClientConfig {
  // pace-server address HOST:PORT, or the replicas of one fleet, comma-separated, tried in turn
  // (robot_client.h, "Several servers").
  std::string server = "127.0.0.1:50051";
  std::string robot_id;                      // this robot's id, as configured on the server
  std::string token;                         // this robot's bearer token
  double observation_rate_hz = 5.0;          // Level-1 observations sent per second
  double control_rate_hz = 10.0;             // planner iterations per second
  double forecast_stale_s = 0.5;             // older forecasts are ignored: plan on Level-1 alone
  double reconnect_initial_backoff_s = 0.1;  // first wait after a failed connection, doubled each time
  double reconnect_max_backoff_s = 2.0;      // cap on the wait between reconnection attempts
  double keepalive_s = 10.0;                 // HTTP/2 ping interval on the stream (the server allows >= 5 s)
  double welcome_timeout_s =
      3.0;                    // a stream not welcomed within this is given up (a hung or unreachable server)
  std::string tls_ca_file;    // PEM CA of the server certificate; empty = plaintext
  std::string tls_cert_file;  // PEM client certificate (when the server requires one)
  std::string tls_key_file;   // PEM key of tls_cert_file
  std::string tls_server_name;  // expected name in the server certificate; empty = host of the target

  TlsFiles tls() const { return {tls_ca_file, tls_cert_file, tls_key_file}; }
  // The entries of `server`, in order (blanks round the commas trimmed).
  std::vector<std::string> servers() const;
  Status Validate() const;
};

}  // namespace pace::client
