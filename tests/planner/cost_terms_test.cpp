// The cost terms through the batch contract of cost_terms.h: a Rollouts batch, a CostContext, and
// XTerm::Score(ctx, batch, k0, k1) for each term.
#include "pace/planner/cost_terms.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pace/planner/goal_field.h"

namespace pace::planner {
namespace {

// 40 x 40 cells of 0.1 m: x, y in [-2, 2). One occupied cell (20, 0), centre (-1.95, 0.05); the square
// x, y in [1, 2) unknown. LiDAR costmap: radius 0.3, lethal within 0.35 m (margin half a cell), band to
// 0.95 m, unknown 0.2.
Costmap TestMap() {
  OccupancyGrid g = OccupancyGrid::Filled(40, 40, 0.1f, kFree);
  g.Set(20, 0, kOccupied);
  for (int r = 30; r < 40; ++r) {
    for (int c = 30; c < 40; ++c) g.Set(r, c, kUnknown);
  }
  return *Costmap::FromGrids(g, nullptr, LidarCostmap());
}

// A batch of the default model at dt 0.1 holding these states (controls zero, no arrival, no collision).
Rollouts FromStates(const Eigen::ArrayXXf& x, const Eigen::ArrayXXf& y) {
  Rollouts b(MotionModel{}, 0.1, static_cast<int>(x.rows()), static_cast<int>(x.cols()));
  b.x = x;
  b.y = y;
  return b;
}

CostContext Context(const Costmap& map, const GoalGeometry& goals = {}, const LethalStart* start = nullptr) {
  CostContext ctx;
  ctx.map = &map;
  ctx.goals = goals;
  ctx.lethal_start = start;
  return ctx;
}

// Three rollouts of four steps (rows: rollouts, columns: steps).
struct Batch {
  Eigen::ArrayXXf x{3, 4}, y{3, 4};
  Batch() {
    // Row 0 drives along y = 0 to G1 = (1, 0) and stays: free cells, cost 0.
    x.row(0) << 0.0f, 0.5f, 1.0f, 1.0f;
    y.row(0) << 0.0f, 0.0f, 0.0f, 0.0f;
    // Row 1 sits in the unknown square at (1.5, 1.5).
    x.row(1) << 1.5f, 1.5f, 1.5f, 1.5f;
    y.row(1) << 1.5f, 1.5f, 1.5f, 1.5f;
    // Row 2: free at step 0, on the occupied cell at step 1, then "through the wall" onto the goal.
    x.row(2) << 0.0f, -1.95f, 1.0f, 1.0f;
    y.row(2) << -1.5f, 0.05f, 0.0f, 0.0f;
  }
};

TEST(CostTermsTest, ObstacleTermByHand) {
  const Costmap map = TestMap();
  const Batch states;
  Rollouts b = FromStates(states.x, states.y);
  ObstacleTerm{CostSettings{}}.Score(Context(map), b, 0, 3);  // obstacle 50, collision 1e7
  EXPECT_EQ(b.first_collision[0], 4);
  EXPECT_EQ(b.first_collision[1], 4);
  EXPECT_EQ(b.first_collision[2], 1);
  EXPECT_FLOAT_EQ(b.cost[0], 0.0f);
  EXPECT_NEAR(b.cost[1], 4 * 50 * 0.1 * 0.2, 1e-5);  // 4 steps x weight 50 x dt 0.1 x unknown 0.2 = 4
  EXPECT_NEAR(b.cost[2], 3 * 1e7 / 4, 1.0);          // collision at step 1 of 4: pays 1e7 / 4 for steps 1..3
}

TEST(CostTermsTest, EarlierCollisionsCostMore) {
  const Costmap map = TestMap();
  Eigen::ArrayXXf x = Eigen::ArrayXXf::Constant(2, 4, -1.95f), y = Eigen::ArrayXXf::Constant(2, 4, 0.05f);
  x(1, 0) = 0.0f;  // row 0 collides at step 0; row 1 is free for two steps and collides at step 2
  x(1, 1) = 0.0f;
  Rollouts b = FromStates(x, y);
  ObstacleTerm{}.Score(Context(map), b, 0, 2);
  EXPECT_EQ(b.first_collision[0], 0);
  EXPECT_EQ(b.first_collision[1], 2);
  EXPECT_NEAR(b.cost[0], 1e7, 4.0);      // 4 of 4 steps
  EXPECT_NEAR(b.cost[1], 1e7 / 2, 2.0);  // 2 of 4 steps (the two free steps cost 0)
}

TEST(CostTermsTest, CollisionHorizonChargesLateCollisionsAsLostSteps) {
  // N = 4, collision_horizon_steps H = 2. Row 0 hits the occupied cell at step 0: steps 0, 1 pay
  // 1e7 / 2 each, steps 2, 3 pay obstacle_weight * dt = 5 each: 1e7 + 10. Row 1 is free (cost 0) until it
  // hits at step 3 >= H: 5. With H = 0 (the default) row 1 would pay 1e7 / 4.
  const Costmap map = TestMap();
  Eigen::ArrayXXf x = Eigen::ArrayXXf::Zero(2, 4), y = Eigen::ArrayXXf::Zero(2, 4);
  x.row(0) << -1.95f, -1.95f, -1.95f, -1.95f;
  y.row(0) << 0.05f, 0.05f, 0.05f, 0.05f;
  x(1, 3) = -1.95f;
  y(1, 3) = 0.05f;
  ObstacleSettings w;
  w.collision_horizon_steps = 2;
  Rollouts b = FromStates(x, y);
  ObstacleTerm{w}.Score(Context(map), b, 0, 2);
  EXPECT_EQ(b.first_collision[0], 0);
  EXPECT_EQ(b.first_collision[1], 3);
  EXPECT_NEAR(b.cost[0], 1e7 + 10.0, 2.0);
  EXPECT_NEAR(b.cost[1], 5.0, 1e-4);
  b.cost.setZero();
  ObstacleTerm{}.Score(Context(map), b, 0, 2);
  EXPECT_NEAR(b.cost[1], 1e7 / 4, 1.0);
}

// avoidable_after_steps, by hand. Every row drives along y = 0.05 towards TestMap's occupied cell, from
// x = 1.9 in steps of 0.5 m to -1.0 (steps 0-6) and onto the cell (-1.95) at step 7 (tc = 7). The path back
// from p_7 is L(6) = 0.95, L(5) = 1.35, L(4) = 1.85, L(3) = 2.35, L(2) = 2.85 m. Deceleration 2 m/s^2 and
// stop margin 0.3 m, so braking from speed v needs v^2 / 4 + 0.3 m of it:
//   row 0, v = 2: 1.3 m, latest s with L(s) >= 1.3 is 5;
//   row 1, v = 3: 2.55 m, latest s is 2;
//   row 2, v = 2 with v_min 1.5 (it cannot slow below): (4 - 2.25) / 4 + 0.3 = 0.7375 m, s = 6.
// With A = 3, rows 0 and 2 can brake out at or after step 3: they end at s and pay obstacle_weight * dt = 5
// for each step after s instead of the collision's 1e7 (8 - 7) / 8; row 1 is committed by step 2 and pays
// the collision as without the option.
TEST(CostTermsTest, ACollisionTheRolloutCanStillBrakeOutOfEndsItWhereBrakingMustStart) {
  const Costmap map = TestMap();
  Eigen::ArrayXXf x(3, 8), y = Eigen::ArrayXXf::Constant(3, 8, 0.05f);
  for (int r = 0; r < 3; ++r) x.row(r) << 1.9f, 1.4f, 0.9f, 0.4f, -0.1f, -0.6f, -1.0f, -1.95f;
  auto score = [&](int avoidable_after, double v_min, const Eigen::Vector3f& speeds) {
    Rollouts b = FromStates(x, y);
    b.model.decel_max_mps2 = 2.0;
    b.model.v_min_mps = v_min;
    for (int r = 0; r < 3; ++r) b.v.row(r).setConstant(speeds[r]);
    ObstacleSettings w;
    w.avoidable_after_steps = avoidable_after;
    w.stop_margin_m = 0.3;
    ObstacleTerm{w}.Score(Context(map), b, 0, 3);
    return b;
  };
  const Rollouts off = score(0, 0.0, {2.0f, 3.0f, 2.0f});
  for (int r = 0; r < 3; ++r) EXPECT_EQ(off.first_collision[r], 7);
  const Rollouts on = score(3, 0.0, {2.0f, 3.0f, 2.0f});
  EXPECT_EQ(on.first_collision[0], 5);
  EXPECT_EQ(on.first_collision[1], 7);
  EXPECT_NEAR(off.cost[0] - on.cost[0], 1e7 / 8 - 2 * 5.0, 0.5);  // steps 6 and 7 pay 5 each
  EXPECT_FLOAT_EQ(on.cost[1], off.cost[1]);
  const Rollouts slow_floor = score(3, 1.5, {2.0f, 3.0f, 2.0f});
  EXPECT_EQ(slow_floor.first_collision[0], 6);
  EXPECT_NEAR(off.cost[0] - slow_floor.cost[0], 1e7 / 8 - 5.0, 0.5);
  // From step 2 on, row 1 (3 m/s) can brake out too; with A = 6 only the v_min row's s = 6 qualifies.
  EXPECT_EQ(score(2, 0.0, {2.0f, 3.0f, 2.0f}).first_collision[1], 2);
  const Rollouts late = score(6, 1.5, {3.0f, 3.0f, 2.0f});
  EXPECT_EQ(late.first_collision[0], 7);  // 3 m/s from 1.5: (9 - 2.25) / 4 + 0.3 = 1.99 m, s = 3 < 6
  EXPECT_EQ(late.first_collision[2], 6);
}

TEST(CostTermsTest, OnALethalCellOnlyTurningInPlaceOrBackingAwayIsNoCollision) {
  // Graded lethal cells (costmap.h): cost 1 + (0.35 - d) / 0.35 within 0.35 m of the occupied centre
  // (-1.95, 0.05). Cell (20, 3), centre (-1.65, 0.05): d = 0.3, cost 1.142857; (20, 2): d = 0.2, 1.428571;
  // (20, 4): d = 0.4, band 0.9 exp(-5 * 0.05) = 0.700921; (17, 0), centre (-1.95, -0.25): d = 0.3 again.
  const Costmap map = TestMap();
  ASSERT_NEAR(map.CellCost(20, 3), 1.0 + 0.05 / 0.35, 1e-5);
  Eigen::ArrayXXf x(4, 4), y = Eigen::ArrayXXf::Constant(4, 4, 0.05f);
  x.row(0) << -1.65f, -1.65f, -1.65f, -1.65f;  // turns in place on its lethal cell
  x.row(1) << -1.55f, -1.55f, -1.55f, -1.55f;  // backs out into the band
  x.row(2) << -1.65f, -1.75f, -1.75f, -1.75f;  // moves closer at step 1
  x.row(3) << -1.65f, -1.95f, -1.95f, -1.95f;  // moves along the disc to a cell of the same cost
  y.row(3) << 0.05f, -0.25f, -0.25f, -0.25f;
  Rollouts b = FromStates(x, y);
  ObstacleTerm{}.Score(Context(map), b, 0, 4);  // no lethal start: every lethal step hits
  EXPECT_EQ(b.first_collision[0], 0);
  EXPECT_EQ(b.first_collision[1], 4);
  EXPECT_EQ(b.first_collision[2], 0);
  EXPECT_EQ(b.first_collision[3], 0);
  b.cost.setZero();
  const LethalStart start{-1.65f, 0.05f, map.CellCost(20, 3)};  // what the planner passes from there
  ObstacleTerm{}.Score(Context(map, {}, &start), b, 0, 4);
  EXPECT_EQ(b.first_collision[0], 4);
  EXPECT_NEAR(b.cost[0], 4 * 50 * 0.1 * (1.0 + 0.05 / 0.35), 1e-4);  // 22.857: charged, not a collision
  EXPECT_EQ(b.first_collision[1], 4);
  EXPECT_NEAR(b.cost[1], 4 * 50 * 0.1 * 0.9 * std::exp(-0.25), 1e-4);  // 14.018: cheaper than staying
  EXPECT_EQ(b.first_collision[2], 1);
  EXPECT_EQ(b.first_collision[3], 1);  // not cheaper than the start, and not the start: a collision
}

TEST(CostTermsTest, GoalAndTerminalTermsByHand) {
  const Costmap map = TestMap();
  const Batch states;
  const CostSettings w;  // goal 200 -> 200 * dt 0.1 = 20 per metre per step; terminal 200 per metre
  const CostContext ctx = Context(map, MakeGoalGeometry({{1.0, 0.0}, std::nullopt}, w));
  Rollouts b = FromStates(states.x, states.y);
  ObstacleTerm{w}.Score(ctx, b, 0, 3);
  b.cost.setZero();
  GoalTerm{w}.Score(ctx, b, 0, 3);
  // Row 0: D = 1, 0.5, 0, 0 -> 20 * 1.5 = 30; within 0.3 m of G1 at step 2 -> reached.
  EXPECT_NEAR(b.cost[0], 30.0, 1e-4);
  EXPECT_EQ(b.reached[0], 1);
  // Row 1: D = sqrt(0.5^2 + 1.5^2) = 1.58114 at all 4 steps -> 20 * 6.32456 = 126.491.
  EXPECT_NEAR(b.cost[1], 20.0 * 4 * std::sqrt(2.5), 1e-3);
  EXPECT_EQ(b.reached[1], 0);
  // Row 2: D(0, -1.5) = sqrt(1 + 2.25) = 1.80278, then frozen at the collision point (-1.95, 0.05):
  // D = sqrt(2.95^2 + 0.05^2) = 2.95042 for steps 1..3 -> 20 * (1.80278 + 3 * 2.95042) = 213.08. The
  // positions "through the wall" on the goal neither lower the cost nor count as reached.
  EXPECT_NEAR(b.cost[2], 20.0 * (std::sqrt(3.25) + 3 * std::sqrt(2.95 * 2.95 + 0.0025)), 1e-3);
  EXPECT_EQ(b.reached[2], 0);

  b.cost.setZero();
  TerminalTerm{w}.Score(ctx, b, 0, 3);
  EXPECT_FLOAT_EQ(b.cost[0], 0.0f);                      // reached
  EXPECT_NEAR(b.cost[1], 200.0 * std::sqrt(2.5), 1e-3);  // neither: 200 * 1.58114 = 316.23
  EXPECT_FLOAT_EQ(b.cost[2], 0.0f);                      // collided
}

TEST(CostTermsTest, BlendedGoalDistanceByHandAndItsMinimumIsG2) {
  CostSettings w;
  w.level1_goal_share = 0.3;
  const GoalGeometry g = MakeGoalGeometry({{0.0, 0.0}, Eigen::Vector2d(4.0, 0.0)}, w);
  EXPECT_NEAR(GoalDistance(g, 2.0f, 0.0f), 0.3 * 2 + 0.7 * 2, 1e-6);
  EXPECT_NEAR(GoalDistance(g, 4.0f, 0.0f), 0.3 * 4, 1e-6);  // at G2: beta |G1 - G2|
  EXPECT_NEAR(GoalDistance(g, 0.0f, 0.0f), 0.7 * 4, 1e-6);  // at G1: (1 - beta) |G1 - G2|
  EXPECT_NEAR(GoalDistance(g, 0.0f, 3.0f), 0.3 * 3 + 0.7 * 5, 1e-6);
  // Brute force over a 0.05 m lattice: the minimum is at G2 (the triangle-inequality argument).
  float best = 1e9f, bx = 0, by = 0;
  for (float x = -3.0f; x <= 7.0f; x += 0.05f) {
    for (float y = -4.0f; y <= 4.0f; y += 0.05f) {
      const float d = GoalDistance(g, x, y);
      if (d < best) best = d, bx = x, by = y;
    }
  }
  EXPECT_NEAR(bx, 4.0f, 0.051f);
  EXPECT_NEAR(by, 0.0f, 0.051f);
  // Without G2 the distance is |p - G1|.
  const GoalGeometry g1 = MakeGoalGeometry({{1.0, 1.0}, std::nullopt}, w);
  EXPECT_NEAR(GoalDistance(g1, 4.0f, 5.0f), 5.0, 1e-6);
}

TEST(CostTermsTest, GoalTermReachesTheFinalGoalG2) {
  // With G2 present, "reached" refers to G2: a row parked on G1 has not reached.
  const Costmap map = TestMap();
  const CostSettings w;
  const CostContext ctx = Context(map, MakeGoalGeometry({{1.0, 0.0}, Eigen::Vector2d(1.0, 1.0)}, w));
  Eigen::ArrayXXf x = Eigen::ArrayXXf::Constant(2, 3, 1.0f), y(2, 3);
  y.row(0).setConstant(0.0f);
  y.row(1).setConstant(1.0f);
  Rollouts b = FromStates(x, y);  // first_collision = N = 3: no collision
  GoalTerm{w}.Score(ctx, b, 0, 2);
  EXPECT_EQ(b.reached[0], 0);
  EXPECT_EQ(b.reached[1], 1);
  // Row 0 on G1: D = 0.7 * 1 per step; row 1 on G2: D = 0.3 * 1. Three steps at 20 per metre.
  EXPECT_NEAR(b.cost[0], 3 * 20 * 0.7, 1e-4);
  EXPECT_NEAR(b.cost[1], 3 * 20 * 0.3, 1e-4);
}

TEST(CostTermsTest, ACollisionBetweenTwoStatesCounts) {
  // Row 0 jumps over the occupied cell (-1.95, 0.05): (-1.95, -0.65) then (-1.95, 0.75), both 0.7 m from it
  // (inflation band), but the midpoint (-1.95, 0.05) is the occupied cell itself: a collision at step 1.
  // Row 1 makes the same 1.4 m jump 1 m further right, clear of the wall: no collision.
  const Costmap map = TestMap();
  Eigen::ArrayXXf x(2, 2), y(2, 2);
  x.row(0) << -1.95f, -1.95f;
  y.row(0) << -0.65f, 0.75f;
  x.row(1) << -0.95f, -0.95f;
  y.row(1) << -0.65f, 0.75f;
  Rollouts b = FromStates(x, y);
  ObstacleTerm{}.Score(Context(map), b, 0, 2);
  EXPECT_EQ(b.first_collision[0], 1);
  EXPECT_EQ(b.first_collision[1], 2);
  EXPECT_NEAR(b.cost[0], 50 * 0.1 * 0.9 * std::exp(-5.0 * 0.35) + 1e7 / 2,
              2.0);                  // band at step 0, then the wall
  EXPECT_FLOAT_EQ(b.cost[1], 0.0f);  // 1 m and more from the wall: beyond the band (0.35 + 0.6 m)
}

// Arrival (cost_terms.h): goal G1 = (-1.25, 0.05), 0.7 m right of the occupied cell (-1.95, 0.05).
// Row 0 drives onto the goal at step 1 and on into the wall at step 2; row 1 passes through the goal and
// leaves it again; row 2 stays 0.6 m short of it.
struct ArrivalBatch {
  Eigen::ArrayXXf x{3, 4}, y = Eigen::ArrayXXf::Constant(3, 4, 0.05f);
  ArrivalBatch() {
    x.row(0) << -0.65f, -1.25f, -1.95f, -1.95f;
    x.row(1) << -0.65f, -1.25f, -0.65f, -0.05f;
    x.row(2) << -0.65f, -0.65f, -0.65f, -0.65f;
  }
};

TEST(CostTermsTest, ArrivalIsTheFirstStepWithinTheTolerance) {
  const Costmap map = TestMap();
  const ArrivalBatch states;
  const GoalGeometry g = MakeGoalGeometry({{-1.25, 0.05}, std::nullopt, true}, GoalSettings{});
  EXPECT_TRUE(g.final_goal);
  Rollouts b = FromStates(states.x, states.y);
  FindArrival(GoalSettings{}, Context(map, g), b, 0, 3);
  EXPECT_EQ(b.arrival[0], 1);
  EXPECT_EQ(b.arrival[1], 1);
  EXPECT_EQ(b.arrival[2], 4);  // never within 0.3 m: N
  // Without a final goal nobody arrives.
  GoalGeometry on_the_way = g;
  on_the_way.final_goal = false;
  FindArrival(GoalSettings{}, Context(map, on_the_way), b, 0, 3);
  EXPECT_EQ(b.arrival[0], 4);
  EXPECT_EQ(b.arrival[1], 4);
}

TEST(CostTermsTest, AfterArrivalNothingIsCharged) {
  const Costmap map = TestMap();
  const ArrivalBatch states;
  const CostSettings w;  // obstacle 50 and goal 200 at dt 0.1: 5 per unit cost, 20 per metre, per step
  const CostContext ctx = Context(map, MakeGoalGeometry({{-1.25, 0.05}, std::nullopt, true}, w));
  CostContext no_arrival = ctx;  // the same goal as a point on the way
  no_arrival.goals.final_goal = false;
  Rollouts b = FromStates(states.x, states.y);

  // Without arrival row 0 hits the wall at step 2; with it, it stopped at the goal at step 1. Its only
  // obstacle cost is the goal cell's band cost, 0.7 m from the wall: 0.9 exp(-5 (0.7 - 0.35)).
  ObstacleTerm{w}.Score(no_arrival, b, 0, 3);
  EXPECT_EQ(b.first_collision[0], 2);
  b.cost.setZero();
  FindArrival(w, ctx, b, 0, 3);
  ObstacleTerm{w}.Score(ctx, b, 0, 3);
  EXPECT_EQ(b.first_collision[0], 4);
  const double band_at_goal = 0.9 * std::exp(-5.0 * 0.35);
  EXPECT_NEAR(b.cost[0], 5.0 * band_at_goal, 1e-4);  // step 0 at 1.3 m costs 0
  EXPECT_NEAR(b.cost[1], 5.0 * band_at_goal, 1e-4);  // step 2 back at 1.3 m is after arrival

  // Goal term: D = 0.6, 0 and then nothing for rows 0 and 1; row 2 pays 0.6 m for all four steps.
  b.cost.setZero();
  GoalTerm{w}.Score(ctx, b, 0, 3);
  EXPECT_NEAR(b.cost[0], 20.0 * 0.6, 1e-4);
  EXPECT_NEAR(b.cost[1], 20.0 * 0.6, 1e-4);
  EXPECT_NEAR(b.cost[2], 20.0 * 4 * 0.6, 1e-4);
  EXPECT_EQ(b.reached[0], 1);
  EXPECT_EQ(b.reached[1], 1);
  EXPECT_EQ(b.reached[2], 0);
  // Without arrival (and without collisions) row 1 pays for leaving the goal again: 20 (0.6 + 0 + 0.6 + 1.2).
  b.first_collision.setConstant(4);
  b.cost.setZero();
  GoalTerm{w}.Score(no_arrival, b, 0, 3);
  EXPECT_NEAR(b.cost[1], 20.0 * 2.4, 1e-4);
}

TEST(CostTermsTest, ControlTermByHand) {
  // Previous command (1, 0); v = 1, 2, 2, 0 -> dv^2 = 0, 1, 0, 4 = 5; omega = 0, .5, .5, .5 ->
  // dw^2 = 0, .25, 0, 0 = .25. Weights 0.5 each: 0.5 * 5 + 0.5 * 0.25 = 2.625.
  Rollouts b(MotionModel{}, 0.1, 1, 4);
  b.v << 1.0f, 2.0f, 2.0f, 0.0f;
  b.steer << 0.0f, 0.5f, 0.5f, 0.5f;
  b.previous = {1.0, 0.0};
  b.cost.setConstant(1.0f);
  ControlTerm{}.Score(CostContext{}, b, 0, 1);  // reads no map
  EXPECT_NEAR(b.cost[0], 1.0 + 2.625, 1e-6);    // adds to what is there
}

TEST(CostTermsTest, BrakingTermByHand) {
  // 240 x 240 at 0.1 m, known free for x < 2 m, unknown beyond. Decel 3 m/s^2, margin 0.3 m, weight 1000,
  // dt 0.1: a state at speed v charges 1000 * 0.1 * v^2 when its stopping point, v^2 / 6 + 0.3 m ahead, is
  // at x >= 2.
  OccupancyGrid g = OccupancyGrid::Filled(240, 240, 0.1f, kFree);
  for (int r = 0; r < 240; ++r) {
    for (int c = 140; c < 240; ++c) g.Set(r, c, kUnknown);  // col 140 starts at x = 2.0
  }
  const Costmap map = *Costmap::FromGrids(g, nullptr, LidarCostmap());
  MotionModel m;
  m.v_max_mps = 3.0;
  m.decel_max_mps2 = 3.0;
  const BrakingTerm braking{CostSettings{}};
  ASSERT_EQ(braking.settings.braking_weight, 1000.0);
  ASSERT_EQ(braking.settings.braking_margin_m, 0.3);
  // Rows, one step each, heading +x, no turn:
  //   0: x = 0,   v = 3: stop at 1.5 + 0.3 = 1.8 < 2, known: 0.
  //   1: x = 0.5, v = 3: stop at 2.3, unknown: 1000 * 0.1 * 9 = 900.
  //   2: x = 1.5, v = 1: stop at 1.5 + 1/6 + 0.3 = 1.967 < 2: 0.
  //   3: x = 2.5, v = 3: the state itself is unknown: 0 (it pays the unknown cost instead).
  //   4: x = 0.5, v = 3, heading +y: stop at (0.5, 1.8), known: 0.
  //   5: x = 0.5, v = -3 heading -x (reversing towards +x): stop at 2.3, unknown: 900.
  Rollouts b(m, 0.1, 6, 1);
  ASSERT_EQ(b.omega.size(), 6);  // a deceleration limit is a rate limit: the yaw rate has its own array
  b.x << 0.0f, 0.5f, 1.5f, 2.5f, 0.5f, 0.5f;
  b.theta << 0.0f, 0.0f, 0.0f, 0.0f, static_cast<float>(M_PI / 2), static_cast<float>(M_PI);
  b.v << 3.0f, 3.0f, 1.0f, 3.0f, 3.0f, -3.0f;
  const CostContext ctx = Context(map);
  braking.Score(ctx, b, 0, 6);
  EXPECT_FLOAT_EQ(b.cost[0], 0.0f);
  EXPECT_NEAR(b.cost[1], 900.0f, 1e-2);
  EXPECT_FLOAT_EQ(b.cost[2], 0.0f);
  EXPECT_FLOAT_EQ(b.cost[3], 0.0f);
  EXPECT_FLOAT_EQ(b.cost[4], 0.0f);
  EXPECT_NEAR(b.cost[5], 900.0f, 1e-2);
  // A collided state is not charged; unlimited deceleration charges nothing at all.
  b.first_collision[1] = 0;
  b.cost.setZero();
  braking.Score(ctx, b, 0, 6);
  EXPECT_FLOAT_EQ(b.cost[1], 0.0f);
  b.model.decel_max_mps2 = 0.0;
  b.cost.setZero();
  b.first_collision[1] = 1;
  braking.Score(ctx, b, 0, 6);
  EXPECT_FLOAT_EQ(b.cost.abs().sum(), 0.0f);
  // Turning: row 1 on an arc of curvature 1 / 2 m (omega = 1.5 at 3 m/s) bends its 1.8 m chord by half
  // of 0.9 rad: the point is (0.5 + 1.8 cos 0.45, 1.8 sin 0.45) = (2.11, 0.78), still unknown; with
  // curvature 1 / 1 m (omega 3) the chord turns 0.9 rad: (0.5 + 1.8 cos 0.9, ...) = (1.62, 1.41), known.
  b.model.decel_max_mps2 = 3.0;
  b.omega(1, 0) = 1.5f;
  b.cost.setZero();
  braking.Score(ctx, b, 0, 6);
  EXPECT_NEAR(b.cost[1], 900.0f, 1e-2);
  b.omega(1, 0) = 3.0f;
  b.cost.setZero();
  braking.Score(ctx, b, 0, 6);
  EXPECT_FLOAT_EQ(b.cost[1], 0.0f);
}

TEST(CostTermsTest, TermsTouchOnlyTheirRows) {
  const Costmap map = TestMap();
  const Batch states;
  Rollouts b = FromStates(states.x, states.y);
  b.cost.setConstant(-1.0f);
  b.first_collision.setConstant(-7);
  b.reached.setConstant(-7);
  b.arrival.setConstant(-7);
  const CostContext ctx = Context(map, MakeGoalGeometry({{1.0, 0.0}, std::nullopt, true}, GoalSettings{}));
  CostPipeline{}.Score(ctx, b, 1, 2);
  for (int k : {0, 2}) {
    EXPECT_EQ(b.cost[k], -1.0f);
    EXPECT_EQ(b.first_collision[k], -7);
    EXPECT_EQ(b.reached[k], -7);
    EXPECT_EQ(b.arrival[k], -7);
  }
  EXPECT_EQ(b.first_collision[1], 4);
  EXPECT_EQ(b.arrival[1], 4);
  EXPECT_EQ(b.reached[1], 0);
}

// The contract end to end, on a batch small enough to add up by hand: 2 rollouts x 3 steps at dt 0.1.
//
// Map: 10 x 10 cells of 0.1 m, x, y in [-0.5, 0.5), cell (r, c) centred at (-0.45 + 0.1 c, -0.45 + 0.1 r).
// Robot radius 0.05 m, no lethal margin and no inflation band, so the costs are: 2 on the occupied cell
// (3, 8) centred at (0.35, -0.15) (lethal, graded 1 + (0.05 - 0) / 0.05), 0.2 on the unknown columns
// c = 0, 1 (x < -0.3), 0 on every other cell, and 0.4 outside the map.
// Model: differential drive with decel_max 1 m/s^2 (so the braking term runs): stopping distance v^2 / 2
// plus the 0.3 m margin, 0.8 m at 1 m/s. Previous command (1 m/s, 0 rad/s). G1 = (-0.45, -0.15), no G2,
// not a final goal, goal tolerance 0.05 m. Otherwise default settings: obstacle 50 -> 5 per unit cost per
// step, goal 200 -> 20 per metre per step, terminal 200 per metre, collision 1e7 -> 1e7 / 3 per step from
// the collision on, braking 1000 -> 100 per (m/s)^2 per step, control 0.5 per unit^2.
//
// Row 0 drives left (theta = pi) along y = -0.15 into the unknown columns: x = -0.05, -0.15, -0.35;
// v = 1, 1, 1; steer (yaw rate) 0, 0, 0.4.
//   obstacle  0 + 0 + 5 * 0.2 (unknown cell)                                              = 1
//   goal      D = 0.4, 0.3, 0.1 -> 20 * 0.8                                               = 16
//   terminal  no collision, and 0.1 m > 0.05 m from G1 at best: 200 * 0.1                 = 20
//   braking   steps 0, 1 stand on known cells with their stopping points 0.8 m to the left
//             outside the map: 100 each; step 2 stands on an unknown cell: 0              = 200
//   control   dv = 0, 0, 0; dsteer^2 = 0, 0, 0.16 -> 0.5 * 0.16                           = 0.08
// Row 1 drives right (theta = 0) along y = -0.15 onto the occupied cell at step 1: x = 0.15, 0.35, 0.45;
// v = 1, 1, 0.5; steer 0.
//   obstacle  0 + 1e7 / 3 + 1e7 / 3 (it keeps paying after the collision)                 = 6666666.67
//   goal      D = 0.6, then frozen at the collision point: 0.8, 0.8 -> 20 * 2.2           = 44
//   terminal  collided                                                                    = 0
//   braking   step 0: known, stopping point (0.95, -0.15) outside: 100; then collided     = 100
//   control   dv^2 = 0, 0, 0.25 -> 0.5 * 0.25                                             = 0.125
// Totals: row 0 1 + 16 + 20 + 200 + 0.08 = 237.08; row 1 6666666.67 + 44 + 100 + 0.125 = 6666810.79.
struct HandBatch {
  Costmap map;
  CostSettings settings;
  Rollouts batch;
  CostContext ctx;
  HandBatch() {
    OccupancyGrid g = OccupancyGrid::Filled(10, 10, 0.1f, kFree);
    g.Set(3, 8, kOccupied);
    for (int r = 0; r < 10; ++r) {
      g.Set(r, 0, kUnknown);
      g.Set(r, 1, kUnknown);
    }
    CostmapConfig mc;
    mc.robot_radius_m = 0.05;
    mc.lethal_margin_cells = 0.0;
    mc.inflation_m = 0.0;
    mc.outside_cost = 0.4;
    map = *Costmap::FromGrids(g, nullptr, mc);
    settings.goal_tolerance_m = 0.05;
    MotionModel m;
    m.decel_max_mps2 = 1.0;
    batch = Rollouts(m, 0.1, 2, 3);
    batch.previous = {1.0, 0.0};
    batch.x << -0.05f, -0.15f, -0.35f, 0.15f, 0.35f, 0.45f;
    batch.y.setConstant(-0.15f);
    batch.theta.row(0).setConstant(static_cast<float>(M_PI));
    batch.v << 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 0.5f;
    batch.steer << 0.0f, 0.0f, 0.4f, 0.0f, 0.0f, 0.0f;
    batch.omega = batch.steer;  // no yaw-rate limit: the step-average yaw rate is the command
    ctx.map = &map;
    ctx.goals = MakeGoalGeometry({{-0.45, -0.15}, std::nullopt}, settings);
  }
};

TEST(CostTermsTest, EveryTermOfASmallBatchByHand) {
  HandBatch h;
  ASSERT_FLOAT_EQ(h.map.CostAt(0.35f, -0.15f), 2.0f);
  ASSERT_FLOAT_EQ(h.map.CostAt(0.25f, -0.15f), 0.0f);
  ASSERT_FLOAT_EQ(h.map.CostAt(-0.35f, -0.15f), 0.2f);
  Rollouts& b = h.batch;
  const CostPipeline terms(h.settings);

  FindArrival(terms.goal.settings, h.ctx, b, 0, 2);
  EXPECT_EQ(b.arrival[0], 3);
  EXPECT_EQ(b.arrival[1], 3);

  terms.obstacle.Score(h.ctx, b, 0, 2);
  EXPECT_EQ(b.first_collision[0], 3);
  EXPECT_EQ(b.first_collision[1], 1);
  EXPECT_NEAR(b.cost[0], 1.0, 1e-5);
  EXPECT_NEAR(b.cost[1], 2e7 / 3, 1.0);

  b.cost.setZero();
  terms.goal.Score(h.ctx, b, 0, 2);
  EXPECT_NEAR(b.cost[0], 16.0, 1e-4);
  EXPECT_NEAR(b.cost[1], 44.0, 1e-4);
  EXPECT_EQ(b.reached[0], 0);
  EXPECT_EQ(b.reached[1], 0);

  b.cost.setZero();
  terms.terminal.Score(h.ctx, b, 0, 2);
  EXPECT_NEAR(b.cost[0], 20.0, 1e-4);
  EXPECT_FLOAT_EQ(b.cost[1], 0.0f);

  b.cost.setZero();
  terms.braking.Score(h.ctx, b, 0, 2);
  EXPECT_NEAR(b.cost[0], 200.0, 1e-3);
  EXPECT_NEAR(b.cost[1], 100.0, 1e-3);

  b.cost.setZero();
  terms.control.Score(h.ctx, b, 0, 2);
  EXPECT_NEAR(b.cost[0], 0.08, 1e-6);
  EXPECT_NEAR(b.cost[1], 0.125, 1e-6);

  // The pipeline zeroes the rows first and adds the same terms in the same order.
  b.cost.setConstant(123.0f);
  terms.Score(h.ctx, b, 0, 2);
  EXPECT_NEAR(b.cost[0], 237.08, 1e-3);
  EXPECT_NEAR(b.cost[1], 2e7 / 3 + 144.125, 1.0);
}

TEST(CostTermsTest, GeodesicGoalAndTerminalTermsChargeTheField) {
  // The same batch with the geodesic distance: the goal and terminal terms are the same code with
  // D(p) = field.Distance(p), frozen at the collision point as before.
  HandBatch h;
  GoalField field(GoalFieldConfig{}, 10, 10);
  field.Compute(h.map, h.ctx.goals);
  h.ctx.field = &field;
  Rollouts& b = h.batch;
  const CostPipeline terms(h.settings);
  terms.obstacle.Score(h.ctx, b, 0, 2);
  b.cost.setZero();
  terms.goal.Score(h.ctx, b, 0, 2);
  const auto d = [&](float x) { return field.Distance(x, -0.15f); };
  EXPECT_FLOAT_EQ(b.cost[0], 20.0f * d(-0.05f) + 20.0f * d(-0.15f) + 20.0f * d(-0.35f));
  EXPECT_FLOAT_EQ(b.cost[1], 20.0f * d(0.15f) + 20.0f * d(0.35f) + 20.0f * d(0.35f));
  EXPECT_GT(d(-0.05f), d(-0.15f));  // and it falls towards G1
  EXPECT_GT(d(-0.15f), d(-0.35f));
  b.cost.setZero();
  terms.terminal.Score(h.ctx, b, 0, 2);
  EXPECT_FLOAT_EQ(b.cost[0], 200.0f * d(-0.35f));
  EXPECT_FLOAT_EQ(b.cost[1], 0.0f);
}

TEST(CostTermsTest, ValidateNamesTheField) {
  CostWeights w;              // the aggregate's old name
  w.level1_goal_share = 0.5;  // the blend's minimum would no longer be unique
  EXPECT_NE(w.Validate("planner.cost").message().find("planner.cost.level1_goal_share"), std::string::npos);
  w = CostWeights{};
  w.goal_weight = std::nan("");
  EXPECT_NE(w.Validate().message().find("goal_weight"), std::string::npos);
  // Each term's settings validate on their own, under the same names.
  GoalSettings goal;
  goal.goal_weight = -1.0;
  EXPECT_EQ(goal.Validate("planner.cost").message(), "planner.cost.goal_weight = -1 must be >= 0");
  ObstacleSettings obstacle;
  obstacle.collision_horizon_steps = -2;
  EXPECT_EQ(obstacle.Validate().message(), "cost.collision_horizon_steps = -2 must be in 0..100000");
  obstacle.collision_horizon_steps = 0;
  obstacle.avoidable_after_steps = -1;
  EXPECT_EQ(obstacle.Validate().message(), "cost.avoidable_after_steps = -1 must be in 0..100000");
  TerminalSettings terminal;
  terminal.terminal_weight = -3.0;
  EXPECT_EQ(terminal.Validate().message(), "cost.terminal_weight = -3 must be >= 0");
  ControlSettings control;
  control.control_weight_omega = -0.5;
  EXPECT_EQ(control.Validate().message(), "cost.control_weight_omega = -0.5 must be >= 0");
  BrakingSettings braking;
  braking.braking_margin_m = 11.0;
  EXPECT_EQ(braking.Validate().message(), "cost.braking_margin_m = 11 must be in [0, 10]");
  // The aggregate reports a bad part under the part's own field name.
  w = CostWeights{};
  w.braking() = braking;
  EXPECT_EQ(w.Validate("planner.cost").message(), "planner.cost.braking_margin_m = 11 must be in [0, 10]");
}

}  // namespace
}  // namespace pace::planner
