#include "pace/planner/log_mppi.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "internal/thread_pool.h"
#include "pace/core/config.h"

namespace pace::planner {

namespace {
constexpr int kBlockRows = 64;  // rollout rows per pool task; matches the noise sampler's chunk
}  // namespace

Status PlannerConfig::Validate() const {
  PACE_RETURN_IF_ERROR(CheckCount("planner.num_rollouts", num_rollouts, 1, 1 << 20));
  PACE_RETURN_IF_ERROR(CheckCount("planner.horizon_steps", horizon_steps, 1, 10000));
  // Five K x N float arrays are preallocated: cap them at 2^26 elements each (5 x 256 MiB).
  if (static_cast<long long>(num_rollouts) * horizon_steps > (1LL << 26)) {
    return InvalidArgumentError("planner.num_rollouts x planner.horizon_steps = " +
                                std::to_string(static_cast<long long>(num_rollouts) * horizon_steps) +
                                " must be <= 2^26 = 67108864");
  }
  PACE_RETURN_IF_ERROR(CheckPositive("planner.dt_s", dt_s));
  PACE_RETURN_IF_ERROR(CheckPositive("planner.lambda", lambda));
  PACE_RETURN_IF_ERROR(CheckCount("planner.iterations_per_plan", iterations_per_plan, 1, 100));
  if (sg_window != 0) {
    if (sg_window < 3 || sg_window % 2 == 0 || sg_window > horizon_steps) {
      return InvalidArgumentError(
          "planner.sg_window = " + std::to_string(sg_window) +
          " must be 0 (off) or odd, >= 3 and <= planner.horizon_steps = " + std::to_string(horizon_steps));
    }
    PACE_RETURN_IF_ERROR(CheckCount("planner.sg_order", sg_order, 0, sg_window - 1));
  }
  PACE_RETURN_IF_ERROR(CheckCount("planner.num_threads", num_threads, 1, 256));
  PACE_RETURN_IF_ERROR(CheckCount("planner.fallback_steps", fallback_steps, 0, horizon_steps));
  PACE_RETURN_IF_ERROR(CheckCount("planner.stall_after_steps", stall_after_steps, 0, 100000));
  PACE_RETURN_IF_ERROR(CheckInRange("planner.stall_speed_mps", stall_speed_mps, 0.0, 100.0));
  PACE_RETURN_IF_ERROR(CheckCount("planner.stall_horizon_steps", stall_horizon_steps, 1, horizon_steps));
  PACE_RETURN_IF_ERROR(CheckCount("planner.stall_hold_steps", stall_hold_steps, 1, 100000));
  PACE_RETURN_IF_ERROR(CheckCount("planner.stall_free_rollouts", stall_free_rollouts, 0, num_rollouts));
  PACE_RETURN_IF_ERROR(
      CheckCount("planner.stall_free_horizon_steps", stall_free_horizon_steps, 0, horizon_steps));
  PACE_RETURN_IF_ERROR(noise.Validate("planner.noise"));
  PACE_RETURN_IF_ERROR(model.Validate("planner.model"));
  PACE_RETURN_IF_ERROR(cost.Validate("planner.cost"));
  if (goal_metric != GoalMetric::kGeodesic && goal_metric != GoalMetric::kEuclidean) {
    return InvalidArgumentError("planner.goal_metric = " + std::to_string(static_cast<int>(goal_metric)) +
                                " must be kGeodesic or kEuclidean");
  }
  PACE_RETURN_IF_ERROR(goal_field.Validate("planner.goal_field"));
  return Status::Ok();
}

double ComputeWeights(const Eigen::ArrayXf& costs, double lambda, Eigen::ArrayXf& weights) {
  const Eigen::Index k = costs.size();
  double min_cost = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < k; ++i) {
    if (std::isfinite(costs[i])) min_cost = std::min(min_cost, static_cast<double>(costs[i]));
  }
  if (!std::isfinite(min_cost)) {
    weights.setConstant(k > 0 ? 1.0f / static_cast<float>(k) : 0.0f);
    return min_cost;
  }
  // Subtracting the minimum first keeps exp() in (0, 1]: the cheapest rollout has weight 1 before
  // normalisation, so the sum is >= 1 and never underflows to 0.
  double sum = 0.0;
  const double inv_lambda = 1.0 / lambda;
  for (Eigen::Index i = 0; i < k; ++i) {
    const double e = std::isfinite(costs[i]) ? std::exp(-(costs[i] - min_cost) * inv_lambda) : 0.0;
    weights[i] = static_cast<float>(e);
    sum += e;
  }
  weights *= static_cast<float>(1.0 / sum);
  return min_cost;
}

LogMppiPlanner::LogMppiPlanner(const PlannerConfig& config)
    : config_(config),
      noise_(config.noise, config.seed),
      goal_field_(config.goal_field),
      pipeline_(config.cost),
      stall_(config.stall_after_steps, config.stall_speed_mps, config.stall_free_rollouts,
             config.stall_hold_steps),
      batch_(config.model, config.dt_s, config.num_rollouts, config.horizon_steps) {
  const int k = config.num_rollouts, n = config.horizon_steps;
  weights_.setZero(k);
  u_v_.setZero(n);
  u_w_.setZero(n);
  smooth_v_.setZero(n);
  smooth_w_.setZero(n);
  if (config.num_threads > 1) pool_ = std::make_unique<internal::ThreadPool>(config.num_threads);
}

LogMppiPlanner::~LogMppiPlanner() = default;

StatusOr<std::unique_ptr<LogMppiPlanner>> LogMppiPlanner::Create(const PlannerConfig& config) {
  PACE_RETURN_IF_ERROR(config.Validate());
  std::unique_ptr<LogMppiPlanner> planner(new LogMppiPlanner(config));
  if (config.sg_window != 0) {
    StatusOr<SavitzkyGolay> sg = SavitzkyGolay::Create(config.sg_window, config.sg_order);
    if (!sg.ok()) return sg.status().WithPrefix("planner");
    planner->smoother_ = std::move(*sg);
  }
  return planner;
}

void LogMppiPlanner::Reset() {
  u_v_.setZero();
  u_w_.setZero();
  iteration_ = 0;
  cold_ = true;
  stall_.Reset();
  last_free_rollouts_ = -1;
}

void LogMppiPlanner::RolloutTask(void* ctx, int task) {
  auto* self = static_cast<LogMppiPlanner*>(ctx);
  const int k0 = task * kBlockRows;
  const int k1 = std::min(k0 + kBlockRows, self->config_.num_rollouts);
  self->RolloutRows(k0, k1);
}

void LogMppiPlanner::RolloutRows(int k0, int k1) {
  const int n = k1 - k0;
  const double dt = config_.dt_s;
  Rollouts& b = batch_;
  noise_.Sample(iteration_, k0, k1, b.v, b.steer);
  if (k0 == 0) {  // rollout 0 is the nominal sequence itself
    b.v.row(0).setZero();
    b.steer.row(0).setZero();
  }
  for (int t = 0; t < config_.horizon_steps; ++t) {
    b.v.col(t).segment(k0, n) += u_v_[t];
    b.steer.col(t).segment(k0, n) += u_w_[t];
  }
  // Rows 1..: the model's recovery rows (recovery.h). They live in the first block only.
  if (config_.recovery_rollouts && k0 == 0) FillRecoveryRows(config_.model, u_v_, u_w_, k1 - 1, b.v, b.steer);
  ClampBatch(config_.model, b.previous, dt, k0, k1, b.v, b.steer);
  // The rollout moves with what the actuators deliver over each step (motion_model.h, StepAverageBatch).
  const Eigen::ArrayXXf* speed = &b.v;
  if (HasRateLimits(config_.model)) {
    StepAverageBatch(config_.model, b.previous, dt, b.v, b.steer, k0, k1, b.v_avg, b.omega);
    speed = &b.v_avg;
  } else if (config_.model.kind != MotionModelKind::kDiffDrive) {
    YawRateBatch(config_.model, b.v, b.steer, k0, k1, b.omega);
  }
  RolloutBatch(state_.pose, dt, *speed, b.yaw_rate(), k0, k1, b.x, b.y, b.theta);
  pipeline_.Score(ctx_, b, k0, k1);
}

void LogMppiPlanner::Iterate() {
  const int k = config_.num_rollouts, n = config_.horizon_steps;
  const int blocks = (k + kBlockRows - 1) / kBlockRows;
  if (pool_) {
    pool_->Run(blocks, &LogMppiPlanner::RolloutTask, this);
  } else {
    for (int b = 0; b < blocks; ++b) RolloutTask(this, b);
  }
  ComputeWeights(batch_.cost, config_.lambda, weights_);
  // U_t = sum_k w_k V_k,t: one fixed-order dot product per step, so the result is thread-count independent.
  for (int t = 0; t < n; ++t) {
    smooth_v_[t] = weights_.matrix().dot(batch_.v.col(t).matrix());
    smooth_w_[t] = weights_.matrix().dot(batch_.steer.col(t).matrix());
  }
  if (config_.sg_window != 0) {
    smoother_.Apply(smooth_v_.data(), u_v_.data(), n);
    smoother_.Apply(smooth_w_.data(), u_w_.data(), n);
  } else {
    u_v_ = smooth_v_;
    u_w_ = smooth_w_;
  }
  Control previous = state_.control(config_.model);
  for (int t = 0; t < n; ++t) {
    const Control u = ClampControl(config_.model, {u_v_[t], u_w_[t]}, previous, config_.dt_s);
    u_v_[t] = static_cast<float>(u.v);
    u_w_[t] = static_cast<float>(u.steer);
    previous = u;
  }
  ++iteration_;
}

namespace {
std::string Vec(double x, double y) {
  std::ostringstream m;
  m << "(" << x << ", " << y << ")";
  return m.str();
}
}  // namespace

bool LogMppiPlanner::G2OnTheWay(const Pose2D& pose) const {
  const float rx = static_cast<float>(pose.x), ry = static_cast<float>(pose.y);
  if (!goal_field_.Reaches(1, rx, ry) || !goal_field_.Reaches(1, goals_.g1x, goals_.g1y)) return false;
  return goal_field_.Value(1, goals_.g1x, goals_.g1y) < goal_field_.Value(1, rx, ry);
}

int LogMppiPlanner::RolloutNominal(const Costmap& costmap, PlanResult* result) const {
  const int n = config_.horizon_steps;
  result->trajectory.resize(static_cast<size_t>(n) + 1);
  result->controls.resize(static_cast<size_t>(n));
  result->trajectory[0] = state_.pose;
  const float fx = goals_.final_x(), fy = goals_.final_y();
  const double tol2 = config_.cost.goal_tolerance_m * config_.cost.goal_tolerance_m;
  bool arrived = false;
  int collision = -1;
  Control before = state_.control(config_.model);
  for (int t = 0; t < n; ++t) {
    const Control now{u_v_[t], u_w_[t]};
    const Twist2D u = ToTwist(config_.model, now);
    result->controls[t] = u;
    const Pose2D& prev = result->trajectory[t];
    const Pose2D next =
        StepUnicycle(prev, StepAverageTwist(config_.model, before, now, config_.dt_s), config_.dt_s);
    before = now;
    result->trajectory[t + 1] = next;
    if (collision >= 0 || arrived) continue;
    const float mx = static_cast<float>(0.5 * (prev.x + next.x)),
                my = static_cast<float>(0.5 * (prev.y + next.y));
    const LethalStart* start = ctx_.lethal_start;
    const float nx = static_cast<float>(next.x), ny = static_cast<float>(next.y);
    const bool mid_lethal = t > 0 && IsCollision(costmap.CostAt(mx, my), mx, my, start);  // as ObstacleTerm
    if (mid_lethal || IsCollision(costmap.CostAt(nx, ny), nx, ny, start)) {
      collision = t + 1;
    } else if (goals_.final_goal && (next.x - fx) * (next.x - fx) + (next.y - fy) * (next.y - fy) <= tol2) {
      arrived = true;
    }
  }
  return collision;
}

namespace {
Status CheckPlanInputs(const PlannerState& state, const Costmap& costmap, const Subgoals& goals,
                       const PlanResult* result) {
  if (result == nullptr) return InvalidArgumentError("planner: result must not be null");
  if (!state.pose.IsFinite()) {
    return InvalidArgumentError("planner: state.pose = " + Vec(state.pose.x, state.pose.y) + ", theta " +
                                std::to_string(state.pose.theta) + " must be finite");
  }
  if (!std::isfinite(state.velocity.v) || !std::isfinite(state.velocity.omega)) {
    return InvalidArgumentError("planner: state.velocity = " + Vec(state.velocity.v, state.velocity.omega) +
                                " must be finite");
  }
  if (!std::isfinite(state.steering_rad)) {
    return InvalidArgumentError("planner: state.steering_rad = " + std::to_string(state.steering_rad) +
                                " must be finite");
  }
  if (!goals.g1.allFinite()) {
    return InvalidArgumentError("planner: subgoal g1 = " + Vec(goals.g1.x(), goals.g1.y()) +
                                " must be finite");
  }
  if (goals.g2.has_value() && !goals.g2->allFinite()) {
    return InvalidArgumentError("planner: subgoal g2 = " + Vec(goals.g2->x(), goals.g2->y()) +
                                " must be finite (leave it empty when there is no Level-2 subgoal)");
  }
  if (costmap.empty()) return InvalidArgumentError("planner: the costmap is empty");
  return Status::Ok();
}
}  // namespace

void LogMppiPlanner::BeginCall(const PlannerState& state, const Costmap& costmap) {
  state_ = state;
  batch_.previous = state.control(config_.model);
  ctx_.map = &costmap;
  // Graded lethal cells (costmap.h): on a lethal cell already, turning in place and backing away are no
  // collisions (IsCollision).
  const float px = static_cast<float>(state.pose.x), py = static_cast<float>(state.pose.y);
  const float here = costmap.CostAt(px, py);
  lethal_start_ = {px, py, here};
  ctx_.lethal_start = here >= kLethalCost ? &lethal_start_ : nullptr;
  if (cold_) {
    // No warm start yet: hold the command being executed rather than 0, so a robot already at speed is
    // not told to brake by the first, unoptimised average.
    const Control now = state.control(config_.model);
    const Control hold = ClampControl(config_.model, now, now, config_.dt_s);
    u_v_.setConstant(static_cast<float>(hold.v));
    u_w_.setConstant(static_cast<float>(hold.steer));
    cold_ = false;
  }
}

void LogMppiPlanner::PrepareGoals(const Subgoals& goals, PlanResult* result) {
  goals_ = MakeGoalGeometry(goals, config_.cost);
  result->g2_used = goals_.has_g2;
  ctx_.field = nullptr;
  // The goals and the map change every call; one field serves all iterations of this call.
  if (config_.goal_metric == GoalMetric::kGeodesic) {
    goal_field_.Compute(*ctx_.map, goals_);
    if (goals_.has_g2 && config_.check_g2 && !G2OnTheWay(state_.pose)) {
      goals_ = MakeGoalGeometry({goals.g1, std::nullopt, goals.final_goal}, config_.cost);
      goal_field_.DropG2();  // G1's field is already computed
      result->g2_used = false;
    }
    ctx_.field = &goal_field_;
  }
  ctx_.goals = goals_;
}

bool LogMppiPlanner::UpdateStallRecovery(const PlannerState& state) {
  const bool parked =
      ParkedAtFinalGoal(goals_, state.pose.x, state.pose.y, 2.0 * config_.cost.goal_tolerance_m);
  const bool on = stall_.Update(state.velocity.v, parked, last_free_rollouts_);
  pipeline_.obstacle.settings =
      on ? StallRecoverySettings(config_.cost, config_.stall_horizon_steps) : config_.cost.obstacle();
  return on;
}

int LogMppiPlanner::NominalWithFallback(const Costmap& costmap, PlanResult* result) {
  int collision = RolloutNominal(costmap, result);
  result->fallback_rollout = -1;
  if (!config_.safe_fallback) return collision;
  const int best = SafeFallbackRollout(collision, config_.fallback_steps, batch_.first_collision, batch_.cost,
                                       config_.num_rollouts);
  if (best < 0) return collision;
  u_v_ = batch_.v.row(best).transpose();
  u_w_ = batch_.steer.row(best).transpose();
  result->fallback_rollout = best;
  return RolloutNominal(costmap, result);
}

void LogMppiPlanner::Finish(int trajectory_collision_step, PlanResult* result) {
  const int n = config_.horizon_steps;
  result->control = {u_v_[0], u_w_[0]};
  result->command = ToTwist(config_.model, result->control);
  result->trajectory_collision_step = trajectory_collision_step;
  result->min_cost = batch_.cost.minCoeff();
  result->collision_free_rollouts = static_cast<int>((batch_.first_collision == n).count());
  const int free_from = config_.stall_free_horizon_steps > 0 ? config_.stall_free_horizon_steps : n;
  last_free_rollouts_ = static_cast<int>((batch_.first_collision >= free_from).count());
  result->effective_samples = 1.0 / static_cast<double>(weights_.square().sum());
  // Warm start: drop the control being applied, repeat the last one.
  for (int t = 0; t + 1 < n; ++t) {
    u_v_[t] = u_v_[t + 1];
    u_w_[t] = u_w_[t + 1];
  }
}

Status LogMppiPlanner::Plan(const PlannerState& state, const Costmap& costmap, const Subgoals& goals,
                            PlanResult* result) {
  PACE_RETURN_IF_ERROR(CheckPlanInputs(state, costmap, goals, result));
  BeginCall(state, costmap);
  PrepareGoals(goals, result);
  result->stall_recovery = UpdateStallRecovery(state);
  for (int i = 0; i < config_.iterations_per_plan; ++i) Iterate();
  const int collision = NominalWithFallback(costmap, result);
  Finish(collision, result);
  ctx_.map = nullptr;
  return Status::Ok();
}

}  // namespace pace::planner
