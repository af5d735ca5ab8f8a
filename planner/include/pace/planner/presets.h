// pace/planner/presets.h — named robots: a motion model with its limits, the planner noise that suits
// its control space, its footprint and actuation delay, and where the numbers come from.
//
//   paper-car       the paper's authors' simulated car: kinematic bicycle, wheelbase 0.32 m, steering
//                   |delta| <= 0.524 rad, speed 0.5 .. v_max (it can neither stop nor reverse), the
//                   commanded speed applied at once (their navigation experiments' dynamics and config).
//   f1tenth         F1TENTH hardware limits (f1tenth_gym, f110_env.py): wheelbase 0.33 m, |delta| <= 0.4189
//                   rad, |d delta/dt| <= 3.2 rad/s, |a| <= 9.51 m/s^2 (below v_switch 7.319 m/s, so the
//                   whole range used here), reverse down to -5 m/s.
//   diff-drive      Nav2's MPPI controller defaults (optimizer.cpp; the velocity smoother agrees):
//                   v -0.35 .. v_max, |omega| <= 1.9 rad/s, |a| <= 3 m/s^2, |alpha| <= 3.5 rad/s^2.
//   ideal-unicycle  the unlimited unicycle this project used first: v 0 .. v_max, |omega| <= 2 rad/s,
//                   speed and yaw rate change at once. Kept for comparison: it stops and pivots for free,
//                   so occluded corners cost it nothing.
// Every preset is a disc of radius 0.3 m for collision (the F1TENTH car is 0.58 x 0.31 m), and v_max is
// set by the caller (the evaluation's --speeds); `v_max_mps` here is the preset's default top speed.
//
//   auto robot = pace::planner::FindRobotPreset("f1tenth");
//   if (!robot.ok()) return robot.status();              // names the presets there are
//   pace::planner::PlannerConfig pc; robot->ApplyTo(pc, /*v_max_mps=*/3.0);
#pragma once

#include <string>
#include <vector>

#include "pace/core/status.h"
#include "pace/planner/costmap.h"
#include "pace/planner/motion_model.h"
#include "pace/planner/noise.h"

namespace pace::planner {

struct PlannerConfig;

struct RobotPreset {
  std::string name;
  MotionModel model;            // limits; v_max_mps is the default top speed
  NoiseConfig noise;            // std of (v, steer) for the planner
  double robot_radius_m = 0.3;  // collision disc
  // Costmap lethal margin beyond the radius on LiDAR-built maps, in cells (costmap.h). One cell: with half
  // of one (kLidarLethalMarginCells) the cars and diff-drive alike grazed thin wall tips, ground truth
  // included (planner/README.md, "Robot presets"; bench/results/nav-diff-drive-margin). Only
  // ideal-unicycle keeps half a cell, the first version's, so its tables stay comparable.
  double lethal_margin_cells = 1.0;
  double actuation_delay_s = 0.0;  // the simulated robot's command delay (plant.h)
  // Planner horizon at dt 0.1 (0: the planner's default, the paper's 100 = 10 s). 4 s for every preset but
  // ideal-unicycle (the first version's 10 s, for comparison): 4 s at 3 m/s is the 12 m half-width of the
  // Level-1 map, and a 10 s rollout, 30 m long, nearly always meets a wall somewhere, which made the update
  // prefer slow rollouts. Measured on 200 paired episodes a cell, f1tenth 3 m/s: 6.6% faster with Level-1
  // alone, 9.0% with ground truth, success unchanged or up (planner/README.md, "Robot presets").
  int horizon_steps = 40;
  // PlannerConfig::stall_free_horizon_steps: 1 s for a robot that can stop, turn in place or reverse (its
  // recovery rows get it out); the whole horizon for a car that can do none of these (paper-car), whose
  // only way out of a spot where every rollout meets a wall is stall recovery's short collision
  // horizon (planner/README.md, "Stall recovery").
  int stall_free_horizon_steps = 10;
  // PlannerConfig::cost.avoidable_after_steps: a collision the robot can still brake out of after 2 s ends
  // the rollout instead of paying the collision cost. 20 for the cars, whose known walls far ahead made
  // them slower; 0 (off) for diff-drive and the ideal unicycle, which stop and turn in place
  // (planner/README.md, "Collisions the robot can still avoid").
  int avoidable_after_steps = 20;
  // PlannerConfig::goal_field.cost_factor: the geodesic goal field's speed factor 1 + k * cell cost. 10 for
  // f1tenth, whose shortest paths hugged wall tips it then could not turn round with its 0.74 m radius;
  // 1 (the planner's default) for the others (planner/README.md, "Paths a car can follow").
  double goal_cost_factor = 1.0;
  std::string source;  // where the limits come from

  // The preset's model, noise and horizon into `config`, with top speed v_max_mps (> 0; keeps the
  // preset's when 0). The top speed also bounds reversing: v_min >= -v_max.
  void ApplyTo(PlannerConfig& config, double v_max_mps = 0.0) const;
  // The model with top speed v_max_mps (the preset's own when 0).
  MotionModel ModelAt(double v_max_mps) const;
};

const std::vector<RobotPreset>& RobotPresets();
// "paper-car, f1tenth, diff-drive, ideal-unicycle".
std::string RobotPresetNames();
// NOT_FOUND naming the presets there are.
StatusOr<RobotPreset> FindRobotPreset(const std::string& name);

}  // namespace pace::planner
