#include "pace/planner/unicycle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace pace::planner {
namespace {

TEST(UnicycleTest, EulerStepByHand) {
  // From (1, 2, pi/2) with v = 2, omega = 0.5, dt = 0.1: x += 2 cos(pi/2) 0.1 = 0, y += 2 * 1 * 0.1 = 0.2,
  // theta += 0.05.
  const Pose2D p = StepUnicycle({1.0, 2.0, M_PI / 2}, {2.0, 0.5}, 0.1);
  EXPECT_NEAR(p.x, 1.0, 1e-12);
  EXPECT_NEAR(p.y, 2.2, 1e-12);
  EXPECT_NEAR(p.theta, M_PI / 2 + 0.05, 1e-12);
}

TEST(UnicycleTest, ClampTwistVelocityLimits) {
  UnicycleLimits lim;  // v in [0, 2], |omega| <= 2, no acceleration limits
  const Twist2D a = ClampTwist(lim, {3.0, -5.0}, {}, 0.1);
  EXPECT_DOUBLE_EQ(a.v, 2.0);
  EXPECT_DOUBLE_EQ(a.omega, -2.0);
  const Twist2D b = ClampTwist(lim, {-1.0, 1.0}, {}, 0.1);
  EXPECT_DOUBLE_EQ(b.v, 0.0);  // forward-only robot
  EXPECT_DOUBLE_EQ(b.omega, 1.0);
}

TEST(UnicycleTest, ClampTwistAccelerationLimits) {
  UnicycleLimits lim;
  lim.accel_max_mps2 = 2.0;  // 0.2 m/s per 0.1 s step
  lim.alpha_max_rps2 = 1.0;  // 0.1 rad/s per step
  const Twist2D u = ClampTwist(lim, {2.0, 1.0}, {1.0, 0.5}, 0.1);
  EXPECT_NEAR(u.v, 1.2, 1e-12);    // 1.0 + 2.0 * 0.1
  EXPECT_NEAR(u.omega, 0.6, 1e-12);  // 0.5 + 1.0 * 0.1
  const Twist2D d = ClampTwist(lim, {0.0, 0.0}, {1.0, 0.5}, 0.1);
  EXPECT_NEAR(d.v, 0.8, 1e-12);
  EXPECT_NEAR(d.omega, 0.4, 1e-12);
}

TEST(UnicycleTest, BatchClampAndRolloutMatchTheScalarModel) {
  // Brute force: every row of the batch against ClampTwist + StepUnicycle in double.
  UnicycleLimits lim;
  lim.accel_max_mps2 = 3.0;
  lim.alpha_max_rps2 = 4.0;
  const int k = 70, n = 25;  // 70 rows: not a multiple of the 64-row block or of a SIMD width
  Eigen::ArrayXXf v(k, n), w(k, n), x(k, n), y(k, n), th(k, n);
  for (int i = 0; i < k; ++i) {
    for (int t = 0; t < n; ++t) {
      v(i, t) = static_cast<float>(std::sin(0.3 * i + 0.7 * t) * 3.0);
      w(i, t) = static_cast<float>(std::cos(0.2 * i - 0.5 * t) * 3.0);
    }
  }
  const Eigen::ArrayXXf v_raw = v, w_raw = w;
  const Twist2D prev{0.5, -0.2};
  const Pose2D start{1.0, -2.0, 0.3};
  ClampBatch(lim, prev, 0.1, 0, k, v, w);
  RolloutBatch(start, 0.1, v, w, 0, k, x, y, th);
  for (int i = 0; i < k; ++i) {
    Twist2D last = prev;
    Pose2D p = start;
    for (int t = 0; t < n; ++t) {
      const Twist2D u = ClampTwist(lim, {v_raw(i, t), w_raw(i, t)}, last, 0.1);
      ASSERT_NEAR(v(i, t), u.v, 1e-5) << i << "," << t;
      ASSERT_NEAR(w(i, t), u.omega, 1e-5) << i << "," << t;
      last = {v(i, t), w(i, t)};
      p = StepUnicycle(p, last, 0.1);
      ASSERT_NEAR(x(i, t), p.x, 1e-4) << i << "," << t;
      ASSERT_NEAR(y(i, t), p.y, 1e-4) << i << "," << t;
      ASSERT_NEAR(th(i, t), p.theta, 1e-4) << i << "," << t;
    }
  }
}

TEST(UnicycleTest, BatchTouchesOnlyItsRows) {
  const int k = 8, n = 3;
  Eigen::ArrayXXf v = Eigen::ArrayXXf::Constant(k, n, 5.0f), w = Eigen::ArrayXXf::Constant(k, n, 5.0f);
  Eigen::ArrayXXf x = Eigen::ArrayXXf::Constant(k, n, -7.0f), y = x, th = x;
  ClampBatch(UnicycleLimits{}, {}, 0.1, 2, 5, v, w);
  RolloutBatch({}, 0.1, v, w, 2, 5, x, y, th);
  for (int i = 0; i < k; ++i) {
    const bool inside = i >= 2 && i < 5;
    EXPECT_EQ(v(i, 0), inside ? 2.0f : 5.0f);
    EXPECT_EQ(x(i, 0), inside ? 0.2f : -7.0f);  // 2 m/s * 0.1 s along +x
  }
}

TEST(UnicycleTest, LimitsValidateNamesTheField) {
  UnicycleLimits lim;
  lim.v_max_mps = -1.0;
  EXPECT_EQ(lim.Validate("planner.limits").message(), "planner.limits.v_max_mps = -1 must be > 0");
  lim = UnicycleLimits{};
  lim.v_min_mps = 3.0;
  EXPECT_NE(lim.Validate().message().find("v_min_mps"), std::string::npos);
  lim = UnicycleLimits{};
  lim.omega_max_rps = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(lim.Validate().message().find("omega_max_rps"), std::string::npos);
  EXPECT_TRUE(UnicycleLimits{}.Validate().ok());
}

}  // namespace
}  // namespace pace::planner
