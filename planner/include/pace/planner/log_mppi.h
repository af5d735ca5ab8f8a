// pace/planner/log_mppi.h — the Log-MPPI local planner a robot client calls once per control period.
//
// Frame: everything is in the robot frame of the grid the costmap was built from (pace/core/grid.h).
// Grids arrive robot-centred, so right after a new grid the robot's pose is (0, 0, 0); between grids the
// client passes its pose relative to that grid (odometry since the observation). Subgoals G1 / G2 and the
// returned trajectory are in the same frame. The warm-started control sequence is body-frame (v, steer),
// so it carries over unchanged when the grid, and with it the frame, is replaced.
//
// One Plan() call = `iterations_per_plan` Log-MPPI iterations (Mohamed et al., RA-L 2022):
//   1. K rollouts of N steps in the motion model's own control space (pace/planner/motion_model.h: speed
//      and yaw rate for a differential drive, speed and steering angle for a car): rollout 0 is the
//      nominal sequence U itself (noise-free), the next rows the recovery rollouts
//      (PlannerConfig::recovery_rollouts, pace/planner/recovery.h: turn in place or at full lock, back
//      up, or stop), the rest U + du with du normal-log-normal (pace/planner/noise.h); every sampled
//      sequence is clamped to the model's limits and rolled out along each step's arc chord.
//   2. Cost S_k per rollout: CostPipeline::Score on the batch (pace/planner/cost_terms.h).
//   3. Weights w_k = exp(-(S_k - min S) / lambda) / sum_j exp(-(S_j - min S) / lambda).
//   4. U <- sum_k w_k V_k, with V_k the clamped sampled sequence U + du_k (clamping first keeps the update
//      a convex combination of feasible sequences, hence feasible).
//   5. Savitzky-Golay smoothing of each channel of U, then one more clamp (smoothing may overshoot).
//   6. Safe fallback (PlannerConfig::safe_fallback): if the rollout of U hits a lethal cell within
//      fallback_steps, U becomes the cheapest collision-free sampled rollout.
// The command is U[0]; the trajectory is the rollout of U; then U shifts by one step (the last control
// repeats) to warm-start the next call. The very first call (and the first after Reset()) starts from U
// filled with the current command instead of zeros, so a robot at speed is not braked by a cold start.
//
//   auto planner = pace::planner::LogMppiPlanner::Create(pace::planner::PlannerConfig{});
//   if (!planner.ok()) return planner.status();
//   pace::planner::PlanResult result;
//   PACE_RETURN_IF_ERROR((*planner)->Plan({pose, last_command}, costmap, {g1, g2}, &result));
//   robot.Send(result.command);          // a car: result.control (speed, steering angle)
//
// Threading: a planner object belongs to one caller thread. With num_threads > 1 it owns a persistent
// pool; rollouts are split into fixed 64-row blocks and the noise of row k is a function of (seed,
// iteration, k, step) alone, so results are bit-identical for a given seed whatever the thread count.
// Plan() does not allocate once `result` has been used for one call (tests/planner/allocation_test.cpp).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pace/core/pose.h"
#include "pace/core/status.h"
#include "pace/planner/cost_terms.h"
#include "pace/planner/costmap.h"
#include "pace/planner/goal_field.h"
#include "pace/planner/motion_model.h"
#include "pace/planner/noise.h"
#include "pace/planner/recovery.h"
#include "pace/planner/savitzky_golay.h"

namespace pace::planner {

namespace internal {
class ThreadPool;
}

struct PlannerConfig {
  int num_rollouts = 1024;      // K; why 1024 and what it costs: planner/README.md, "Performance"
  int horizon_steps = 100;      // N (paper: 10 s at 0.1 s)
  double dt_s = 0.1;            // integration and control step, s (paper: 0.1)
  double lambda = 0.5;          // temperature (paper: 0.5)
  int iterations_per_plan = 1;  // Log-MPPI iterations per Plan() call
  int sg_window = 9;            // Savitzky-Golay window (odd), samples; 0 disables smoothing
  int sg_order = 2;             // Savitzky-Golay polynomial order
  int num_threads = 1;          // rollout threads, the caller included
  uint64_t seed = 1;            // noise seed
  NoiseConfig noise;            // std [0.5, 0.1] (paper) of (v, steer), log-normal multiplier
  MotionModel model;            // kind and limits (default: forward-only differential drive, 2 m/s, 2 rad/s)
  CostSettings cost;            // per term (cost_terms.h): goal 200, obstacle 50 (paper) and the rest
  // Distance in the goal and terminal terms: geodesic over the costmap (goal_field.h) or straight line.
  // Geodesic is the default: the straight line traps the robot in front of walls when G2 lies round a
  // corner (planner/README.md, "Goal metric").
  GoalMetric goal_metric = GoalMetric::kGeodesic;
  GoalFieldConfig goal_field;  // raster and speed factor of the geodesic field
  // Geodesic metric only: use G2 only when it is consistent with G1 (planner/README.md, "G2 check"): the
  // field of G2 reaches the robot and G1, and G1 is closer to G2 than the robot is (G1 lies on the way).
  // Otherwise plan on G1 alone; PlanResult::g2_used says which. It assumes G1 is given anew as the robot
  // advances (the farthest observed point of the way, as the oracle and the robot client give it): a fixed
  // G1 that the robot has passed fails the check, so disable it for fixed goals.
  bool check_g2 = true;
  // Recovery rollouts (planner/README.md, "Recovery"; rows in recovery.h): rows 1.. of every iteration are
  // not U + noise but "turn in place (a car: full lock; and back up where it can reverse), then resume
  // U", and one row that stops (or slows to v_min) for the whole horizon. Noise around U cannot find
  // these: with a v std of 0.5 m/s and an omega std of 0.1 rad/s every sample of a robot at 3 m/s in
  // front of a wall still runs into it.
  bool recovery_rollouts = true;
  // Safe fallback: when the rollout of the optimised U reaches a lethal cell within fallback_steps (before
  // arrival at a final goal), U is replaced by the cheapest sampled rollout that never does, or, when every
  // rollout does, by the one that does latest if that is later than U. PlanResult::fallback_rollout says
  // which. A collision further ahead is left to the next periods' re-planning: in a room smaller than the
  // 10 s horizon most rollouts meet a wall somewhere, and replacing U for those made the robot creep.
  bool safe_fallback = true;
  int fallback_steps = 10;  // 1 s at dt 0.1: 3 m at 3 m/s
  // Stall recovery (planner/README.md, "Recovery"): after stall_after_steps consecutive calls with the
  // robot slower than stall_speed_mps (and not parked within 2 goal tolerances of a final goal), the next
  // stall_hold_steps calls charge collisions as cost.collision_horizon_steps = stall_horizon_steps does:
  // in full only within the first 3 s. Why: in a tight turn every moving rollout meets a wall somewhere in
  // the 10 s horizon, standing still is the only collision-free rollout, and the robot never leaves. 0
  // disables. PlanResult::stall_recovery says when it is on.
  int stall_after_steps = 20;  // 2 s at dt 0.1
  double stall_speed_mps = 0.1;
  int stall_horizon_steps = 30;  // 3 s
  int stall_hold_steps = 30;     // 3 s
  // Also a stall: the previous call found fewer than this many collision-free rollouts (a corridor where
  // nearly every rollout meets a wall within 10 s). 0: speed only.
  int stall_free_rollouts = 16;
  // The horizon of that count, steps: a rollout counts as collision-free when its first collision comes
  // at or after this step (0: the whole horizon). 1 s, not the whole horizon: with a known map ahead (a
  // Level-2) nearly every 10 s rollout meets a wall somewhere, the rule stayed on and a car that knew more
  // shuffled where one on Level-1 alone drove (planner/README.md, "Stall recovery").
  int stall_free_horizon_steps = 10;  // 1 s at dt 0.1

  Status Validate() const;
};

// The robot's state at the start of the control period, in the grid's frame.
struct PlannerState {
  Pose2D pose;       // pose relative to the grid the costmap was built from
  Twist2D velocity;  // the speed and yaw rate being executed (reference for the rate limits and control cost)
  double steering_rad = 0.0;  // kAckermann: the steering angle being executed (velocity.omega is ignored)
  // The command being executed in the model's control space.
  Control control(const MotionModel& model) const {
    return {velocity.v, model.kind == MotionModelKind::kAckermann ? steering_rad : velocity.omega};
  }
};

struct PlanResult {
  Twist2D command;                     // U[0] as speed and yaw rate: send this now (a differential drive)
  Control control;                     // U[0] in the model's control space (a car: speed and steering angle)
  std::vector<Pose2D> trajectory;      // N + 1 poses: the state, then the rollout of the optimised U
  std::vector<Twist2D> controls;       // the N optimised controls (before the warm-start shift)
  double min_cost = 0.0;               // cheapest sampled rollout's cost
  int collision_free_rollouts = 0;     // sampled rollouts without a lethal cell, of K
  double effective_samples = 0.0;      // 1 / sum w_k^2: how many rollouts the update really averaged
  int trajectory_collision_step = -1;  // first step of `trajectory` on a lethal cell, -1 when none
  bool g2_used = false;                // a G2 was given and passed the check (PlannerConfig::check_g2)
  int fallback_rollout = -1;  // the sampled rollout that replaced U (PlannerConfig::safe_fallback), -1: none
  bool stall_recovery = false;  // this call used the stall-recovery collision horizon (PlannerConfig)
};

// w_k = exp(-(S_k - min S) / lambda), normalised to sum 1, in place; returns min S. Non-finite costs get
// weight 0; if every cost is non-finite the weights are uniform.
double ComputeWeights(const Eigen::ArrayXf& costs, double lambda, Eigen::ArrayXf& weights);

class LogMppiPlanner {
 public:
  static StatusOr<std::unique_ptr<LogMppiPlanner>> Create(const PlannerConfig& config);
  ~LogMppiPlanner();

  // One control period. Errors (INVALID_ARGUMENT) for a non-finite state or subgoal or an empty costmap;
  // `result` is then left untouched.
  Status Plan(const PlannerState& state, const Costmap& costmap, const Subgoals& goals, PlanResult* result);

  // Forgets the warm start and restarts the noise stream at iteration 0. The next Plan() starts from U
  // filled with the robot's current command (clamped), as the first Plan() after Create() does.
  void Reset();

  const PlannerConfig& config() const { return config_; }
  // The current (shifted) control sequence, N x 1 each.
  const Eigen::ArrayXf& nominal_v() const { return u_v_; }
  const Eigen::ArrayXf& nominal_omega() const { return u_w_; }
  // Per-rollout costs and weights of the last iteration (K values): for tests and diagnostics.
  const Eigen::ArrayXf& last_costs() const { return batch_.cost; }
  const Eigen::ArrayXf& last_weights() const { return weights_; }

 private:
  explicit LogMppiPlanner(const PlannerConfig& config);
  static void RolloutTask(void* ctx, int task);
  void RolloutRows(int k0, int k1);
  void Iterate();

  // The steps of Plan(), in order.
  // This call's map, state and lethal start; a cold start fills U with the current command.
  void BeginCall(const PlannerState& state, const Costmap& costmap);
  // The goal geometry and, with the geodesic metric, the field; the G2 check. Sets result->g2_used.
  void PrepareGoals(const Subgoals& goals, PlanResult* result);
  // Stall recovery (recovery.h): this call's obstacle settings; returns whether recovery is on.
  bool UpdateStallRecovery(const PlannerState& state);
  // Rolls out U into result->trajectory and applies the safe fallback (recovery.h); returns the
  // trajectory's first lethal step (-1: none) and sets result->fallback_rollout.
  int NominalWithFallback(const Costmap& costmap, PlanResult* result);
  // The command and diagnostics into `result`, then the warm-start shift of U.
  void Finish(int trajectory_collision_step, PlanResult* result);

  // PlannerConfig::check_g2 on the field just computed with G1 and G2.
  bool G2OnTheWay(const Pose2D& pose) const;
  // Rolls out U into result->trajectory; returns the index of its first lethal state (-1: none), checking
  // midpoints as ObstacleTerm does and nothing after arrival at a final goal.
  int RolloutNominal(const Costmap& costmap, PlanResult* result) const;

  PlannerConfig config_;
  NormalLogNormalNoise noise_;
  SavitzkyGolay smoother_;
  std::unique_ptr<internal::ThreadPool> pool_;
  uint64_t iteration_ = 0;
  bool cold_ = true;  // no warm start yet: the next Plan() seeds U with the current command

  // Per-call inputs, valid during Plan().
  PlannerState state_;
  LethalStart lethal_start_;  // the robot's cell when it is lethal (ctx_.lethal_start points here)
  GoalGeometry goals_;
  GoalField goal_field_;   // recomputed once per Plan() when goal_metric == kGeodesic
  CostContext ctx_;        // the costmap, goals_, &goal_field_ (geodesic) and the lethal start of this call
  CostPipeline pipeline_;  // config_.cost, with the stall-recovery horizon when it is on
  StallDetector stall_;    // stall recovery's trigger (recovery.h)
  int last_free_rollouts_ = -1;  // collision-free rollouts of the previous call, -1: none yet

  // The rollout batch (cost_terms.h), K x N, allocated once in the constructor. Noise lands in v / steer,
  // U is added, the recovery rows are written, the clamp and the rollout follow, then the cost.
  Rollouts batch_;
  Eigen::ArrayXf weights_;
  Eigen::ArrayXf u_v_, u_w_, smooth_v_, smooth_w_;
};

}  // namespace pace::planner
