// Geodesic goal field (pace/planner/goal_field.h): fast-marching values on a tiny grid by hand, lookup
// conventions, and the U-shaped wall where the straight-line distance has a local minimum and the
// geodesic one has none.
#include "pace/planner/goal_field.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

namespace pace::planner {
namespace {

// Field on a raw raster at the raster's resolution, pure path length, only the goal's own cell seeded:
// the values are the textbook first-order fast-marching values.
GoalFieldConfig HandConfig() {
  GoalFieldConfig c;
  c.downsample = 1;
  c.cost_factor = 0.0;
  c.seed_radius_m = 0.0;
  return c;
}

// 5 x 3 cells of 1 m; cell (r, c) is centred at (c - 2, r - 1). A wall (lethal) at column 2, rows 0-1:
//   r2  .  .  .  .  .
//   r1  .  .  #  .  .
//   r0  G  .  #  .  .
TEST(GoalFieldTest, FastMarchingValuesRoundAWallByHand) {
  std::vector<float> costs(15, 0.0f);
  costs[0 * 5 + 2] = kLethalCost;
  costs[1 * 5 + 2] = kLethalCost;
  GoalField field(HandConfig(), 5, 3);
  GoalGeometry goals;
  goals.g1x = -2.0f;  // centre of cell (0, 0)
  goals.g1y = -1.0f;
  field.Compute(costs.data(), 5, 3, 1.0f, goals);
  ASSERT_TRUE(field.seeded(0));
  // Axis neighbours: one step of h = 1.
  EXPECT_NEAR(field.CellValue(0, 0, 1), 1.0, 1e-5);
  EXPECT_NEAR(field.CellValue(0, 1, 0), 1.0, 1e-5);
  // (1, 1): both axes at 1, root of (u - 1)^2 + (u - 1)^2 = 1: u = 1 + sqrt(2) / 2 = 1.70711.
  const double u11 = 1.0 + std::sqrt(2.0) / 2.0;
  EXPECT_NEAR(field.CellValue(0, 1, 1), u11, 1e-5);
  // (2, 0): one-sided from (1, 0): 2.
  EXPECT_NEAR(field.CellValue(0, 2, 0), 2.0, 1e-5);
  // (2, 1): a = 2 from (2, 0), b = u11; |a - b| < 1: (a + b + sqrt(2 - (a - b)^2)) / 2 = 2.54538.
  const double d = 2.0 - u11;
  const double u21 = 0.5 * (2.0 + u11 + std::sqrt(2.0 - d * d));
  EXPECT_NEAR(field.CellValue(0, 2, 1), u21, 1e-5);
  // Over the wall's top: (2, 2) one-sided = u21 + 1 (its only known neighbour), (2, 3) = u21 + 2,
  // (1, 3) = u21 + 3 (down from (2, 3)), (0, 3) = u21 + 4 = 6.54538 where the straight line says 3.
  EXPECT_NEAR(field.CellValue(0, 2, 2), u21 + 1.0, 1e-5);
  EXPECT_NEAR(field.CellValue(0, 2, 3), u21 + 2.0, 1e-5);
  EXPECT_NEAR(field.CellValue(0, 1, 3), u21 + 3.0, 1e-5);
  EXPECT_NEAR(field.CellValue(0, 0, 3), u21 + 4.0, 1e-5);
  // (1, 4): both axes at u21 + 3 ((1, 3) and (2, 4)): u21 + 3 + sqrt(2) / 2.
  EXPECT_NEAR(field.CellValue(0, 1, 4), u21 + 3.0 + std::sqrt(2.0) / 2.0, 1e-5);
  // Lethal cells are never reached.
  EXPECT_EQ(field.CellValue(0, 0, 2), GoalField::kUnreached);
  EXPECT_EQ(field.CellValue(0, 1, 2), GoalField::kUnreached);
}

TEST(GoalFieldTest, LookupInterpolatesContinuesOutsideAndFallsBack) {
  // Same raster without the wall. Along row 0 the values are 0, 1, 2, 3, 4 (one-sided steps).
  std::vector<float> costs(15, 0.0f);
  costs[2 * 5 + 4] = kLethalCost;  // one lethal corner, cell (2, 4) centred at (2, 1)
  GoalField field(HandConfig(), 5, 3);
  GoalGeometry goals;
  goals.g1x = -2.0f;
  goals.g1y = -1.0f;
  field.Compute(costs.data(), 5, 3, 1.0f, goals);
  // Half way between the centres of (0, 1) and (0, 2): (1 + 2) / 2 = 1.5.
  EXPECT_NEAR(field.Value(0, -0.5f, -1.0f), 1.5, 1e-5);
  // 1.5 m left of the leftmost centre (-2, -1): u(-2, -1) + 1.5 = 1.5 (Euclidean continuation).
  EXPECT_NEAR(field.Value(0, -3.5f, -1.0f), 1.5, 1e-5);
  // Next to the lethal corner (2, 1): at (1.5, 1) the corners (2, 3) and (2, 4) share the weight, (2, 4)
  // has none, so the value is that of (2, 3) alone. (2, 3): FMM from (1, 3) and (2, 2); both are
  // the same distance class, read it back rather than re-derive: the point is the renormalisation.
  EXPECT_NEAR(field.Value(0, 1.5f, 1.0f), field.CellValue(0, 2, 3), 1e-5);
  // The Distance() of a single goal is its Value().
  EXPECT_NEAR(field.Distance(0.3f, 0.2f), field.Value(0, 0.3f, 0.2f), 1e-6);
  // A goal with no traversable cell near it (everything lethal): Euclidean fallback |p - G|.
  std::vector<float> walls(15, kLethalCost);
  field.Compute(walls.data(), 5, 3, 1.0f, goals);
  EXPECT_FALSE(field.seeded(0));
  EXPECT_NEAR(field.Distance(1.0f, 3.0f), std::hypot(3.0, 4.0), 1e-5);  // (1, 3) - (-2, -1) = (3, 4)
}

TEST(GoalFieldTest, BlendOfTwoGoalsIsBetaWeighted) {
  // Open 5 x 3 raster, G1 at (-2, -1), G2 at (2, -1): along row 0, u1 = c and u2 = 4 - c (one-sided
  // steps), so D = 0.3 c + 0.7 (4 - c) at the centre of column c: 2.8 - 0.4 c; at (0, -1): 2.0.
  std::vector<float> costs(15, 0.0f);
  GoalField field(HandConfig(), 5, 3);
  GoalGeometry goals;
  goals.g1x = -2.0f;
  goals.g1y = -1.0f;
  goals.has_g2 = true;
  goals.g2x = 2.0f;
  goals.g2y = -1.0f;
  goals.beta = 0.3f;
  field.Compute(costs.data(), 5, 3, 1.0f, goals);
  EXPECT_NEAR(field.Distance(0.0f, -1.0f), 2.0, 1e-5);
  EXPECT_NEAR(field.Distance(2.0f, -1.0f), 1.2, 1e-5);  // G2: 0.3 x 4

  // DropG2: D is G1's field alone, u1 = c along row 0 (4 at (2, -1), 2 at (0, -1)), as with G1 only.
  field.DropG2();
  EXPECT_FALSE(field.goals().has_g2);
  EXPECT_FALSE(field.seeded(1));
  EXPECT_NEAR(field.Distance(0.0f, -1.0f), 2.0, 1e-5);
  EXPECT_NEAR(field.Distance(2.0f, -1.0f), 4.0, 1e-5);
  GoalGeometry g1_only = goals;
  g1_only.has_g2 = false;
  GoalField fresh(HandConfig(), 5, 3);
  fresh.Compute(costs.data(), 5, 3, 1.0f, g1_only);
  for (float x = -2.0f; x <= 2.0f; x += 0.5f) {
    for (float y = -1.0f; y <= 1.0f; y += 0.5f) EXPECT_FLOAT_EQ(field.Distance(x, y), fresh.Distance(x, y));
  }
}

TEST(GoalFieldTest, GoalOutsideTheGridIsClampedWithItsOffset) {
  // Goal at (-5, -1), 3 m left of the centre (-2, -1) of cell (0, 0): values = 3 + the in-grid field.
  std::vector<float> costs(15, 0.0f);
  GoalField field(HandConfig(), 5, 3);
  GoalGeometry goals;
  goals.g1x = -5.0f;
  goals.g1y = -1.0f;
  field.Compute(costs.data(), 5, 3, 1.0f, goals);
  EXPECT_NEAR(field.CellValue(0, 0, 0), 3.0, 1e-5);
  EXPECT_NEAR(field.CellValue(0, 0, 4), 7.0, 1e-5);  // 3 + four one-sided steps
}

// A cup open towards -x; the goal lies behind its bottom wall. 0.1 m cells, 0.3 m robot.
//   arms along y = +-1.5 from x = -3 to 1.1, bottom wall at x in [1, 1.1], goal at (2.5, 0).
OccupancyGrid CupWorld() {
  OccupancyGrid g = OccupancyGrid::Filled(120, 80, 0.1f, kFree);  // x in [-6, 6), y in [-4, 4)
  for (int r = 0; r < 80; ++r) {
    for (int c = 0; c < 120; ++c) {
      const Eigen::Vector2d p = g.CellCenter(r, c);
      const bool arm = std::fabs(std::fabs(p.y()) - 1.55) < 0.05 && p.x() > -3.0 && p.x() < 1.1;
      const bool bottom = p.x() > 1.0 && p.x() < 1.1 && std::fabs(p.y()) < 1.6;
      if (arm || bottom) g.Set(r, c, kOccupied);
    }
  }
  return g;
}

// Greedy descent over non-lethal 8-neighbour cells from the start cell; returns the end point.
template <typename Fn>
Eigen::Vector2d Descend(const Costmap& map, const OccupancyGrid& g, int r, int c, Fn distance) {
  for (int it = 0; it < 2000; ++it) {
    Eigen::Vector2d p = g.CellCenter(r, c);
    float best = distance(static_cast<float>(p.x()), static_cast<float>(p.y()));
    int br = r, bc = c;
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        const int nr = r + dr, nc = c + dc;
        if (nr < 0 || nc < 0 || nr >= 80 || nc >= 120 || map.CellCost(nr, nc) >= kLethalCost) continue;
        const Eigen::Vector2d q = g.CellCenter(nr, nc);
        const float v = distance(static_cast<float>(q.x()), static_cast<float>(q.y()));
        if (v < best) {
          best = v;
          br = nr;
          bc = nc;
        }
      }
    }
    if (br == r && bc == c) return p;
    r = br;
    c = bc;
  }
  return g.CellCenter(r, c);
}

TEST(GoalFieldTest, UShapedWallTrapsEuclideanDescentButNotGeodesic) {
  const OccupancyGrid world = CupWorld();
  const Costmap map = *Costmap::FromGrids(world, nullptr, CostmapConfig{});
  GoalGeometry goals;
  goals.g1x = 2.5f;
  goals.g1y = 0.0f;
  GoalField field(GoalFieldConfig{}, 120, 80);
  field.Compute(map, goals);
  ASSERT_TRUE(field.seeded(0));
  const Eigen::Vector2d goal(2.5, 0.0);
  // Every non-lethal cell inside the cup and around it: the geodesic descent ends at the goal (within
  // one coarse cell), i.e. no local minimum anywhere. The straight line, from the cup's middle (0, 0),
  // ends against the bottom wall's lethal band, 1.5 m or more short of the goal: its local minimum.
  int checked = 0;
  for (int r = 0; r < 80; r += 3) {
    for (int c = 0; c < 120; c += 3) {
      if (map.CellCost(r, c) >= kLethalCost) continue;
      const Eigen::Vector2d end =
          Descend(map, world, r, c, [&](float x, float y) { return field.Distance(x, y); });
      EXPECT_LT((end - goal).norm(), 0.25)
          << "descent from cell " << r << ", " << c << " ends at " << end.transpose();
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
  const auto start = world.CellOf(0.05, 0.05);
  ASSERT_TRUE(start.has_value());
  const Eigen::Vector2d trapped = Descend(map, world, start->row, start->col, [&](float x, float y) {
    return std::hypot(x - goals.g1x, y - goals.g1y);
  });
  EXPECT_LT(trapped.x(), 1.0);
  EXPECT_GT((trapped - goal).norm(), 1.5);
  // Geodesic from (0, 0): out of the cup (3 m), round the arm's end and back (>= 3 m + 1.5 m lateral
  // and 2.5 m forward): far more than the 2.5 m straight line.
  EXPECT_GT(field.Distance(0.0f, 0.0f), 8.0f);
}

// DistanceBatch() of n points is Distance() of each, bit for bit (the goal term uses one, the terminal term
// and the G2 check the other; closed-loop results depend on every bit):
// points inside the raster, outside it, next to lethal and unreached cells, NaN, and counts that are
// not a multiple of its 64-point chunks; on the cup map with two goals, on a one-column raster, and with
// a goal that could not be seeded (the Euclidean fallback everywhere).
std::vector<float> BatchOf(const GoalField& field, const std::vector<float>& x, const std::vector<float>& y) {
  std::vector<float> out(x.size(), -1.0f);
  field.DistanceBatch(x.data(), y.data(), static_cast<int>(x.size()), out.data());
  return out;
}

void ExpectBatchIsPointwise(const GoalField& field, float half_w, float half_h, int n) {
  std::vector<float> x, y;
  uint32_t state = 12345u;
  auto uniform = [&](float lo, float hi) {
    state = state * 1664525u + 1013904223u;  // LCG: reproducible, no library dependence
    return lo + (hi - lo) * static_cast<float>(state >> 8) / 16777216.0f;
  };
  for (int i = 0; i < n; ++i) {
    x.push_back(uniform(-1.5f * half_w, 1.5f * half_w));  // a third of them outside the raster
    y.push_back(uniform(-1.5f * half_h, 1.5f * half_h));
  }
  x.push_back(std::nanf(""));
  y.push_back(0.0f);
  x.push_back(half_w);  // exactly on the raster's border
  y.push_back(-half_h);
  const std::vector<float> batch = BatchOf(field, x, y);
  for (size_t i = 0; i < x.size(); ++i) {
    const float one = field.Distance(x[i], y[i]);
    uint32_t a, b;
    std::memcpy(&a, &one, 4);
    std::memcpy(&b, &batch[i], 4);
    EXPECT_EQ(a, b) << "point " << i << " (" << x[i] << ", " << y[i] << "): " << one << " against "
                    << batch[i];
  }
}

TEST(GoalFieldTest, DistanceBatchIsDistanceBitForBit) {
  const OccupancyGrid world = CupWorld();
  const Costmap map = *Costmap::FromGrids(world, nullptr, CostmapConfig{});
  GoalGeometry goals;
  goals.g1x = 2.5f;
  goals.g1y = 0.0f;
  goals.has_g2 = true;
  goals.g2x = -3.0f;
  goals.g2y = 1.0f;
  goals.beta = 0.3f;
  GoalField field(GoalFieldConfig{}, 120, 80);
  field.Compute(map, goals);
  ASSERT_TRUE(field.seeded(0) && field.seeded(1));
  ExpectBatchIsPointwise(field, 6.0f, 4.0f, 64 * 20 + 37);
  field.DropG2();
  ExpectBatchIsPointwise(field, 6.0f, 4.0f, 5);

  // One column of cells: both corners of a row are the same cell.
  std::vector<float> column(7, 0.0f);
  column[3] = kLethalCost;
  GoalField thin(HandConfig(), 1, 7);
  GoalGeometry below;
  below.g1x = 0.0f;
  below.g1y = -3.0f;
  thin.Compute(column.data(), 1, 7, 1.0f, below);
  ASSERT_TRUE(thin.seeded(0));
  ExpectBatchIsPointwise(thin, 0.5f, 3.5f, 200);

  // The goal on a lethal cell cannot be seeded: every value is the straight distance.
  std::vector<float> walled(15, 0.0f);
  walled[0] = kLethalCost;
  GoalField unseeded(HandConfig(), 5, 3);
  GoalGeometry on_wall;
  on_wall.g1x = -2.0f;
  on_wall.g1y = -1.0f;
  unseeded.Compute(walled.data(), 5, 3, 1.0f, on_wall);
  ASSERT_FALSE(unseeded.seeded(0));
  ExpectBatchIsPointwise(unseeded, 2.5f, 1.5f, 100);
}

}  // namespace
}  // namespace pace::planner
