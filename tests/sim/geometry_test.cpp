#include "pace/sim/geometry.h"

#include <gtest/gtest.h>

namespace pace::sim {
namespace {

TEST(GeometryTest, SignedAreaOfUnitSquareIsOneCounterClockwise) {
  // Shoelace by hand: 1 x 1 square listed counter-clockwise has area +1, reversed -1.
  Ring sq = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_DOUBLE_EQ(SignedArea(sq), 1.0);
  std::reverse(sq.begin(), sq.end());
  EXPECT_DOUBLE_EQ(SignedArea(sq), -1.0);
}

TEST(GeometryTest, SegmentsIntersectCrossingTouchingAndDisjoint) {
  EXPECT_TRUE(SegmentsIntersect({0, 0}, {2, 2}, {0, 2}, {2, 0}));   // an X crossing at (1, 1)
  EXPECT_TRUE(SegmentsIntersect({0, 0}, {2, 0}, {1, 0}, {1, 5}));   // a T: touching counts
  EXPECT_FALSE(SegmentsIntersect({0, 0}, {2, 0}, {0, 1}, {2, 1}));  // parallel, 1 apart
  EXPECT_FALSE(SegmentsIntersect({0, 0}, {1, 0}, {2, 0}, {3, 0}));  // collinear, a gap of 1
}

TEST(GeometryTest, PointInRing) {
  const Ring sq = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  EXPECT_TRUE(PointInRing(sq, {1, 1}));
  EXPECT_FALSE(PointInRing(sq, {3, 1}));
  EXPECT_FALSE(PointInRing(sq, {1, -0.5}));
}

TEST(GeometryTest, DistanceToSegmentInteriorAndEnds) {
  EXPECT_DOUBLE_EQ(DistanceToSegment({1, 3}, {0, 0}, {2, 0}), 3.0);  // foot inside the segment
  EXPECT_DOUBLE_EQ(DistanceToSegment({5, 4}, {0, 0}, {2, 0}), 5.0);  // nearest end (2, 0): 3-4-5 triangle
}

TEST(GeometryTest, FindSelfIntersectionOfBowTie) {
  // Bow tie 0-1-2-3: edge 0 (0,0)-(2,2) crosses edge 2 (2,0)-(0,2).
  const Ring bow = {{0, 0}, {2, 2}, {2, 0}, {0, 2}};
  auto bad = FindSelfIntersection(bow);
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(bad->first, 0);
  EXPECT_EQ(bad->second, 2);
  EXPECT_FALSE(FindSelfIntersection({{0, 0}, {2, 0}, {2, 2}, {0, 2}}).has_value());
}

TEST(GeometryTest, RaySegmentDistance) {
  // Ray from the origin along +x meets the vertical segment x = 3 at t = 3; a ray along -x misses it.
  auto t = RaySegment({0, 0}, {1, 0}, {3, -1}, {3, 1});
  ASSERT_TRUE(t.has_value());
  EXPECT_DOUBLE_EQ(*t, 3.0);
  EXPECT_FALSE(RaySegment({0, 0}, {-1, 0}, {3, -1}, {3, 1}).has_value());
}

}  // namespace
}  // namespace pace::sim
