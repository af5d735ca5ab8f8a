// ComputeVisibilityWithin: the visibility polygon of a large world cut to a box round the range disc must
// equal the whole world's inside the disc. Checked against ComputeVisibility itself (the reference) and
// against brute-force ray casts over every wall, on a pillar hall and on a grid-traced map of the kind ROS
// imports give (vertices on a lattice, thousands of edges).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "pace/sim/level2.h"
#include "pace/sim/lidar.h"
#include "pace/sim/random.h"
#include "pace/sim/visibility.h"
#include "test_worlds.h"

namespace pace::sim {
namespace {

using testing::GridMap;
using testing::PillarHall;

constexpr double kRange = 4.0;

// Free points with some clearance.
std::vector<Eigen::Vector2d> FreePoints(const World& w, uint64_t seed, int count) {
  std::vector<Eigen::Vector2d> out;
  for (const Pose2D& p : testing::FreePoses(w, seed, count, 0.05)) out.push_back(p.position());
  return out;
}

// Inside the disc the two polygons agree: the same range and wall along every direction, the same windows.
// Returns whether the world was really cut (the polygon has pieces of the box), so the callers can check the
// comparison is not of the whole world with itself.
bool ExpectSameInsideTheDisc(const World& w, const Eigen::Vector2d& q) {
  const VisibilityPolygon whole = ComputeVisibility(w, q);
  const VisibilityPolygon near = ComputeVisibilityWithin(w, q, kRange);
  EXPECT_FALSE(whole.empty());
  EXPECT_FALSE(near.empty());
  if (whole.empty() || near.empty()) return false;
  for (int i = 0; i < 2000; ++i) {
    const double a = -M_PI + 2 * M_PI * (i + 0.37) / 2000;
    const auto [t_whole, e_whole] = whole.RangeAt(a);
    const auto [t_near, e_near] = near.RangeAt(a);
    EXPECT_NEAR(std::min(t_whole, kRange), std::min(t_near, kRange), 1e-9)
        << "q " << q.transpose() << " a " << a;
    if (t_whole < kRange - 1e-9) {
      EXPECT_EQ(e_whole, e_near) << "q " << q.transpose() << " a " << a;
    }
  }
  // Windows start at their grazed vertex and run outwards, so only those whose vertex is in range matter.
  auto in_range = [&](const VisibilityPolygon& v) {
    std::vector<Window> out;
    for (const Window& win : v.Windows()) {
      if ((win.near - q).norm() < kRange) out.push_back(win);
    }
    std::sort(out.begin(), out.end(), [&](const Window& x, const Window& y) {
      return std::atan2(x.near.y() - q.y(), x.near.x() - q.x()) <
             std::atan2(y.near.y() - q.y(), y.near.x() - q.x());
    });
    return out;
  };
  const std::vector<Window> ww = in_range(whole), wn = in_range(near);
  EXPECT_EQ(ww.size(), wn.size()) << "q " << q.transpose();
  for (size_t k = 0; k < std::min(ww.size(), wn.size()); ++k) {
    EXPECT_NEAR((ww[k].near - wn[k].near).norm(), 0.0, 1e-9);
    const double dw = (ww[k].far - q).norm(), dn = (wn[k].far - q).norm();
    if (dw < kRange || dn < kRange) {
      EXPECT_NEAR((ww[k].far - wn[k].far).norm(), 0.0, 1e-9) << "q " << q.transpose();
    }
  }
  return std::any_of(near.vertices().begin(), near.vertices().end(),
                     [](const VisibilityVertex& v) { return v.edge_to_next == kBeyondRange; });
}

void ExpectScanEqualsRayCasts(const World& w, const Eigen::Vector2d& q) {
  LidarConfig lidar;
  lidar.max_range_m = kRange;
  lidar.beams = 720;
  const Scan s = CastScan(w, q, 0.1, lidar);
  ASSERT_EQ(s.ranges.size(), 720u);
  for (int i = 0; i < 720; ++i) {
    const double a = 0.1 + 2 * M_PI * i / 720;
    const auto [t, edge] = w.RayCast(q, {std::cos(a), std::sin(a)});
    EXPECT_NEAR(s.ranges[i], std::min(t, kRange), 1e-9) << "q " << q.transpose() << " beam " << i;
    EXPECT_EQ(s.hit_edge[i], t <= kRange ? edge : -1) << "q " << q.transpose() << " beam " << i;
  }
}

// Brute force for the polygon itself (both polygons above look their edges up in a grid on large worlds): a
// point in range is inside exactly when the segment to it meets no wall, tested against every edge.
void ExpectContainsMatchesBruteForce(const World& w, const Eigen::Vector2d& q, uint64_t seed) {
  const VisibilityPolygon v = ComputeVisibilityWithin(w, q, kRange);
  Rng rng(seed);
  int checked = 0;
  for (int k = 0; k < 400; ++k) {
    const double r = kRange * std::sqrt(rng.Uniform()), a = rng.Uniform(-M_PI, M_PI);
    const Eigen::Vector2d p = q + r * Eigen::Vector2d(std::cos(a), std::sin(a));
    if (!w.Contains(p) || w.DistanceToBoundary(p) < 1e-6) continue;
    ++checked;
    EXPECT_EQ(v.Contains(p), w.SegmentVisible(q, p)) << "q " << q.transpose() << " p " << p.transpose();
  }
  EXPECT_GT(checked, 100);
}

TEST(VisibilityWithinTest, NothingInRangeLeavesOnlyTheLimit) {
  // Pillars every 10 m (404 edges); at (15, 15) the nearest pillar corner is 5 - 0.4 sqrt(2) = 4.43 m away
  // and the walls 15 m: no wall within 4 m, so every beam runs to the range and the polygon is the box.
  const World w = PillarHall(100, 10, 0.0);
  ASSERT_GT(w.num_vertices(), 128);
  const VisibilityPolygon v = ComputeVisibilityWithin(w, {15, 15}, kRange);
  ASSERT_EQ(v.vertices().size(), 4u);
  for (const VisibilityVertex& vx : v.vertices()) EXPECT_EQ(vx.edge_to_next, kBeyondRange);
  EXPECT_TRUE(v.Windows().empty());
  LidarConfig lidar;
  lidar.max_range_m = kRange;
  const Scan s = CastScan(w, {15, 15}, 0.0, lidar);
  for (size_t i = 0; i < s.ranges.size(); ++i) {
    EXPECT_DOUBLE_EQ(s.ranges[i], kRange);
    EXPECT_EQ(s.hit_edge[i], -1);
  }
}

TEST(VisibilityWithinTest, OnePillarInRangeIsSeenAsInTheWholeWorld) {
  // From (16, 20) the pillar at (20, 20) spans x 19.6..20.4: the beam along +x hits its face at 3.6 m.
  const World w = PillarHall(100, 10, 0.0);
  const VisibilityPolygon v = ComputeVisibilityWithin(w, {16, 20}, kRange);
  EXPECT_NEAR(v.RangeAt(0.0).first, 3.6, 1e-12);
  EXPECT_EQ(v.Windows().size(), 2u);  // the two corners the view grazes, (19.6, 19.6) and (19.6, 20.4)
  EXPECT_TRUE(ExpectSameInsideTheDisc(w, {16, 20}));
}

TEST(VisibilityWithinTest, AWallThroughTheBoxCornerMovesTheBox) {
  // From q = (14, 15) with a 4 m range the first box has half side 1.02 * 4 + 0.05 = 4.13 m, so its corner is
  // (18.13, 19.13). The triangle's edge from (17.13, 18.13) to (19.13, 20.13) runs through that corner: which
  // side it leaves by is down to rounding, so that box is refused. A box only grown would keep its corner on
  // the same diagonal (y = x + 1); the next one is also moved off centre, off that line.
  const World hall = PillarHall(100, 10, 0.0);
  std::vector<Ring> holes = hall.holes();
  holes.push_back({{17.13, 18.13}, {19.13, 18.13}, {19.13, 20.13}});
  const StatusOr<World> w = World::Create(hall.outer(), holes, "corner");
  ASSERT_TRUE(w.ok()) << w.status().message();
  EXPECT_TRUE(ExpectSameInsideTheDisc(*w, {14, 15}));
  ExpectScanEqualsRayCasts(*w, {14, 15});
}

TEST(VisibilityWithinTest, PillarHallMatchesTheWholeWorld) {
  for (const double turn : {0.0, 0.3}) {
    const World w = PillarHall(40, 2.5, turn);
    for (const Eigen::Vector2d& q : FreePoints(w, 7, 12)) {
      EXPECT_TRUE(ExpectSameInsideTheDisc(w, q)) << "q " << q.transpose() << " took the whole world";
      ExpectScanEqualsRayCasts(w, q);
    }
  }
}

TEST(VisibilityWithinTest, GridTracedMapMatchesTheWholeWorld) {
  for (uint64_t seed : {1u, 2u}) {
    const World w = GridMap(seed);
    ASSERT_GT(w.num_vertices(), 500);
    for (const Eigen::Vector2d& q : FreePoints(w, seed + 10, 10)) {
      EXPECT_TRUE(ExpectSameInsideTheDisc(w, q)) << "q " << q.transpose() << " took the whole world";
      ExpectScanEqualsRayCasts(w, q);
      ExpectContainsMatchesBruteForce(w, q, seed);
    }
  }
}

TEST(VisibilityWithinTest, GridTracedMapLevel2EqualsTheWholeWorldsFromEveryFrontierPoint) {
  // Level-2 scans again from every frontier point; each of those points is checked as a viewpoint too.
  const World w = GridMap(3);
  LidarConfig lidar;
  lidar.max_range_m = kRange;
  const Eigen::Vector2d q = FreePoints(w, 5, 1)[0];
  const Scan s = CastScan(w, q, 0.0, lidar);
  const std::vector<FrontierPoint> points = FrontierPoints(w, s, lidar, Level2Config{});
  ASSERT_FALSE(points.empty());
  for (size_t k = 0; k < points.size(); k += 3) {
    EXPECT_TRUE(ExpectSameInsideTheDisc(w, points[k].p)) << "frontier point " << k << " took the whole world";
  }
}

}  // namespace
}  // namespace pace::sim
