#include "pace/planner/presets.h"

#include "pace/planner/log_mppi.h"

#include <algorithm>

namespace pace::planner {

namespace {
std::vector<RobotPreset> MakePresets() {
  std::vector<RobotPreset> out;
  {
    RobotPreset p;
    p.name = "paper-car";
    p.model = MotionModel::Ackermann(0.32, 0.524, 0.0);
    p.model.v_min_mps = 0.5;
    p.model.v_max_mps = 2.5;
    p.noise.std_v = 0.5;
    p.noise.std_omega = 0.1;  // steering angle, rad (the authors' u_std [0.5, 0.1])
    p.stall_free_horizon_steps = 0;
    p.source =
        "the paper authors' simulation: kinematic bicycle, wheelbase 0.32 m, |delta| <= 0.524 rad, "
        "speed 0.5..v_max, no acceleration limit";
    out.push_back(p);
  }
  {
    RobotPreset p;
    p.name = "f1tenth";
    p.model = MotionModel::Ackermann(0.33, 0.4189, 3.2);
    p.model.v_min_mps = -5.0;
    p.model.v_max_mps = 3.0;
    p.model.accel_max_mps2 = 9.51;
    p.model.decel_max_mps2 = 9.51;
    p.noise.std_v = 0.5;
    p.noise.std_omega = 0.1;
    p.goal_cost_factor = 10.0;
    p.source =
        "f1tenth_gym f110_env.py: wheelbase 0.33 m, |delta| <= 0.4189 rad, |d delta/dt| <= 3.2 rad/s, "
        "|a| <= 9.51 m/s^2, v -5..20 m/s";
    out.push_back(p);
  }
  {
    RobotPreset p;
    p.name = "diff-drive";
    p.model = MotionModel::DiffDrive(2.0, 1.9);
    p.model.v_min_mps = -0.35;
    p.model.accel_max_mps2 = 3.0;
    p.model.decel_max_mps2 = 3.0;
    p.model.alpha_max_rps2 = 3.5;
    // It stops within 1.5 m at 3 m/s and turns in place: knowing the map never slowed it (planner/README.md,
    // "Collisions the robot can still avoid"), and the scan cost it an episode and a fleet-demo robot.
    p.avoidable_after_steps = 0;
    p.source =
        "Nav2 MPPI controller defaults: vx -0.35..max, |wz| <= 1.9 rad/s, ax +-3 m/s^2, "
        "az 3.5 rad/s^2";
    out.push_back(p);
  }
  {
    RobotPreset p;
    p.name = "ideal-unicycle";
    p.model = MotionModel::DiffDrive(2.0, 2.0);
    p.lethal_margin_cells = kLidarLethalMarginCells;  // the first version's, for comparison
    p.horizon_steps = 0;                              // the first version's 10 s, likewise
    p.avoidable_after_steps = 0;
    p.source = "unlimited unicycle (v 0..max, |omega| <= 2 rad/s, instant changes), for comparison";
    out.push_back(p);
  }
  return out;
}
}  // namespace

const std::vector<RobotPreset>& RobotPresets() {
  static const std::vector<RobotPreset> presets = MakePresets();
  return presets;
}

std::string RobotPresetNames() {
  std::string names;
  for (const RobotPreset& p : RobotPresets()) names += (names.empty() ? "" : ", ") + p.name;
  return names;
}

StatusOr<RobotPreset> FindRobotPreset(const std::string& name) {
  for (const RobotPreset& p : RobotPresets()) {
    if (p.name == name) return p;
  }
  return NotFoundError("robot preset '" + name + "': expected one of " + RobotPresetNames());
}

MotionModel RobotPreset::ModelAt(double v_max_mps) const {
  MotionModel m = model;
  if (v_max_mps > 0.0) m.v_max_mps = v_max_mps;
  // The top speed bounds reversing too: f1tenth's hardware allows -5 m/s, and a planner allowed that
  // backed through a 3 m/s evaluation at 5 m/s.
  m.v_min_mps = std::max(m.v_min_mps, -m.v_max_mps);
  return m;
}

void RobotPreset::ApplyTo(PlannerConfig& config, double v_max_mps) const {
  config.model = ModelAt(v_max_mps);
  if (horizon_steps > 0) config.horizon_steps = horizon_steps;
  config.stall_free_horizon_steps = std::min(stall_free_horizon_steps, config.horizon_steps);
  config.cost.avoidable_after_steps = avoidable_after_steps;
  config.goal_field.cost_factor = goal_cost_factor;
  config.noise.std_v = noise.std_v;
  config.noise.std_omega = noise.std_omega;
  config.noise.lognormal_sigma = noise.lognormal_sigma;
}

}  // namespace pace::planner
