// pace/planner/goal_field.h — geodesic goal distance ("navigation function") over the costmap.
//
// The Euclidean goal term |p - G| pulls a rollout straight at the goal, through walls: when G2 lies
// around a corner the pull runs into the wall and MPPI settles in a local minimum in front of it. The
// geodesic term replaces |p - G| by the length of the shortest path from p to G through traversable
// cells, so the cost falls along the way round the corner instead.
//
// Computation, once per Plan() call and per goal (G1, and G2 when given):
//   * Raster: the costmap downsampled by `downsample` (default 2: 0.2 m cells, 120 x 120 for the standard
//     map). A coarse cell is traversable when at least one of its fine cells is not lethal, with speed
//     factor F = 1 + cost_factor * c_min (c_min the cheapest non-lethal fine cost: free 0, inflation band
//     up to 0.9, unknown 0.2). Lethal bands are at least 2 x 0.44 m wide, wider than a coarse cell, so the
//     "any fine cell" rule neither closes a passage the robot could use nor opens one through a wall.
//   * Eikonal equation |grad u| = F, u = 0 at the goal, solved by first-order fast marching (Sethian
//     1996; four-neighbour upwind update) with an untidy bucket queue instead of a heap (Yatziv,
//     Bartesaghi & Sapiro, "O(N) implementation of the fast marching algorithm", JCP 2006): bucket width
//     s/4, ordering error below that, linear time. Seeds: every traversable coarse cell within 0.5 m of the
//     goal and the goal's own cell get their exact Euclidean distance, which removes the point-source
//     error of first-order fast marching near the goal.
//   * Goal outside the grid: it is clamped to the nearest point of the grid's box of coarse cell centres,
//     and the field is offset by the straight distance from that point to the goal.
//   * Lookup u(p): bilinear interpolation of the four surrounding coarse centres, renormalised over the
//     corners that were reached (lethal and unreachable cells have no value). A point outside the box of
//     centres uses the nearest point p' of the box: u(p) = u(p') + |p - p'| (Euclidean continuation from
//     the border). When no corner has a value, or the goal could not be seeded (deep in a lethal band),
//     u(p) = |p - G| (the Euclidean fallback).
// Distance D(p) with both goals: beta u1(p) + (1 - beta) u2(p), the Euclidean blend of cost_terms.h with
// geodesic distances. Geodesic distance is a metric, so the triangle-inequality argument there carries
// over: for beta < 1/2 the unique minimum of D is G2.
//
//   pace::planner::GoalField field;                 // preallocates for the standard 240 x 240 map
//   field.Compute(costmap, goals);                  // once per Plan(), allocation-free for that size
//   float d = field.Distance(x, y);                 // D(p), metres (times the speed factor)
//   pace::planner::CostContext ctx{&costmap, goals, &field};  // the goal and terminal terms then use D
//
// Threading: Compute() writes, Distance() / Value() only read; concurrent readers are safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pace/core/status.h"
#include "pace/planner/cost_terms.h"
#include "pace/planner/costmap.h"

namespace pace::planner {

// Which distance the goal and terminal terms use.
enum class GoalMetric {
  kGeodesic,   // shortest traversable path over the costmap (this header)
  kEuclidean,  // straight line |p - G| (cost_terms.h)
};

struct GoalFieldConfig {
  int downsample = 2;          // fine cells per coarse cell side (1 = costmap resolution)
  double cost_factor = 1.0;    // speed factor F = 1 + cost_factor * cell cost; 0 = pure path length
  double seed_radius_m = 0.5;  // coarse cells this close to the goal start at their Euclidean distance

  Status Validate(const std::string& prefix = "goal_field") const;
};

class GoalField {
 public:
  static constexpr float kUnreached = 3.0e38f;

  // Preallocates for a `width` x `height` costmap (the standard 240 x 240 by default).
  explicit GoalField(const GoalFieldConfig& config = {}, uint32_t width = 240, uint32_t height = 240);

  // Computes the field of G1 and, when goals.has_g2, of G2. Allocation-free when the costmap has the
  // preallocated size (a different size reallocates once).
  void Compute(const Costmap& map, const GoalGeometry& goals);
  // Same on a raw row-major cost raster (costs >= kLethalCost impassable), robot-frame layout of
  // core/grid.h: cell (r, c) centred at ((c + 0.5 - width / 2) res, (r + 0.5 - height / 2) res).
  void Compute(const float* costs, uint32_t width, uint32_t height, float resolution_m,
               const GoalGeometry& goals);

  // D(p) of the header comment. The blend is formed per coarse cell in Compute() (bilinear interpolation
  // is linear, so interpolating the blend equals blending the interpolations): one lookup per state.
  // Where either goal's value is missing, D falls back to the Euclidean blend GoalDistance().
  float Distance(float x, float y) const { return Lookup(d_, d_valid_, x, y, -1); }
  // Distance() of n points, bit for bit (the same code): the goal term asks for one position of every
  // rollout per step.
  void DistanceBatch(const float* x, const float* y, int n, float* out) const;
  // u(p) for goal 0 (G1) or 1 (G2) alone.
  float Value(int goal, float x, float y) const { return Lookup(u_[goal], valid_[goal], x, y, goal); }

  // True when the front of goal 0 / 1 reached the coarse cell of (x, y) or one of its eight neighbours
  // (so Value() there is geodesic, not the Euclidean fallback).
  bool Reaches(int goal, float x, float y) const;

  // Forgets G2 after Compute(): D becomes G1's field alone, as Compute() with G1 only would give, without
  // marching G1 again (the planner's G2 check).
  void DropG2();

  // The coarse raster, for tests and pictures.
  int width() const { return cw_; }
  int height() const { return ch_; }
  float cell_m() const { return cell_m_; }
  // Value at coarse cell (row, col) of goal 0 / 1; kUnreached where the front never arrived.
  float CellValue(int goal, int row, int col) const { return u_[goal][static_cast<size_t>(row) * cw_ + col]; }
  bool seeded(int goal) const { return seeded_[goal]; }
  const GoalFieldConfig& config() const { return config_; }
  const GoalGeometry& goals() const { return goals_; }

 private:
  void Resize(uint32_t width, uint32_t height);
  int BucketCount(float cell_m) const;
  void Downsample(const float* costs, uint32_t width, uint32_t height, float resolution_m);
  void March(int goal, float gx, float gy);
  void Push(int cell, float value);
  void Unlink(int cell);
  // u or D at (x, y): one point of LookupBatch. goal = 0 / 1 for u_[goal], -1 for the blend D.
  float Lookup(const std::vector<float>& u, const std::vector<float>& valid, float x, float y,
               int goal) const;
  // The interpolation of the header comment for n points (the one implementation; AVX2 clone, bit for bit).
  void LookupBatch(const float* u, const float* valid, int goal, const float* x, const float* y, int n,
                   float* out) const;

  GoalFieldConfig config_;
  GoalGeometry goals_;
  uint32_t fine_w_ = 0, fine_h_ = 0;
  int cw_ = 0, ch_ = 0;
  float cell_m_ = 0.0f;
  float x0_ = 0.0f, y0_ = 0.0f;  // robot-frame corner of the raster (most negative x, y)
  float bucket_m_ = 0.0f;
  int num_buckets_ = 0;
  bool seeded_[2] = {false, false};
  float goal_x_[2] = {0.0f, 0.0f}, goal_y_[2] = {0.0f, 0.0f};
  std::vector<float> speed_;        // F per coarse cell; 0 = impassable
  std::vector<float> u_[2];         // values per goal
  std::vector<float> valid_[2];     // 1 where u is defined, else 0 (multiplies interpolation weights)
  std::vector<float> d_, d_valid_;  // the blend D per coarse cell and where it is defined
  int cur_ = 0;                     // absolute index of the bucket being drained
  int queued_ = 0;
  // Untidy queue: doubly linked lists per circular bucket.
  std::vector<int> head_, next_, prev_, bucket_of_;
  std::vector<unsigned char> frozen_;
};

}  // namespace pace::planner
