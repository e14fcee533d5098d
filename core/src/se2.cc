#include "densik/se2.h"

#include <cmath>
#include <numbers>

namespace densik {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;
}  // namespace

namespace internal {
double WrapAngleSlow(double angle) {
  if (!std::isfinite(angle)) return angle;
  double wrapped = std::fmod(angle + kPi, kTwoPi);
  if (wrapped < 0.0) wrapped += kTwoPi;
  wrapped -= kPi;
  // fmod can round up to exactly pi for inputs just below an odd multiple of pi.
  return wrapped >= kPi ? -kPi : wrapped;
}
}  // namespace internal

Pose2::Pose2(double x, double y, double theta)
    : x_(x), y_(y), theta_(WrapAngle(theta)), cos_(std::cos(theta)), sin_(std::sin(theta)) {}

Eigen::Matrix2d Pose2::rotation() const {
  Eigen::Matrix2d r;
  r << cos_, -sin_, sin_, cos_;
  return r;
}

Eigen::Matrix3d Pose2::matrix() const {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m.topLeftCorner<2, 2>() = rotation();
  m(0, 2) = x_;
  m(1, 2) = y_;
  return m;
}

Pose2 Pose2::inverse() const { return Between(Pose2()); }

double PoseError(const Pose2& reached, const Pose2& target, double length_scale_squared) {
  const double dx = target.x() - reached.x();
  const double dy = target.y() - reached.y();
  const double dtheta = WrapAngle(target.theta() - reached.theta());
  const double sum = dx * dx + dy * dy + length_scale_squared * dtheta * dtheta;
  if (std::isfinite(sum)) return std::sqrt(sum);
  // The squares overflow for differences beyond about 1e154 (a far target is finite and
  // valid); hypot scales instead. Kept off the common path, whose result it would change in
  // the last bit.
  return std::hypot(dx, dy, std::sqrt(length_scale_squared) * dtheta);
}

}  // namespace densik
