#include "pace/nav/episode.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include "pace/core/config.h"
#include "pace/planner/log_mppi.h"
#include "pace/planner/plant.h"

namespace pace::nav {

char CaseLetter(NavCase c) { return static_cast<char>('a' + static_cast<int>(c)); }

StatusOr<NavCase> CaseFromLetter(char letter) {
  const char l = (letter >= 'A' && letter <= 'Z') ? static_cast<char>(letter - 'A' + 'a') : letter;
  if (l < 'a' || l > 'e') {
    return InvalidArgumentError(std::string("case '") + letter + "': expected one of a, b, c, d, e");
  }
  return static_cast<NavCase>(l - 'a');
}

bool UsesLevel2(NavCase c) { return c != NavCase::kA; }
bool UsesPredictedMap(NavCase c) { return c == NavCase::kC || c == NavCase::kE; }
bool UsesPredictedSubgoal(NavCase c) { return c == NavCase::kD || c == NavCase::kE; }

Status EpisodeConfig::Validate() const {
  PACE_RETURN_IF_ERROR(CheckPositive("episode.max_speed_mps", max_speed_mps));
  PACE_RETURN_IF_ERROR(robot.ModelAt(max_speed_mps).Validate("episode.robot(" + robot.name + ")"));
  PACE_RETURN_IF_ERROR(CheckInRange("episode.actuation_delay_s", actuation_delay_s, 0.0, 10.0));
  PACE_RETURN_IF_ERROR(CheckNonNegative("episode.braking_weight", braking_weight));
  PACE_RETURN_IF_ERROR(CheckPositive("episode.goal_tolerance_m", goal_tolerance_m));
  PACE_RETURN_IF_ERROR(CheckPositive("episode.robot_radius_m", robot_radius_m));
  PACE_RETURN_IF_ERROR(CheckPositive("episode.time_limit_factor", time_limit_factor));
  PACE_RETURN_IF_ERROR(CheckInRange("episode.time_limit_margin_s", time_limit_margin_s, 0.0, 1e4));
  PACE_RETURN_IF_ERROR(CheckPositive("episode.control_period_s", control_period_s));
  PACE_RETURN_IF_ERROR(CheckCount("episode.substeps", substeps, 1, 1000));
  PACE_RETURN_IF_ERROR(CheckCount("episode.level2_period_steps", level2_period_steps, 1, 1000));
  PACE_RETURN_IF_ERROR(CheckCount("episode.num_rollouts", num_rollouts, 2, 1 << 16));
  PACE_RETURN_IF_ERROR(CheckCount("episode.collision_horizon_steps", collision_horizon_steps, 0, 100000));
  PACE_RETURN_IF_ERROR(CheckCount("episode.avoidable_after_steps", avoidable_after_steps, -1, 100000));
  if (noise_std_v >= 0.0) PACE_RETURN_IF_ERROR(CheckPositive("episode.noise_std_v", noise_std_v));
  if (noise_std_steer >= 0.0) PACE_RETURN_IF_ERROR(CheckPositive("episode.noise_std_steer", noise_std_steer));
  PACE_RETURN_IF_ERROR(lidar.Validate().WithPrefix("episode.lidar"));
  PACE_RETURN_IF_ERROR(level2.Validate().WithPrefix("episode.level2"));
  PACE_RETURN_IF_ERROR(oracle.Validate().WithPrefix("episode.oracle"));
  PACE_RETURN_IF_ERROR(costmap.Validate("episode.costmap"));
  return Status::Ok();
}

double NearestOccupiedCentre(const OccupancyGrid& grid, double within_m) {
  double best = within_m;
  const std::optional<CellIndex> here = grid.CellOf(0.0, 0.0);
  if (!here) return best;
  const int reach = static_cast<int>(std::ceil(within_m / grid.resolution_m()));
  for (int r = here->row - reach; r <= here->row + reach; ++r) {
    for (int c = here->col - reach; c <= here->col + reach; ++c) {
      if (!grid.InBounds(r, c) || grid.At(r, c) != kOccupied) continue;
      best = std::min(best, grid.CellCenter(r, c).norm());
    }
  }
  return best;
}

OccupancyGrid CarryGrid(const OccupancyGrid& grid, const Pose2D& from, const Pose2D& to) {
  OccupancyGrid out = OccupancyGrid::Filled(grid.width(), grid.height(), grid.resolution_m(), kUnknown);
  // Cell centre of `to`'s grid -> world -> `from`'s frame: one rigid transform per cell.
  const Pose2D rel = from.Inverse().Compose(to);
  const double c = std::cos(rel.theta), s = std::sin(rel.theta);
  for (int r = 0; r < static_cast<int>(grid.height()); ++r) {
    for (int col = 0; col < static_cast<int>(grid.width()); ++col) {
      const Eigen::Vector2d p = grid.CellCenter(r, col);
      const double x = rel.x + c * p.x() - s * p.y();
      const double y = rel.y + s * p.x() + c * p.y();
      const std::optional<CellIndex> src = grid.CellOf(x, y);
      if (src) out.Set(r, col, grid.At(*src));
    }
  }
  return out;
}

StatusOr<EpisodeResult> RunEpisode(const EpisodeSpec& spec, const EpisodeConfig& config,
                                   ForecastSource* forecaster) {
  PACE_RETURN_IF_ERROR(config.Validate());
  if (spec.world == nullptr || spec.path == nullptr || spec.turns == nullptr || spec.path->empty()) {
    return InvalidArgumentError("episode: world, path and turns are required");
  }
  const NavCase nav_case = spec.nav_case;
  if (UsesForecast(nav_case) && forecaster == nullptr) {
    return FailedPreconditionError(std::string("episode: case ") + CaseLetter(nav_case) +
                                   " needs a forecaster (--model or --server)");
  }
  const sim::World& world = *spec.world;
  const sim::Path& path = *spec.path;

  planner::PlannerConfig pc;  // paper settings: std [0.5, 0.1], 10 s at 0.1 s, lambda 0.5, weights 200 / 50
  pc.num_rollouts = config.num_rollouts;
  pc.goal_metric = config.goal_metric;
  pc.dt_s = config.control_period_s;
  pc.seed = spec.seed;
  pc.num_threads = 1;  // episodes run in parallel instead
  config.robot.ApplyTo(pc, config.max_speed_mps);
  if (config.horizon_steps > 0) pc.horizon_steps = config.horizon_steps;
  pc.cost.collision_horizon_steps = config.collision_horizon_steps;
  if (config.avoidable_after_steps >= 0) pc.cost.avoidable_after_steps = config.avoidable_after_steps;
  if (config.stall_free_horizon_steps >= 0) pc.stall_free_horizon_steps = config.stall_free_horizon_steps;
  if (config.stall_free_rollouts >= 0) pc.stall_free_rollouts = config.stall_free_rollouts;
  if (config.reverse_max_mps >= 0.0)
    pc.model.v_min_mps = std::max(pc.model.v_min_mps, -config.reverse_max_mps);
  if (config.noise_std_v >= 0.0) pc.noise.std_v = config.noise_std_v;
  if (config.noise_std_steer >= 0.0) pc.noise.std_omega = config.noise_std_steer;
  if (config.goal_cost_factor >= 0.0) pc.goal_field.cost_factor = config.goal_cost_factor;
  pc.cost.braking_weight = config.braking_weight;
  StatusOr<std::unique_ptr<planner::LogMppiPlanner>> made = planner::LogMppiPlanner::Create(pc);
  if (!made.ok()) return made.status().WithPrefix("episode planner");
  planner::LogMppiPlanner& mppi = **made;
  planner::CostmapConfig costmap_config = config.costmap;
  costmap_config.robot_radius_m = config.robot_radius_m;
  costmap_config.lethal_margin_cells =
      config.lethal_margin_cells >= 0.0 ? config.lethal_margin_cells : config.robot.lethal_margin_cells;

  EpisodeResult res;
  res.path_length_m = path.length();
  res.time_limit_s = config.TimeLimit(path.length());
  const Eigen::Vector2d goal = path.points().back();
  Pose2D pose{path.points().front().x(), path.points().front().y(), path.HeadingAt(0.0)};
  // The simulated robot starts at rest (a car that cannot stop starts at its slowest speed).
  const double delay =
      config.actuation_delay_s > 0.0 ? config.actuation_delay_s : config.robot.actuation_delay_s;
  planner::Plant robot(pc.model, delay);
  PACE_RETURN_IF_ERROR(robot.Validate().WithPrefix("episode"));
  robot.Reset(pose, {std::max(pc.model.v_min_mps, 0.0), 0.0});
  const double dt = config.control_period_s;
  const double h = dt / config.substeps;
  const bool uses_l2 = UsesLevel2(nav_case);

  std::optional<double> s_hint = 0.0;
  OccupancyGrid l2_map;  // Level-2 the planner uses, in the robot frame of l2_pose
  Pose2D l2_pose;
  std::optional<Eigen::Vector2d> g2_world;
  planner::PlanResult plan;
  double t = 0.0;
  std::ostringstream trace;  // EpisodeConfig::trace_csv rows of this episode

  for (int step = 0;; ++step) {
    if (config.record_trajectory) res.trajectory.push_back(pose);
    if ((pose.position() - goal).norm() <= config.goal_tolerance_m) {
      res.success = true;
      break;
    }
    if (t >= res.time_limit_s - 1e-9) {
      res.timed_out = true;
      break;
    }
    OccupancyGrid l1 = sim::SimulateLevel1(world, pose, config.lidar);
    const bool refresh = uses_l2 && step % config.level2_period_steps == 0;
    StatusOr<sim::OracleResult> oracle = InternalError("unset");
    if (refresh) {
      OccupancyGrid gt_l2 = sim::ComputeLevel2(world, pose, l1, config.lidar, config.level2);
      oracle = sim::RunOracle(path, *spec.turns, pose, l1, gt_l2, config.oracle, s_hint);
      if (!oracle.ok()) return oracle.status().WithPrefix("episode oracle");
      std::optional<Forecast> forecast;
      if (UsesForecast(nav_case)) {
        ForecastQuery query{l1, oracle->instructions, oracle->g1};
        const auto t0 = std::chrono::steady_clock::now();
        StatusOr<Forecast> f = forecaster->Predict(query);
        res.forecast_ms +=
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        if (!f.ok()) return f.status().WithPrefix("episode forecast");
        ++res.forecasts;
        forecast = *std::move(f);
      }
      l2_map = UsesPredictedMap(nav_case) ? forecast->level2 : std::move(gt_l2);
      l2_pose = pose;
      g2_world = UsesPredictedSubgoal(nav_case) ? pose.ToWorld(forecast->subgoal) : oracle->g2_world;
    } else {
      // G1 needs Level-1 only: the oracle's walk with Level-1 standing in for Level-2.
      oracle = sim::RunOracle(path, *spec.turns, pose, l1, l1, config.oracle, s_hint);
      if (!oracle.ok()) return oracle.status().WithPrefix("episode oracle");
    }
    s_hint = oracle->progress_s;
    res.progress_m = oracle->progress_s;

    OccupancyGrid l2_here;
    if (uses_l2) l2_here = step % config.level2_period_steps == 0 ? l2_map : CarryGrid(l2_map, l2_pose, pose);
    StatusOr<planner::Costmap> costmap =
        planner::Costmap::FromGrids(l1, uses_l2 ? &l2_here : nullptr, costmap_config);
    if (!costmap.ok()) return costmap.status().WithPrefix("episode costmap");
    planner::Subgoals goals;
    goals.g1 = oracle->g1;
    // Once the goal itself is G1 it is observed: every case drives to it directly.
    const bool goal_observed = oracle->g1_s >= path.length() - 1e-6;
    if (uses_l2 && g2_world && !goal_observed) goals.g2 = pose.ToLocal(*g2_world);
    goals.final_goal = goal_observed;  // the robot parks at its goal (cost_terms.h, "Arrival")

    res.last_pose = pose;
    res.last_g1_world = oracle->g1_world;
    res.last_g2_world = goals.g2 ? g2_world : std::nullopt;
    res.last_level1 = std::move(l1);
    res.last_level2 = std::move(l2_here);

    const planner::PlannerState state{Pose2D{0.0, 0.0, 0.0}, robot.twist(), robot.actual().steer};
    PACE_RETURN_IF_ERROR(mppi.Plan(state, *costmap, goals, &plan).WithPrefix("episode plan"));
    robot.Command(plan.control);
    ++res.steps;
    if (!config.trace_csv.empty()) {
      std::ostringstream& row = trace;
      const Eigen::Vector2d g2w = goals.g2 ? pose.ToWorld(*goals.g2) : Eigen::Vector2d(NAN, NAN);
      row << CaseLetter(nav_case) << "," << spec.trace_key << "," << t << "," << pose.x << "," << pose.y
          << "," << pose.theta << "," << robot.actual().v << "," << robot.actual().steer << ","
          << plan.control.v << "," << plan.control.steer << "," << oracle->g1_world.x() << ","
          << oracle->g1_world.y() << "," << g2w.x() << "," << g2w.y() << "," << plan.g2_used << ","
          << plan.collision_free_rollouts << "," << plan.fallback_rollout << "," << plan.stall_recovery << ","
          << world.DistanceToBoundary(pose.position()) << "," << NearestOccupiedCentre(costmap->merged(), 2.0)
          << "," << plan.trajectory_collision_step << "\n";
    }

    bool ended = false;
    for (int i = 0; i < config.substeps; ++i) {
      robot.Advance(h);
      res.driven_m += std::fabs(robot.actual().v) * h;
      pose = robot.pose();
      t += h;
      if (world.DiscCollides(pose.position(), config.robot_radius_m)) {
        res.collided = true;
        ended = true;
        break;
      }
      if ((pose.position() - goal).norm() <= config.goal_tolerance_m) {
        res.success = true;
        ended = true;
        break;
      }
    }
    if (ended) {
      if (config.record_trajectory) res.trajectory.push_back(pose);
      break;
    }
  }
  if (!config.trace_csv.empty()) {
    // One append per episode (episodes run on several threads): the rows stay together.
    static std::mutex trace_mutex;
    std::lock_guard<std::mutex> lock(trace_mutex);
    const bool fresh = !std::filesystem::exists(config.trace_csv);
    std::ofstream out(config.trace_csv, std::ios::app);
    if (fresh) {
      out << "case,speed,link_diameter,episode,t_s,x,y,theta,v,steer,cmd_v,cmd_steer,g1_x,g1_y,g2_x,g2_y,g2_"
             "used,"
             "free_rollouts,fallback,stall,wall_clearance_m,map_clearance_m,plan_collision_step\n";
    }
    out << trace.str();
    if (!out) return InternalError("episode: cannot write the trace " + config.trace_csv);
  }
  res.time_s = t;
  res.final_distance_m = (pose.position() - goal).norm();
  if (res.success) res.progress_m = path.length();
  return res;
}

}  // namespace pace::nav
