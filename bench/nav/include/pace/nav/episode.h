// pace/nav/episode.h — one closed-loop navigation episode of the evaluation (paper section V, Table I).
//
// A disc robot starts at the start of a world's maximum-clearance path, facing along it, and drives with the
// Log-MPPI planner towards the path's end. Every control period (0.1 s) it takes a fresh Level-1 scan of the
// true polygon world and the oracle gives G1 (and, on Level-2 refresh steps, the instructions and G2), as in
// the paper ("the oracle gives instructions and G1 at every step"). The case decides what else the planner
// gets:
//   (a) Level-1 only, goal G1;
//   (b) ground-truth Level-2 map (sim::ComputeLevel2) and ground-truth G2 (oracle);
//   (c) predicted Level-2 map, ground-truth G2;
//   (d) ground-truth Level-2 map, predicted G2;
//   (e) predicted Level-2 map and predicted G2.
// Level-2 (ground truth or forecast, the same rule for every case) is refreshed every
// `level2_period_steps` control periods; in between, the last one is carried into the current robot frame
// (nearest-cell resampling through the world poses), and G2 is kept in the world frame.
// Once G1 is the goal itself (the goal is observed), G2 is dropped in every case: the mission goal is known.
// Outcome: success = within goal_tolerance_m of the goal, no collision, before the time limit
// time_limit_factor * path length / max speed + time_limit_margin_s. A collision is any overlap of the
// robot's disc with a wall of the true world (checked at every integration sub-step); the episode ends there.
//
//   pace::nav::EpisodeConfig config;                  // 3 m/s, tolerance 0.5 m, disc 0.3 m
//   pace::nav::EpisodeSpec spec{&world, &path, &turns, pace::nav::NavCase::kB, /*seed=*/7};
//   pace::StatusOr<pace::nav::EpisodeResult> r = pace::nav::RunEpisode(spec, config, /*forecaster=*/nullptr);
//
// Threading: RunEpisode is reentrant (its planner is its own); a ForecastSource must be callable from
// many threads at once.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pace/core/forecast.h"
#include "pace/core/grid.h"
#include "pace/core/instruction.h"
#include "pace/core/pose.h"
#include "pace/core/status.h"
#include "pace/planner/costmap.h"
#include "pace/planner/goal_field.h"
#include "pace/planner/presets.h"
#include "pace/sim/level2.h"
#include "pace/sim/lidar.h"
#include "pace/sim/oracle.h"
#include "pace/sim/path.h"
#include "pace/sim/world.h"

namespace pace::nav {

enum class NavCase { kA, kB, kC, kD, kE };

char CaseLetter(NavCase c);                     // 'a' .. 'e'
StatusOr<NavCase> CaseFromLetter(char letter);  // 'a' .. 'e' (either case)
bool UsesLevel2(NavCase c);                     // b .. e
bool UsesPredictedMap(NavCase c);               // c, e
bool UsesPredictedSubgoal(NavCase c);           // d, e
inline bool UsesForecast(NavCase c) { return UsesPredictedMap(c) || UsesPredictedSubgoal(c); }

// What the forecaster is asked: the robot's Level-1 map, the oracle's instructions and G1 (robot frame).
struct ForecastQuery {
  OccupancyGrid level1;
  std::vector<Instruction> instructions;
  Eigen::Vector2d g1{0.0, 0.0};
};

// Where forecasts come from (in-process runtime or a pace-server); see forecast_sources.h.
class ForecastSource {
 public:
  virtual ~ForecastSource() = default;
  // Must be safe to call from several threads at once.
  virtual StatusOr<Forecast> Predict(const ForecastQuery& query) = 0;
  // "in-process compact/1", "server 127.0.0.1:50051 compact/1": for logs and the results header.
  virtual std::string Describe() const = 0;
};

struct EpisodeConfig {
  double max_speed_mps = 3.0;  // top speed of the robot and its planner (the paper's 2 and 3 m/s)
  // The robot (planner/presets.h): motion model and limits for the planner and for the simulated robot,
  // which integrates the same model at `substeps` per period with its actuators' rate limits and
  // `actuation_delay_s` (planner/plant.h). Its top speed is max_speed_mps.
  planner::RobotPreset robot = planner::FindRobotPreset("f1tenth").value();
  double actuation_delay_s = 0.0;     // command delay of the simulated robot (0: the preset's own)
  double goal_tolerance_m = 0.5;      // success radius around the path's end
  double robot_radius_m = 0.3;        // disc robot (sim and planner)
  double time_limit_factor = 3.0;     // time limit = factor * path length / max speed + margin
  double time_limit_margin_s = 10.0;  // see time_limit_factor
  double control_period_s = 0.1;      // command held this long (paper: dt 0.1)
  int substeps = 10;                  // plant integration steps and collision checks per period
  int level2_period_steps = 1;        // Level-2 (GT or forecast) refreshed every this many periods
  int num_rollouts = 1024;            // planner rollouts (planner default)
  int horizon_steps = 0;              // planner horizon; 0: the robot preset's (else the planner's 100)
  planner::GoalMetric goal_metric =
      planner::GoalMetric::kGeodesic;  // planner goal distance (planner default)
  int collision_horizon_steps = 0;     // planner cost.collision_horizon_steps (0: whole horizon, the default)
  int avoidable_after_steps = -1;      // planner cost.avoidable_after_steps (< 0: the planner's default)
  int stall_free_horizon_steps = -1;   // planner stall_free_horizon_steps (< 0: the planner's default)
  int stall_free_rollouts = -1;        // planner stall_free_rollouts (< 0: the planner's default; 0: off)
  double reverse_max_mps = -1.0;       // fastest reverse of planner and plant (< 0: the preset's, -v_max)
  double noise_std_v = -1.0;           // planner sampling std of speed, m/s (< 0: the preset's)
  double noise_std_steer = -1.0;       // planner sampling std of steering (rad) or yaw rate (< 0: preset's)
  double goal_cost_factor = -1.0;      // planner goal_field.cost_factor (< 0: the robot preset's)
  double braking_weight = planner::CostWeights{}.braking_weight;  // planner cost.braking_weight (safe speed)
  bool record_trajectory = true;                                  // keep the poses (for the gallery)
  // When set, every control period of every episode appends one row to this CSV (pace-eval-nav --trace):
  // case, link diameter, episode, time, pose, actual speed and steering, command, G1 / G2 in the world
  // frame, whether G2 was used, collision-free rollouts, fallback row, stall recovery. For diagnosis.
  std::string trace_csv;
  sim::LidarConfig lidar;                                    // 1440 beams, 12 m, 240 x 240 at 0.1 m
  sim::Level2Config level2;                                  // frontier spacing 0.5 m
  sim::OracleConfig oracle;                                  // turn detection, G1 / G2 walk
  planner::CostmapConfig costmap = planner::LidarCostmap();  // inflation, unknown and outside 0.2
  // Lethal margin beyond the radius, cells; < 0: the robot preset's (1 for the cars, 0.5 otherwise).
  double lethal_margin_cells = -1.0;

  Status Validate() const;
  double TimeLimit(double path_length_m) const {
    return time_limit_factor * path_length_m / max_speed_mps + time_limit_margin_s;
  }
};

struct EpisodeSpec {
  const sim::World* world = nullptr;      // the true world
  const sim::Path* path = nullptr;        // start = path start, goal = path end
  const sim::PathTurns* turns = nullptr;  // sim::DetectTurns(*path, config.oracle)
  NavCase nav_case = NavCase::kA;
  uint64_t seed = 1;           // planner noise seed
  std::string trace_key = "";  // "speed,link_diameter,episode" of EpisodeConfig::trace_csv rows
};

struct EpisodeResult {
  bool success = false;
  bool collided = false;
  bool timed_out = false;  // neither reached nor collided within the limit
  double time_s = 0.0;     // time of success, collision or limit
  double time_limit_s = 0.0;
  double path_length_m = 0.0;
  double progress_m = 0.0;         // last progress along the path
  double driven_m = 0.0;           // distance the robot drove (odometry), for mean speed = driven_m / time_s
  double final_distance_m = 0.0;   // distance to the goal at the end
  int steps = 0;                   // control periods run
  int forecasts = 0;               // forecaster calls
  double forecast_ms = 0.0;        // total wall time spent waiting for forecasts
  std::vector<Pose2D> trajectory;  // pose at each period start and the last pose (if recorded)
  // The last observation, for failure pictures: robot pose, its Level-1, the Level-2 the planner had
  // (in the robot frame of `last_pose`; empty for case a), and the subgoals in the world frame.
  Pose2D last_pose;
  OccupancyGrid last_level1;
  OccupancyGrid last_level2;
  Eigen::Vector2d last_g1_world{0.0, 0.0};
  std::optional<Eigen::Vector2d> last_g2_world;
};

// Runs one episode. `forecaster` is required for cases c, d, e. Errors only for bad inputs or a failed
// forecast / plan call (a collision or time-out is a result, not an error).
StatusOr<EpisodeResult> RunEpisode(const EpisodeSpec& spec, const EpisodeConfig& config,
                                   ForecastSource* forecaster);

// `grid` (robot frame of `from`) resampled into the robot frame of `to` (both world poses): each cell of
// the result takes the class of the source cell containing its centre, unknown outside the source.
OccupancyGrid CarryGrid(const OccupancyGrid& grid, const Pose2D& from, const Pose2D& to);

// Distance from the grid's origin (the robot) to the nearest occupied cell centre, m; `within_m` when none
// lies within it. The trace's map_clearance_m: the planner keeps it above radius + lethal margin.
double NearestOccupiedCentre(const OccupancyGrid& grid, double within_m);

}  // namespace pace::nav
