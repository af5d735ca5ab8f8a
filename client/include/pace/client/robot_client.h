// pace/client/robot_client.h — a robot's connection to pace-server's Fleet service.
//
// The client keeps one Fleet.Connect stream open (reconnecting with exponential backoff), sends the latest
// observation at most observation_rate_hz (a newer one replaces an unsent one: nothing queues), keeps the
// latest forecast with the observation it answers, the supervisor's current instructions (acknowledging
// each new id) and the emergency-stop latch. It never blocks the caller's control loop.
//
//   pace::client::RobotClient::Options o{config};
//   auto client = pace::client::RobotClient::Create(o);
//   (*client)->Start();
//   (*client)->SubmitObservation(obs);                        // at the robot's own rate
//   auto f = (*client)->FreshForecast();                      // nullopt when stale / none / disconnected
//   if ((*client)->emergency_stopped()) StopMotors();
//
// Several servers: ClientConfig::server may name the replicas of one fleet, "a:50051,b:50051". The client
// holds one stream at a time. When it ends, the same server is tried again first if it had welcomed the
// robot, else the next in the list; a server that accepts the connection but sends no welcome within
// welcome_timeout_s counts as failed. The wait before an attempt doubles (reconnect_initial_backoff_s up to
// reconnect_max_backoff_s) only after every server has failed in a row, so with one replica down the robot
// is on another within about two short waits. ClientStatus::server says which one it is on.
//
// Threading: every method is thread-safe; two internal threads (stream writer/reconnect, stream reader).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pace/client/config.h"
#include "pace/core/clock.h"
#include "pace/core/forecast.h"
#include "pace/core/grid.h"
#include "pace/core/instruction.h"
#include "pace/core/pose.h"
#include "pace/core/status.h"

namespace pace::client {

struct RobotObservation {
  OccupancyGrid level1;              // robot frame at `pose`
  Eigen::Vector2d g1{0.0, 0.0};      // Level-1 subgoal, robot frame
  bool g1_is_goal = false;           // G1 is the mission's goal itself: the robot parks there, no G2
  Pose2D pose;                       // odometry frame
  Twist2D velocity;                  // robot frame
  double odometry_m = 0.0;           // cumulative distance travelled
  std::vector<Instruction> onboard;  // on-board co-pilot instructions (robot frame, from `pose`)
  int64_t stamp_unix_ns = 0;         // 0 = now
};

// A forecast with the observation it answers (its frame).
struct ReceivedForecast {
  uint64_t sequence = 0;
  Forecast forecast;               // robot frame of `observation.pose`
  RobotObservation observation;    // the observation it answers (grid, G1, pose)
  double server_latency_ms = 0.0;  // server receipt -> send
  int64_t received_unix_ns = 0;    // when the client got it
  double age_ms(int64_t now_ns) const { return (now_ns - observation.stamp_unix_ns) / 1e6; }
};

struct ClientInstruction {
  std::string instruction_id;
  Instruction instruction;  // distance and bin as the server last updated them
  double remaining_m = 0.0;
  int64_t expires_unix_ns = 0;
};

struct ClientStatus {
  bool connected = false;  // welcome received on the current stream
  std::string server;      // the server of the current (or last) stream, one entry of ClientConfig::server
  int connects = 0;        // streams that reached welcome
  std::string last_error;  // why the last stream ended / failed
  uint64_t observations_sent = 0;
  uint64_t forecasts_received = 0;
  uint64_t observation_errors = 0;  // ObservationError messages
  std::string last_observation_error;
  uint64_t instruction_updates = 0;
  std::vector<std::string> instruction_ids_seen;  // every supervisor id received, first-seen order
  bool emergency_stopped = false;
  std::string model_version;
};

class RobotClient {
 public:
  static StatusOr<std::unique_ptr<RobotClient>> Create(const ClientConfig& config);
  ~RobotClient();  // Stop()

  void Start();
  void Stop();  // closes the stream, joins the threads; idempotent

  // The newest observation replaces one not yet sent. Stamped now when stamp_unix_ns is 0.
  void SubmitObservation(RobotObservation obs);

  // The latest forecast, when its observation is younger than forecast_stale_s (by the robot clock).
  std::optional<ReceivedForecast> FreshForecast() const;
  std::optional<ReceivedForecast> LatestForecast() const;  // whatever its age
  std::vector<ClientInstruction> instructions() const;
  bool emergency_stopped() const;
  ClientStatus status() const;

  struct Impl;

 private:
  explicit RobotClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

using ::pace::UnixNowNs;  // pace/core/clock.h

}  // namespace pace::client
