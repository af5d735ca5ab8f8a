// pace/planner/kinematic_sim.h — a small kinematic simulator to run the planner in closed loop.
//
// The robot is a disc of radius r driven by unicycle commands; it collides when the disc overlaps an
// occupied cell's square (exact disc-square test, independent of the costmap's inflation). The world is
// static and fully given as one grid, which also serves as the planner's map: the planner's frame is the
// grid's frame and the robot's pose in it is passed every period (the "pose relative to the grid" form
// of the planner API). Each control period the command is held and integrated in `substeps` steps
// (StepUnicycle).
//
//   pace::planner::ClosedLoopConfig sim;                    // 0.1 s period, 30 s budget
//   auto run = pace::planner::RunClosedLoop(*planner, costmap, world, 0.3, start, {}, goals, sim);
//   if (run.ok() && run->reached && !run->collided) ...
//
// Threading: RunClosedLoop drives one planner from the calling thread.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "pace/core/grid.h"
#include "pace/core/pose.h"
#include "pace/core/status.h"
#include "pace/planner/cost_terms.h"
#include "pace/planner/costmap.h"
#include "pace/planner/log_mppi.h"

namespace pace::planner {

// A fully known world for closed-loop runs: a width x height grid at resolution_m (robot-frame convention of
// pace/core/grid.h), free where `free(x, y)` holds at the cell centre, occupied elsewhere.
OccupancyGrid GridWorld(const std::function<bool(double, double)>& free, uint32_t width = 240,
                        uint32_t height = 240, float resolution_m = 0.1f);

// True when a disc of `radius` at (x, y) overlaps an occupied cell of `world` (cells outside the grid are
// free: the simulated world is the grid).
bool DiscCollides(const OccupancyGrid& world, double x, double y, double radius);

struct ClosedLoopConfig {
  double control_period_s = 0.1;  // time each command is held
  int substeps = 10;              // integration steps of the simulation per period
  double max_time_s = 30.0;       // the run stops (not reached) after this
  double goal_tolerance_m = 0.3;  // reached when within this of the final goal (G2, else G1)
  double stop_speed_mps = 0.05;   // a run also ends when the commanded |v| stays below this ...
  double still_time_s = 0.0;      // ... for this long (0: never ends that way)

  Status Validate() const;
};

struct ClosedLoopResult {
  bool reached = false;
  bool collided = false;
  double time_s = 0.0;
  std::vector<Pose2D> path;       // pose at the start of each period, then the last pose
  std::vector<Twist2D> commands;  // command applied in each period
  double max_speed_mps = 0.0;
  Status first_plan_error;  // OK unless a Plan() call failed (the run stops there)
};

StatusOr<ClosedLoopResult> RunClosedLoop(LogMppiPlanner& planner, const Costmap& costmap,
                                         const OccupancyGrid& world, double robot_radius_m,
                                         const Pose2D& start, const Twist2D& start_velocity,
                                         const Subgoals& goals, const ClosedLoopConfig& config);

}  // namespace pace::planner
