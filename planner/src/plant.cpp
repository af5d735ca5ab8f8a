#include "pace/planner/plant.h"

#include <algorithm>
#include <cmath>

#include "pace/core/config.h"

namespace pace::planner {

Status Plant::Validate() const {
  PACE_RETURN_IF_ERROR(model_.Validate("plant.model"));
  return CheckInRange("plant.actuation_delay_s", delay_s_, 0.0, 10.0);
}

void Plant::Reset(const Pose2D& pose, const Control& actual) {
  pose_ = pose;
  actual_ = {std::clamp(actual.v, model_.v_min_mps, model_.v_max_mps),
             std::clamp(actual.steer, -model_.steer_max(), model_.steer_max())};
  target_ = actual_;
  pending_.clear();
  time_s_ = 0.0;
}

void Plant::Command(const Control& u) {
  if (delay_s_ <= 0.0) {
    target_ = u;
    return;
  }
  pending_.emplace_back(time_s_ + delay_s_, u);
}

namespace {
// `from` moved towards `to` by at most `up` when |value| grows and `down` when it shrinks (<= 0: at once).
double Track(double from, double to, double up, double down) {
  if (to == from) return to;
  const double step = SpeedsUp(from, to) ? up : down;
  if (step <= 0.0) return to;
  return to > from ? std::min(to, from + step) : std::max(to, from - step);
}
}  // namespace

void Plant::Advance(double h) {
  while (!pending_.empty() && pending_.front().first <= time_s_ + 1e-12) {
    target_ = pending_.front().second;
    pending_.pop_front();
  }
  const double v_target = std::clamp(target_.v, model_.v_min_mps, model_.v_max_mps);
  const double bound = model_.steer_max();
  const double s_target = std::clamp(target_.steer, -bound, bound);
  actual_.v = Track(actual_.v, v_target, model_.accel_max_mps2 * h, model_.decel_max_mps2 * h);
  const double rate = model_.steer_rate_max() * h;
  actual_.steer = Track(actual_.steer, s_target, rate, rate);
  const Twist2D u = ToTwist(model_, actual_);
  pose_ = StepUnicycle(pose_, u, h);
  pose_.theta = WrapAngle(pose_.theta);
  time_s_ += h;
}

}  // namespace pace::planner
