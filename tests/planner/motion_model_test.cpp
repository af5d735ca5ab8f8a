// Motion models (pace/planner/motion_model.h), presets (presets.h) and the plant (plant.h): hand-derived
// steps and clamps, and the batch functions against the scalar ones row by row.
#include "pace/planner/motion_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "pace/planner/log_mppi.h"
#include "pace/planner/plant.h"
#include "pace/planner/presets.h"

namespace pace::planner {
namespace {

TEST(MotionModelTest, UnicycleStepFollowsTheArcByHand) {
  // From (1, 2, pi/2) with v = 2, omega = 0.5, dt = 0.1 the robot drives 0.2 m of a circle of radius
  // v / omega = 4 and turns phi = 0.05. Closed form of the arc from heading a to b = a + phi:
  // x += R (sin b - sin a), y -= R (cos b - cos a). The chord step has its direction exactly and its
  // length to 0.2 phi^4 / 1920 (3e-9 m).
  const double r = 4.0, a = M_PI / 2, b = a + 0.05;
  const Pose2D p = StepUnicycle({1.0, 2.0, a}, {2.0, 0.5}, 0.1);
  EXPECT_NEAR(p.x, 1.0 + r * (std::sin(b) - std::sin(a)), 1e-8);  // -0.0049990
  EXPECT_NEAR(p.y, 2.0 - r * (std::cos(b) - std::cos(a)), 1e-8);  // +0.1999792
  EXPECT_NEAR(p.theta, b, 1e-12);
  // Forward Euler would put it at (1, 2.2): 5 mm outside the arc after one step.
  EXPECT_GT(std::abs(p.x - 1.0), 4.9e-3);
  // Straight: exactly v dt along the heading.
  const Pose2D q = StepUnicycle({0.0, 0.0, 0.0}, {3.0, 0.0}, 0.1);
  EXPECT_NEAR(q.x, 0.3, 1e-12);
  EXPECT_EQ(q.y, 0.0);
}

TEST(MotionModelTest, AckermannStepByHand) {
  // Wheelbase 0.5 m, delta = atan(0.25) so tan(delta) = 0.25: yaw rate = v tan(delta) / L = 2 * 0.25 / 0.5
  // = 1 rad/s; from the origin heading +x with dt 0.1 along a circle of radius 2: x = 2 sin(0.1) =
  // 0.199667, y = 2 (1 - cos(0.1)) = 0.009992, theta = 0.1.
  const MotionModel car = MotionModel::Ackermann(0.5, 0.6, 0.0);
  const Control u{2.0, std::atan(0.25)};
  EXPECT_NEAR(car.YawRate(u), 1.0, 1e-12);
  const Pose2D p = StepModel(car, {}, u, 0.1);
  // The chord's length is short of the arc's by 0.2 phi^4 / 1920 = 1.0e-8 m (phi = 0.1).
  EXPECT_NEAR(p.x, 2.0 * std::sin(0.1), 2e-8);
  EXPECT_NEAR(p.y, 2.0 * (1.0 - std::cos(0.1)), 2e-8);
  EXPECT_NEAR(p.theta, 0.1, 1e-12);
  // Tightest radius L / tan(steer_max): 0.32 / tan(0.524) = 0.5540 m for the paper's car.
  EXPECT_NEAR(MotionModel::Ackermann(0.32, 0.524, 0.0).MinTurningRadius(), 0.32 / std::tan(0.524), 1e-12);
  EXPECT_EQ(MotionModel{}.MinTurningRadius(), 0.0);  // a differential drive turns in place
}

TEST(MotionModelTest, RolloutOfAFullLockTurnStaysOnTheCircle) {
  // f1tenth at 3 m/s on full lock: radius R = 0.33 / tan(0.4189) = 0.741 m, a turn of 0.405 rad a step.
  // Ten steps (more than a U-turn) from the origin heading +x: every state lies on the circle of radius R
  // round (0, R), as the closed form says. Forward Euler ends about one step (v dt = 0.3 m) off it, as
  // RolloutPredictsTheFinePlantThroughATurn measures.
  const MotionModel car = MotionModel::Ackermann(0.33, 0.4189, 0.0);
  const double radius = car.MinTurningRadius();
  const int n = 10;
  Eigen::ArrayXXf v = Eigen::ArrayXXf::Constant(1, n, 3.0f), s = Eigen::ArrayXXf::Constant(1, n, 0.4189f);
  Eigen::ArrayXXf w(1, n), x(1, n), y(1, n), th(1, n);
  YawRateBatch(car, v, s, 0, 1, w);
  RolloutBatch({}, 0.1, v, w, 0, 1, x, y, th);
  for (int t = 0; t < n; ++t) {
    const double angle = 3.0 / radius * 0.1 * (t + 1);
    EXPECT_NEAR(x(0, t), radius * std::sin(angle), 2e-4) << t;
    EXPECT_NEAR(y(0, t), radius * (1.0 - std::cos(angle)), 2e-4) << t;
  }
}

TEST(MotionModelTest, RolloutPredictsTheFinePlantThroughATurn) {
  // What the planner predicts against what the simulated robot does: f1tenth at 3 m/s steers from straight
  // to full lock (at its 3.2 rad/s rate limit, 0.13 s) and holds it for 1 s, a turn of about 3.7 rad. The
  // batch rollout (clamp, step averages, arc chords at 0.1 s) against the plant at 1 ms steps. The
  // remaining gap is the step average's (the mean of tan over the ramp is not tan of the mean) and the
  // chord's length: 0.012 m at worst (measured). Forward Euler on the same step averages lags by half a
  // step's turn (0.2 rad) and ends about one step's length off, 0.3 m (measured 0.305 m).
  MotionModel car = MotionModel::Ackermann(0.33, 0.4189, 3.2);
  car.v_min_mps = -3.0;
  car.v_max_mps = 3.0;
  car.accel_max_mps2 = car.decel_max_mps2 = 9.51;
  const int n = 10;
  Eigen::ArrayXXf v = Eigen::ArrayXXf::Constant(1, n, 3.0f), s = Eigen::ArrayXXf::Constant(1, n, 0.4189f);
  Eigen::ArrayXXf va(1, n), w(1, n), x(1, n), y(1, n), th(1, n);
  const Control previous{3.0, 0.0};
  ClampBatch(car, previous, 0.1, 0, 1, v, s);
  StepAverageBatch(car, previous, 0.1, v, s, 0, 1, va, w);
  RolloutBatch({}, 0.1, va, w, 0, 1, x, y, th);
  Plant robot(car, 0.0);
  robot.Reset({}, previous);
  Pose2D euler;
  double worst = 0.0, worst_euler = 0.0;
  for (int t = 0; t < n; ++t) {
    robot.Command({v(0, t), s(0, t)});
    for (int i = 0; i < 100; ++i) robot.Advance(0.001);
    euler = {euler.x + va(0, t) * std::cos(euler.theta) * 0.1,
             euler.y + va(0, t) * std::sin(euler.theta) * 0.1, euler.theta + w(0, t) * 0.1};
    const Pose2D& p = robot.pose();
    worst = std::max(worst, std::hypot(x(0, t) - p.x, y(0, t) - p.y));
    worst_euler = std::max(worst_euler, std::hypot(euler.x - p.x, euler.y - p.y));
  }
  EXPECT_LT(worst, 0.02);
  EXPECT_GT(worst_euler, 0.2);
}

TEST(MotionModelTest, ClampVelocityLimits) {
  MotionModel m;  // diff drive: v in [0, 2], |omega| <= 2, no rate limits
  const Control a = ClampControl(m, {3.0, -5.0}, {}, 0.1);
  EXPECT_DOUBLE_EQ(a.v, 2.0);
  EXPECT_DOUBLE_EQ(a.steer, -2.0);
  const Control b = ClampControl(m, {-1.0, 1.0}, {}, 0.1);
  EXPECT_DOUBLE_EQ(b.v, 0.0);  // forward-only robot
  EXPECT_DOUBLE_EQ(b.steer, 1.0);
  // A car that cannot stop: v >= 0.5.
  MotionModel car = MotionModel::Ackermann(0.32, 0.524, 0.0);
  car.v_min_mps = 0.5;
  const Control c = ClampControl(car, {0.0, 1.0}, {}, 0.1);
  EXPECT_DOUBLE_EQ(c.v, 0.5);
  EXPECT_NEAR(c.steer, 0.524, 1e-7);
}

TEST(MotionModelTest, ClampRateLimitsAreAsymmetricForSpeed) {
  MotionModel m;
  m.v_min_mps = -1.0;
  m.accel_max_mps2 = 2.0;  // speeding up: 0.2 m/s per 0.1 s step
  m.decel_max_mps2 = 5.0;  // slowing down: 0.5 m/s per step
  m.alpha_max_rps2 = 1.0;  // 0.1 rad/s per step
  const Control up = ClampControl(m, {2.0, 1.0}, {1.0, 0.5}, 0.1);
  EXPECT_NEAR(up.v, 1.2, 1e-6);      // 1.0 + 2.0 * 0.1
  EXPECT_NEAR(up.steer, 0.6, 1e-6);  // 0.5 + 1.0 * 0.1
  const Control down = ClampControl(m, {0.0, 0.0}, {1.0, 0.5}, 0.1);
  EXPECT_NEAR(down.v, 0.5, 1e-6);  // 1.0 - 5.0 * 0.1
  EXPECT_NEAR(down.steer, 0.4, 1e-6);
  // Reversing at -0.8: speeding up backwards (towards -1) is the acceleration bound, braking the decel one.
  const Control back_faster = ClampControl(m, {-1.0, 0.0}, {-0.8, 0.0}, 0.1);
  EXPECT_NEAR(back_faster.v, -1.0, 1e-6);  // -0.8 - 0.2 = -1.0, also the v_min bound
  const Control back_brake = ClampControl(m, {0.0, 0.0}, {-0.8, 0.0}, 0.1);
  EXPECT_NEAR(back_brake.v, -0.3, 1e-6);  // -0.8 + 0.5
  // A steering-rate bound for a car: 3.2 rad/s * 0.1 s = 0.32 rad per step, then the 0.4189 rad lock.
  const MotionModel car = MotionModel::Ackermann(0.33, 0.4189, 3.2);
  EXPECT_NEAR(ClampControl(car, {1.0, 1.0}, {1.0, 0.0}, 0.1).steer, 0.32, 1e-6);
  EXPECT_NEAR(ClampControl(car, {1.0, 1.0}, {1.0, 0.2}, 0.1).steer, 0.4189, 1e-6);
}

TEST(MotionModelTest, StoppingDistanceByHand) {
  MotionModel m;
  m.decel_max_mps2 = 3.0;
  EXPECT_NEAR(m.StoppingDistance(3.0), 1.5, 1e-12);  // v^2 / (2 b) = 9 / 6
  EXPECT_NEAR(m.StoppingDistance(-3.0), 1.5, 1e-12);
  m.v_min_mps = 1.0;  // slows to 1 m/s only: (9 - 1) / 6
  EXPECT_NEAR(m.StoppingDistance(3.0), 8.0 / 6.0, 1e-12);
  m.decel_max_mps2 = 0.0;  // unlimited: stops at once
  EXPECT_EQ(m.StoppingDistance(3.0), 0.0);
}

// Brute force: every row of the batch against ClampControl + StepModel in double, for both kinds.
void ExpectBatchMatchesScalar(const MotionModel& model) {
  const int k = 70, n = 25;  // 70 rows: not a multiple of the 64-row block or of a SIMD width
  Eigen::ArrayXXf v(k, n), s(k, n), w(k, n), x(k, n), y(k, n), th(k, n);
  for (int i = 0; i < k; ++i) {
    for (int t = 0; t < n; ++t) {
      v(i, t) = static_cast<float>(std::sin(0.3 * i + 0.7 * t) * 3.0);
      s(i, t) = static_cast<float>(std::cos(0.2 * i - 0.5 * t) * 3.0);
    }
  }
  const Eigen::ArrayXXf v_raw = v, s_raw = s;
  const Control prev{0.5, -0.2};
  const Pose2D start{1.0, -2.0, 0.3};
  ClampBatch(model, prev, 0.1, 0, k, v, s);
  YawRateBatch(model, v, s, 0, k, w);
  RolloutBatch(start, 0.1, v, w, 0, k, x, y, th);
  for (int i = 0; i < k; ++i) {
    Control last = prev;
    Pose2D p = start;
    for (int t = 0; t < n; ++t) {
      const Control u = ClampControl(model, {v_raw(i, t), s_raw(i, t)}, last, 0.1);
      ASSERT_NEAR(v(i, t), u.v, 1e-5) << i << "," << t;
      ASSERT_NEAR(s(i, t), u.steer, 1e-5) << i << "," << t;
      last = {v(i, t), s(i, t)};
      p = StepModel(model, p, last, 0.1);
      ASSERT_NEAR(x(i, t), p.x, 1e-4) << i << "," << t;
      ASSERT_NEAR(y(i, t), p.y, 1e-4) << i << "," << t;
      ASSERT_NEAR(th(i, t), p.theta, 1e-4) << i << "," << t;
    }
  }
}

TEST(MotionModelTest, BatchMatchesScalarDiffDrive) {
  MotionModel m;
  m.v_min_mps = -0.35;
  m.accel_max_mps2 = 3.0;
  m.decel_max_mps2 = 4.0;
  m.alpha_max_rps2 = 4.0;
  ExpectBatchMatchesScalar(m);
}

TEST(MotionModelTest, BatchMatchesScalarAckermann) {
  MotionModel car = MotionModel::Ackermann(0.33, 0.4189, 3.2);
  car.v_min_mps = -1.0;
  car.v_max_mps = 3.0;
  car.accel_max_mps2 = 9.51;
  car.decel_max_mps2 = 9.51;
  ExpectBatchMatchesScalar(car);
}

TEST(MotionModelTest, BatchTouchesOnlyItsRows) {
  const int k = 8, n = 3;
  Eigen::ArrayXXf v = Eigen::ArrayXXf::Constant(k, n, 5.0f), w = Eigen::ArrayXXf::Constant(k, n, 5.0f);
  Eigen::ArrayXXf x = Eigen::ArrayXXf::Constant(k, n, -7.0f), y = x, th = x;
  ClampBatch(MotionModel{}, {}, 0.1, 2, 5, v, w);
  RolloutBatch({}, 0.1, v, w, 2, 5, x, y, th);
  for (int i = 0; i < k; ++i) {
    const bool inside = i >= 2 && i < 5;
    EXPECT_EQ(v(i, 0), inside ? 2.0f : 5.0f);
    // 2 m/s, 2 rad/s for 0.1 s: sin(0.2) along +x on the unit circle.
    if (inside) {
      EXPECT_NEAR(x(i, 0), std::sin(0.2), 1e-6);
    } else {
      EXPECT_EQ(x(i, 0), -7.0f);
    }
  }
}

TEST(MotionModelTest, ValidateNamesTheField) {
  MotionModel m;
  m.v_max_mps = -1.0;
  EXPECT_EQ(m.Validate("planner.model").message(), "planner.model.v_max_mps = -1 must be > 0");
  m = MotionModel{};
  m.v_min_mps = 3.0;
  EXPECT_NE(m.Validate().message().find("v_min_mps"), std::string::npos);
  m = MotionModel{};
  m.omega_max_rps = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(m.Validate().message().find("omega_max_rps"), std::string::npos);
  MotionModel car = MotionModel::Ackermann(0.0, 0.5, 0.0);
  EXPECT_NE(car.Validate().message().find("wheelbase_m"), std::string::npos);
  EXPECT_TRUE(MotionModel{}.Validate().ok());
  EXPECT_TRUE(MotionModel::Ackermann(0.32, 0.524, 0.0).Validate().ok());
}

TEST(RobotPresetTest, NamedPresetsCarryTheirSourcedLimits) {
  EXPECT_EQ(RobotPresetNames(), "paper-car, f1tenth, diff-drive, ideal-unicycle");
  for (const RobotPreset& p : RobotPresets()) {
    EXPECT_TRUE(p.model.Validate().ok()) << p.name;
    EXPECT_FALSE(p.source.empty()) << p.name;
  }
  const RobotPreset car = *FindRobotPreset("paper-car");
  EXPECT_EQ(car.model.kind, MotionModelKind::kAckermann);
  EXPECT_DOUBLE_EQ(car.model.v_min_mps, 0.5);  // cannot stop
  EXPECT_FALSE(car.model.can_reverse());
  const RobotPreset f1 = *FindRobotPreset("f1tenth");
  EXPECT_DOUBLE_EQ(f1.model.steer_max_rad, 0.4189);
  EXPECT_DOUBLE_EQ(f1.model.steer_rate_max_rps, 3.2);
  EXPECT_TRUE(f1.model.can_reverse());
  PlannerConfig pc;
  f1.ApplyTo(pc, 4.0);
  EXPECT_DOUBLE_EQ(pc.model.v_max_mps, 4.0);
  EXPECT_TRUE(pc.Validate().ok());
  // Stall recovery's free-rollout count: 1 s for a robot with a way out (stop, reverse, turn in place),
  // the whole horizon for the car that has none.
  EXPECT_EQ(pc.stall_free_horizon_steps, 10);
  EXPECT_DOUBLE_EQ(pc.goal_field.cost_factor, 10.0);  // f1tenth's paths keep off the walls
  car.ApplyTo(pc, 3.0);
  EXPECT_EQ(pc.stall_free_horizon_steps, 0);
  EXPECT_DOUBLE_EQ(pc.goal_field.cost_factor, 1.0);
  // Lethal margins the committed tables were measured with: one cell, half a cell for the first version's
  // robot (bench/results/nav-diff-drive-margin).
  for (const char* name : {"paper-car", "f1tenth", "diff-drive"}) {
    EXPECT_DOUBLE_EQ(FindRobotPreset(name)->lethal_margin_cells, 1.0) << name;
  }
  EXPECT_DOUBLE_EQ(FindRobotPreset("ideal-unicycle")->lethal_margin_cells, kLidarLethalMarginCells);
  // Horizons the committed tables were measured with (bench/results/nav-horizon-4s): 4 s for the three
  // realistic presets, the planner's (the paper's) 10 s for the first version's robot.
  for (const char* name : {"paper-car", "f1tenth", "diff-drive"}) {
    PlannerConfig c;
    FindRobotPreset(name)->ApplyTo(c, 3.0);
    EXPECT_EQ(c.horizon_steps, 40) << name;
    EXPECT_TRUE(c.Validate().ok()) << name;  // stall recovery's 3 s fit inside it
  }
  PlannerConfig ideal;
  FindRobotPreset("ideal-unicycle")->ApplyTo(ideal, 3.0);
  EXPECT_EQ(ideal.horizon_steps, PlannerConfig{}.horizon_steps);
  EXPECT_EQ(ideal.horizon_steps, 100);
  const StatusOr<RobotPreset> none = FindRobotPreset("tank");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().message(),
            "robot preset 'tank': expected one of paper-car, f1tenth, diff-drive, ideal-unicycle");
}

TEST(PlantTest, ActuatorsTrackAtTheRateLimits) {
  // Diff drive with a = 2 m/s^2 up, 4 m/s^2 down, alpha = 10 rad/s^2; h = 0.01 s.
  MotionModel m;
  m.v_max_mps = 3.0;
  m.accel_max_mps2 = 2.0;
  m.decel_max_mps2 = 4.0;
  m.alpha_max_rps2 = 10.0;
  Plant robot(m, 0.0);
  ASSERT_TRUE(robot.Validate().ok());
  robot.Reset({}, {});
  robot.Command({3.0, 1.0});
  for (int i = 0; i < 50; ++i) robot.Advance(0.01);
  // After 0.5 s: v = 2 * 0.5 = 1.0 m/s; omega reached 1.0 after 0.1 s. Distance while accelerating in a
  // straight line would be a t^2 / 2 = 0.25 m; the robot also turned, so check speeds exactly and the
  // path length through |pose| bounds.
  EXPECT_NEAR(robot.actual().v, 1.0, 1e-9);
  EXPECT_NEAR(robot.actual().steer, 1.0, 1e-9);
  robot.Command({0.0, 0.0});
  for (int i = 0; i < 10; ++i) robot.Advance(0.01);
  EXPECT_NEAR(robot.actual().v, 0.6, 1e-9);  // 1.0 - 4 * 0.1
  // No limits: the command acts at once (the ideal unicycle).
  Plant ideal(MotionModel{}, 0.0);
  ideal.Reset({}, {});
  ideal.Command({2.0, 0.0});
  ideal.Advance(0.1);
  EXPECT_NEAR(ideal.pose().x, 0.2, 1e-12);
}

TEST(MotionModelTest, StepAverageByHandAndAgainstTheFinePlant) {
  // Steering rate 3.2 rad/s, dt 0.1: a full-rate change 0 -> 0.32 rad ramps over the whole step and
  // averages 0.16; a change of 0.16 rad takes half the step: average 0.16 - 0.16 * 0.5 / 2 = 0.12.
  MotionModel car = MotionModel::Ackermann(0.33, 0.4189, 3.2);
  car.v_max_mps = 3.0;
  car.accel_max_mps2 = car.decel_max_mps2 = 9.51;
  const Twist2D full = StepAverageTwist(car, {2.0, 0.0}, {2.0, 0.32}, 0.1);
  EXPECT_NEAR(full.omega, 2.0 * std::tan(0.16) / 0.33, 1e-5);
  const Twist2D half = StepAverageTwist(car, {2.0, 0.0}, {2.0, 0.16}, 0.1);
  EXPECT_NEAR(half.omega, 2.0 * std::tan(0.12) / 0.33, 1e-5);
  // Speed 2 -> 2.951 (the full 0.951 m/s of a step): average 2.4755.
  EXPECT_NEAR(StepAverageTwist(car, {2.0, 0.0}, {2.951, 0.0}, 0.1).v, 2.4755, 1e-5);
  // The fine plant (1 ms steps) over one 0.1 s step turns as much as the averaged step predicts (within
  // 2 mrad: the mean of tan over the ramp is not tan of the mean), where the unaveraged command would
  // predict 2 * tan(0.32) / 0.33 * 0.1 = 0.201 rad against the plant's ~0.097. The plant's steering ramps
  // over the whole step, so its turn comes late: y = v theta T / 3 = 6.5 mm for a yaw growing linearly,
  // against the averaged chord's v T sin(theta / 2) = 9.7 mm (forward Euler: 0).
  Plant robot(car, 0.0);
  robot.Reset({}, {2.0, 0.0});
  robot.Command({2.0, 0.32});
  for (int i = 0; i < 100; ++i) robot.Advance(0.001);
  const Pose2D coarse = StepUnicycle({}, full, 0.1);
  EXPECT_NEAR(robot.pose().theta, coarse.theta, 2e-3);
  EXPECT_NEAR(robot.pose().x, coarse.x, 2e-3);
  EXPECT_NEAR(robot.pose().y, coarse.y, 4e-3);
  // The batch form against the scalar one.
  const int k = 5, n = 4;
  Eigen::ArrayXXf v(k, n), st(k, n), va(k, n), w(k, n);
  for (int i = 0; i < k; ++i) {
    for (int t = 0; t < n; ++t) {
      v(i, t) = static_cast<float>(2.0 + 0.3 * std::sin(i + 2.0 * t));
      st(i, t) = static_cast<float>(0.3 * std::cos(3.0 * i - t));
    }
  }
  ClampBatch(car, {2.0, 0.0}, 0.1, 0, k, v, st);
  StepAverageBatch(car, {2.0, 0.0}, 0.1, v, st, 0, k, va, w);
  for (int i = 0; i < k; ++i) {
    Control prev{2.0, 0.0};
    for (int t = 0; t < n; ++t) {
      const Control now{v(i, t), st(i, t)};
      const Twist2D expect = StepAverageTwist(car, prev, now, 0.1);
      EXPECT_NEAR(va(i, t), expect.v, 1e-5);
      EXPECT_NEAR(w(i, t), expect.omega, 1e-4);
      prev = now;
    }
  }
}

TEST(PlantTest, ActuationDelayHoldsTheOldCommand) {
  Plant robot(MotionModel{}, 0.05);  // commands act 50 ms after they are given
  robot.Reset({}, {1.0, 0.0});
  robot.Command({2.0, 0.0});
  for (int i = 0; i < 10; ++i) robot.Advance(0.01);
  // 0.05 s at 1 m/s, then 0.05 s at 2 m/s: x = 0.05 + 0.10 = 0.15 m.
  EXPECT_NEAR(robot.pose().x, 0.15, 1e-9);
  EXPECT_NEAR(robot.actual().v, 2.0, 1e-12);
}

}  // namespace
}  // namespace pace::planner
