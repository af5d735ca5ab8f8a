// pace-eval-nav: closed-loop navigation evaluation, the paper's Table I (see bench/README.md).
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "pace/nav/evaluation.h"
#ifdef PACE_NAV_WITH_FORECASTER
#include "pace/nav/forecast_sources.h"
#endif

namespace {

std::atomic<bool> g_interrupt{false};
extern "C" void OnSignal(int) { g_interrupt = true; }

pace::StatusOr<Eigen::Vector2d> ParsePoint(const std::string& text, const std::string& flag) {
  double x = 0, y = 0;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf%c", &x, &y, &extra) != 2) {
    return pace::InvalidArgumentError(flag + " '" + text + "': expected x,y in metres");
  }
  return Eigen::Vector2d(x, y);
}

}  // namespace

int main(int argc, char** argv) {
  pace::nav::EvalConfig config;
  std::string start, goal, model_dir, server;
  int forecast_batch = 8;
  std::string precision = "auto";
  bool no_progress = false;
  CLI::App app{
      "pace-eval-nav: success rates of Level-1-only and forecast-assisted navigation (paper Table I)"};
  // An option whose default --help shows.
  const auto opt = [&app](const std::string& name, auto& value, const std::string& help) {
    return app.add_option(name, value, help)->capture_default_str();
  };
  app.add_option("--out", config.out_dir,
                 "output directory (episodes.csv, results.md, success.png, pace.png, gallery/)")
      ->required();
  opt("--cases", config.cases, "cases to run, letters of abcde");
  opt("--speeds", config.speeds, "maximum speeds, m/s")->delimiter(',');
  opt("--link-diameters", config.link_diameters, "link diameters")->delimiter(',');
  opt("--episodes", config.episodes, "episodes per link diameter and speed");
  app.add_option("--data", config.data_dir, "pace-datagen dataset (its test split); default: fresh worlds");
  opt("--world-seed", config.world_seed, "seed of fresh worlds (without --data)");
  opt("--worlds-per-ld", config.worlds_per_link_diameter, "fresh worlds per link diameter");
  app.add_option("--model", model_dir, "exported model directory, in-process forecasts (cases c-e)");
  app.add_option("--server", server, "HOST:PORT of a running pace-server, forecasts over gRPC (cases c-e)");
  opt("--forecast-batch", forecast_batch, "in-process: most queries per forward pass (1: bit-reproducible)");
  app.add_option("--precision", precision,
                 "in-process: auto (bf16 where the CPU has AVX-512 BF16 or AMX, as pace-server) or fp32 "
                 "(to add to a table run in fp32 on another CPU)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "fp32"}));
  opt("--threads", config.threads, "parallel episodes (0: all cores)");
  opt("--seed", config.seed, "episode seed");
  opt("--level2-period", config.episode.level2_period_steps,
      "refresh Level-2 (ground truth or forecast) every N control periods");
  opt("--goal-tolerance", config.episode.goal_tolerance_m, "success radius, m");
  opt("--gallery", config.gallery_max, "failed episodes drawn at most");
  app.add_option("--world", config.world_file, "external world: pace.world JSON or ROS map_server YAML");
  app.add_option("--start", start, "start x,y for --world (metres, world frame)");
  app.add_option("--goal", goal, "goal x,y for --world");
  app.add_flag("--no-progress", no_progress, "no progress bar");
  opt("--lethal-margin", config.episode.lethal_margin_cells,
      "costmap lethal distance beyond the robot radius, in cells (< 0: the robot preset's)");
  opt("--collision-horizon", config.episode.collision_horizon_steps,
      "planner steps within which a collision pays the full collision cost (0: all; planner/README.md)");
  opt("--avoidable-after", config.episode.avoidable_after_steps,
      "planner steps after which a collision the rollout can still brake out of along its path "
      "ends the rollout instead of paying the collision cost (0: off; < 0: the planner's default; "
      "planner/README.md)");
  opt("--stall-free-horizon", config.episode.stall_free_horizon_steps,
      "planner steps within which a rollout must stay collision-free to count towards stall "
      "recovery's free-rollout rule (0: whole horizon; < 0: the planner's default)");
  opt("--stall-free-rollouts", config.episode.stall_free_rollouts,
      "stall recovery's free-rollout rule: on below this many free rollouts (0: off; < 0: the "
      "planner's default)");
  opt("--reverse-max", config.episode.reverse_max_mps,
      "fastest reverse of the planner and the simulated robot, m/s (< 0: the preset's, down to "
      "minus the top speed)");
  opt("--noise-v", config.episode.noise_std_v,
      "planner sampling std of the speed, m/s (< 0: the robot preset's)");
  opt("--noise-steer", config.episode.noise_std_steer,
      "planner sampling std of the steering angle (cars, rad) or yaw rate (rad/s) (< 0: the robot "
      "preset's)");
  opt("--goal-cost-factor", config.episode.goal_cost_factor,
      "geodesic goal field: speed factor 1 + k * cell cost, so paths keep away from walls (< 0: the "
      "robot preset's; planner/goal_field.h)");
  bool keep_far_faces_open = false;
  app.add_flag("--no-extend-observed", keep_far_faces_open,
               "with a Level-2, do not close the cells Level-1 left unknown next to an observed wall "
               "(planner/costmap.h, extend_observed_obstacles)");
  app.add_option("--trace", config.episode.trace_csv,
                 "append one row per control period of every episode to this CSV (diagnosis; small runs)");
  opt("--horizon", config.episode.horizon_steps, "planner horizon in 0.1 s steps (0: the robot preset's)");
  std::string robot = "f1tenth";
  opt("--robot", robot, "robot preset: " + pace::planner::RobotPresetNames() + " (planner/presets.h)");
  opt("--actuation-delay", config.episode.actuation_delay_s,
      "command delay of the simulated robot, s (0: the preset's)");
  opt("--braking-weight", config.episode.braking_weight,
      "planner braking (safe-speed) weight, 0 disables (planner/README.md, \"Safe speed\")");
  std::string goal_metric = "geodesic";
  opt("--goal-metric", goal_metric, "planner goal distance: geodesic or euclidean")
      ->check(CLI::IsMember({"geodesic", "euclidean"}));
  CLI11_PARSE(app, argc, argv);
  {
    auto preset = pace::planner::FindRobotPreset(robot);
    if (!preset.ok()) {
      std::fprintf(stderr, "pace-eval-nav: --robot: %s\n", preset.status().ToString().c_str());
      return 2;
    }
    config.episode.robot = *preset;
  }
  config.episode.goal_metric = goal_metric == "euclidean" ? pace::planner::GoalMetric::kEuclidean
                                                          : pace::planner::GoalMetric::kGeodesic;
  config.progress = !no_progress;
  if (keep_far_faces_open) config.episode.costmap.extend_observed_obstacles = false;
  if (!start.empty()) {
    auto p = ParsePoint(start, "--start");
    if (!p.ok()) {
      std::fprintf(stderr, "pace-eval-nav: %s\n", p.status().ToString().c_str());
      return 2;
    }
    config.start = *p;
  }
  if (!goal.empty()) {
    auto p = ParsePoint(goal, "--goal");
    if (!p.ok()) {
      std::fprintf(stderr, "pace-eval-nav: %s\n", p.status().ToString().c_str());
      return 2;
    }
    config.goal = *p;
  }

  std::unique_ptr<pace::nav::ForecastSource> forecaster;
#ifdef PACE_NAV_WITH_FORECASTER
  if (!model_dir.empty() && !server.empty()) {
    std::fprintf(stderr, "pace-eval-nav: give --model or --server, not both\n");
    return 2;
  }
  if (!model_dir.empty()) {
    pace::nav::InProcessOptions o;
    o.model_dir = model_dir;
    o.max_batch_size = forecast_batch;
    o.force_fp32 = precision == "fp32";
    auto f = pace::nav::InProcessForecaster::Create(o);
    if (!f.ok()) {
      std::fprintf(stderr, "pace-eval-nav: %s\n", f.status().ToString().c_str());
      return 1;
    }
    forecaster = *std::move(f);
  } else if (!server.empty()) {
    auto f = pace::nav::RemoteForecaster::Create(server);
    if (!f.ok()) {
      std::fprintf(stderr, "pace-eval-nav: %s\n", f.status().ToString().c_str());
      return 1;
    }
    forecaster = *std::move(f);
  }
#else
  if (!model_dir.empty() || !server.empty()) {
    std::fprintf(
        stderr, "pace-eval-nav: built without the forecaster (PACE_BUILD_MODELS / PACE_BUILD_SERVICE off)\n");
    return 2;
  }
#endif
  if (forecaster) config.forecaster_name = forecaster->Describe();
  // Ctrl-C / SIGTERM: finish the running episodes, write the report of what is done (a rerun resumes).
  config.interrupt = &g_interrupt;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  pace::Status s = pace::nav::RunEvaluation(config, forecaster.get());
  if (!s.ok()) {
    std::fprintf(stderr, "pace-eval-nav: %s\n", s.ToString().c_str());
    return 1;
  }
  std::printf("pace-eval-nav: wrote %s/results.md, episodes.csv, success.png, pace.png, gallery/\n",
              config.out_dir.c_str());
  return 0;
}
