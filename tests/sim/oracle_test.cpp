#include "pace/sim/oracle.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pace::sim {
namespace {

// Straight `lead` metres along +x, then a circular turn of `degrees` (left if positive) with `radius`, then
// straight `tail` metres; points every 0.05 m.
Path TurnPath(double lead, double degrees, double radius, double tail, double second_degrees = 0.0,
              double gap = 0.0) {
  std::vector<Eigen::Vector2d> pts;
  Eigen::Vector2d p(0, 0);
  double h = 0.0;
  auto straight = [&](double len) {
    for (double s = 0; s < len; s += 0.05) {
      pts.push_back(p);
      p += 0.05 * Eigen::Vector2d(std::cos(h), std::sin(h));
    }
  };
  auto arc = [&](double deg) {
    const double total = std::fabs(deg) * M_PI / 180.0 * radius;
    const double sign = deg > 0 ? 1.0 : -1.0;
    for (double s = 0; s < total; s += 0.05) {
      pts.push_back(p);
      p += 0.05 * Eigen::Vector2d(std::cos(h), std::sin(h));
      h += sign * 0.05 / radius;
    }
  };
  straight(lead);
  arc(degrees);
  if (second_degrees != 0.0) {
    straight(gap);
    arc(second_degrees);
  }
  straight(tail);
  pts.push_back(p);
  return *Path::FromPoints(pts);
}

TEST(OracleTest, NinetyDegreeTurnIsSeverityThree) {
  // 90 degrees is in [90, 120): severity 3. The turn starts ~0.3 m before the arc (the curvature window),
  // i.e. ~6.7 m from the start: medium; from s0 = 3 m it is ~3.7 m away: short.
  const Path path = TurnPath(7.0, 90.0, 2.0, 8.0);
  const PathTurns turns = DetectTurns(path, {});
  ASSERT_EQ(turns.turns.size(), 1u);
  EXPECT_NEAR(turns.turns[0].angle_rad, M_PI / 2, 0.03);
  auto ins = InstructionsFor(turns, 0.0, path.length(), {});
  ASSERT_EQ(ins.size(), 1u);
  EXPECT_EQ(ins[0].direction, Direction::kLeft);
  EXPECT_EQ(ins[0].severity, 3);
  EXPECT_EQ(ins[0].distance, DistanceBin::kMedium);
  EXPECT_NEAR(*ins[0].distance_m, 7.0, 0.5);
  ins = InstructionsFor(turns, 3.0, path.length(), {});
  EXPECT_EQ(ins[0].distance, DistanceBin::kShort);
  EXPECT_TRUE(ValidateInstructions(ins).ok());
}

TEST(OracleTest, HairpinIsSeverityOneAndRightTurnsAreRight) {
  // 180 degrees >= 150: severity 1.
  const PathTurns hairpin = DetectTurns(TurnPath(7.0, 180.0, 1.5, 7.0), {});
  ASSERT_EQ(hairpin.turns.size(), 1u);
  auto ins = InstructionsFor(hairpin, 0.0, 100.0, {});
  EXPECT_EQ(ins[0].direction, Direction::kLeft);
  EXPECT_EQ(ins[0].severity, 1);
  // A 45 degree right turn: [30, 60) is severity 5.
  ins = InstructionsFor(DetectTurns(TurnPath(7.0, -45.0, 3.0, 7.0), {}), 0.0, 100.0, {});
  ASSERT_EQ(ins.size(), 1u);
  EXPECT_EQ(ins[0].direction, Direction::kRight);
  EXPECT_EQ(ins[0].severity, 5);
}

TEST(OracleTest, TwoTurnsInOrderAndHorizonCutsLaterOnes) {
  // Left 90, 4 m straight, right 90: two instructions, in path order.
  const Path path = TurnPath(6.0, 90.0, 2.0, 6.0, -90.0, 4.0);
  const PathTurns turns = DetectTurns(path, {});
  ASSERT_EQ(turns.turns.size(), 2u);
  auto ins = InstructionsFor(turns, 0.0, path.length(), {});
  ASSERT_EQ(ins.size(), 2u);
  EXPECT_EQ(ins[0].direction, Direction::kLeft);
  EXPECT_EQ(ins[1].direction, Direction::kRight);
  EXPECT_LT(*ins[0].distance_m, *ins[1].distance_m);
  // With the horizon (G2) before the second turn only the first is told.
  ins = InstructionsFor(turns, 0.0, turns.turns[1].s_start - 0.5, {});
  EXPECT_EQ(ins.size(), 1u);
}

TEST(OracleTest, NoTurnGivesStraight) {
  const Path path = *Path::FromPoints({{0, 0}, {20, 0}});
  auto ins = InstructionsFor(DetectTurns(path, {}), 2.0, 14.0, {});
  ASSERT_EQ(ins.size(), 1u);
  EXPECT_EQ(ins[0].direction, Direction::kStraight);
  EXPECT_EQ(ins[0].severity, 6);
  EXPECT_DOUBLE_EQ(*ins[0].distance_m, 12.0);  // 14 - 2
  EXPECT_EQ(ins[0].distance, DistanceBin::kLong);
}

TEST(OracleTest, SubgoalsAreTheFarthestFreePathPoints) {
  // Path along +x from the robot. Level-1 free for x < 5 m (cols < 170), Level-2 free for x < 8 m
  // (cols < 200): G1 lands at ~4.9 m, G2 at ~7.9 m (0.1 m walk steps).
  const Path path = *Path::FromPoints({{0, 0}, {20, 0}});
  OccupancyGrid l1 = OccupancyGrid::Filled(240, 240, 0.1f, kUnknown);
  OccupancyGrid l2 = l1;
  for (int r = 0; r < 240; ++r) {
    for (int c = 0; c < 240; ++c) {
      if (c < 170) l1.Set(r, c, kFree);
      if (c < 200) l2.Set(r, c, kFree);
    }
  }
  auto o = RunOracle(path, DetectTurns(path, {}), {0, 0, 0}, l1, l2, {});
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_NEAR(o->g1_s, 4.9, 0.11);
  EXPECT_NEAR(o->g2_s, 7.9, 0.11);
  EXPECT_NEAR(o->g2.x(), 7.9, 0.11);
  EXPECT_NEAR(o->g2.y(), 0.0, 1e-9);
  EXPECT_EQ(o->instructions[0].direction, Direction::kStraight);

  // Augmentation moves G2 along the Level-2 boundary (col 199, x in [7.9, 8.0)) by at most 1.5 m.
  for (uint64_t seed = 0; seed < 10; ++seed) {
    Rng rng(seed);
    auto moved = AugmentSubgoal(l2, o->g2, rng, {});
    ASSERT_TRUE(moved.has_value());
    EXPECT_NEAR(moved->x(), 7.95, 1e-6);
    EXPECT_LE(std::fabs(moved->y() - o->g2.y()), 1.5 + 0.1);
  }
  // A G2 that is not on the boundary (all free) is not moved.
  Rng rng(1);
  EXPECT_FALSE(AugmentSubgoal(OccupancyGrid::Filled(240, 240, 0.1f, kFree), {3, 0}, rng, {}).has_value());
}

}  // namespace
}  // namespace pace::sim
