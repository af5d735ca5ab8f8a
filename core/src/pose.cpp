#include "pace/core/pose.h"

#include <cmath>

namespace pace {

double WrapAngle(double a) {
  if (!std::isfinite(a)) return a;
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

Eigen::Vector2d Pose2D::ToLocal(const Eigen::Vector2d& p) const {
  const double c = std::cos(theta), s = std::sin(theta);
  const double dx = p.x() - x, dy = p.y() - y;
  return {c * dx + s * dy, -s * dx + c * dy};
}

Eigen::Vector2d Pose2D::ToWorld(const Eigen::Vector2d& p) const {
  const double c = std::cos(theta), s = std::sin(theta);
  return {x + c * p.x() - s * p.y(), y + s * p.x() + c * p.y()};
}

Pose2D Pose2D::Compose(const Pose2D& o) const {
  const Eigen::Vector2d p = ToWorld(o.position());
  return {p.x(), p.y(), WrapAngle(theta + o.theta)};
}

Pose2D Pose2D::Inverse() const {
  const double c = std::cos(theta), s = std::sin(theta);
  return {-(c * x + s * y), -(-s * x + c * y), WrapAngle(-theta)};
}

bool Pose2D::IsFinite() const { return std::isfinite(x) && std::isfinite(y) && std::isfinite(theta); }

}  // namespace pace
