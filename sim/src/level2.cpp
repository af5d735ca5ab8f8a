#include "pace/sim/level2.h"

#include <cmath>

#include "lidar_internal.h"
#include "pace/core/config.h"
#include "raster.h"

namespace pace::sim {

Status Level2Config::Validate() const {
  PACE_RETURN_IF_ERROR(CheckPositive("level2.frontier_spacing_m", frontier_spacing_m));
  PACE_RETURN_IF_ERROR(CheckNonNegative("level2.endpoint_inset_m", endpoint_inset_m));
  return Status::Ok();
}

std::vector<FrontierPoint> FrontierPoints(const World& world, const Scan& scan, const LidarConfig& lidar,
                                          const Level2Config& config) {
  std::vector<FrontierPoint> out;
  if (scan.ranges.empty()) return out;
  auto keep = [&](const Eigen::Vector2d& p, bool on_window) {
    if (world.Contains(p) && world.DistanceToBoundary(p) > 1e-6) out.push_back({p, on_window});
  };
  // (a) windows clipped to the range disc.
  for (const Window& win : scan.visibility.Windows()) {
    double t0, t1;
    if (!internal::ClipSegmentToDisc(win.near, win.far, scan.origin, lidar.max_range_m, &t0, &t1)) continue;
    const Eigen::Vector2d d = win.far - win.near;
    const Eigen::Vector2d a = win.near + t0 * d;
    const Eigen::Vector2d b = win.near + t1 * d;
    const double len = (b - a).norm();
    if (len <= 2 * config.endpoint_inset_m) {
      keep(0.5 * (a + b), true);
      continue;
    }
    const Eigen::Vector2d u = (b - a) / len;
    const Eigen::Vector2d s = a + config.endpoint_inset_m * u;
    const Eigen::Vector2d e = b - config.endpoint_inset_m * u;
    const double inner = (e - s).norm();
    const int segments = std::max(1, static_cast<int>(std::ceil(inner / config.frontier_spacing_m)));
    for (int i = 0; i <= segments; ++i) keep(s + (e - s) * (static_cast<double>(i) / segments), true);
  }
  // (b) range arcs: maximal cyclic runs of beams without a hit.
  const int n = static_cast<int>(scan.ranges.size());
  const double beam_gap = lidar.max_range_m * 2.0 * M_PI / n;
  const int stride = std::max(1, static_cast<int>(std::floor(config.frontier_spacing_m / beam_gap)));
  int start = -1;  // a beam that has a hit, so runs never straddle the scan's start
  for (int i = 0; i < n; ++i) {
    if (scan.hit_edge[i] >= 0) {
      start = i;
      break;
    }
  }
  auto beam_end = [&](int i) {
    const double a = scan.start_angle + 2.0 * M_PI * i / n;
    return Eigen::Vector2d(scan.origin + scan.ranges[i] * Eigen::Vector2d(std::cos(a), std::sin(a)));
  };
  if (start < 0) {
    for (int i = 0; i < n; i += stride) keep(beam_end(i), false);  // a full circle
    return out;
  }
  for (int j = 1; j <= n; ++j) {
    const int i = (start + j) % n;
    if (scan.hit_edge[i] >= 0) continue;
    int len = 0;
    while (scan.hit_edge[(i + len) % n] < 0) ++len;
    for (int k = 0; k < len; k += stride) keep(beam_end((i + k) % n), false);
    if ((len - 1) % stride != 0) keep(beam_end((i + len - 1) % n), false);
    j += len - 1;
  }
  return out;
}

OccupancyGrid ComputeLevel2(const World& world, const Pose2D& pose, const OccupancyGrid& level1,
                            const LidarConfig& lidar, const Level2Config& config) {
  OccupancyGrid level2 = level1;
  const internal::BeamFan fan = internal::MakeBeamFan(pose.theta, lidar.beams);
  const Scan robot = internal::CastScanWithFan(world, pose.position(), fan, lidar.max_range_m);
  const std::vector<FrontierPoint> points = FrontierPoints(world, robot, lidar, config);
  if (points.empty()) return level2;
  const size_t cells = static_cast<size_t>(lidar.grid_size) * lidar.grid_size;
  std::vector<uint8_t> free_mask(cells, 0), occ_mask(cells, 0);
  for (const FrontierPoint& fp : points) {
    const Scan s = internal::CastScanWithFan(world, fp.p, fan, lidar.max_range_m);
    internal::RasterizeScanWithFan(s, fan, pose, lidar, free_mask, occ_mask);
  }
  // Level-2 contains Level-1 cell for cell.
  internal::PaintUnknownCells(free_mask, occ_mask, level2.mutable_cells());
  return level2;
}

}  // namespace pace::sim
