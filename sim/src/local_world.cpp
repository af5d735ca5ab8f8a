#include "local_world.h"

#include <algorithm>
#include <cmath>

namespace pace::sim::internal {

struct WorldCut {
  static World Make(Ring outer, std::vector<Ring> holes, std::string name) {
    return World::FromOrientedRings(std::move(outer), std::move(holes), std::move(name));
  }
};

namespace {

// A piece of one ring inside the box: from where it enters the box to where it leaves it.
struct Chain {
  std::vector<Eigen::Vector2d> points;  // entry, the ring's vertices inside, exit
  std::vector<int> edges;               // world edge of the segment from points[i] to points[i + 1]
  double s_in = 0.0;                    // perimeter coordinates of the entry and the exit
  double s_out = 0.0;
};

class Box {
 public:
  Box(const Eigen::Vector2d& center, double half)
      : lo_(center.array() - half), hi_(center.array() + half), side_(2.0 * half) {}

  bool Inside(const Eigen::Vector2d& p) const {
    return p.x() > lo_.x() && p.x() < hi_.x() && p.y() > lo_.y() && p.y() < hi_.y();
  }
  bool NearCorner(const Eigen::Vector2d& p, double tol) const {
    return (std::fabs(p.x() - lo_.x()) <= tol || std::fabs(p.x() - hi_.x()) <= tol) &&
           (std::fabs(p.y() - lo_.y()) <= tol || std::fabs(p.y() - hi_.y()) <= tol);
  }
  // Near one of the box's four sides (a vertex far off along a side's line does not matter).
  bool NearSide(const Eigen::Vector2d& p, double tol) const {
    const bool in_x = p.x() >= lo_.x() - tol && p.x() <= hi_.x() + tol;
    const bool in_y = p.y() >= lo_.y() - tol && p.y() <= hi_.y() + tol;
    return (in_y && (std::fabs(p.x() - lo_.x()) <= tol || std::fabs(p.x() - hi_.x()) <= tol)) ||
           (in_x && (std::fabs(p.y() - lo_.y()) <= tol || std::fabs(p.y() - hi_.y()) <= tol));
  }
  // Liang-Barsky: the parameter interval [t0, t1] of a + t (b - a), t in [0, 1], inside the box.
  bool Clip(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double* t0, double* t1) const {
    const Eigen::Vector2d d = b - a;
    double lo = 0.0, hi = 1.0;
    const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
    const double q[4] = {a.x() - lo_.x(), hi_.x() - a.x(), a.y() - lo_.y(), hi_.y() - a.y()};
    for (int k = 0; k < 4; ++k) {
      if (p[k] == 0.0) {
        if (q[k] < 0.0) return false;
        continue;
      }
      const double r = q[k] / p[k];
      if (p[k] < 0.0) {
        lo = std::max(lo, r);
      } else {
        hi = std::min(hi, r);
      }
      if (lo > hi) return false;
    }
    *t0 = lo;
    *t1 = hi;
    return true;
  }
  double Perimeter() const { return 4.0 * side_; }
  // Counter-clockwise arc length from the lower left corner to a point on the boundary.
  double PerimeterAt(const Eigen::Vector2d& p) const {
    const double d[4] = {std::fabs(p.y() - lo_.y()), std::fabs(p.x() - hi_.x()), std::fabs(p.y() - hi_.y()),
                         std::fabs(p.x() - lo_.x())};
    const int k = static_cast<int>(std::min_element(d, d + 4) - d);
    switch (k) {
      case 0:
        return p.x() - lo_.x();
      case 1:
        return side_ + (p.y() - lo_.y());
      case 2:
        return 2.0 * side_ + (hi_.x() - p.x());
      default:
        return 3.0 * side_ + (hi_.y() - p.y());
    }
  }
  // Corner k = 1..4 at perimeter coordinate k * side (corner 4 is the lower left one, at 0).
  Eigen::Vector2d Corner(int k) const {
    switch (k % 4) {
      case 1:
        return {hi_.x(), lo_.y()};
      case 2:
        return {hi_.x(), hi_.y()};
      case 3:
        return {lo_.x(), hi_.y()};
      default:
        return {lo_.x(), lo_.y()};
    }
  }
  double side() const { return side_; }

 private:
  Eigen::Vector2d lo_, hi_;
  double side_;
};

enum class Crossing { kNone, kChains, kBroken };

// Cuts one ring (world edges [begin, end)) into the chains inside the box.
Crossing ChainsOfRing(const World& world, int begin, int end, const Box& box, double tolerance,
                      std::vector<Chain>* chains) {
  const std::vector<Edge>& edges = world.edges();
  const int n = end - begin;
  struct Cut {
    bool entry = false, exit = false;
    Eigen::Vector2d in, out;
  };
  std::vector<Cut> cuts(n);
  int first_entry = -1;
  for (int j = 0; j < n; ++j) {
    const Edge& e = edges[begin + j];
    const bool ai = box.Inside(e.a), bi = box.Inside(e.b);
    if (ai && bi) continue;
    double t0, t1;
    if (!box.Clip(e.a, e.b, &t0, &t1)) continue;
    if (!ai && !bi && !(t1 > t0)) continue;  // touches a corner only
    Cut& c = cuts[j];
    const Eigen::Vector2d d = e.b - e.a;
    if (!ai) {
      c.entry = true;
      c.in = e.a + t0 * d;
      // Which side a crossing at a corner lies on is down to rounding: the caller moves the box instead.
      if (box.NearCorner(c.in, tolerance)) return Crossing::kBroken;
      if (first_entry < 0) first_entry = j;
    }
    if (!bi) {
      c.exit = true;
      c.out = e.a + t1 * d;
      if (box.NearCorner(c.out, tolerance)) return Crossing::kBroken;
    }
  }
  if (first_entry < 0) return Crossing::kNone;
  // Walk once round the ring from the first entry; the first entry's edge starts outside, so the last chain
  // leaves the box before the walk returns to it.
  bool open = false;
  for (int k = 0; k < n; ++k) {
    const int j = (first_entry + k) % n;
    const Cut& c = cuts[j];
    if (!open && c.entry) {
      chains->push_back({});
      chains->back().points.push_back(c.in);
      open = true;
    }
    if (!open) continue;
    Chain& ch = chains->back();
    ch.edges.push_back(begin + j);
    if (c.exit) {
      ch.points.push_back(c.out);
      open = false;
    } else {
      ch.points.push_back(edges[begin + j].b);
    }
  }
  return open ? Crossing::kBroken : Crossing::kChains;
}

}  // namespace

std::optional<LocalWorld> ClipWorldToBox(const World& world, const Eigen::Vector2d& viewpoint,
                                         const Eigen::Vector2d& center, double half, double tolerance) {
  const std::vector<Edge>& edges = world.edges();
  const Box box(center, half);
  if (!world.Contains(viewpoint) || !box.Inside(viewpoint)) return std::nullopt;
  for (const Edge& e : edges) {
    if (box.NearSide(e.a, tolerance)) return std::nullopt;
  }
  std::vector<Chain> chains;
  std::vector<std::pair<int, int>> whole_rings;  // edge ranges of rings entirely inside the box
  bool outer_encloses_box = false;
  const int n = static_cast<int>(edges.size());
  for (int begin = 0; begin < n;) {
    int end = begin;
    while (end < n && edges[end].ring == edges[begin].ring) ++end;
    bool all_inside = true;
    for (int i = begin; i < end && all_inside; ++i) all_inside = box.Inside(edges[i].a);
    if (all_inside) {
      whole_rings.emplace_back(begin, end);
    } else {
      const Crossing c = ChainsOfRing(world, begin, end, box, tolerance, &chains);
      if (c == Crossing::kBroken) return std::nullopt;
      // Outside the box without crossing it: the outer ring then encloses the box (the centre is free); a
      // hole lies apart from it.
      if (c == Crossing::kNone && edges[begin].ring == 0) outer_encloses_box = true;
    }
    begin = end;
  }

  // Boundary loops of the clipped region: each chain's exit continues counter-clockwise along the box to the
  // next crossing, which must be an entry.
  std::vector<Ring> loops;
  std::vector<std::vector<int>> loop_edges;
  const double perimeter = box.Perimeter();
  auto ccw = [&](double from, double to) {
    const double d = std::fmod(to - from + perimeter, perimeter);
    return d < 0 ? d + perimeter : d;
  };
  if (!chains.empty()) {
    for (Chain& c : chains) {
      c.s_in = box.PerimeterAt(c.points.front());
      c.s_out = box.PerimeterAt(c.points.back());
    }
    const size_t m = chains.size();
    std::vector<int> next(m, -1);
    for (size_t i = 0; i < m; ++i) {
      double best = perimeter + 1.0;
      for (size_t j = 0; j < m; ++j) {
        const double d = ccw(chains[i].s_out, chains[j].s_in);
        if (d > 0.0 && d < best) {
          best = d;
          next[i] = static_cast<int>(j);
        }
      }
      if (next[i] < 0) return std::nullopt;
      // No other chain may leave the box between this exit and that entry.
      for (size_t j = 0; j < m; ++j) {
        if (j == i) continue;
        const double d = ccw(chains[i].s_out, chains[j].s_out);
        if (d > 0.0 && d < best) return std::nullopt;
      }
    }
    std::vector<bool> used(m, false);
    for (size_t start = 0; start < m; ++start) {
      if (used[start]) continue;
      Ring ring;
      std::vector<int> ids;
      size_t cur = start;
      while (!used[cur]) {
        used[cur] = true;
        const Chain& c = chains[cur];
        for (size_t k = 0; k + 1 < c.points.size(); ++k) {
          ring.push_back(c.points[k]);
          ids.push_back(c.edges[k]);
        }
        ring.push_back(c.points.back());
        ids.push_back(kBoxEdge);
        const Chain& to = chains[next[cur]];
        const double span = ccw(c.s_out, to.s_in);
        // The box corners passed on the way, in order.
        const int first_corner = static_cast<int>(std::floor(c.s_out / box.side())) + 1;
        for (int k = first_corner; k <= first_corner + 4; ++k) {
          if (!(k * box.side() - c.s_out < span)) break;
          ring.push_back(box.Corner(k));
          ids.push_back(kBoxEdge);
        }
        cur = static_cast<size_t>(next[cur]);
      }
      if (cur != start) return std::nullopt;  // chains that do not close into loops
      loops.push_back(std::move(ring));
      loop_edges.push_back(std::move(ids));
    }
  } else if (outer_encloses_box) {
    loops.push_back({box.Corner(0), box.Corner(1), box.Corner(2), box.Corner(3)});
    loop_edges.push_back({kBoxEdge, kBoxEdge, kBoxEdge, kBoxEdge});
  }

  // The outer boundary: the loop around the centre, or the world's own outer ring when it fits in the box.
  Ring outer;
  std::vector<int> ids;
  for (size_t i = 0; i < loops.size(); ++i) {
    if (PointInRing(loops[i], viewpoint)) {
      outer = loops[i];
      ids = loop_edges[i];
      break;
    }
  }
  std::vector<std::pair<int, int>> holes;
  for (const auto& [begin, end] : whole_rings) {
    if (edges[begin].ring == 0) {
      if (!outer.empty()) return std::nullopt;
      for (int i = begin; i < end; ++i) {
        outer.push_back(edges[i].a);
        ids.push_back(i);
      }
    } else {
      holes.emplace_back(begin, end);
    }
  }
  if (outer.size() < 3 || SignedArea(outer) <= 0.0) return std::nullopt;
  std::vector<Ring> hole_rings;
  for (const auto& [begin, end] : holes) {
    if (!PointInRing(outer, edges[begin].a)) continue;  // in another piece of the box
    Ring h;
    for (int i = begin; i < end; ++i) {
      h.push_back(edges[i].a);
      ids.push_back(i);
    }
    hole_rings.push_back(std::move(h));
  }
  // Valid without World::Create's O(n^2) checks: the pieces come from a valid world's rings, which do not
  // cross, and the box's sides, which no ring vertex is near; the loops run counter-clockwise (checked
  // above) and the whole holes keep their clockwise order, so the ids follow the vertex order.
  World local = WorldCut::Make(std::move(outer), std::move(hole_rings), world.name());
  if (local.num_vertices() != static_cast<int>(ids.size())) return std::nullopt;
  return LocalWorld{std::move(local), std::move(ids)};
}

}  // namespace pace::sim::internal
