// Recovery rollouts, the safe fallback and graded lethal cells (pace/planner/log_mppi.h, costmap.h).
//
// The scenes are one straight wall in a 240 x 240 grid at 0.1 m (x = (col - 120 + 0.5) * 0.1 at a cell
// centre), with the LiDAR costmap: lethal distance 0.3 + 0.05 = 0.35 m from an occupied cell's centre.
#include <gtest/gtest.h>

#include <cmath>

#include "pace/planner/costmap.h"
#include "pace/planner/log_mppi.h"
#include "pace/planner/motion_model.h"

namespace pace::planner {
namespace {

// Occupied column `col` (every row): a wall across the whole grid at x = (col - 119.5) * 0.1.
Costmap WallColumn(int col) {
  OccupancyGrid g = OccupancyGrid::Filled(240, 240, 0.1f, kFree);
  for (int r = 0; r < 240; ++r) g.Set(r, col, kOccupied);
  return *Costmap::FromGrids(g, nullptr, LidarCostmap());
}

PlannerConfig Config(bool recovery, bool fallback, uint64_t seed = 7) {
  PlannerConfig cfg;
  cfg.seed = seed;
  cfg.model.v_max_mps = 3.0;
  cfg.recovery_rollouts = recovery;
  cfg.safe_fallback = fallback;
  return cfg;
}

float CostAtPose(const Costmap& map, const Pose2D& p) {
  return map.CostAt(static_cast<float>(p.x), static_cast<float>(p.y));
}

// Wall at x = 1.25 m (col 132); lethal from the cell [0.9, 1.0) on (centre 0.95, d = 0.3). The robot is
// at the origin heading +x at 3 m/s, G1 = (0, 3) on its left. Noise round U = (3, 0) (the cold start
// holds the command) has an omega std of 0.1 rad/s: no sample turns 90 degrees within the 0.9 m it has,
// and none stops within it (that needs a mean speed under 0.09 m/s for 10 s), so every sample hits.
TEST(RecoveryTest, AtSpeedBeforeAWallOnlyTheRecoveryRowsAreFree) {
  const Costmap map = WallColumn(132);
  const Subgoals goals{{0.0, 3.0}, std::nullopt};
  const PlannerState start{{0.0, 0.0, 0.0}, {3.0, 0.0}};

  auto plain = LogMppiPlanner::Create(Config(false, false));
  ASSERT_TRUE(plain.ok());
  PlanResult r;
  ASSERT_TRUE((*plain)->Plan(start, map, goals, &r).ok());
  EXPECT_EQ(r.collision_free_rollouts, 0);
  EXPECT_GT(r.trajectory_collision_step, 0);  // the command drives into the wall

  auto safe = LogMppiPlanner::Create(Config(true, true));
  ASSERT_TRUE(safe.ok());
  ASSERT_TRUE((*safe)->Plan(start, map, goals, &r).ok());
  // The stop row stands at the origin (cost 0) and the turn rows of 8 steps or more (1.6 rad and up)
  // turn away before they drive: at least those are free.
  EXPECT_GE(r.collision_free_rollouts, 1);
  EXPECT_LE(r.collision_free_rollouts, kRecoveryRows);
  EXPECT_EQ(r.trajectory_collision_step, -1);
}

// Closed loop on the same scene: the robot stops, turns and drives to G1 without ever standing on a
// lethal cell. (Without the recovery rows plain MPPI also brakes in time here, over several calls, from
// the least bad of its colliding samples; the single call above shows what it commands first.)
TEST(RecoveryTest, ClosedLoopStopsTurnsAndReachesTheGoal) {
  const Costmap map = WallColumn(132);
  const Subgoals goals{{0.0, 3.0}, std::nullopt, true};
  auto p = LogMppiPlanner::Create(Config(true, true));
  ASSERT_TRUE(p.ok());
  PlannerState s{{0.0, 0.0, 0.0}, {3.0, 0.0}};
  PlanResult r;
  bool reached = false;
  for (int step = 0; step < 80 && !reached; ++step) {
    ASSERT_TRUE((*p)->Plan(s, map, goals, &r).ok());
    s.velocity = r.command;
    s.pose = StepUnicycle(s.pose, r.command, 0.1);
    ASSERT_LT(CostAtPose(map, s.pose), kLethalCost) << "step " << step;
    reached = std::hypot(s.pose.x - 0.0, s.pose.y - 3.0) <= 0.5;
  }
  EXPECT_TRUE(reached) << "ended at " << s.pose.x << ", " << s.pose.y;
}

// With uniform weights (lambda = 1e9) the update is the mean of all rollouts: the colliding noise rows
// outnumber the recovery rows 1006 to 17, so the mean still drives into the wall. The fallback replaces
// it with the cheapest free rollout, which is one of the recovery rows.
TEST(RecoveryTest, FallbackReplacesACollidingAverageWithTheCheapestFreeRollout) {
  const Costmap map = WallColumn(132);
  const Subgoals goals{{0.0, 3.0}, std::nullopt};
  const PlannerState start{{0.0, 0.0, 0.0}, {3.0, 0.0}};
  for (bool fallback : {false, true}) {
    PlannerConfig cfg = Config(true, fallback);
    cfg.lambda = 1e9;
    auto p = LogMppiPlanner::Create(cfg);
    ASSERT_TRUE(p.ok());
    PlanResult r;
    ASSERT_TRUE((*p)->Plan(start, map, goals, &r).ok());
    ASSERT_GE(r.collision_free_rollouts, 1);
    if (!fallback) {
      EXPECT_GT(r.trajectory_collision_step, 0);
      EXPECT_EQ(r.fallback_rollout, -1);
      continue;
    }
    EXPECT_EQ(r.trajectory_collision_step, -1);
    ASSERT_GE(r.fallback_rollout, 1);
    EXPECT_LE(r.fallback_rollout, kRecoveryRows);
    // It is the cheapest rollout: free rollouts cost far less than any collision (>= 1e5).
    const Eigen::ArrayXf& costs = (*p)->last_costs();
    EXPECT_FLOAT_EQ(costs[r.fallback_rollout], costs.minCoeff());
    // A recovery row starts by standing still (turn in place or stop).
    EXPECT_EQ(r.command.v, 0.0);
  }
}

// The fallback's decision on its own (recovery.h): U collides at trajectory step c, which is rollout
// column c - 1. Rollouts: 0 collides at column 2, 1 never (N = 5), 2 never but cheaper, 3 at column 4.
TEST(RecoveryTest, SafeFallbackPicksTheCheapestFreeRolloutOnlyForAnEarlyCollision) {
  Eigen::ArrayXi first_collision(4);
  first_collision << 2, 5, 5, 4;
  Eigen::ArrayXf costs(4);
  costs << 1.0f, 7.0f, 3.0f, 0.5f;
  EXPECT_EQ(LatestCollisionRollout(first_collision, costs, 4), 2);
  EXPECT_EQ(SafeFallbackRollout(3, 10, first_collision, costs, 4), 2);    // within 1 s: replace U
  EXPECT_EQ(SafeFallbackRollout(-1, 10, first_collision, costs, 4), -1);  // U is free
  EXPECT_EQ(SafeFallbackRollout(11, 10, first_collision, costs, 4), -1);  // beyond fallback_steps
  // Every rollout collides: the latest one (column 4), only when that is later than U's column.
  first_collision << 2, 3, 4, 4;
  EXPECT_EQ(SafeFallbackRollout(3, 10, first_collision, costs, 4), 3);   // U at column 2; 3 hits at 4
  EXPECT_EQ(SafeFallbackRollout(5, 10, first_collision, costs, 4), -1);  // U at column 4: none later
  EXPECT_EQ(SafeFallbackRollout(3, 10, first_collision, costs, 0), -1);  // no rollouts
}

// Start inside the lethal disc: wall at x = 0.35 (col 123), robot at the cell centre (0.05, 0.05),
// d = 0.3 < 0.35, cost 1 + 0.05 / 0.35 = 1.143. Turning in place and backing away (-x) are no collisions;
// anything else inside the disc is. G1 = (0.05, 3.05) along the wall: the robot must back off, then go.
TEST(RecoveryTest, OnALethalCellTheRobotBacksAwayAndGoes) {
  const Costmap map = WallColumn(123);
  const Pose2D pose{0.05, 0.05, M_PI / 2};
  ASSERT_NEAR(CostAtPose(map, pose), 1.0 + 0.05 / 0.35, 1e-5);
  auto p = LogMppiPlanner::Create(Config(true, true));
  ASSERT_TRUE(p.ok());
  const Subgoals goals{{0.05, 3.05}, std::nullopt, true};
  PlannerState s{pose, {0.0, 0.0}};
  PlanResult r;
  ASSERT_TRUE((*p)->Plan(s, map, goals, &r).ok());
  EXPECT_GT(r.collision_free_rollouts, 0);  // before graded cells: 0, every row started on a lethal cell
  EXPECT_EQ(r.trajectory_collision_step, -1);
  const float start_cost = CostAtPose(map, pose);
  bool reached = false;
  for (int step = 0; step < 60 && !reached; ++step) {
    if (step > 0) {
      ASSERT_TRUE((*p)->Plan(s, map, goals, &r).ok());
    }
    s.velocity = r.command;
    s.pose = StepUnicycle(s.pose, r.command, 0.1);
    EXPECT_LE(CostAtPose(map, s.pose), start_cost + 1e-4f) << "step " << step;
    reached = std::hypot(s.pose.x - 0.05, s.pose.y - 3.05) <= 0.5;
  }
  EXPECT_TRUE(reached) << "ended at " << s.pose.x << ", " << s.pose.y;
}

// Stall recovery (PlannerConfig::stall_*): the counting rule, by hand. The state passed in is never
// advanced, so the robot "stays" slow for as many calls as the test makes.
PlannerConfig StallConfig() {
  PlannerConfig cfg = Config(true, true);
  cfg.num_rollouts = 256;
  cfg.stall_free_rollouts = 0;  // speed rule only
  return cfg;
}

Costmap Open() {
  return *Costmap::FromGrids(OccupancyGrid::Filled(240, 240, 0.1f, kFree), nullptr, LidarCostmap());
}

// stall_after_steps = 20: calls 1..19 at v = 0 count up, call 20 turns recovery on for stall_hold_steps =
// 30 calls (20..49) even once the robot moves again from call 21; call 50 is back to normal.
TEST(StallRecoveryTest, TwentySlowCallsTurnItOnForThirtyCalls) {
  const Costmap map = Open();
  const Subgoals goals{{8.0, 0.0}, std::nullopt};
  auto p = LogMppiPlanner::Create(StallConfig());
  ASSERT_TRUE(p.ok());
  PlanResult r;
  for (int call = 1; call <= 55; ++call) {
    const double v = call <= 20 ? 0.0 : 1.0;
    ASSERT_TRUE((*p)->Plan({{0.0, 0.0, 0.0}, {v, 0.0}}, map, goals, &r).ok());
    EXPECT_EQ(r.stall_recovery, call >= 20 && call <= 49) << "call " << call;
  }
  (*p)->Reset();  // forgets the count
  for (int call = 1; call <= 19; ++call) {
    ASSERT_TRUE((*p)->Plan({{0.0, 0.0, 0.0}, {0.0, 0.0}}, map, goals, &r).ok());
    EXPECT_FALSE(r.stall_recovery) << "after Reset, call " << call;
  }
}

// Standing within 2 goal tolerances (0.6 m with the default 0.3) of a final goal is parking, not a stall;
// 0.7 m away it is a stall again.
TEST(StallRecoveryTest, ParkedAtTheFinalGoalIsNoStall) {
  const Costmap map = Open();
  const Subgoals goals{{0.5, 0.0}, std::nullopt, true};
  auto p = LogMppiPlanner::Create(StallConfig());
  ASSERT_TRUE(p.ok());
  PlanResult r;
  for (int call = 1; call <= 40; ++call) {
    ASSERT_TRUE((*p)->Plan({{0.0, 0.0, 0.0}, {0.0, 0.0}}, map, goals, &r).ok());
    EXPECT_FALSE(r.stall_recovery) << "call " << call;
  }
  const Subgoals farther{{0.7, 0.0}, std::nullopt, true};
  for (int call = 1; call <= 20; ++call) {
    ASSERT_TRUE((*p)->Plan({{0.0, 0.0, 0.0}, {0.0, 0.0}}, map, farther, &r).ok());
    EXPECT_EQ(r.stall_recovery, call == 20) << "0.7 m away, call " << call;
  }
}

// Walls 0.6 m from the origin on all four sides: a 1.2 m box.
Costmap HemmedIn() {
  OccupancyGrid g = OccupancyGrid::Filled(240, 240, 0.1f, kFree);
  for (int i = 114; i <= 126; ++i) {
    g.Set(114, i, kOccupied);
    g.Set(126, i, kOccupied);
    g.Set(i, 114, kOccupied);
    g.Set(i, 126, kOccupied);
  }
  return *Costmap::FromGrids(g, nullptr, LidarCostmap());
}

// Hemmed in: walls 0.6 m from the robot on all four sides (a 1.2 m box whose lethal zone leaves a 0.5 m
// square). Every rollout that moves more than about 0.25 m hits; only the stop row, the turn-in-place
// rows and samples that barely move are free, far fewer than 100 of 256. So with stall_free_rollouts =
// 100 the second call is in recovery although the robot reports 1 m/s (no speed stall).
TEST(StallRecoveryTest, FewFreeRolloutsTurnItOn) {
  const Costmap map = HemmedIn();
  PlannerConfig cfg = StallConfig();
  cfg.stall_free_rollouts = 100;
  auto p = LogMppiPlanner::Create(cfg);
  ASSERT_TRUE(p.ok());
  const Subgoals goals{{5.0, 0.0}, std::nullopt};
  PlanResult r;
  ASSERT_TRUE((*p)->Plan({{0.0, 0.0, 0.0}, {1.0, 0.0}}, map, goals, &r).ok());
  EXPECT_FALSE(r.stall_recovery);  // nothing counted yet
  EXPECT_LT(r.collision_free_rollouts, 100);
  ASSERT_TRUE((*p)->Plan({{0.0, 0.0, 0.0}, {1.0, 0.0}}, map, goals, &r).ok());
  EXPECT_TRUE(r.stall_recovery);
}

// The same box, counting only the first step (stall_free_horizon_steps = 1): in one 0.1 s step a rollout
// moves at most v_max dt = 0.2 m (the model's 2 m/s), less than the 0.25 m from the centre to the lethal
// zone, so all 256 rollouts are free that far and the rule does not fire. Counted to step 30 (3 s) it
// fires, as over the whole horizon: nearly every rollout moves farther than 0.25 m in 3 s.
TEST(StallRecoveryTest, TheFreeRolloutCountHasItsOwnHorizon) {
  const Costmap map = HemmedIn();
  const Subgoals goals{{5.0, 0.0}, std::nullopt};
  for (const int horizon : {1, 30}) {
    PlannerConfig cfg = StallConfig();
    cfg.stall_free_rollouts = 100;
    cfg.stall_free_horizon_steps = horizon;
    auto p = LogMppiPlanner::Create(cfg);
    ASSERT_TRUE(p.ok());
    PlanResult r;
    ASSERT_TRUE((*p)->Plan({{0.0, 0.0, 0.0}, {1.0, 0.0}}, map, goals, &r).ok());
    ASSERT_TRUE((*p)->Plan({{0.0, 0.0, 0.0}, {1.0, 0.0}}, map, goals, &r).ok());
    EXPECT_EQ(r.stall_recovery, horizon == 30) << "free-rollout horizon " << horizon;
  }
  PlannerConfig bad;
  bad.stall_free_horizon_steps = bad.horizon_steps + 1;
  EXPECT_EQ(LogMppiPlanner::Create(bad).status().message(),
            "planner.stall_free_horizon_steps = 101 must be in 0..100");
}

// Stall recovery's pieces (recovery.h): parking at a final goal, and the horizon it switches to.
TEST(StallRecoveryTest, ParkingAndTheRecoveryHorizon) {
  GoalGeometry goals = MakeGoalGeometry({{3.0, 4.0}, std::nullopt, true}, GoalSettings{});
  EXPECT_TRUE(ParkedAtFinalGoal(goals, 0.0, 0.0, 5.0));  // 5 m away, radius 5
  EXPECT_FALSE(ParkedAtFinalGoal(goals, 0.0, 0.0, 4.9));
  goals.final_goal = false;  // a point on the way: never parked
  EXPECT_FALSE(ParkedAtFinalGoal(goals, 3.0, 4.0, 1.0));
  ObstacleSettings configured;  // collision_horizon_steps 0: the whole horizon
  configured.obstacle_weight = 7.0;
  ObstacleSettings stalled = StallRecoverySettings(configured, 30);
  EXPECT_EQ(stalled.collision_horizon_steps, 30);
  EXPECT_EQ(stalled.obstacle_weight, 7.0);  // nothing else changes
  configured.collision_horizon_steps = 50;  // a configured horizon longer than recovery's is cut
  EXPECT_EQ(StallRecoverySettings(configured, 30).collision_horizon_steps, 30);
  configured.collision_horizon_steps = 20;  // a shorter one is kept
  EXPECT_EQ(StallRecoverySettings(configured, 30).collision_horizon_steps, 20);
}

TEST(StallRecoveryTest, BadSettingsNameTheField) {
  const auto message = [](const PlannerConfig& c) { return LogMppiPlanner::Create(c).status().message(); };
  PlannerConfig cfg;
  cfg.stall_horizon_steps = 0;
  EXPECT_EQ(message(cfg), "planner.stall_horizon_steps = 0 must be in 1..100");
  cfg = PlannerConfig();
  cfg.stall_speed_mps = -1.0;
  EXPECT_NE(message(cfg).find("planner.stall_speed_mps"), std::string::npos);
  cfg = PlannerConfig();
  cfg.stall_free_rollouts = cfg.num_rollouts + 1;
  EXPECT_EQ(message(cfg), "planner.stall_free_rollouts = 1025 must be in 0..1024");
}

}  // namespace
}  // namespace pace::planner
