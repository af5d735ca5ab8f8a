#include "pace/planner/motion_model.h"

#include <algorithm>
#include <cmath>

#include "internal/batch_clones.h"
#include "internal/fast_math.h"
#include "pace/core/config.h"

namespace pace::planner {

const char* MotionModelKindName(MotionModelKind kind) {
  return kind == MotionModelKind::kAckermann ? "ackermann" : "diff-drive";
}

MotionModel MotionModel::DiffDrive(double v_max_mps, double omega_max_rps) {
  MotionModel m;
  m.kind = MotionModelKind::kDiffDrive;
  m.v_max_mps = v_max_mps;
  m.omega_max_rps = omega_max_rps;
  return m;
}

MotionModel MotionModel::Ackermann(double wheelbase_m, double steer_max_rad, double steer_rate_max_rps) {
  MotionModel m;
  m.kind = MotionModelKind::kAckermann;
  m.wheelbase_m = wheelbase_m;
  m.steer_max_rad = steer_max_rad;
  m.steer_rate_max_rps = steer_rate_max_rps;
  return m;
}

double MotionModel::YawRate(const Control& u) const {
  if (kind == MotionModelKind::kDiffDrive) return u.steer;
  return u.v * std::tan(u.steer) / wheelbase_m;
}

double MotionModel::MinTurningRadius() const {
  if (kind == MotionModelKind::kDiffDrive) return 0.0;
  return wheelbase_m / std::tan(steer_max_rad);
}

double MotionModel::StoppingDistance(double v) const {
  const double slowest = std::max(v_min_mps, 0.0);
  const double speed = std::fabs(v);
  if (decel_max_mps2 <= 0.0 || speed <= slowest) return 0.0;
  return (speed * speed - slowest * slowest) / (2.0 * decel_max_mps2);
}

Status MotionModel::Validate(const std::string& prefix) const {
  if (kind != MotionModelKind::kDiffDrive && kind != MotionModelKind::kAckermann) {
    return InvalidArgumentError(prefix + ".kind = " + std::to_string(static_cast<int>(kind)) +
                                " must be kDiffDrive or kAckermann");
  }
  PACE_RETURN_IF_ERROR(CheckFinite(prefix + ".v_min_mps", v_min_mps));
  PACE_RETURN_IF_ERROR(CheckPositive(prefix + ".v_max_mps", v_max_mps));
  if (v_min_mps > v_max_mps) {
    return InvalidArgumentError(prefix + ".v_min_mps = " + std::to_string(v_min_mps) +
                                " must be <= v_max_mps = " + std::to_string(v_max_mps));
  }
  PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".accel_max_mps2", accel_max_mps2));
  PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".decel_max_mps2", decel_max_mps2));
  if (kind == MotionModelKind::kDiffDrive) {
    PACE_RETURN_IF_ERROR(CheckPositive(prefix + ".omega_max_rps", omega_max_rps));
    PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".alpha_max_rps2", alpha_max_rps2));
  } else {
    PACE_RETURN_IF_ERROR(CheckPositive(prefix + ".wheelbase_m", wheelbase_m));
    PACE_RETURN_IF_ERROR(CheckInRange(prefix + ".steer_max_rad", steer_max_rad, 1e-3, 1.4));
    PACE_RETURN_IF_ERROR(CheckNonNegative(prefix + ".steer_rate_max_rps", steer_rate_max_rps));
  }
  return Status::Ok();
}

Pose2D StepUnicycle(const Pose2D& pose, const Twist2D& u, double dt) {
  const double phi = u.omega * dt;
  const double heading = pose.theta + 0.5 * phi;
  const double chord = u.v * dt * std::max(0.0, 1.0 - phi * phi * (1.0 / 24.0));
  return {pose.x + chord * std::cos(heading), pose.y + chord * std::sin(heading), pose.theta + phi};
}

Pose2D StepModel(const MotionModel& model, const Pose2D& pose, const Control& u, double dt) {
  return StepUnicycle(pose, ToTwist(model, u), dt);
}

namespace {

// The speed window reachable from `previous` in one step: growing |v| by at most accel dt, shrinking it by
// at most decel dt (a bound of 0 is unlimited), intersected with [lo_abs, hi_abs]. A previous speed outside
// the box snaps to its nearest bound (the velocity limit is the hard one).
inline void SpeedWindow(float lo_abs, float hi_abs, float up_step, float down_step, float previous, float* lo,
                        float* hi) {
  constexpr float kInf = 3.0e38f;
  const bool forward = previous >= 0.0f;
  const float below = forward ? down_step : up_step;  // how far v may fall
  const float above = forward ? up_step : down_step;  // how far v may rise
  const float l = below > 0.0f ? previous - below : -kInf;
  const float h = above > 0.0f ? previous + above : kInf;
  *lo = std::max(lo_abs, std::min(l, hi_abs));
  *hi = std::min(hi_abs, std::max(h, lo_abs));
}

inline void SymmetricWindow(float bound, float rate_step, float previous, float* lo, float* hi) {
  constexpr float kInf = 3.0e38f;
  const float l = rate_step > 0.0f ? previous - rate_step : -kInf;
  const float h = rate_step > 0.0f ? previous + rate_step : kInf;
  *lo = std::max(-bound, std::min(l, bound));
  *hi = std::min(bound, std::max(h, -bound));
}

}  // namespace

Control ClampControl(const MotionModel& model, const Control& u, const Control& previous, double dt) {
  float lo, hi;
  SpeedWindow(static_cast<float>(model.v_min_mps), static_cast<float>(model.v_max_mps),
              static_cast<float>(model.accel_max_mps2 * dt), static_cast<float>(model.decel_max_mps2 * dt),
              static_cast<float>(previous.v), &lo, &hi);
  Control out;
  out.v = std::clamp(u.v, static_cast<double>(lo), static_cast<double>(hi));
  SymmetricWindow(static_cast<float>(model.steer_max()), static_cast<float>(model.steer_rate_max() * dt),
                  static_cast<float>(previous.steer), &lo, &hi);
  out.steer = std::clamp(u.steer, static_cast<double>(lo), static_cast<double>(hi));
  return out;
}

namespace {
// One channel of rows [k0, k1), column by column, with a symmetric rate bound `step` per column (<= 0:
// none). Written on raw pointers, rollouts inner, without branches in the inner loops so they vectorise.
void ClampChannel(float lo_abs, float hi_abs, float step, float previous, int k0, int k1,
                  Eigen::ArrayXXf& u) {
  const Eigen::Index rows = u.rows();
  const int n = k1 - k0;
  for (Eigen::Index t = 0; t < u.cols(); ++t) {
    float* col = u.data() + t * rows + k0;
    if (step <= 0.0f) {
      for (int i = 0; i < n; ++i) col[i] = std::min(std::max(col[i], lo_abs), hi_abs);
    } else if (t == 0) {
      const float lo = std::max(lo_abs, std::min(previous - step, hi_abs));
      const float hi = std::min(hi_abs, std::max(previous + step, lo_abs));
      for (int i = 0; i < n; ++i) col[i] = std::min(std::max(col[i], lo), hi);
    } else {
      const float* prev = col - rows;
      for (int i = 0; i < n; ++i) {
        const float lo = std::max(lo_abs, std::min(prev[i] - step, hi_abs));
        const float hi = std::min(hi_abs, std::max(prev[i] + step, lo_abs));
        col[i] = std::min(std::max(col[i], lo), hi);
      }
    }
  }
}

// The speed channel with different bounds for speeding up and slowing down (SpeedWindow, per element).
void ClampSpeedAsymmetric(float lo_abs, float hi_abs, float up, float down, float previous, int k0, int k1,
                          Eigen::ArrayXXf& v) {
  const Eigen::Index rows = v.rows();
  const int n = k1 - k0;
  for (Eigen::Index t = 0; t < v.cols(); ++t) {
    float* col = v.data() + t * rows + k0;
    if (t == 0) {
      float lo, hi;
      SpeedWindow(lo_abs, hi_abs, up, down, previous, &lo, &hi);
      for (int i = 0; i < n; ++i) col[i] = std::min(std::max(col[i], lo), hi);
      continue;
    }
    const float* prev = col - rows;
    for (int i = 0; i < n; ++i) {
      float lo, hi;
      SpeedWindow(lo_abs, hi_abs, up, down, prev[i], &lo, &hi);
      col[i] = std::min(std::max(col[i], lo), hi);
    }
  }
}
}  // namespace

PACE_BATCH_CLONES
void ClampBatch(const MotionModel& model, const Control& previous, double dt, int k0, int k1,
                Eigen::ArrayXXf& v, Eigen::ArrayXXf& steer) {
  const float v_lo = static_cast<float>(model.v_min_mps), v_hi = static_cast<float>(model.v_max_mps);
  const float up = static_cast<float>(model.accel_max_mps2 * dt),
              down = static_cast<float>(model.decel_max_mps2 * dt);
  if (up == down) {  // one bound both ways (or none): the symmetric, vectorised clamp
    ClampChannel(v_lo, v_hi, up, static_cast<float>(previous.v), k0, k1, v);
  } else {
    ClampSpeedAsymmetric(v_lo, v_hi, up, down, static_cast<float>(previous.v), k0, k1, v);
  }
  const float bound = static_cast<float>(model.steer_max());
  ClampChannel(-bound, bound, static_cast<float>(model.steer_rate_max() * dt),
               static_cast<float>(previous.steer), k0, k1, steer);
}

PACE_BATCH_CLONES
void YawRateBatch(const MotionModel& model, const Eigen::ArrayXXf& v, const Eigen::ArrayXXf& steer, int k0,
                  int k1, Eigen::ArrayXXf& omega) {
  const Eigen::Index rows = v.rows();
  const int n = k1 - k0;
  if (model.kind == MotionModelKind::kDiffDrive) {
    for (Eigen::Index t = 0; t < v.cols(); ++t) omega.col(t).segment(k0, n) = steer.col(t).segment(k0, n);
    return;
  }
  const float inv_l = static_cast<float>(1.0 / model.wheelbase_m);
  for (Eigen::Index t = 0; t < v.cols(); ++t) {
    const float* vc = v.data() + t * rows + k0;
    const float* sc = steer.data() + t * rows + k0;
    float* wc = omega.data() + t * rows + k0;
    for (int i = 0; i < n; ++i) {
      float s, c;
      internal::FastSinCos(sc[i], &s, &c);
      wc[i] = vc[i] * s / c * inv_l;  // |delta| <= 1.4 rad keeps cos > 0.17
    }
  }
}

bool HasRateLimits(const MotionModel& model) {
  return model.accel_max_mps2 > 0.0 || model.decel_max_mps2 > 0.0 || model.steer_rate_max() > 0.0;
}

namespace {
// The step average of a channel ramping from `prev` to `now`; inv_step = 1 / (rate bound per step), 0 when
// unlimited (the change acts at once). Branch-free so the batch loops vectorise.
inline float RampAverage(float prev, float now, float inv_step) {
  const float delta = now - prev;
  const float r = std::min(std::abs(delta) * inv_step, 1.0f);
  return now - 0.5f * delta * r;
}
// The speed ramps at the acceleration bound when |v| grows (same sign), at the deceleration bound otherwise.
inline float SpeedInvStep(float prev, float now, float inv_up, float inv_down) {
  return SpeedsUp(prev, now) ? inv_up : inv_down;
}
inline float Inverse(double step) { return step > 0.0 ? static_cast<float>(1.0 / step) : 0.0f; }

// One column of step averages for n rows; `vp`, `sp` the previous column (or the broadcast previous command).
template <bool kCar>
__attribute__((always_inline)) inline void StepAverageColumn(
    int n, float inv_up, float inv_down, float inv_rate, float inv_l, const float* __restrict vp,
    const float* __restrict sp, const float* __restrict vc, const float* __restrict sc, float* __restrict va,
    float* __restrict wc) {
  for (int i = 0; i < n; ++i) {
    const float vm = RampAverage(vp[i], vc[i], SpeedInvStep(vp[i], vc[i], inv_up, inv_down));
    const float sm = RampAverage(sp[i], sc[i], inv_rate);
    va[i] = vm;
    if constexpr (kCar) {
      float s, c;
      internal::FastSinCos(sm, &s, &c);
      wc[i] = vm * s / c * inv_l;
    } else {
      wc[i] = sm;
    }
  }
}
}  // namespace

Twist2D StepAverageTwist(const MotionModel& model, const Control& previous, const Control& u, double dt) {
  const float inv_up = Inverse(model.accel_max_mps2 * dt), inv_down = Inverse(model.decel_max_mps2 * dt);
  const float pv = static_cast<float>(previous.v), v = static_cast<float>(u.v);
  const float va = RampAverage(pv, v, SpeedInvStep(pv, v, inv_up, inv_down));
  const float sa = RampAverage(static_cast<float>(previous.steer), static_cast<float>(u.steer),
                               Inverse(model.steer_rate_max() * dt));
  return ToTwist(model, {va, sa});
}

PACE_BATCH_CLONES
void StepAverageBatch(const MotionModel& model, const Control& previous, double dt, const Eigen::ArrayXXf& v,
                      const Eigen::ArrayXXf& steer, int k0, int k1, Eigen::ArrayXXf& v_avg,
                      Eigen::ArrayXXf& omega) {
  const Eigen::Index rows = v.rows();
  const int n = k1 - k0;
  if (n <= 0 || v.cols() == 0) return;
  const float inv_up = Inverse(model.accel_max_mps2 * dt), inv_down = Inverse(model.decel_max_mps2 * dt);
  const float inv_rate = Inverse(model.steer_rate_max() * dt);
  const bool car = model.kind == MotionModelKind::kAckermann;
  const float inv_l = static_cast<float>(1.0 / model.wheelbase_m);
  // Column 0 follows the robot's current command: broadcast it once.
  constexpr int kChunk = 64;
  alignas(64) float pv0[kChunk], ps0[kChunk];
  std::fill(pv0, pv0 + kChunk, static_cast<float>(previous.v));
  std::fill(ps0, ps0 + kChunk, static_cast<float>(previous.steer));
  for (Eigen::Index t = 0; t < v.cols(); ++t) {
    const Eigen::Index off = t * rows + k0;
    for (int i0 = 0; i0 < n; i0 += (t == 0 ? kChunk : n)) {
      const int m = t == 0 ? std::min(kChunk, n - i0) : n;
      const float* vp = t == 0 ? pv0 : v.data() + off - rows + i0;
      const float* sp = t == 0 ? ps0 : steer.data() + off - rows + i0;
      const float* vc = v.data() + off + i0;
      const float* sc = steer.data() + off + i0;
      float* va = v_avg.data() + off + i0;
      float* wc = omega.data() + off + i0;
      if (car) {
        StepAverageColumn<true>(m, inv_up, inv_down, inv_rate, inv_l, vp, sp, vc, sc, va, wc);
      } else {
        StepAverageColumn<false>(m, inv_up, inv_down, inv_rate, inv_l, vp, sp, vc, sc, va, wc);
      }
    }
  }
}

namespace {
// One step along the arc's chord (StepUnicycle) for n rows; the columns are distinct, which __restrict
// tells the vectoriser. kFromStart: column 0, every row starting from the one pose in x_prev[0], y_prev[0],
// th_prev[0]. Always inlined, so that each clone of RolloutBatch vectorises it at its own width.
template <bool kFromStart>
__attribute__((always_inline)) inline void StepColumn(int n, float dt, const float* __restrict th_prev,
                                                      const float* __restrict x_prev,
                                                      const float* __restrict y_prev,
                                                      const float* __restrict v, const float* __restrict w,
                                                      float* __restrict x, float* __restrict y,
                                                      float* __restrict th) {
  for (int i = 0; i < n; ++i) {
    const int j = kFromStart ? 0 : i;
    const float phi = dt * w[i];
    float s, c;
    internal::FastSinCos(th_prev[j] + 0.5f * phi, &s, &c);
    const float chord = dt * v[i] * std::max(0.0f, 1.0f - phi * phi * (1.0f / 24.0f));
    x[i] = x_prev[j] + chord * c;
    y[i] = y_prev[j] + chord * s;
    th[i] = th_prev[j] + phi;
  }
}
}  // namespace

PACE_BATCH_CLONES
void RolloutBatch(const Pose2D& start, double dt, const Eigen::ArrayXXf& v, const Eigen::ArrayXXf& omega,
                  int k0, int k1, Eigen::ArrayXXf& x, Eigen::ArrayXXf& y, Eigen::ArrayXXf& theta) {
  const int n = k1 - k0;
  const float fdt = static_cast<float>(dt);
  const Eigen::Index steps = v.cols();
  if (steps == 0 || n <= 0) return;
  const float x0 = static_cast<float>(start.x), y0 = static_cast<float>(start.y),
              th0 = static_cast<float>(start.theta);
  StepColumn<true>(n, fdt, &th0, &x0, &y0, v.data() + k0, omega.data() + k0, x.data() + k0, y.data() + k0,
                   theta.data() + k0);
  const Eigen::Index rows = v.rows();
  for (Eigen::Index t = 1; t < steps; ++t) {
    const Eigen::Index prev = (t - 1) * rows + k0, now = t * rows + k0;
    StepColumn<false>(n, fdt, theta.data() + prev, x.data() + prev, y.data() + prev, v.data() + now,
                      omega.data() + now, x.data() + now, y.data() + now, theta.data() + now);
  }
}

}  // namespace pace::planner
