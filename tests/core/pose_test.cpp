#include "pace/core/pose.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pace {
namespace {

TEST(PoseTest, ToLocalOfAPointAheadAfterAQuarterTurn) {
  // Robot at (2, 1) facing +y (theta = pi/2): the world point (2, 3) is 2 m straight ahead, (1, 1) is
  // 1 m to its left (left of +y is -x).
  Pose2D robot{2.0, 1.0, M_PI / 2};
  Eigen::Vector2d ahead = robot.ToLocal({2.0, 3.0});
  EXPECT_NEAR(ahead.x(), 2.0, 1e-12);
  EXPECT_NEAR(ahead.y(), 0.0, 1e-12);
  Eigen::Vector2d left = robot.ToLocal({1.0, 1.0});
  EXPECT_NEAR(left.x(), 0.0, 1e-12);
  EXPECT_NEAR(left.y(), 1.0, 1e-12);
}

TEST(PoseTest, ToWorldInvertsToLocal) {
  Pose2D robot{-3.5, 7.25, 2.1};
  Eigen::Vector2d p(4.0, -1.5);
  Eigen::Vector2d back = robot.ToWorld(robot.ToLocal(p));
  EXPECT_NEAR(back.x(), p.x(), 1e-12);
  EXPECT_NEAR(back.y(), p.y(), 1e-12);
}

TEST(PoseTest, ComposeWithInverseIsIdentity) {
  Pose2D a{1.0, -2.0, 0.7};
  Pose2D id = a.Compose(a.Inverse());
  EXPECT_NEAR(id.x, 0.0, 1e-12);
  EXPECT_NEAR(id.y, 0.0, 1e-12);
  EXPECT_NEAR(id.theta, 0.0, 1e-12);
}

TEST(PoseTest, WrapAngleRange) {
  EXPECT_NEAR(WrapAngle(3 * M_PI / 2), -M_PI / 2, 1e-12);
  EXPECT_NEAR(WrapAngle(-M_PI), M_PI, 1e-12);  // (-pi, pi]: -pi maps to +pi
  EXPECT_NEAR(WrapAngle(M_PI), M_PI, 1e-12);
  EXPECT_NEAR(WrapAngle(0.25), 0.25, 1e-12);
  EXPECT_NEAR(WrapAngle(4 * M_PI + 0.25), 0.25, 1e-9);
}

}  // namespace
}  // namespace pace
