#include "pace/sim/lidar.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "lidar_internal.h"
#include "pace/core/config.h"
#include "raster.h"

namespace pace::sim {

Status LidarConfig::Validate() const {
  PACE_RETURN_IF_ERROR(CheckCount("lidar.beams", beams, 8, 1 << 16));
  PACE_RETURN_IF_ERROR(CheckPositive("lidar.max_range_m", max_range_m));
  PACE_RETURN_IF_ERROR(CheckCount("lidar.grid_size", grid_size, 1, kMaxGridSide));
  PACE_RETURN_IF_ERROR(CheckPositive("lidar.resolution_m", resolution_m));
  return Status::Ok();
}

namespace internal {

BeamFan MakeBeamFan(double start_angle, int beams) {
  BeamFan fan;
  fan.start_angle = start_angle;
  fan.dirs.resize(beams);
  fan.wrapped.resize(beams);
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < beams; ++i) {
    const double a = start_angle + 2.0 * M_PI * i / beams;
    fan.dirs[i] = {std::cos(a), std::sin(a)};
    fan.wrapped[i] = std::atan2(fan.dirs[i].y(), fan.dirs[i].x());
    if (fan.wrapped[i] < best) {
      best = fan.wrapped[i];
      fan.first = i;
    }
  }
  return fan;
}

Scan CastScanWithFan(const World& world, const Eigen::Vector2d& origin, const BeamFan& fan,
                     double max_range_m) {
  Scan scan;
  scan.origin = origin;
  scan.start_angle = fan.start_angle;
  scan.visibility = ComputeVisibilityWithin(world, origin, max_range_m);
  const auto& vs = scan.visibility.vertices();
  if (vs.empty()) return scan;
  const size_t n = fan.dirs.size();
  const size_t m = vs.size();
  scan.ranges.resize(n);
  scan.hit_edge.resize(n);
  // Angular walk: beams in increasing wrapped angle, `idx` = number of vertices with angle <= beam angle.
  size_t idx = 0;
  for (size_t j = 0; j < n; ++j) {
    const size_t i = (fan.first + j) % n;
    const double a = fan.wrapped[i];
    while (idx < m && vs[idx].angle <= a) ++idx;
    const size_t k = idx == 0 ? m - 1 : idx - 1;
    double t = RayToBoundaryEdge(scan.visibility, k, fan.dirs[i]);
    int edge = vs[k].edge_to_next;
    // A piece of a range-limited polygon's limit lies beyond the range: no hit (checked, so a numerically
    // odd piece cannot cut a beam short).
    const bool beyond = edge == kBeyondRange && t > max_range_m;
    if (!beyond && (!(t >= 0.0) || !std::isfinite(t) || edge < 0)) {
      // Degenerate (a beam exactly along a window): ask the walls directly.
      std::tie(t, edge) = world.RayCast(origin, fan.dirs[i]);
    }
    if (t <= max_range_m) {
      scan.ranges[i] = t;
      scan.hit_edge[i] = edge;
    } else {
      scan.ranges[i] = max_range_m;
      scan.hit_edge[i] = -1;
    }
  }
  return scan;
}

void RasterizeScanWithFan(const Scan& scan, const BeamFan& fan, const Pose2D& frame,
                          const LidarConfig& config, std::vector<uint8_t>& free_mask,
                          std::vector<uint8_t>& occ_mask) {
  if (scan.ranges.empty()) return;
  const int w = static_cast<int>(config.grid_size);
  const GridFrame gf(w, w, static_cast<double>(config.resolution_m), frame);
  thread_local std::vector<Eigen::Vector2d> pts;
  pts.resize(scan.ranges.size());
  for (size_t i = 0; i < scan.ranges.size(); ++i)
    pts[i] = gf.ToGrid(scan.origin + scan.ranges[i] * fan.dirs[i]);
  FillPolygon(pts, w, w, free_mask);
  // Walls: every visible wall piece of the exact visibility polygon, clipped to the range disc.
  const auto& vs = scan.visibility.vertices();
  for (size_t k = 0; k < vs.size(); ++k) {
    if (vs[k].edge_to_next < 0) continue;
    const Eigen::Vector2d& a = vs[k].p;
    const Eigen::Vector2d& b = vs[(k + 1) % vs.size()].p;
    double t0, t1;
    if (!ClipSegmentToDisc(a, b, scan.origin, config.max_range_m, &t0, &t1)) continue;
    const Eigen::Vector2d d = b - a;
    MarkSegment(gf.ToGrid(a + t0 * d), gf.ToGrid(a + t1 * d), w, w, occ_mask);
  }
}

}  // namespace internal

Scan CastScan(const World& world, const Eigen::Vector2d& origin, double start_angle,
              const LidarConfig& config) {
  return internal::CastScanWithFan(world, origin, internal::MakeBeamFan(start_angle, config.beams),
                                   config.max_range_m);
}

void RasterizeScan(const Scan& scan, const Pose2D& frame, const LidarConfig& config,
                   std::vector<uint8_t>& free_mask, std::vector<uint8_t>& occ_mask) {
  internal::RasterizeScanWithFan(scan, internal::MakeBeamFan(scan.start_angle, config.beams), frame, config,
                                 free_mask, occ_mask);
}

OccupancyGrid SimulateLevel1(const World& world, const Pose2D& pose, const LidarConfig& config) {
  const uint32_t w = config.grid_size;
  OccupancyGrid grid = OccupancyGrid::Filled(w, w, config.resolution_m, kUnknown);
  const internal::BeamFan fan = internal::MakeBeamFan(pose.theta, config.beams);
  const Scan scan = internal::CastScanWithFan(world, pose.position(), fan, config.max_range_m);
  std::vector<uint8_t> free_mask(static_cast<size_t>(w) * w, 0), occ_mask(static_cast<size_t>(w) * w, 0);
  internal::RasterizeScanWithFan(scan, fan, pose, config, free_mask, occ_mask);
  internal::PaintUnknownCells(free_mask, occ_mask, grid.mutable_cells());  // every cell is unknown so far
  return grid;
}

}  // namespace pace::sim
