// pace/planner/costmap.h — the planner's costmap: an occupancy grid inflated by the robot radius.
//
// Built from the Level-1 grid alone, or from Level-1 merged with a Level-2 forecast (same raster). The
// merge keeps every cell Level-1 knows (it is observed) and takes Level-2's class where Level-1 says
// unknown (Level-2 contains Level-1 cell for cell: sim/level2.h). Costs per cell, in [0, 1]:
//   * lethal (>= 1.0, graded below): with d the distance between the cell's centre and the nearest occupied
//   cell's centre,
//     d < robot_radius + lethal_margin_cells * resolution. The default margin is the worst case of a cell
//     lookup, sqrt(2) cells: res / sqrt(2) for the occupied square's extent plus res / sqrt(2) for where
//     in its own cell the queried point lies (0.441 m for 0.3 m at 0.1 m/cell); safe when occupied cells
//     are solid squares. Maps built from LiDAR hits (Level-1, Level-2) mark a cell occupied where a wall
//     surface crosses it, and there the worst case closes passages the robot fits through: worlds keep
//     0.5 m of clearance (1 m passages) and a rasterised wall moves up to a cell inwards, so a 1 m passage
//     can be lethal from wall to wall; Level-1-only runs timed out in such passages and in the narrow
//     tips where goals lie (planner/README.md, "Costmap"). LidarCostmap() therefore uses
//     kLidarLethalMarginCells, half a cell (0.35 m); the robot presets widen it to one cell (presets.h).
//     Nav2's inflation layer uses no margin at all (lethal within the inscribed radius of occupied cell
//     centres). Lethal cells are graded: cost 1 + (lethal distance - d) / lethal distance, so 1 at the disc's
//     edge and 2 on an occupied cell; any cost >= kLethalCost (1) is lethal. Why: a robot that stopped at the
//     edge of the disc can find itself a little inside it after the next scan (a cell lookup is off by up to
//     half a diagonal), and then every rollout, standing still included, starts on a lethal cell. The
//     planner then counts as a collision only a cost above the one the robot stands on
//     (cost_terms.h, ObstacleTerm), so it backs away from the wall instead of giving up.
//   * inflation band: for d beyond that, max_inflation_cost * exp(-cost_scaling * (d - lethal distance))
//     while d - lethal distance < inflation_m, else 0 (the Nav2 inflation-layer shape).
//   * unknown cells cost max(unknown_cost, inflation); points outside the grid cost outside_cost.
//   * extend_observed_obstacles (LidarCostmap): when a Level-2 is merged, a cell Level-1 left unknown that
//     touches a cell Level-1 saw occupied is occupied, whatever Level-2 says there: a forecast may not
//     open the unseen side of an observed wall. Why: a LiDAR sees a thin wall's near face and tip but not
//     its far face; a forecast that paints the far face free lets the planner cut round the tip closer
//     than the real wall allows, and at 3 m/s it hits it. Measured with predicted maps (5 episodes per
//     link diameter 4-7 at 3 m/s): collisions 4 -> 3 of 20 with the ground-truth subgoal (c), success
//     14 -> 18 of 20 with the predicted subgoal (e); without a Level-2 nothing changes (it closed
//     passages for Level-1-only runs, 20 -> 15 of 20, so it is not applied there).
// Because the map is inflated by the radius, testing the robot's centre is the disc-footprint test.
//
//   pace::planner::CostmapConfig cfg;                        // radius 0.3 m
//   auto map = pace::planner::Costmap::FromGrids(level1, &level2, cfg);
//   if (!map.ok()) return map.status();
//   float c = map->CostAt(2.0, 0.5);                         // robot frame of the grids, metres
//
// Threading: immutable after construction; concurrent CostAt calls are safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pace/core/grid.h"
#include "pace/core/status.h"

namespace pace::planner {

inline constexpr float kLethalCost = 1.0f;
// Lethal margins beyond the robot radius, in cells (see the header comment).
inline constexpr double kWorstCaseLethalMarginCells = 1.4142135623730951;  // occupied cells are solid squares
inline constexpr double kLidarLethalMarginCells =
    0.5;  // occupied cells mark a surface point (Level-1 / Level-2)

struct CostmapConfig {
  double robot_radius_m = 0.3;  // disc footprint radius; the map is inflated by it
  // Lethal distance = robot_radius_m + lethal_margin_cells * resolution (see the header comment).
  double lethal_margin_cells = kWorstCaseLethalMarginCells;
  double inflation_m = 0.6;         // width of the decaying band beyond the lethal distance
  double cost_scaling = 5.0;        // decay rate of the band, 1/m
  double max_inflation_cost = 0.9;  // band cost at the lethal boundary; must stay < 1 (not lethal)
  // Unknown cells are not obstacles: a planner that refused unknown space could never plan past the
  // 12 m map or round an occluded corner. A small cost makes it prefer known free space when the goal
  // term is indifferent. 1 would make unknown space lethal (a cautious mode).
  double unknown_cost = 0.2;
  // A 10 s horizon at 3 m/s reaches 30 m, past the 12 m map: outside the grid nothing is known, so it
  // costs what an unknown cell costs by default.
  double outside_cost = 0.2;
  // With a Level-2: cells Level-1 did not observe that touch (8-neighbourhood) a cell Level-1 saw occupied
  // count as occupied, whatever Level-2 says. See the header comment.
  bool extend_observed_obstacles = false;

  Status Validate(const std::string& prefix = "costmap") const;
};

// The settings for maps built from LiDAR hits: the defaults with kLidarLethalMarginCells and
// extend_observed_obstacles.
inline CostmapConfig LidarCostmap() {
  CostmapConfig c;
  c.lethal_margin_cells = kLidarLethalMarginCells;
  c.extend_observed_obstacles = true;
  return c;
}

class Costmap {
 public:
  Costmap() = default;

  // Level-1 alone (level2 == nullptr) or Level-1 merged with Level-2. Both grids are validated and must
  // share size and resolution.
  static StatusOr<Costmap> FromGrids(const OccupancyGrid& level1, const OccupancyGrid* level2,
                                     const CostmapConfig& config);

  // Cost of the robot-frame point (x, y): the cell's cost or outside_cost. NaN counts as outside.
  float CostAt(float x, float y) const {
    const float fc = x * inv_resolution_ + half_width_;
    const float fr = y * inv_resolution_ + half_height_;
    if (!(fc >= 0.0f && fr >= 0.0f && fc < width_f_ && fr < height_f_)) return outside_cost_;
    return costs_[static_cast<size_t>(static_cast<int>(fr)) * width_ + static_cast<int>(fc)];
  }
  // Whether the point's cell is known (observed by Level-1 or given by Level-2, free or occupied): false
  // on unknown cells and outside the grid. The braking term (cost_terms.h) keeps stopping points on known
  // cells.
  bool KnownAt(float x, float y) const {
    const float fc = x * inv_resolution_ + half_width_;
    const float fr = y * inv_resolution_ + half_height_;
    if (!(fc >= 0.0f && fr >= 0.0f && fc < width_f_ && fr < height_f_)) return false;
    return known_[static_cast<size_t>(static_cast<int>(fr)) * width_ + static_cast<int>(fc)] != 0;
  }
  float CellCost(int row, int col) const { return costs_[static_cast<size_t>(row) * width_ + col]; }
  // All cell costs, row-major (row 0 = most negative y), width() x height().
  const std::vector<float>& costs() const { return costs_; }

  uint32_t width() const { return width_; }
  uint32_t height() const { return height_; }
  float resolution_m() const { return resolution_m_; }
  float outside_cost() const { return outside_cost_; }
  bool empty() const { return costs_.empty(); }
  // The merged classes the costs were computed from.
  const OccupancyGrid& merged() const { return merged_; }

 private:
  uint32_t width_ = 0;
  uint32_t height_ = 0;
  float resolution_m_ = 0.0f;
  float inv_resolution_ = 0.0f;
  float half_width_ = 0.0f;
  float half_height_ = 0.0f;
  float width_f_ = 0.0f;
  float height_f_ = 0.0f;
  float outside_cost_ = 0.0f;
  std::vector<float> costs_;
  std::vector<uint8_t> known_;  // 1 where the merged class is not unknown
  OccupancyGrid merged_;
};

// Exact squared Euclidean distance (in cells) from each cell to the nearest cell with `is_site` set,
// Felzenszwalb & Huttenlocher, "Distance Transforms of Sampled Functions" (2012), applied to rows then
// columns. Cells with no site in the grid get +infinity. Exposed for its tests.
std::vector<float> SquaredDistanceTransform(const std::vector<unsigned char>& is_site, int width, int height);

}  // namespace pace::planner
