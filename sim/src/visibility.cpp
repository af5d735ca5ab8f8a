#include "pace/sim/visibility.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "local_world.h"

namespace pace::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Entry {
  Eigen::Vector2d p;
  double angle;
  int event;     // index of the world vertex that produced it
  bool far;      // the far end of a window
  int edges[2];  // world edges the point lies on (-1 for none)
};

// A uniform grid over the edges: each edge is listed in every cell its segment passes through, so the edges
// a segment can meet are among those listed in the cells that segment passes through. Both walks pad the
// cells by a hair, so rounding cannot lose a meeting near a cell's side. Built per visibility query, O(n).
class EdgeGrid {
 public:
  explicit EdgeGrid(const std::vector<Edge>& edges) : seen_(edges.size(), 0) {
    lo_ = hi_ = edges.front().a;
    for (const Edge& e : edges) {
      lo_ = lo_.cwiseMin(e.a);
      hi_ = hi_.cwiseMax(e.a);
    }
    const Eigen::Vector2d extent = hi_ - lo_;
    // About two edges a cell, at most 512 cells a side.
    const double area = std::max(extent.x() * extent.y(), 1e-12);
    cell_ = std::max(
        {1.5 * std::sqrt(area / static_cast<double>(edges.size())), extent.maxCoeff() / 512.0, 1e-6});
    nx_ = static_cast<int>(extent.x() / cell_) + 1;
    ny_ = static_cast<int>(extent.y() / cell_) + 1;
    pad_ = 1e-7 * cell_ + 1e-9;
    cells_.resize(static_cast<size_t>(nx_) * ny_);
    for (int i = 0; i < static_cast<int>(edges.size()); ++i) {
      ForCells(edges[i].a, edges[i].b, [&](size_t c) {
        cells_[c].push_back(i);
        return false;
      });
    }
  }
  // Calls f(edge) once for every edge listed along segment a-b until f returns true; returns whether it did.
  template <class F>
  bool Any(const Eigen::Vector2d& a, const Eigen::Vector2d& b, F f) {
    ++tick_;
    return ForCells(a, b, [&](size_t c) {
      for (int e : cells_[c]) {
        if (seen_[e] == tick_) continue;
        seen_[e] = tick_;
        if (f(e)) return true;
      }
      return false;
    });
  }
  // A length of segment from any point of the grid that is sure to leave it.
  double Span(const Eigen::Vector2d& from) const {
    return (hi_ - lo_).norm() + (from - 0.5 * (lo_ + hi_)).norm() + 2 * cell_;
  }

 private:
  // The cells along a-b, row by row: in each row, the x-range of the segment within the row's band.
  template <class F>
  bool ForCells(const Eigen::Vector2d& a, const Eigen::Vector2d& b, F f) const {
    const double y0 = std::min(a.y(), b.y()) - pad_, y1 = std::max(a.y(), b.y()) + pad_;
    const int j0 = std::max(0, Index(y0 - lo_.y())), j1 = std::min(ny_ - 1, Index(y1 - lo_.y()));
    const double dy = b.y() - a.y();
    for (int j = j0; j <= j1; ++j) {
      const double band0 = std::max(y0, lo_.y() + j * cell_ - pad_);
      const double band1 = std::min(y1, lo_.y() + (j + 1) * cell_ + pad_);
      double x0 = std::min(a.x(), b.x()), x1 = std::max(a.x(), b.x());
      if (std::fabs(dy) > 1e-300) {
        const double ta = std::clamp((band0 - a.y()) / dy, 0.0, 1.0);
        const double tb = std::clamp((band1 - a.y()) / dy, 0.0, 1.0);
        const double xa = a.x() + ta * (b.x() - a.x()), xb = a.x() + tb * (b.x() - a.x());
        x0 = std::min(xa, xb);
        x1 = std::max(xa, xb);
      }
      const int i0 = std::max(0, Index(x0 - pad_ - lo_.x())),
                i1 = std::min(nx_ - 1, Index(x1 + pad_ - lo_.x()));
      for (int i = i0; i <= i1; ++i) {
        if (f(static_cast<size_t>(j) * nx_ + i)) return true;
      }
    }
    return false;
  }
  int Index(double d) const {
    const double k = std::floor(d / cell_);
    return k < -1.0 ? -1 : (k > 1e9 ? 1000000000 : static_cast<int>(k));
  }

  Eigen::Vector2d lo_, hi_;
  double cell_ = 1.0, pad_ = 0.0;
  int nx_ = 1, ny_ = 1;
  std::vector<std::vector<int>> cells_;
  std::vector<uint32_t> seen_;
  uint32_t tick_ = 0;
};

bool SharesEdge(const Entry& a, const Entry& b, int* edge) {
  for (int i : a.edges) {
    if (i < 0) continue;
    for (int j : b.edges) {
      if (i == j) {
        *edge = i;
        return true;
      }
    }
  }
  return false;
}

}  // namespace

VisibilityPolygon ComputeVisibility(const World& world, const Eigen::Vector2d& q) {
  VisibilityPolygon poly;
  poly.origin_ = q;
  if (!world.Contains(q) || world.DistanceToBoundary(q) < 1e-9) return poly;
  const std::vector<Edge>& edges = world.edges();
  const int n = static_cast<int>(edges.size());

  // Large worlds look up the edges near each line of sight instead of testing them all.
  constexpr int kGridAbove = 96;
  std::optional<EdgeGrid> grid;
  if (n > kGridAbove) grid.emplace(edges);

  std::vector<Entry> entries;
  entries.reserve(2 * n);
  for (int v = 0; v < n; ++v) {
    const Eigen::Vector2d& u = edges[v].a;
    const int e_prev = edges[v].prev;
    auto blocks = [&](int i) {
      return i != v && i != e_prev && SegmentsIntersect(q, u, edges[i].a, edges[i].b);
    };
    bool visible = true;
    if (grid) {
      visible = !grid->Any(q, u, blocks);
    } else {
      for (int i = 0; i < n && visible; ++i) visible = !blocks(i);
    }
    if (!visible) continue;
    const Eigen::Vector2d& a = edges[e_prev].a;
    const Eigen::Vector2d& b = edges[v].b;
    const double sa = Orient(q, u, a);
    const double sb = Orient(q, u, b);
    const double angle = std::atan2(u.y() - q.y(), u.x() - q.x());
    Entry near{u, angle, v, false, {e_prev, v}};
    const double du = (u - q).norm();
    if (std::fabs(sa) <= 1e-12 * du * (a - q).norm() || std::fabs(sb) <= 1e-12 * du * (b - q).norm()) {
      // An edge at u is collinear with the line of sight (e.g. the viewpoint on the extension of a wall):
      // the grazing test is undecided, so look just clockwise and just counter-clockwise of u instead.
      for (const double eps : {-1e-7, 1e-7}) {
        const Eigen::Vector2d d(std::cos(eps) * (u.x() - q.x()) - std::sin(eps) * (u.y() - q.y()),
                                std::sin(eps) * (u.x() - q.x()) + std::cos(eps) * (u.y() - q.y()));
        const auto [t, e] = world.RayCast(q, d);
        if (e < 0) continue;
        entries.push_back({q + t * d, angle, v, t > 1.0 + 1e-6, {e, -1}});
      }
      continue;
    }
    const bool grazing = (sa > 0 && sb > 0) || (sa < 0 && sb < 0);
    if (!grazing) {
      entries.push_back(near);
      continue;
    }
    // The line of sight grazes a reflex vertex and lands on the next wall behind it: a window.
    const Eigen::Vector2d dir = u - q;
    double best = kInf;
    int best_edge = -1;
    // The nearest wall beyond u; of equally near ones the lowest index, whichever order they come in.
    auto nearer = [&](int i) {
      if (i == v || i == e_prev) return false;
      if (auto t = RaySegment(q, dir, edges[i].a, edges[i].b);
          t && *t > 1.0 + 1e-12 && (*t < best || (*t == best && i < best_edge))) {
        best = *t;
        best_edge = i;
      }
      return false;
    };
    if (grid) {
      grid->Any(q, q + dir * (grid->Span(q) / dir.norm()), nearer);
    } else {
      for (int i = 0; i < n; ++i) nearer(i);
    }
    if (best_edge < 0) {
      entries.push_back(near);
      continue;
    }
    Entry far{q + best * dir, angle, v, true, {best_edge, -1}};
    // Walls next to u lie on the counter-clockwise side (sa > 0): just before u's angle the view passes u
    // and reaches the far wall, so the far point comes first in counter-clockwise order.
    if (sa > 0) {
      entries.push_back(far);
      entries.push_back(near);
    } else {
      entries.push_back(near);
      entries.push_back(far);
    }
  }
  std::stable_sort(entries.begin(), entries.end(),
                   [](const Entry& x, const Entry& y) { return x.angle < y.angle; });
  const size_t m = entries.size();
  poly.vertices_.resize(m);
  for (size_t k = 0; k < m; ++k) {
    const Entry& cur = entries[k];
    const Entry& nxt = entries[(k + 1) % m];
    VisibilityVertex& out = poly.vertices_[k];
    out.p = cur.p;
    out.angle = cur.angle;
    int edge = -1;
    if (cur.event == nxt.event && cur.far != nxt.far && m > 1) {
      edge = -1;  // the window itself
    } else if (SharesEdge(cur, nxt, &edge)) {
      // wall piece between two consecutive vertices
    } else {
      // Numerically inconsistent neighbours (near-degenerate input): ask the wall along the middle angle.
      double a0 = cur.angle;
      double a1 = nxt.angle;
      if (a1 <= a0) a1 += 2 * M_PI;
      const double mid = 0.5 * (a0 + a1);
      edge = world.RayCast(q, {std::cos(mid), std::sin(mid)}).second;
    }
    out.edge_to_next = edge;
  }
  return poly;
}

VisibilityPolygon ComputeVisibilityWithin(const World& world, const Eigen::Vector2d& q, double radius) {
  // Below this many edges the cut costs more than it saves.
  constexpr int kCutAbove = 128;
  const bool box_holds_world = (world.min_corner() - q).cwiseAbs().maxCoeff() < radius &&
                               (world.max_corner() - q).cwiseAbs().maxCoeff() < radius;
  if (world.num_vertices() <= kCutAbove || box_holds_world || !(radius > 0.0)) {
    return ComputeVisibility(world, q);
  }
  // The box's half side exceeds the radius by at least 0.13 m, so its sides lie outside the disc. When a
  // map vertex sits on a side line (grid-traced maps put their vertices on a lattice) or a wall runs through
  // a corner, the box grows and moves off centre by a few millimetres and is tried again.
  for (int attempt = 0; attempt < 4; ++attempt) {
    const double half = radius * 1.02 + 0.05 + 0.0137 * attempt;
    const Eigen::Vector2d center = q + attempt * Eigen::Vector2d(0.0071, -0.0043);
    std::optional<internal::LocalWorld> local = internal::ClipWorldToBox(world, q, center, half);
    if (!local) continue;
    VisibilityPolygon poly = ComputeVisibility(local->world, q);
    for (VisibilityVertex& v : poly.vertices_) {
      if (v.edge_to_next < 0) continue;
      const int id = local->world_edge[v.edge_to_next];
      v.edge_to_next = id == internal::kBoxEdge ? kBeyondRange : id;
    }
    return poly;
  }
  return ComputeVisibility(world, q);
}

double RayToBoundaryEdge(const VisibilityPolygon& poly, size_t k, const Eigen::Vector2d& dir) {
  const auto& vs = poly.vertices();
  const Eigen::Vector2d& a = vs[k].p;
  const Eigen::Vector2d& b = vs[(k + 1) % vs.size()].p;
  const Eigen::Vector2d e = b - a;
  const double denom = Cross(dir, e);
  if (denom == 0.0) return kInf;
  return Cross(a - poly.origin(), e) / denom;
}

std::pair<double, int> VisibilityPolygon::RangeAt(double angle) const {
  if (vertices_.empty()) return {0.0, -1};
  const double a = std::atan2(std::sin(angle), std::cos(angle));
  // k = last vertex with angle <= a (cyclic: before the first vertex means the closing edge).
  auto it = std::upper_bound(vertices_.begin(), vertices_.end(), a,
                             [](double x, const VisibilityVertex& v) { return x < v.angle; });
  size_t k = it == vertices_.begin() ? vertices_.size() - 1 : static_cast<size_t>(it - vertices_.begin()) - 1;
  const Eigen::Vector2d dir(std::cos(a), std::sin(a));
  const double t = RayToBoundaryEdge(*this, k, dir);
  return {t, vertices_[k].edge_to_next};
}

std::vector<Window> VisibilityPolygon::Windows() const {
  std::vector<Window> out;
  const size_t m = vertices_.size();
  for (size_t k = 0; k < m; ++k) {
    if (vertices_[k].edge_to_next != -1) continue;
    const Eigen::Vector2d& a = vertices_[k].p;
    const Eigen::Vector2d& b = vertices_[(k + 1) % m].p;
    const bool a_near = (a - origin_).squaredNorm() < (b - origin_).squaredNorm();
    out.push_back(a_near ? Window{a, b} : Window{b, a});
  }
  return out;
}

bool VisibilityPolygon::Contains(const Eigen::Vector2d& p) const {
  if (vertices_.empty()) return false;
  const Eigen::Vector2d d = p - origin_;
  const double r = d.norm();
  if (r == 0.0) return true;
  return r < RangeAt(std::atan2(d.y(), d.x())).first;
}

}  // namespace pace::sim
