// pace/planner/unicycle.h — the differential-drive (unicycle) model the planner rolls out.
//
// State (x, y, theta) in the planner's frame (the frame of the latest grid, see pace/planner/log_mppi.h),
// control (v, omega). Forward Euler at dt, the model of REFERENCE section 3:
//   x' = x + v cos(theta) dt,  y' = y + v sin(theta) dt,  theta' = theta + omega dt.
// Limits: v in [v_min, v_max], |omega| <= omega_max, and optionally |dv| <= a_max dt and
// |domega| <= alpha_max dt between consecutive commands.
//
//   pace::planner::UnicycleLimits limits;                  // 0..2 m/s, |omega| <= 2 rad/s
//   pace::Twist2D u = pace::planner::ClampTwist(limits, {3.0, 0.5}, previous, 0.1);   // v -> 2.0
//   pace::Pose2D next = pace::planner::StepUnicycle(pose, u, 0.1);
//
// Threading: free functions on values; the batch functions write only the rows they are given, so
// disjoint row ranges may run on different threads.
#pragma once

#include <string>

#include <Eigen/Core>

#include "pace/core/pose.h"
#include "pace/core/status.h"

namespace pace::planner {

struct UnicycleLimits {
  double v_min_mps = 0.0;         // slowest speed; 0 = forward only, negative allows reversing
  double v_max_mps = 2.0;         // top speed (the paper's experiments run at 2 and 3 m/s)
  double omega_max_rps = 2.0;     // |omega| bound
  double accel_max_mps2 = 0.0;    // |dv/dt| bound between consecutive commands; 0 = unlimited
  double alpha_max_rps2 = 0.0;    // |domega/dt| bound between consecutive commands; 0 = unlimited

  // Names the first bad field, prefixed with `prefix` (e.g. "planner.limits").
  Status Validate(const std::string& prefix = "limits") const;
};

// One forward-Euler step of the unicycle.
Pose2D StepUnicycle(const Pose2D& pose, const Twist2D& u, double dt);

// `u` clamped to the velocity limits and, when enabled, to the acceleration limits relative to `previous`.
Twist2D ClampTwist(const UnicycleLimits& limits, const Twist2D& u, const Twist2D& previous, double dt);

// Batch form. Arrays are rollouts x steps (column-major: one column = one step of every rollout).
// Clamps v, omega in place for rows [k0, k1), sequentially in time (acceleration limits refer to the
// previous column; column 0 refers to `previous`).
void ClampBatch(const UnicycleLimits& limits, const Twist2D& previous, double dt, int k0, int k1,
                Eigen::ArrayXXf& v, Eigen::ArrayXXf& omega);

// Rolls rows [k0, k1) out from `start`: column t of x, y, theta is the state after applying control t.
void RolloutBatch(const Pose2D& start, double dt, const Eigen::ArrayXXf& v, const Eigen::ArrayXXf& omega,
                  int k0, int k1, Eigen::ArrayXXf& x, Eigen::ArrayXXf& y, Eigen::ArrayXXf& theta);

}  // namespace pace::planner
