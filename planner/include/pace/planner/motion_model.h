// pace/planner/motion_model.h — the robot motion models the planner samples, clamps and rolls out.
//
// Two kinds, each in its own control space (channel 0 is always the signed speed v, m/s):
//   kDiffDrive  differential drive (unicycle): channel 1 is the yaw rate omega, rad/s; it can turn in place.
//               theta' = theta + omega dt, and the position moves along the chord of that arc (below).
//   kAckermann  kinematic bicycle with the reference point on the rear axle: channel 1 is the front-wheel
//               steering angle delta, rad; yaw rate = v tan(delta) / wheelbase, so it cannot turn in place
//               and its tightest turning radius is wheelbase / tan(steer_max).
// Both integrate a step of constant (v, omega) along its arc's chord (the planner's step is dt; the
// simulated robot, plant.h, integrates the same equations at a finer step with its own actuation):
//   phi = omega dt,  x' = x + v dt s(phi) cos(theta + phi / 2),  y' = y + v dt s(phi) sin(theta + phi / 2),
//   s(phi) = max(0, 1 - phi^2 / 24), the series of sin(phi / 2) / (phi / 2) to fourth order.
// The chord's direction is exact; its length is exact to 5e-4 relative for |phi| <= 1 rad. Forward Euler
// (x' = x + v cos(theta) dt) moves along the step's first heading instead: the rollout lags the robot by
// half a step's turn, so after a turn it places the robot up to one step's length (0.3 m at 3 m/s) wide of
// where it is, on the outside; a car planned round a wall tip that way cuts inside its plan.
// Limits, applied per step between consecutive commands (as Nav2's MPPI constrains its controls):
//   v in [v_min, v_max]; v_min < 0 allows reversing, v_min > 0 is a robot that cannot stop (the authors'
//     simulated car runs at 0.5 .. v_max m/s);
//   speeding up (|v| growing) by at most accel_max dt, slowing down by at most decel_max dt (0: unlimited);
//   kDiffDrive: |omega| <= omega_max, |d omega| <= alpha_max dt;
//   kAckermann: |delta| <= steer_max, |d delta| <= steer_rate_max dt.
//
//   pace::planner::MotionModel car = pace::planner::MotionModel::Ackermann(0.33, 0.4189, 3.2);
//   car.v_max_mps = 3.0; car.accel_max_mps2 = car.decel_max_mps2 = 9.51;
//   pace::planner::Control u = pace::planner::ClampControl(car, {5.0, 0.6}, previous, 0.1);  // v 3, delta
//   0.4189 at most pace::Pose2D next = pace::planner::StepModel(car, pose, u, 0.1);
//
// Threading: free functions on values; the batch functions write only the rows they are given, so
// disjoint row ranges may run on different threads.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Core>

#include "pace/core/pose.h"
#include "pace/core/status.h"

namespace pace::planner {

enum class MotionModelKind { kDiffDrive, kAckermann };

// "diff-drive", "ackermann".
const char* MotionModelKindName(MotionModelKind kind);

// A command in the model's own control space: speed v (m/s, negative = reverse) and `steer`, the yaw rate
// omega (rad/s) for kDiffDrive or the steering angle delta (rad, positive = left) for kAckermann.
struct Control {
  double v = 0.0;
  double steer = 0.0;
};

struct MotionModel {
  MotionModelKind kind = MotionModelKind::kDiffDrive;
  double v_min_mps = 0.0;       // slowest speed: 0 = forward only, < 0 reverses, > 0 cannot stop
  double v_max_mps = 2.0;       // top speed
  double accel_max_mps2 = 0.0;  // bound on speeding up (|v| growing) per second; 0 = unlimited
  double decel_max_mps2 = 0.0;  // bound on slowing down (|v| shrinking) per second; 0 = unlimited
  // kDiffDrive
  double omega_max_rps = 2.0;   // |omega| bound
  double alpha_max_rps2 = 0.0;  // |d omega / dt| bound; 0 = unlimited
  // kAckermann
  double wheelbase_m = 0.32;        // rear axle to front axle
  double steer_max_rad = 0.524;     // |delta| bound
  double steer_rate_max_rps = 0.0;  // |d delta / dt| bound; 0 = unlimited

  static MotionModel DiffDrive(double v_max_mps, double omega_max_rps);
  static MotionModel Ackermann(double wheelbase_m, double steer_max_rad, double steer_rate_max_rps);

  bool can_reverse() const { return v_min_mps < 0.0; }
  bool can_turn_in_place() const { return kind == MotionModelKind::kDiffDrive; }
  // Channel-1 bounds: omega_max / alpha_max (kDiffDrive) or steer_max / steer_rate_max (kAckermann).
  double steer_max() const { return kind == MotionModelKind::kDiffDrive ? omega_max_rps : steer_max_rad; }
  double steer_rate_max() const {
    return kind == MotionModelKind::kDiffDrive ? alpha_max_rps2 : steer_rate_max_rps;
  }
  // Yaw rate of a command, rad/s.
  double YawRate(const Control& u) const;
  // The tightest turning radius at speed v > 0, m (0 for a differential drive: it turns in place).
  double MinTurningRadius() const;
  // Distance to slow from speed |v| to the slowest forward speed max(v_min, 0) at decel_max (0 when
  // deceleration is unlimited or |v| is already that slow), m.
  double StoppingDistance(double v) const;

  // Names the first bad field, prefixed with `prefix` (e.g. "planner.model").
  Status Validate(const std::string& prefix = "model") const;
};

// Whether a speed change from `from` to `to` speeds the robot up (|v| grows without changing direction):
// the acceleration bound applies, else the deceleration bound. One rule for the
// rollout's step averages and the plant's actuators. Branch-free for the batch loops.
template <typename T>
inline bool SpeedsUp(T from, T to) {
  return (std::abs(to) > std::abs(from)) & ((to >= T(0)) == (from >= T(0)));
}

// One step of the model along the arc's chord (the header comment).
Pose2D StepModel(const MotionModel& model, const Pose2D& pose, const Control& u, double dt);
// One step of the unicycle (kDiffDrive) along the arc's chord: with phi = omega dt, x += v dt s(phi)
// cos(theta + phi / 2), y += v dt s(phi) sin(theta + phi / 2), theta += phi (the header comment).
Pose2D StepUnicycle(const Pose2D& pose, const Twist2D& u, double dt);

// `u` clamped to the velocity limits and, where set, to the rate limits relative to `previous`.
Control ClampControl(const MotionModel& model, const Control& u, const Control& previous, double dt);

// The body twist of a command (v, yaw rate).
inline Twist2D ToTwist(const MotionModel& model, const Control& u) { return {u.v, model.YawRate(u)}; }

// Batch form. Arrays are rollouts x steps (column-major: one column = one step of every rollout).
// Clamps v and steer in place for rows [k0, k1), sequentially in time (rate limits refer to the previous
// column; column 0 refers to `previous`).
void ClampBatch(const MotionModel& model, const Control& previous, double dt, int k0, int k1,
                Eigen::ArrayXXf& v, Eigen::ArrayXXf& steer);

// Rows [k0, k1) of the yaw rate: omega = steer for kDiffDrive (copied), v tan(steer) / wheelbase for
// kAckermann.
void YawRateBatch(const MotionModel& model, const Eigen::ArrayXXf& v, const Eigen::ArrayXXf& steer, int k0,
                  int k1, Eigen::ArrayXXf& omega);

// The actuators do not jump: a rate-limited channel ramps from the previous command to the new one at its
// rate limit (plant.h) and holds it once there, so over the step it averages
//   u_avg = u_t - (u_t - u_{t-1}) * r / 2,  r = |u_t - u_{t-1}| / (rate_limit * dt) in [0, 1]
// (r = 0 when the channel is unlimited: the step change acts at once). The rollout moves with these step
// averages: v_avg for the distance and, for the yaw rate, steer_avg (kDiffDrive) or
// v_avg tan(steer_avg) / wheelbase (kAckermann). Without this a car at 3 m/s is predicted to turn up to
// 0.15 rad a step more than it does whenever its steering moves at the limit.
// Reports whether the model has any rate limit (else the rollout may use the commands themselves).
bool HasRateLimits(const MotionModel& model);
// Scalar form: the step average of `u` after `previous`, as speed and yaw rate.
Twist2D StepAverageTwist(const MotionModel& model, const Control& previous, const Control& u, double dt);
// Batch form for rows [k0, k1) of clamped commands: v_avg and the yaw rate omega.
void StepAverageBatch(const MotionModel& model, const Control& previous, double dt, const Eigen::ArrayXXf& v,
                      const Eigen::ArrayXXf& steer, int k0, int k1, Eigen::ArrayXXf& v_avg,
                      Eigen::ArrayXXf& omega);

// Rolls rows [k0, k1) out from `start` with the unicycle equations on (v, omega): column t of x, y, theta
// is the state after applying control t. Every model's rollout is this, after YawRateBatch.
void RolloutBatch(const Pose2D& start, double dt, const Eigen::ArrayXXf& v, const Eigen::ArrayXXf& omega,
                  int k0, int k1, Eigen::ArrayXXf& x, Eigen::ArrayXXf& y, Eigen::ArrayXXf& theta);

}  // namespace pace::planner
