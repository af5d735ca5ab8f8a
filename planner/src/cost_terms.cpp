#include "pace/planner/cost_terms.h"

#include <algorithm>
#include <cmath>

#include "internal/batch_clones.h"
#include "internal/fast_math.h"
#include "pace/core/config.h"
#include "pace/planner/goal_field.h"

namespace pace::planner {

Status ObstacleSettings::Validate(const std::string& prefix) const {
  PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".obstacle_weight", obstacle_weight));
  PACE_RETURN_IF_ERROR(CheckInRange(prefix + ".collision_cost", collision_cost, 0.0, 1e12));
  PACE_RETURN_IF_ERROR(CheckCount(prefix + ".collision_horizon_steps", collision_horizon_steps, 0, 100000));
  PACE_RETURN_IF_ERROR(CheckCount(prefix + ".avoidable_after_steps", avoidable_after_steps, 0, 100000));
  PACE_RETURN_IF_ERROR(CheckInRange(prefix + ".stop_margin_m", stop_margin_m, 0.0, 10.0));
  return Status::Ok();
}

Status GoalSettings::Validate(const std::string& prefix) const {
  PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".goal_weight", goal_weight));
  PACE_RETURN_IF_ERROR(CheckInRange(prefix + ".level1_goal_share", level1_goal_share, 0.0, 0.4999));
  PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".goal_tolerance_m", goal_tolerance_m));
  return Status::Ok();
}

Status TerminalSettings::Validate(const std::string& prefix) const {
  return CheckNonNegative(prefix + ".terminal_weight", terminal_weight);
}

Status ControlSettings::Validate(const std::string& prefix) const {
  PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".control_weight_v", control_weight_v));
  PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".control_weight_omega", control_weight_omega));
  return Status::Ok();
}

Status BrakingSettings::Validate(const std::string& prefix) const {
  PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".braking_weight", braking_weight));
  PACE_RETURN_IF_ERROR(CheckCount(prefix + ".braking_horizon_steps", braking_horizon_steps, 0, 100000));
  PACE_RETURN_IF_ERROR(CheckInRange(prefix + ".braking_margin_m", braking_margin_m, 0.0, 10.0));
  return Status::Ok();
}

Status CostSettings::Validate(const std::string& prefix) const {
  PACE_RETURN_IF_ERROR(obstacle().Validate(prefix));
  PACE_RETURN_IF_ERROR(goal().Validate(prefix));
  PACE_RETURN_IF_ERROR(terminal().Validate(prefix));
  PACE_RETURN_IF_ERROR(braking().Validate(prefix));
  PACE_RETURN_IF_ERROR(control().Validate(prefix));
  return Status::Ok();
}

Rollouts::Rollouts(const MotionModel& m, double step_s, int rollouts, int steps) : model(m), dt(step_s) {
  v.setZero(rollouts, steps);
  steer.setZero(rollouts, steps);
  if (m.kind != MotionModelKind::kDiffDrive || HasRateLimits(m)) omega.setZero(rollouts, steps);
  if (HasRateLimits(m)) v_avg.setZero(rollouts, steps);
  x.setZero(rollouts, steps);
  y.setZero(rollouts, steps);
  theta.setZero(rollouts, steps);
  arrival.setConstant(rollouts, steps);
  first_collision.setConstant(rollouts, steps);
  reached.setZero(rollouts);
  cost.setZero(rollouts);
}

GoalGeometry MakeGoalGeometry(const Subgoals& goals, const GoalSettings& settings) {
  GoalGeometry g;
  g.g1x = static_cast<float>(goals.g1.x());
  g.g1y = static_cast<float>(goals.g1.y());
  if (goals.g2.has_value()) {
    g.has_g2 = true;
    g.g2x = static_cast<float>(goals.g2->x());
    g.g2y = static_cast<float>(goals.g2->y());
    g.beta = static_cast<float>(settings.level1_goal_share);
  }
  g.final_goal = goals.final_goal;
  return g;
}

namespace {

// The goal distances the goal and terminal terms are written for: D(p) of one point, and of n points at once
// (the goal term asks for one position of every rollout per step).

// D(p), the Euclidean blend: beta |p - G1| + gamma |p - G2|, with beta = 1, gamma = 0 without G2.
struct EuclideanDistance {
  explicit EuclideanDistance(const GoalGeometry& g)
      : g1x(g.g1x),
        g1y(g.g1y),
        g2x(g.g2x),
        g2y(g.g2y),
        beta(g.has_g2 ? g.beta : 1.0f),
        gamma(g.has_g2 ? 1.0f - g.beta : 0.0f) {}
  float operator()(float x, float y) const {
    const float d1 = std::sqrt((x - g1x) * (x - g1x) + (y - g1y) * (y - g1y));
    const float d2 = std::sqrt((x - g2x) * (x - g2x) + (y - g2y) * (y - g2y));
    return beta * d1 + gamma * d2;
  }
  void Batch(const float* __restrict x, const float* __restrict y, int n, float* __restrict out) const {
    const EuclideanDistance d = *this;  // on the stack, so the loop vectorises
    for (int i = 0; i < n; ++i) out[i] = d(x[i], y[i]);
  }
  float g1x, g1y, g2x, g2y, beta, gamma;
};

// D(p) from the geodesic field (goal_field.h): interpolated lookups.
struct GeodesicDistance {
  explicit GeodesicDistance(const GoalField& f) : field(&f) {}
  float operator()(float x, float y) const { return field->Distance(x, y); }
  void Batch(const float* x, const float* y, int n, float* out) const { field->DistanceBatch(x, y, n, out); }
  const GoalField* field;
};

// The arrival array, or nullptr when there is no final goal (every entry is N): the loops then skip the test.
const int* ArrivalOrNull(const CostContext& ctx, const Rollouts& b) {
  return ctx.goals.final_goal ? b.arrival.data() : nullptr;
}

template <typename Distance>
PACE_BATCH_CLONES void ScoreGoal(const GoalSettings& s, const Distance& distance, const CostContext& ctx,
                                 Rollouts& b, int k0, int k1) {
  const int steps = b.steps();
  const Eigen::Index rows = b.x.rows();
  const float scale = static_cast<float>(s.goal_weight * b.dt);
  const float tol2 = static_cast<float>(s.goal_tolerance_m * s.goal_tolerance_m);
  const float fx = ctx.goals.final_x(), fy = ctx.goals.final_y();
  const int* arrival = ArrivalOrNull(ctx, b);
  for (int k = k0; k < k1; ++k) b.reached[k] = 0;
  // Rows in blocks of kRows so the frozen positions live on the stack; inside a block, time outer and
  // rows inner keeps every access contiguous and the freeze / reached loops branch-free (vectorised).
  constexpr int kRows = 64;
  alignas(64) float px[kRows], py[kRows];
  alignas(64) int last[kRows];  // the last step that pays: arrival, or N
  alignas(64) float dist[kRows];
  for (int kb = k0; kb < k1; kb += kRows) {
    const int n = std::min(kRows, k1 - kb);
    for (int i = 0; i < n; ++i) last[i] = arrival != nullptr ? arrival[kb + i] : steps;
    const int* tc = b.first_collision.data() + kb;
    float* c = b.cost.data() + kb;
    int* re = b.reached.data() + kb;
    for (int t = 0; t < steps; ++t) {
      const float* xc = b.x.data() + t * rows + kb;
      const float* yc = b.y.data() + t * rows + kb;
      for (int i = 0; i < n; ++i) {
        // Up to and including the collision step the position is live; after it, it stays frozen.
        // Both values are read unconditionally and then selected, which if-converts to a blend.
        const bool live = t <= tc[i];
        const float x_now = xc[i], y_now = yc[i], x_old = px[i], y_old = py[i];
        px[i] = live ? x_now : x_old;
        py[i] = live ? y_now : y_old;
      }
      // D of every row, paying or not, then the sum selected (a blend, not a branch): the same additions
      // as charging only the rows that pay.
      distance.Batch(px, py, n, dist);
      for (int i = 0; i < n; ++i) c[i] = t <= last[i] ? c[i] + scale * dist[i] : c[i];
      for (int i = 0; i < n; ++i) {
        const float df2 = (px[i] - fx) * (px[i] - fx) + (py[i] - fy) * (py[i] - fy);
        re[i] |= static_cast<int>(t < tc[i]) & static_cast<int>(df2 <= tol2);  // & not &&: no branch
      }
    }
  }
}

template <typename Distance>
void ScoreTerminal(const TerminalSettings& s, const Distance& distance, Rollouts& b, int k0, int k1) {
  const int steps = b.steps();
  if (steps == 0) return;
  const float weight = static_cast<float>(s.terminal_weight);
  for (int k = k0; k < k1; ++k) {
    if (b.first_collision[k] == steps && b.reached[k] == 0) {
      b.cost[k] += weight * distance(b.x(k, steps - 1), b.y(k, steps - 1));
    }
  }
}

}  // namespace

float GoalDistance(const GoalGeometry& g, float x, float y) { return EuclideanDistance(g)(x, y); }

PACE_BATCH_CLONES
void FindArrival(const GoalSettings& s, const CostContext& ctx, Rollouts& b, int k0, int k1) {
  const int steps = b.steps();
  int* arrival = b.arrival.data();
  for (int k = k0; k < k1; ++k) arrival[k] = steps;
  if (!ctx.goals.final_goal) return;
  const Eigen::Index rows = b.x.rows();
  const float fx = ctx.goals.final_x(), fy = ctx.goals.final_y();
  const float tol2 = static_cast<float>(s.goal_tolerance_m * s.goal_tolerance_m);
  // Backwards in time, so the last write per row is its first arrival; contiguous and branch-free.
  for (int t = steps - 1; t >= 0; --t) {
    const float* xc = b.x.data() + t * rows;
    const float* yc = b.y.data() + t * rows;
    for (int k = k0; k < k1; ++k) {
      const float d2 = (xc[k] - fx) * (xc[k] - fx) + (yc[k] - fy) * (yc[k] - fy);
      arrival[k] = d2 <= tol2 ? t : arrival[k];
    }
  }
}

namespace {

// MotionModel::StoppingDistance in float for the batch loops: the same formula, 0 with unlimited
// deceleration.
struct FloatStoppingDistance {
  explicit FloatStoppingDistance(const MotionModel& m)
      : slowest2(static_cast<float>(std::max(m.v_min_mps, 0.0) * std::max(m.v_min_mps, 0.0))),
        inv_2b(m.decel_max_mps2 > 0.0 ? static_cast<float>(0.5 / m.decel_max_mps2) : 0.0f) {}
  float operator()(float speed) const { return std::max(speed * speed - slowest2, 0.0f) * inv_2b; }
  float slowest2, inv_2b;
};

// The latest step s in [first, tc) from which braking along rollout k's own path stops short of its lethal
// step tc (ObstacleSettings::avoidable_after_steps), or -1. The path from p_s to p_tc is the sum of the
// segments between consecutive states; the stop needs StoppingDistance(|v_s|) + margin of it.
int BrakeOutStep(const Rollouts& b, int k, int tc, int first, double margin) {
  const FloatStoppingDistance stopping(b.model);
  const float stop_margin = static_cast<float>(margin);
  const bool has_avg = b.v_avg.size() != 0;
  // Backwards from the collision; the scan ends once the path is longer than any stop needs, a few steps.
  float path = 0.0f;  // from p_s to p_tc
  for (int s = tc - 1; s >= first; --s) {
    const float dx = b.x(k, s + 1) - b.x(k, s), dy = b.y(k, s + 1) - b.y(k, s);
    path += std::sqrt(dx * dx + dy * dy);
    float speed = std::abs(b.v(k, s));
    if (has_avg) speed = std::max(speed, std::abs(b.v_avg(k, s)));
    const float stop = stopping(speed) + stop_margin;
    if (stop <= path) return s;
  }
  return -1;
}

}  // namespace

PACE_BATCH_CLONES
void ObstacleTerm::Score(const CostContext& ctx, Rollouts& b, int k0, int k1) const {
  const Costmap& map = *ctx.map;
  const LethalStart* start = ctx.lethal_start;
  const ObstacleSettings& w = settings;
  const int steps = b.steps();
  const Eigen::Index rows = b.x.rows();
  const int horizon = w.collision_horizon_steps > 0 ? std::min(w.collision_horizon_steps, steps) : steps;
  const float per_step_collision = static_cast<float>(w.collision_cost / std::max(horizon, 1));
  const float per_step_late = static_cast<float>(w.obstacle_weight * b.dt);
  const float scale = static_cast<float>(w.obstacle_weight * b.dt);
  const int* arrival = ArrivalOrNull(ctx, b);
  int* first_collision = b.first_collision.data();
  float* cost = b.cost.data();
  for (int k = k0; k < k1; ++k) first_collision[k] = steps;
  // Time outer, rollouts inner: every access is contiguous in the column-major arrays. Steps before the
  // collision are charged here; the collision's own charge (from tc on) is added per row below, in the
  // same order of additions as if it were charged step by step here.
  for (int t = 0; t < steps; ++t) {
    const float* xc = b.x.data() + t * rows;
    const float* yc = b.y.data() + t * rows;
    for (int k = k0; k < k1; ++k) {
      if (arrival != nullptr && t > arrival[k]) continue;  // parked at the goal
      if (first_collision[k] < t) continue;
      const float c = map.CostAt(xc[k], yc[k]);
      bool hit = IsCollision(c, xc[k], yc[k], start);
      // At 3 m/s a step is 0.3 m, less than the lethal disc round a wall's tip is wide but enough to cut
      // its edge between two states: the midpoint is checked for collision too (not charged).
      if (!hit && t > 0) {
        const float mx = 0.5f * (xc[k] + xc[k - rows]), my = 0.5f * (yc[k] + yc[k - rows]);
        hit = IsCollision(map.CostAt(mx, my), mx, my, start);
      }
      if (hit) {
        first_collision[k] = t;
      } else {
        cost[k] += scale * c;
      }
    }
  }
  for (int k = k0; k < k1; ++k) {
    int tc = first_collision[k];
    if (tc == steps) continue;
    const int last = arrival != nullptr ? std::min(arrival[k], steps - 1) : steps - 1;
    bool avoidable = false;
    if (w.avoidable_after_steps > 0 && tc > w.avoidable_after_steps) {
      const int s = BrakeOutStep(b, k, tc, w.avoidable_after_steps, w.stop_margin_m);
      if (s >= 0) {
        avoidable = true;
        tc = s;
        first_collision[k] = s;
      }
    }
    for (int t = tc + (avoidable ? 1 : 0); t <= last; ++t) {
      cost[k] += !avoidable && t < horizon ? per_step_collision : per_step_late;
    }
  }
}

void GoalTerm::Score(const CostContext& ctx, Rollouts& b, int k0, int k1) const {
  if (ctx.field != nullptr) {
    ScoreGoal(settings, GeodesicDistance(*ctx.field), ctx, b, k0, k1);
  } else {
    ScoreGoal(settings, EuclideanDistance(ctx.goals), ctx, b, k0, k1);
  }
}

void TerminalTerm::Score(const CostContext& ctx, Rollouts& b, int k0, int k1) const {
  if (ctx.field != nullptr) {
    ScoreTerminal(settings, GeodesicDistance(*ctx.field), b, k0, k1);
  } else {
    ScoreTerminal(settings, EuclideanDistance(ctx.goals), b, k0, k1);
  }
}

PACE_BATCH_CLONES
void ControlTerm::Score(const CostContext& /*ctx*/, Rollouts& b, int k0, int k1) const {
  const int n = k1 - k0;
  const Eigen::Index steps = b.v.cols();
  if (steps == 0 || n <= 0) return;
  const float wv = static_cast<float>(settings.control_weight_v);
  const float ww = static_cast<float>(settings.control_weight_omega);
  const Eigen::ArrayXXf& v = b.v;
  const Eigen::ArrayXXf& s = b.steer;
  auto c = b.cost.segment(k0, n);
  c += wv * (v.col(0).segment(k0, n) - static_cast<float>(b.previous.v)).square() +
       ww * (s.col(0).segment(k0, n) - static_cast<float>(b.previous.steer)).square();
  for (Eigen::Index t = 1; t < steps; ++t) {
    c += wv * (v.col(t).segment(k0, n) - v.col(t - 1).segment(k0, n)).square() +
         ww * (s.col(t).segment(k0, n) - s.col(t - 1).segment(k0, n)).square();
  }
}

PACE_BATCH_CLONES
void BrakingTerm::Score(const CostContext& ctx, Rollouts& b, int k0, int k1) const {
  const MotionModel& model = b.model;
  const BrakingSettings& w = settings;
  if (w.braking_weight <= 0.0 || model.decel_max_mps2 <= 0.0) return;  // it stops at once: nothing to charge
  const Costmap& map = *ctx.map;
  const int steps = std::min(b.steps(), w.braking_horizon_steps);
  const Eigen::Index rows = b.x.rows();
  const float scale = static_cast<float>(w.braking_weight * b.dt);
  const FloatStoppingDistance stopping(model);
  const float margin = static_cast<float>(w.braking_margin_m);
  const int* arrival = ArrivalOrNull(ctx, b);
  const int* first_collision = b.first_collision.data();
  const float* omega = b.yaw_rate().data();
  float* cost = b.cost.data();
  // The stopping points of a block of rows first, for every row (a loop without branches, vectorised; the
  // values of rows that do not pay are never read), then the two map lookups and the charge per row.
  constexpr int kRows = 64;
  alignas(64) float sx[kRows], sy[kRows];
  for (int t = 0; t < steps; ++t) {
    const float* xc = b.x.data() + t * rows;
    const float* yc = b.y.data() + t * rows;
    const float* tc = b.theta.data() + t * rows;
    const float* vc = b.v.data() + t * rows;
    const float* wc = omega + t * rows;
    for (int kb = k0; kb < k1; kb += kRows) {
      const int n = std::min(kRows, k1 - kb);
      for (int i = 0; i < n; ++i) {
        const int k = kb + i;
        const float speed = std::abs(vc[k]);
        const float d = stopping(speed) + margin;
        // The robot brakes along its current arc: the chord of length ~d points half the arc's turn ahead.
        const float turn = std::clamp(wc[k] / speed * d, -3.14159265f, 3.14159265f);
        const float dir = (vc[k] < 0.0f ? 3.14159265f : 0.0f) + tc[k] + 0.5f * turn;
        float s, c;
        internal::FastSinCos(dir, &s, &c);
        sx[i] = xc[k] + d * c;
        sy[i] = yc[k] + d * s;
      }
      for (int i = 0; i < n; ++i) {
        const int k = kb + i;
        if (t >= first_collision[k] || (arrival != nullptr && t > arrival[k])) continue;
        if (std::abs(vc[k]) <= 1e-3f) continue;
        if (!map.KnownAt(xc[k], yc[k])) continue;  // already in unknown space: its cost is the unknown cost
        if (!map.KnownAt(sx[i], sy[i])) cost[k] += scale * vc[k] * vc[k];
      }
    }
  }
}

void CostPipeline::Score(const CostContext& ctx, Rollouts& b, int k0, int k1) const {
  b.cost.segment(k0, k1 - k0).setZero();
  FindArrival(goal.settings, ctx, b, k0, k1);
  obstacle.Score(ctx, b, k0, k1);
  goal.Score(ctx, b, k0, k1);
  terminal.Score(ctx, b, k0, k1);
  braking.Score(ctx, b, k0, k1);
  control.Score(ctx, b, k0, k1);
}

}  // namespace pace::planner
