#include "pace/planner/unicycle.h"

#include <algorithm>
#include <cmath>

#include "internal/fast_math.h"
#include "pace/core/config.h"

namespace pace::planner {

Status UnicycleLimits::Validate(const std::string& prefix) const {
  PACE_RETURN_IF_ERROR(CheckFinite(prefix + ".v_min_mps", v_min_mps));
  PACE_RETURN_IF_ERROR(CheckPositive(prefix + ".v_max_mps", v_max_mps));
  if (v_min_mps > v_max_mps) {
    return InvalidArgumentError(prefix + ".v_min_mps = " + std::to_string(v_min_mps) +
                                " must be <= v_max_mps = " + std::to_string(v_max_mps));
  }
  PACE_RETURN_IF_ERROR(CheckPositive(prefix + ".omega_max_rps", omega_max_rps));
  PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".accel_max_mps2", accel_max_mps2));
  PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".alpha_max_rps2", alpha_max_rps2));
  return Status::Ok();
}

Pose2D StepUnicycle(const Pose2D& pose, const Twist2D& u, double dt) {
  return {pose.x + u.v * std::cos(pose.theta) * dt, pose.y + u.v * std::sin(pose.theta) * dt,
          pose.theta + u.omega * dt};
}

Twist2D ClampTwist(const UnicycleLimits& limits, const Twist2D& u, const Twist2D& previous, double dt) {
  double v_lo = limits.v_min_mps, v_hi = limits.v_max_mps;
  double w_lo = -limits.omega_max_rps, w_hi = limits.omega_max_rps;
  if (limits.accel_max_mps2 > 0.0) {
    v_lo = std::max(v_lo, previous.v - limits.accel_max_mps2 * dt);
    v_hi = std::min(v_hi, previous.v + limits.accel_max_mps2 * dt);
  }
  if (limits.alpha_max_rps2 > 0.0) {
    w_lo = std::max(w_lo, previous.omega - limits.alpha_max_rps2 * dt);
    w_hi = std::min(w_hi, previous.omega + limits.alpha_max_rps2 * dt);
  }
  // A previous command outside the velocity box (e.g. measured overspeed) can make lo > hi; the velocity
  // limit wins because it is the hard one.
  if (v_lo > v_hi) v_lo = v_hi = std::clamp(previous.v, limits.v_min_mps, limits.v_max_mps);
  if (w_lo > w_hi) w_lo = w_hi = std::clamp(previous.omega, -limits.omega_max_rps, limits.omega_max_rps);
  return {std::clamp(u.v, v_lo, v_hi), std::clamp(u.omega, w_lo, w_hi)};
}

namespace {
// Clamps one channel of rows [k0, k1) column by column. Written on raw pointers so the inner loop over
// rollouts vectorises.
void ClampChannel(float lo_abs, float hi_abs, float rate_max, float previous, float dt, int k0, int k1,
                  Eigen::ArrayXXf& u) {
  const Eigen::Index rows = u.rows();
  float* data = u.data();
  const int n = k1 - k0;
  for (Eigen::Index t = 0; t < u.cols(); ++t) {
    float* col = data + t * rows + k0;
    if (rate_max <= 0.0f) {
      for (int i = 0; i < n; ++i) col[i] = std::min(std::max(col[i], lo_abs), hi_abs);
      continue;
    }
    const float step = rate_max * dt;
    if (t == 0) {
      const float lo = std::max(lo_abs, std::min(previous - step, hi_abs));
      const float hi = std::min(hi_abs, std::max(previous + step, lo_abs));
      for (int i = 0; i < n; ++i) col[i] = std::min(std::max(col[i], lo), hi);
    } else {
      const float* prev = col - rows;
      for (int i = 0; i < n; ++i) {
        const float lo = std::max(lo_abs, prev[i] - step);
        const float hi = std::min(hi_abs, prev[i] + step);
        col[i] = std::min(std::max(col[i], lo), hi);
      }
    }
  }
}
}  // namespace

void ClampBatch(const UnicycleLimits& limits, const Twist2D& previous, double dt, int k0, int k1,
                Eigen::ArrayXXf& v, Eigen::ArrayXXf& omega) {
  ClampChannel(static_cast<float>(limits.v_min_mps), static_cast<float>(limits.v_max_mps),
               static_cast<float>(limits.accel_max_mps2), static_cast<float>(previous.v),
               static_cast<float>(dt), k0, k1, v);
  ClampChannel(static_cast<float>(-limits.omega_max_rps), static_cast<float>(limits.omega_max_rps),
               static_cast<float>(limits.alpha_max_rps2), static_cast<float>(previous.omega),
               static_cast<float>(dt), k0, k1, omega);
}

namespace {
// One Euler step for n rows; the columns are distinct, which __restrict tells the vectoriser.
void StepColumn(int n, float dt, const float* __restrict th_prev, const float* __restrict x_prev,
                const float* __restrict y_prev, const float* __restrict v, const float* __restrict w,
                float* __restrict x, float* __restrict y, float* __restrict th) {
  for (int i = 0; i < n; ++i) {
    float s, c;
    internal::FastSinCos(th_prev[i], &s, &c);
    x[i] = x_prev[i] + dt * v[i] * c;
    y[i] = y_prev[i] + dt * v[i] * s;
    th[i] = th_prev[i] + dt * w[i];
  }
}
}  // namespace

void RolloutBatch(const Pose2D& start, double dt, const Eigen::ArrayXXf& v, const Eigen::ArrayXXf& omega,
                  int k0, int k1, Eigen::ArrayXXf& x, Eigen::ArrayXXf& y, Eigen::ArrayXXf& theta) {
  const int n = k1 - k0;
  const float fdt = static_cast<float>(dt);
  const Eigen::Index steps = v.cols();
  if (steps == 0 || n <= 0) return;
  // Step 0 starts from the common pose: cos/sin once for all rows.
  const float c0 = static_cast<float>(std::cos(start.theta)) * fdt;
  const float s0 = static_cast<float>(std::sin(start.theta)) * fdt;
  x.col(0).segment(k0, n) = static_cast<float>(start.x) + c0 * v.col(0).segment(k0, n);
  y.col(0).segment(k0, n) = static_cast<float>(start.y) + s0 * v.col(0).segment(k0, n);
  theta.col(0).segment(k0, n) = static_cast<float>(start.theta) + fdt * omega.col(0).segment(k0, n);
  const Eigen::Index rows = v.rows();
  for (Eigen::Index t = 1; t < steps; ++t) {
    const Eigen::Index prev = (t - 1) * rows + k0, now = t * rows + k0;
    StepColumn(n, fdt, theta.data() + prev, x.data() + prev, y.data() + prev, v.data() + now,
               omega.data() + now, x.data() + now, y.data() + now, theta.data() + now);
  }
}

}  // namespace pace::planner
