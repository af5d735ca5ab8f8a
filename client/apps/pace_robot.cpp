// pace-robot: a simulated robot. Loads a world file, simulates its LiDAR (Level-1) and its motion (a named
// robot preset: motion model, limits, actuation; planner/presets.h, planner/plant.h) in real time, streams
// observations to pace-server's Fleet service, plans with Log-MPPI every control period (with the forecast
// when fresh, else on Level-1 alone) and drives to the end of the world's path. Writes
// OUT/<id>.trajectory.csv, OUT/<id>.result.json and OUT/<id>.png. See client/README.md.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <iostream>
#include <thread>

#include "pace/client/local_controller.h"
#include "pace/client/robot_client.h"
#include "pace/core/file.h"
#include "pace/planner/plant.h"
#include "pace/planner/presets.h"
#include "pace/sim/lidar.h"
#include "pace/sim/oracle.h"
#include "pace/sim/path.h"
#include "pace/sim/render.h"
#include "pace/sim/world.h"

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return -1.0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(std::ceil(q * v.size())) - (q > 0 ? 1 : 0));
  return v[i];
}

}  // namespace

int main(int argc, char** argv) {
  pace::client::ClientConfig config;
  std::string world_file, out_dir = ".", token_file;
  double max_time_s = 90.0, v_max = 2.0, goal_tolerance_m = 0.5, radius_m = 0.3;
  bool no_server = false;
  int rollouts = 1024;
  std::string robot_name = "diff-drive";
  double actuation_delay_s = -1.0;
  CLI::App app{"pace-robot: a simulated robot that streams to pace-server and drives to its goal"};
  app.add_option("--server", config.server,
                 "pace-server HOST:PORT, or several replicas HOST:PORT,HOST:PORT,... tried in turn")
      ->capture_default_str();
  app.add_option("--robot-id", config.robot_id, "this robot's id")->required();
  app.add_option("--token", config.token, "bearer token");
  app.add_option("--token-file", token_file, "file holding the bearer token");
  app.add_option("--world", world_file, "pace.world JSON file")->required();
  app.add_option("--out", out_dir, "output directory")->capture_default_str();
  app.add_option("--rate", config.observation_rate_hz, "observations per second")->capture_default_str();
  app.add_option("--control-rate", config.control_rate_hz, "control periods per second")
      ->capture_default_str();
  app.add_option("--stale-s", config.forecast_stale_s, "forecasts older than this are not used")
      ->capture_default_str();
  app.add_option("--max-time", max_time_s, "give up after this many seconds")->capture_default_str();
  app.add_option("--v-max", v_max, "top speed, m/s")->capture_default_str();
  app.add_option("--rollouts", rollouts, "Log-MPPI rollouts")->capture_default_str();
  app.add_option("--robot", robot_name, "robot preset: " + pace::planner::RobotPresetNames())
      ->capture_default_str();
  app.add_option("--actuation-delay", actuation_delay_s,
                 "command delay of the simulated robot, s (default: the preset's)");
  app.add_option("--tls-ca", config.tls_ca_file, "PEM CA of the server (enables TLS)");
  app.add_option("--tls-cert", config.tls_cert_file, "PEM client certificate");
  app.add_option("--tls-key", config.tls_key_file, "PEM client key");
  app.add_flag("--no-server", no_server, "drive on Level-1 alone without connecting");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  if (!token_file.empty()) {
    pace::StatusOr<std::string> token = pace::ReadSecretFile("token file", token_file);
    if (!token.ok()) {
      std::cerr << "pace-robot: " << token.status().message() << "\n";
      return 2;
    }
    config.token = *std::move(token);
  }

  auto world = pace::sim::LoadWorldJson(world_file);
  if (!world.ok()) {
    std::cerr << "pace-robot: " << world.status().ToString() << "\n";
    return 2;
  }
  auto path = pace::sim::MissionPath(*world);
  if (!path.ok()) {
    std::cerr << "pace-robot: " << world_file << ": " << path.status().ToString() << "\n";
    return 2;
  }
  const pace::sim::PathTurns turns = pace::sim::DetectTurns(*path, {});
  auto robot_config = pace::client::LocalControllerConfig::ForRobot(robot_name, v_max);
  if (!robot_config.ok()) {
    std::cerr << "pace-robot: --robot: " << robot_config.status().ToString() << "\n";
    return 2;
  }
  pace::client::LocalControllerConfig cc = *robot_config;
  cc.planner.num_rollouts = rollouts;
  radius_m = cc.costmap.robot_radius_m;
  const pace::planner::RobotPreset preset = *pace::planner::FindRobotPreset(robot_name);
  pace::planner::Plant plant(cc.planner.model,
                             actuation_delay_s >= 0.0 ? actuation_delay_s : preset.actuation_delay_s);
  if (auto s = plant.Validate(); !s.ok()) {
    std::cerr << "pace-robot: " << s.ToString() << "\n";
    return 2;
  }
  auto controller = pace::client::LocalController::Create(cc);
  if (!controller.ok()) {
    std::cerr << "pace-robot: " << controller.status().ToString() << "\n";
    return 2;
  }
  auto client = pace::client::RobotClient::Create(config);
  if (!client.ok()) {
    std::cerr << "pace-robot: " << client.status().ToString() << "\n";
    return 2;
  }
  if (!no_server) (*client)->Start();

  const Eigen::Vector2d goal = path->points().back();
  pace::Pose2D pose{path->points().front().x(), path->points().front().y(), path->HeadingAt(0.0)};
  plant.Reset(pose, {std::max(cc.planner.model.v_min_mps, 0.0), 0.0});
  pace::Twist2D twist = plant.twist();
  double odometry = 0.0, s_hint = 0.0;
  const double dt = 1.0 / config.control_rate_hz;
  const int obs_every =
      std::max(1, static_cast<int>(std::lround(config.control_rate_hz / config.observation_rate_hz)));
  pace::sim::LidarConfig lidar;
  pace::client::RobotObservation latest;
  std::vector<pace::Pose2D> trajectory{pose};
  std::vector<double> ages_ms, latencies_ms;
  int steps_with_forecast = 0, steps = 0;
  uint64_t last_forecast_seq = 0;
  std::string outcome = "timed_out";
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0;
  for (int k = 0; !g_stop; ++k) {
    const double t = k * dt;
    if (t >= max_time_s) break;
    if (k % obs_every == 0) {
      latest.level1 = pace::sim::SimulateLevel1(*world, pose, lidar);
      auto oracle = pace::sim::RunOracle(*path, turns, pose, latest.level1, latest.level1, {}, s_hint);
      if (oracle.ok()) {
        latest.g1 = oracle->g1;
        latest.g1_is_goal = oracle->g1_s >= path->length() - 1e-6;
        s_hint = oracle->progress_s;
      } else {
        latest.g1 = pose.ToLocal(goal);
        latest.g1_is_goal = true;
      }
      latest.pose = pose;
      latest.velocity = twist;
      latest.odometry_m = odometry;
      latest.stamp_unix_ns = pace::client::UnixNowNs();
      if (!no_server) (*client)->SubmitObservation(latest);
    }
    std::optional<pace::client::ReceivedForecast> fresh;
    bool estop = false;
    if (!no_server) {
      fresh = (*client)->FreshForecast();
      estop = (*client)->emergency_stopped();
      if (auto f = (*client)->LatestForecast(); f && (*client)->status().connected) {
        ages_ms.push_back(f->age_ms(pace::client::UnixNowNs()));
        if (f->sequence != last_forecast_seq) {
          last_forecast_seq = f->sequence;
          latencies_ms.push_back((f->received_unix_ns - f->observation.stamp_unix_ns) / 1e6);
        }
      }
    }
    auto out = (*controller)->Step(latest, pose, plant.twist(), fresh, estop, plant.actual().steer);
    if (!out.ok()) {
      std::cerr << "pace-robot: plan failed: " << out.status().ToString() << "\n";
      outcome = "plan_error";
      break;
    }
    ++steps;
    steps_with_forecast += out->used_forecast ? 1 : 0;
    // An emergency stop commands the slowest speed the robot has (a car that cannot stop rolls at v_min).
    plant.Command(out->stopped ? pace::planner::Control{std::max(cc.planner.model.v_min_mps, 0.0), 0.0}
                               : out->control);
    // The robot's model with its actuators, 10 substeps per period, disc collision against the true walls.
    bool collided = false;
    for (int i = 0; i < 10; ++i) {
      const double h = dt / 10.0;
      plant.Advance(h);
      pose = plant.pose();
      twist = plant.twist();
      odometry += std::abs(twist.v) * h;
      if (world->DiscCollides({pose.x, pose.y}, radius_m)) {
        collided = true;
        break;
      }
    }
    trajectory.push_back(pose);
    if (collided) {
      outcome = "collided";
      break;
    }
    if ((Eigen::Vector2d(pose.x, pose.y) - goal).norm() < goal_tolerance_m) {
      outcome = "reached";
      break;
    }
    next +=
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(dt));
    std::this_thread::sleep_until(next);
  }
  const double time_s = (trajectory.size() - 1) * dt;
  const pace::client::ClientStatus st = (*client)->status();
  (*client)->Stop();

  std::ofstream csv(out_dir + "/" + config.robot_id + ".trajectory.csv");
  csv << "t_s,x_m,y_m,theta_rad\n";
  for (size_t i = 0; i < trajectory.size(); ++i) {
    csv << i * dt << "," << trajectory[i].x << "," << trajectory[i].y << "," << trajectory[i].theta << "\n";
  }
  nlohmann::json r;
  r["robot_id"] = config.robot_id;
  r["world"] = world_file;
  r["outcome"] = outcome;
  r["time_s"] = time_s;
  r["path_length_m"] = path->length();
  r["odometry_m"] = odometry;
  r["instructions_received"] = st.instruction_ids_seen.size();
  r["instruction_ids"] = st.instruction_ids_seen;
  r["forecasts_received"] = st.forecasts_received;
  r["observations_sent"] = st.observations_sent;
  r["observation_errors"] = st.observation_errors;
  r["last_observation_error"] = st.last_observation_error;
  r["last_stream_error"] = st.last_error;
  r["connects"] = st.connects;
  r["control_steps"] = steps;
  r["steps_with_forecast"] = steps_with_forecast;
  r["forecast_age_ms"] = ages_ms;           // age of the latest forecast at each control step
  r["forecast_latency_ms"] = latencies_ms;  // observation stamp -> forecast received, per forecast
  r["forecast_age_p99_ms"] = Percentile(ages_ms, 0.99);
  r["forecast_latency_p99_ms"] = Percentile(latencies_ms, 0.99);
  r["model_version"] = st.model_version;
  std::ofstream(out_dir + "/" + config.robot_id + ".result.json") << r.dump() << "\n";

  std::vector<Eigen::Vector2d> pts;
  for (const pace::Pose2D& p : trajectory) pts.emplace_back(p.x, p.y);
  pace::sim::RenderScene scene;
  scene.world = &*world;
  auto traj_path = pace::sim::Path::FromPoints(pts);
  if (traj_path.ok()) scene.path = &*traj_path;
  scene.robot = pose;
  scene.g1 = goal;
  if (auto s = pace::sim::RenderPng(scene, {}, out_dir + "/" + config.robot_id + ".png"); !s.ok()) {
    std::cerr << "pace-robot: " << s.ToString() << "\n";
  }
  std::cout << config.robot_id << ": " << outcome << " in " << time_s << " s, "
            << st.instruction_ids_seen.size() << " instructions, " << st.forecasts_received << " forecasts, "
            << steps_with_forecast << "/" << steps << " steps planned with a forecast\n";
  return 0;
}
