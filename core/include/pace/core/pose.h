// pace/core/pose.h — planar poses and the world <-> robot frame transforms.
//
// A Pose2D is the robot's position (metres) and heading (radians, counter-clockwise from the world +x axis)
// in the world frame. The robot frame has x forward and y left (REP 103).
//
//   pace::Pose2D robot{2.0, 1.0, M_PI / 2};
//   Eigen::Vector2d local = robot.ToLocal({2.0, 3.0});   // (2, 0): two metres straight ahead
//   Eigen::Vector2d world = robot.ToWorld(local);        // back to (2, 3)
//
// Threading: a value type.
#pragma once

#include <Eigen/Core>

namespace pace {

// Wraps an angle to (-pi, pi].
double WrapAngle(double radians);

struct Pose2D {
  double x = 0.0;      // world frame, metres
  double y = 0.0;      // world frame, metres
  double theta = 0.0;  // heading, radians, counter-clockwise from world +x

  Eigen::Vector2d position() const { return {x, y}; }
  // A world-frame point expressed in this pose's frame.
  Eigen::Vector2d ToLocal(const Eigen::Vector2d& world_point) const;
  // A point in this pose's frame expressed in the world frame.
  Eigen::Vector2d ToWorld(const Eigen::Vector2d& local_point) const;
  // this * other: `other` given in this pose's frame, returned in the world frame.
  Pose2D Compose(const Pose2D& other) const;
  Pose2D Inverse() const;
  bool IsFinite() const;
};

// Velocity of a differential-drive robot in its own frame.
struct Twist2D {
  double v = 0.0;      // forward speed, m/s
  double omega = 0.0;  // yaw rate, rad/s, counter-clockwise positive
};

}  // namespace pace
