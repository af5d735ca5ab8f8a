// pace/sim/visibility.h — the exact visibility polygon: the one geometric core behind Level-1, Level-2 and
// link distance.
//
// The visibility polygon V(q) of a point q in free space is the set of points p such that the segment q-p
// stays in free space. It is star-shaped around q. Its boundary alternates between pieces of walls and
// *windows*: radial segments that start at a reflex vertex the line of sight grazes and end on the wall
// behind it. Windows are exactly where unknown space begins (they are part of the frontier: sim/level2.h).
//
// Algorithm: for every world vertex u visible from q, the ray q->u either stops at u (its two edges lie on
// both sides of the ray) or grazes it and continues to the next wall (both edges on one side), which makes a
// window. Events are sorted by angle; consecutive vertices are joined by the wall edge they share.
// O(n^2) for n vertices, which for the 25-vertex worlds costs microseconds; ComputeVisibilityWithin keeps n
// to the walls within range on large maps.
//
//   pace::sim::VisibilityPolygon v = pace::sim::ComputeVisibility(world, {0.5, 0.5});
//   double r = v.RangeAt(M_PI / 4);          // distance to the wall along 45 degrees
//   for (const auto& w : v.Windows()) ...    // frontier segments
//
// Threading: pure function; the result is a value type.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "pace/sim/world.h"

namespace pace::sim {

// edge_to_next of a boundary piece outside the range of ComputeVisibilityWithin (not a wall, not a window).
inline constexpr int kBeyondRange = -2;

struct VisibilityVertex {
  Eigen::Vector2d p;      // world frame
  double angle = 0.0;     // atan2 of p - origin, in (-pi, pi]
  int edge_to_next = -1;  // world edge carrying the boundary from this vertex to the next; -1: a window;
                          // kBeyondRange: the limit of a range-limited polygon
};

struct Window {
  Eigen::Vector2d near;  // the grazed reflex vertex
  Eigen::Vector2d far;   // where the line of sight lands on the wall behind it
};

class VisibilityPolygon {
 public:
  const Eigen::Vector2d& origin() const { return origin_; }
  // Boundary vertices in counter-clockwise angular order around origin().
  const std::vector<VisibilityVertex>& vertices() const { return vertices_; }
  bool empty() const { return vertices_.empty(); }

  // Distance from the origin to the boundary along world angle `angle`, and the wall edge hit there.
  // Angular walk helpers for many ordered queries live in lidar.cpp; this one is O(log n).
  std::pair<double, int> RangeAt(double angle) const;
  std::vector<Window> Windows() const;
  // Whether p lies inside (ray from the origin reaches p before the boundary).
  bool Contains(const Eigen::Vector2d& p) const;

 private:
  friend VisibilityPolygon ComputeVisibility(const World& world, const Eigen::Vector2d& origin);
  friend VisibilityPolygon ComputeVisibilityWithin(const World& world, const Eigen::Vector2d& origin,
                                                   double radius);
  Eigen::Vector2d origin_{0, 0};
  std::vector<VisibilityVertex> vertices_;
};

// `origin` must lie in free space (not on a wall); otherwise the result is empty.
VisibilityPolygon ComputeVisibility(const World& world, const Eigen::Vector2d& origin);

// The same polygon inside the disc of `radius` around `origin` (the LiDAR's range): equal ranges, walls and
// windows there, up to rounding (a wall cut by the box ends at a computed crossing point). Large worlds
// (imported SLAM maps with thousands of wall edges) are first cut to a box just round the disc, so the cost
// depends on the walls in range, not on the size of the map. Outside the disc the boundary may follow that
// box instead of the world: those pieces carry edge_to_next == kBeyondRange and lie farther than `radius`
// from the origin. Small worlds, and any cut that would not be exact (a vertex on the box), take the whole
// world.
VisibilityPolygon ComputeVisibilityWithin(const World& world, const Eigen::Vector2d& origin, double radius);

// Distance along the ray from the origin at `angle` to the line through vertices k and k+1 of `poly`
// (used by the angular walk); +inf when the ray is parallel to that edge.
double RayToBoundaryEdge(const VisibilityPolygon& poly, size_t k, const Eigen::Vector2d& dir);

}  // namespace pace::sim
