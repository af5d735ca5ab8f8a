// Private: the part of a world inside an axis-aligned box, as a world of its own (Weiler-Atherton clipping of
// the free region against a convex box).
//
// The scans of Level-1 and Level-2 only need the visibility polygon inside the LiDAR's range disc, and for a
// point p in that disc the segment from the scan origin to p lies in any box around the disc. So the free
// region cut to the box sees exactly what the world sees inside the disc, with a number of edges that depends
// on the range instead of on the size of the map. This is what makes an imported SLAM map with tens of
// thousands of wall edges affordable.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "pace/sim/world.h"

namespace pace::sim::internal {

// The edge id of the box's own sides in LocalWorld::world_edge.
inline constexpr int kBoxEdge = -2;

struct LocalWorld {
  World world;
  // world_edge[i]: the edge of the full world that local edge i is a piece of, or kBoxEdge.
  std::vector<int> world_edge;
};

// The connected part of (free space of `world`) intersected with the open box center +- half that contains
// `viewpoint`. nullopt when it cannot be built exactly: `viewpoint` not in free space or not in the box, a
// world vertex within `tolerance` of the box's sides or a wall crossing within `tolerance` of a
// corner (the caller moves the box), or crossings that do not alternate entry and exit along the box. The
// caller then falls back to the whole world.
std::optional<LocalWorld> ClipWorldToBox(const World& world, const Eigen::Vector2d& viewpoint,
                                         const Eigen::Vector2d& center, double half, double tolerance = 1e-7);

}  // namespace pace::sim::internal
