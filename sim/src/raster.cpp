#include "raster.h"

#include "pace/core/grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pace::sim::internal {

GridFrame::GridFrame(int width, int height, double resolution_m, const Pose2D& frame)
    : width_(width),
      height_(height),
      res_(resolution_m),
      c_(std::cos(frame.theta)),
      s_(std::sin(frame.theta)),
      frame_(frame) {}

Eigen::Vector2d GridFrame::ToGrid(const Eigen::Vector2d& w) const {
  const double dx = w.x() - frame_.x;
  const double dy = w.y() - frame_.y;
  const double lx = c_ * dx + s_ * dy;
  const double ly = -s_ * dx + c_ * dy;
  return {lx / res_ + width_ * 0.5, ly / res_ + height_ * 0.5};
}

Eigen::Vector2d GridFrame::ToWorld(const Eigen::Vector2d& g) const {
  const double lx = (g.x() - width_ * 0.5) * res_;
  const double ly = (g.y() - height_ * 0.5) * res_;
  return {frame_.x + c_ * lx - s_ * ly, frame_.y + s_ * lx + c_ * ly};
}

void FillPolygon(const std::vector<Eigen::Vector2d>& pts, int width, int height, std::vector<uint8_t>& mask) {
  thread_local std::vector<std::vector<double>> rows;
  if (static_cast<int>(rows.size()) < height) rows.resize(height);
  int row_lo = height;
  int row_hi = -1;
  const size_t n = pts.size();
  if (n < 3) return;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& p = pts[i];
    const Eigen::Vector2d& q = pts[(i + 1) % n];
    if (p.y() == q.y()) continue;
    const double ylo = std::min(p.y(), q.y());
    const double yhi = std::max(p.y(), q.y());
    // Rows whose centre yc = r + 0.5 satisfies ylo <= yc < yhi.
    int r0 = static_cast<int>(std::ceil(ylo - 0.5));
    int r1 = static_cast<int>(std::ceil(yhi - 0.5)) - 1;
    r0 = std::max(r0, 0);
    r1 = std::min(r1, height - 1);
    if (r0 > r1) continue;
    const double inv = (q.x() - p.x()) / (q.y() - p.y());
    for (int r = r0; r <= r1; ++r) rows[r].push_back(p.x() + (r + 0.5 - p.y()) * inv);
    row_lo = std::min(row_lo, r0);
    row_hi = std::max(row_hi, r1);
  }
  for (int r = row_lo; r <= row_hi; ++r) {
    std::vector<double>& xs = rows[r];
    std::sort(xs.begin(), xs.end());
    uint8_t* row = mask.data() + static_cast<size_t>(r) * width;
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      // Columns whose centre c + 0.5 lies in [x0, x1).
      const int c0 = std::max(0, static_cast<int>(std::ceil(std::max(xs[k], -1.0) - 0.5)));
      const int c1 =
          std::min(width - 1, static_cast<int>(std::ceil(std::min(xs[k + 1], width + 1.0) - 0.5)) - 1);
      if (c0 <= c1) std::fill(row + c0, row + c1 + 1, uint8_t{1});
    }
    xs.clear();
  }
}

namespace {
// Liang-Barsky clip of a + t (b - a) to [0, w] x [0, h].
bool ClipToBox(Eigen::Vector2d& a, Eigen::Vector2d& b, double w, double h) {
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a.x(), w - a.x(), a.y(), h - a.y()};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
    if (t0 > t1) return false;
  }
  const Eigen::Vector2d a0 = a;
  a = a0 + t0 * d;
  b = a0 + t1 * d;
  return true;
}
}  // namespace

void MarkSegment(Eigen::Vector2d a, Eigen::Vector2d b, int width, int height, std::vector<uint8_t>& mask) {
  if (!ClipToBox(a, b, width, height)) return;
  int cx = std::clamp(static_cast<int>(std::floor(a.x())), 0, width - 1);
  int cy = std::clamp(static_cast<int>(std::floor(a.y())), 0, height - 1);
  const int ex = std::clamp(static_cast<int>(std::floor(b.x())), 0, width - 1);
  const int ey = std::clamp(static_cast<int>(std::floor(b.y())), 0, height - 1);
  const Eigen::Vector2d d = b - a;
  const int sx = d.x() > 0 ? 1 : -1;
  const int sy = d.y() > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double tdx = d.x() != 0 ? std::fabs(1.0 / d.x()) : inf;
  const double tdy = d.y() != 0 ? std::fabs(1.0 / d.y()) : inf;
  double tmx = d.x() != 0 ? ((sx > 0 ? cx + 1 - a.x() : a.x() - cx) * tdx) : inf;
  double tmy = d.y() != 0 ? ((sy > 0 ? cy + 1 - a.y() : a.y() - cy) * tdy) : inf;
  const int max_steps = std::abs(ex - cx) + std::abs(ey - cy) + 2;
  for (int step = 0; step <= max_steps; ++step) {
    mask[static_cast<size_t>(cy) * width + cx] = 1;
    if (cx == ex && cy == ey) break;
    if (tmx < tmy) {
      if (tmx > 1.0) break;
      cx += sx;
      tmx += tdx;
    } else {
      if (tmy > 1.0) break;
      cy += sy;
      tmy += tdy;
    }
    if (cx < 0 || cy < 0 || cx >= width || cy >= height) break;
  }
}

bool ClipSegmentToDisc(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, double r,
                       double* t0, double* t1) {
  const Eigen::Vector2d d = b - a;
  const Eigen::Vector2d f = a - c;
  const double A = d.squaredNorm();
  const double B = 2 * f.dot(d);
  const double C = f.squaredNorm() - r * r;
  if (A == 0.0) {
    if (C > 0) return false;
    *t0 = 0;
    *t1 = 1;
    return true;
  }
  const double disc = B * B - 4 * A * C;
  if (disc < 0) return false;
  const double sq = std::sqrt(disc);
  const double lo = std::max(0.0, (-B - sq) / (2 * A));
  const double hi = std::min(1.0, (-B + sq) / (2 * A));
  if (lo > hi) return false;
  *t0 = lo;
  *t1 = hi;
  return true;
}

void PaintUnknownCells(const std::vector<uint8_t>& free_mask, const std::vector<uint8_t>& occ_mask,
                       std::vector<int8_t>& cells) {
  const size_t n = std::min({cells.size(), free_mask.size(), occ_mask.size()});
  for (size_t i = 0; i < n; ++i) {
    if (cells[i] != kUnknown) continue;
    if (occ_mask[i]) {
      cells[i] = kOccupied;
    } else if (free_mask[i]) {
      cells[i] = kFree;
    }
  }
}

}  // namespace pace::sim::internal
