#include "pace/planner/goal_field.h"

#include <algorithm>
#include <cmath>

#include "internal/batch_clones.h"
#include "pace/core/config.h"

namespace pace::planner {

namespace {
// Bucket width of the untidy queue in coarse cells: front ordering errors stay below a quarter cell
// (Yatziv et al. 2006 use one bucket per minimum step; a finer bucket costs nothing but a longer ring).
constexpr float kBucketCells = 0.25f;
}  // namespace

Status GoalFieldConfig::Validate(const std::string& prefix) const {
  PACE_RETURN_IF_ERROR(CheckCount(prefix + ".downsample", downsample, 1, 16));
  PACE_RETURN_IF_ERROR(CheckInRange(prefix + ".cost_factor", cost_factor, 0.0, 100.0));
  PACE_RETURN_IF_ERROR(CheckInRange(prefix + ".seed_radius_m", seed_radius_m, 0.0, 10.0));
  return Status::Ok();
}

GoalField::GoalField(const GoalFieldConfig& config, uint32_t width, uint32_t height) : config_(config) {
  Resize(width, height);
}

void GoalField::Resize(uint32_t width, uint32_t height) {
  fine_w_ = width;
  fine_h_ = height;
  const int ds = std::max(config_.downsample, 1);
  cw_ = static_cast<int>((width + ds - 1) / ds);
  ch_ = static_cast<int>((height + ds - 1) / ds);
  const size_t n = static_cast<size_t>(cw_) * ch_;
  speed_.assign(n, 0.0f);
  for (int g = 0; g < 2; ++g) {
    u_[g].assign(n, kUnreached);
    valid_[g].assign(n, 0.0f);
  }
  d_.assign(n, 0.0f);
  d_valid_.assign(n, 0.0f);
  next_.assign(n, -1);
  prev_.assign(n, -1);
  bucket_of_.assign(n, -1);
  frozen_.assign(n, 0);
  // The ring for the standard resolution, so the first Compute() on a standard map does not allocate.
  head_.assign(static_cast<size_t>(BucketCount(kStandardResolutionM * static_cast<float>(ds))), -1);
}

int GoalField::BucketCount(float cell_m) const {
  // Ring size: the seeds start in [0, seed radius + cell diagonal]; later every queued value lies within
  // one step (cell * F_max <= cell * (1 + cost_factor)) of the front. Four spare buckets for rounding.
  const double span_m =
      std::max(config_.seed_radius_m + 1.5 * cell_m, cell_m * (1.0 + config_.cost_factor) * 1.5);
  return static_cast<int>(std::ceil(span_m / (kBucketCells * cell_m))) + 4;
}

void GoalField::Downsample(const float* costs, uint32_t width, uint32_t height, float resolution_m) {
  const int ds = std::max(config_.downsample, 1);
  cell_m_ = resolution_m * static_cast<float>(ds);
  x0_ = -0.5f * static_cast<float>(width) * resolution_m;
  y0_ = -0.5f * static_cast<float>(height) * resolution_m;
  bucket_m_ = kBucketCells * cell_m_;
  num_buckets_ = BucketCount(cell_m_);
  if (static_cast<int>(head_.size()) < num_buckets_) head_.resize(static_cast<size_t>(num_buckets_));
  const float k = static_cast<float>(config_.cost_factor);
  for (int r = 0; r < ch_; ++r) {
    for (int c = 0; c < cw_; ++c) {
      float c_min = kLethalCost;
      const uint32_t r1 = std::min<uint32_t>(height, static_cast<uint32_t>((r + 1) * ds));
      const uint32_t c1 = std::min<uint32_t>(width, static_cast<uint32_t>((c + 1) * ds));
      for (uint32_t fr = static_cast<uint32_t>(r * ds); fr < r1; ++fr) {
        const float* row = costs + static_cast<size_t>(fr) * width;
        for (uint32_t fc = static_cast<uint32_t>(c * ds); fc < c1; ++fc) c_min = std::min(c_min, row[fc]);
      }
      speed_[static_cast<size_t>(r) * cw_ + c] = c_min < kLethalCost ? 1.0f + k * c_min : 0.0f;
    }
  }
}

void GoalField::Unlink(int cell) {
  const int b = bucket_of_[cell];
  if (b < 0) return;
  const int p = prev_[cell], n = next_[cell];
  if (p >= 0) {
    next_[p] = n;
  } else {
    head_[b] = n;
  }
  if (n >= 0) prev_[n] = p;
  bucket_of_[cell] = -1;
  --queued_;
}

void GoalField::Push(int cell, float value) {
  Unlink(cell);
  // Never behind the bucket being drained: an untidy queue may see a value a hair below the front.
  const int abs_bucket = std::max(cur_, static_cast<int>(value / bucket_m_));
  const int b = abs_bucket % num_buckets_;
  bucket_of_[cell] = b;
  prev_[cell] = -1;
  next_[cell] = head_[b];
  if (head_[b] >= 0) prev_[head_[b]] = cell;
  head_[b] = cell;
  ++queued_;
}

void GoalField::March(int goal, float gx, float gy) {
  std::vector<float>& u = u_[goal];
  std::vector<float>& valid = valid_[goal];
  std::fill(u.begin(), u.end(), kUnreached);
  std::fill(valid.begin(), valid.end(), 0.0f);
  std::fill(frozen_.begin(), frozen_.end(), 0);
  std::fill(bucket_of_.begin(), bucket_of_.end(), -1);
  std::fill(head_.begin(), head_.begin() + num_buckets_, -1);
  cur_ = 0;
  queued_ = 0;
  goal_x_[goal] = gx;
  goal_y_[goal] = gy;

  // A goal outside the box of coarse centres is clamped into it; its values carry the straight
  // distance from the clamped point (Euclidean continuation, as for queries outside the box).
  const float s = cell_m_;
  const float cx = std::clamp(gx, x0_ + 0.5f * s, x0_ + (static_cast<float>(cw_) - 0.5f) * s);
  const float cy = std::clamp(gy, y0_ + 0.5f * s, y0_ + (static_cast<float>(ch_) - 0.5f) * s);
  const float offset = std::hypot(gx - cx, gy - cy);
  const int gc = std::clamp(static_cast<int>(std::floor((cx - x0_) / s)), 0, cw_ - 1);
  const int gr = std::clamp(static_cast<int>(std::floor((cy - y0_) / s)), 0, ch_ - 1);
  const float radius = static_cast<float>(config_.seed_radius_m);
  const int reach = static_cast<int>(std::ceil(radius / s)) + 1;
  bool any = false;
  for (int r = std::max(0, gr - reach); r <= std::min(ch_ - 1, gr + reach); ++r) {
    for (int c = std::max(0, gc - reach); c <= std::min(cw_ - 1, gc + reach); ++c) {
      const int i = r * cw_ + c;
      if (speed_[i] <= 0.0f) continue;
      const float px = x0_ + (static_cast<float>(c) + 0.5f) * s,
                  py = y0_ + (static_cast<float>(r) + 0.5f) * s;
      const float d = std::hypot(px - cx, py - cy);
      if (d > radius && !(r == gr && c == gc)) continue;
      u[i] = offset + d;
      Push(i, u[i]);
      any = true;
    }
  }
  seeded_[goal] = any;
  if (!any) return;

  const int w = cw_, h = ch_;
  auto known = [&](int r, int c) -> float {
    if (r < 0 || c < 0 || r >= h || c >= w) return kUnreached;
    const int i = r * w + c;
    return frozen_[i] ? u[i] : kUnreached;
  };
  while (queued_ > 0) {
    int b = cur_ % num_buckets_;
    while (head_[b] < 0) {
      ++cur_;
      b = cur_ % num_buckets_;
    }
    const int i = head_[b];
    Unlink(i);
    frozen_[i] = 1;
    valid[i] = 1.0f;
    const int r = i / w, c = i % w;
    const int nr[4] = {r, r, r - 1, r + 1};
    const int nc[4] = {c - 1, c + 1, c, c};
    for (int k = 0; k < 4; ++k) {
      if (nr[k] < 0 || nc[k] < 0 || nr[k] >= h || nc[k] >= w) continue;
      const int j = nr[k] * w + nc[k];
      if (frozen_[j] || speed_[j] <= 0.0f) continue;
      // First-order upwind update of |grad u| = F at j from its frozen neighbours (Sethian 1996):
      // one-sided a + hF when only one axis is known or the axes differ by >= hF, else the root of
      // (u - a)^2 + (u - b)^2 = (hF)^2.
      float a = std::min(known(nr[k], nc[k] - 1), known(nr[k], nc[k] + 1));
      float bb = std::min(known(nr[k] - 1, nc[k]), known(nr[k] + 1, nc[k]));
      if (bb < a) std::swap(a, bb);
      const float step = s * speed_[j];
      float cand;
      if (bb - a >= step) {
        cand = a + step;
      } else {
        const float diff = bb - a;
        cand = 0.5f * (a + bb + std::sqrt(2.0f * step * step - diff * diff));
      }
      if (cand < u[j]) {
        u[j] = cand;
        Push(j, cand);
      }
    }
  }
}

void GoalField::Compute(const Costmap& map, const GoalGeometry& goals) {
  Compute(map.costs().data(), map.width(), map.height(), map.resolution_m(), goals);
}

void GoalField::Compute(const float* costs, uint32_t width, uint32_t height, float resolution_m,
                        const GoalGeometry& goals) {
  if (width != fine_w_ || height != fine_h_) Resize(width, height);
  goals_ = goals;
  Downsample(costs, width, height, resolution_m);
  March(0, goals.g1x, goals.g1y);
  const size_t n = d_.size();
  if (!goals.has_g2) {
    DropG2();
    return;
  }
  March(1, goals.g2x, goals.g2y);
  const float beta = goals.beta;
  for (size_t i = 0; i < n; ++i) {
    const float both = valid_[0][i] * valid_[1][i];
    d_valid_[i] = both;
    d_[i] = both > 0.0f ? beta * u_[0][i] + (1.0f - beta) * u_[1][i] : 0.0f;
  }
}

float GoalField::Lookup(const std::vector<float>& u, const std::vector<float>& valid, float x, float y,
                        int goal) const {
  float out;
  LookupBatch(u.data(), valid.data(), goal, &x, &y, 1, &out);
  return out;
}

void GoalField::DistanceBatch(const float* x, const float* y, int n, float* out) const {
  LookupBatch(d_.data(), d_valid_.data(), -1, x, y, n, out);
}

PACE_BATCH_CLONES
void GoalField::LookupBatch(const float* u, const float* valid, int goal, const float* x, const float* y,
                            int n, float* out) const {
  // Where the field has no value: the Euclidean blend of both goals (goal < 0) or the one goal's distance.
  auto euclid = [&](float px, float py) {
    if (goal < 0) return GoalDistance(goals_, px, py);
    return std::hypot(px - goal_x_[goal], py - goal_y_[goal]);
  };
  const bool seeded = goal < 0 ? (seeded_[0] && (!goals_.has_g2 || seeded_[1])) : seeded_[goal];
  if (!seeded || cw_ == 0) {
    for (int i = 0; i < n; ++i) out[i] = euclid(x[i], y[i]);
    return;
  }
  // Per block of points: corners and weights in one loop without branches (vectorised), on locals (members
  // could alias `out` and would keep it scalar), then the four values, then the sum. A point outside the box
  // of centres is clamped into it (NaN lands on 0) and pays the distance to the box. c0 <= max(cw - 2, 0),
  // so the corner offsets min(c0 + 1, cw - 1) - c0 and the row's are the same for every point.
  const float cell = cell_m_, x0 = x0_, y0 = y0_;
  const int cw = cw_;
  const float inv = 1.0f / cell;
  const float max_x = static_cast<float>(cw_ - 1), max_y = static_cast<float>(ch_ - 1);
  const int c_last = std::max(cw_ - 2, 0), r_last = std::max(ch_ - 2, 0);
  const int dc = cw_ > 1 ? 1 : 0, dr = ch_ > 1 ? cw_ : 0;
  constexpr int kChunk = 64;
  alignas(64) int base[kChunk];
  alignas(64) float tx[kChunk], ty[kChunk], outside[kChunk], sum[kChunk];
  alignas(64) float u00[kChunk], u01[kChunk], u10[kChunk], u11[kChunk];
  alignas(64) float v00[kChunk], v01[kChunk], v10[kChunk], v11[kChunk];
  for (int i0 = 0; i0 < n; i0 += kChunk) {
    const int m = std::min(kChunk, n - i0);
    const float* xs = x + i0;
    const float* ys = y + i0;
    float* o = out + i0;
    for (int i = 0; i < m; ++i) {
      const float fx = (xs[i] - x0) * inv - 0.5f, fy = (ys[i] - y0) * inv - 0.5f;
      const float lx = fx > 0.0f ? fx : 0.0f, ly = fy > 0.0f ? fy : 0.0f;
      const float cx = lx < max_x ? lx : max_x, cy = ly < max_y ? ly : max_y;
      outside[i] = cell * std::sqrt((fx - cx) * (fx - cx) + (fy - cy) * (fy - cy));
      const int c0 = std::min(static_cast<int>(cx), c_last);
      const int r0 = std::min(static_cast<int>(cy), r_last);
      tx[i] = cx - static_cast<float>(c0);
      ty[i] = cy - static_cast<float>(r0);
      base[i] = r0 * cw + c0;
    }
    for (int i = 0; i < m; ++i) {
      const int b = base[i];
      u00[i] = u[b];
      u01[i] = u[b + dc];
      u10[i] = u[b + dr];
      u11[i] = u[b + dr + dc];
      v00[i] = valid[b];
      v01[i] = valid[b + dc];
      v10[i] = valid[b + dr];
      v11[i] = valid[b + dr + dc];
    }
    for (int i = 0; i < m; ++i) {
      const float w00 = (1.0f - tx[i]) * (1.0f - ty[i]) * v00[i], w01 = tx[i] * (1.0f - ty[i]) * v01[i];
      const float w10 = (1.0f - tx[i]) * ty[i] * v10[i], w11 = tx[i] * ty[i] * v11[i];
      sum[i] = w00 + w01 + w10 + w11;
      o[i] = (w00 * u00[i] + w01 * u01[i] + w10 * u10[i] + w11 * u11[i]) / sum[i] + outside[i];
    }
    for (int i = 0; i < m; ++i) {
      if (!(sum[i] > 1e-6f)) o[i] = euclid(xs[i], ys[i]);
    }
  }
}

void GoalField::DropG2() {
  goals_.has_g2 = false;
  goals_.beta = 0.0f;
  std::copy(u_[0].begin(), u_[0].end(), d_.begin());
  std::copy(valid_[0].begin(), valid_[0].end(), d_valid_.begin());
  seeded_[1] = false;
}

bool GoalField::Reaches(int goal, float x, float y) const {
  if (!seeded_[goal] || cw_ == 0) return false;
  const float fc = std::floor((x - x0_) / cell_m_), fr = std::floor((y - y0_) / cell_m_);
  if (!(fc >= -1.0f && fr >= -1.0f && fc <= static_cast<float>(cw_) && fr <= static_cast<float>(ch_)))
    return false;
  const int c = static_cast<int>(fc), r = static_cast<int>(fr);
  for (int rr = std::max(r - 1, 0); rr <= std::min(r + 1, ch_ - 1); ++rr) {
    for (int cc = std::max(c - 1, 0); cc <= std::min(c + 1, cw_ - 1); ++cc) {
      if (valid_[goal][static_cast<size_t>(rr) * cw_ + cc] > 0.0f) return true;
    }
  }
  return false;
}

}  // namespace pace::planner
