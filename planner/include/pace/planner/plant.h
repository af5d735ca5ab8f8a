// pace/planner/plant.h — the simulated robot: the motion model integrated finely, with actuation.
//
// The plant is not the planner's rollout. It integrates the same equations (motion_model.h) at its own,
// finer step h, and its actuators track the commanded (v, steer) at the model's rate limits: each step the
// actual speed moves towards the command by at most accel_max h (speeding up) or decel_max h (slowing
// down), the actual yaw rate (kDiffDrive) or steering angle (kAckermann) by at most alpha_max h or
// steer_rate_max h, and both stay inside the velocity limits. A command takes effect actuation_delay_s
// after it is given (0: at once). The planner, by contrast, treats each 0.1 s control as a step change
// clamped against the previous one.
//
//   pace::planner::Plant robot(model, /*actuation_delay_s=*/0.05);
//   robot.Reset(start_pose, {});
//   robot.Command(plan.control);                // every control period
//   for (int i = 0; i < 10; ++i) robot.Advance(0.01);
//   pace::planner::PlannerState state{robot.pose(), robot.twist(), robot.actual().steer};
//
// Threading: a value type; one thread at a time.
#pragma once

#include <deque>
#include <utility>

#include "pace/core/pose.h"
#include "pace/core/status.h"
#include "pace/planner/motion_model.h"

namespace pace::planner {

class Plant {
 public:
  Plant() = default;
  Plant(const MotionModel& model, double actuation_delay_s) : model_(model), delay_s_(actuation_delay_s) {}

  // Validates the model and the delay (>= 0, at most 10 s).
  Status Validate() const;
  // Puts the robot at `pose` with actuators at `actual` (clamped to the limits); forgets pending commands.
  void Reset(const Pose2D& pose, const Control& actual);
  // Gives a command now (in the model's control space); it acts from now + actuation delay.
  void Command(const Control& u);
  // Integrates h seconds: actuators first, then one step of the pose with the actual control (StepUnicycle).
  void Advance(double h);

  const Pose2D& pose() const { return pose_; }
  const Control& actual() const { return actual_; }
  Twist2D twist() const { return ToTwist(model_, actual_); }
  double time_s() const { return time_s_; }
  const MotionModel& model() const { return model_; }

 private:
  MotionModel model_;
  double delay_s_ = 0.0;
  Pose2D pose_;
  Control actual_;
  Control target_;                                  // the command in effect
  std::deque<std::pair<double, Control>> pending_;  // (time it takes effect, command)
  double time_s_ = 0.0;
};

}  // namespace pace::planner
