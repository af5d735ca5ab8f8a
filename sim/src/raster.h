// Private rasterisation helpers shared by the LiDAR, Level-2, link-distance and planning code.
// Grid coordinates: gx = x_local / res + width / 2, gy = y_local / res + height / 2, so cell (r, c) covers
// [c, c + 1) x [r, r + 1) and its centre is (c + 0.5, r + 0.5) (pace/core/grid.h convention).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "pace/core/pose.h"

namespace pace::sim::internal {

class GridFrame {
 public:
  GridFrame(int width, int height, double resolution_m, const Pose2D& frame);
  Eigen::Vector2d ToGrid(const Eigen::Vector2d& world) const;
  Eigen::Vector2d ToWorld(const Eigen::Vector2d& grid) const;
  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return res_; }

 private:
  int width_;
  int height_;
  double res_;
  double c_;
  double s_;
  Pose2D frame_;
};

// Sets mask = 1 in every cell whose centre lies inside the polygon `pts` (grid coordinates, even-odd rule,
// half-open spans [x_in, x_out) per row). No allocation after the first call on a thread.
void FillPolygon(const std::vector<Eigen::Vector2d>& pts, int width, int height, std::vector<uint8_t>& mask);

// Sets mask = 1 in every cell the segment a-b (grid coordinates) passes through (Amanatides-Woo traversal,
// 4-connected), clipped to the grid.
void MarkSegment(Eigen::Vector2d a, Eigen::Vector2d b, int width, int height, std::vector<uint8_t>& mask);

// Portion [t0, t1] of a + t (b - a), t in [0, 1], inside the disc |x - c| <= r; false when empty.
bool ClipSegmentToDisc(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, double r,
                       double* t0, double* t1);

// Writes scan masks into the grid cells that are still unknown: occupied where occ_mask is set, else free
// where free_mask is set (a wall wins over free space; known cells keep their value).
void PaintUnknownCells(const std::vector<uint8_t>& free_mask, const std::vector<uint8_t>& occ_mask,
                       std::vector<int8_t>& cells);

}  // namespace pace::sim::internal
