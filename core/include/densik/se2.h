// Rigid motions of the plane (the group SE(2)) as used throughout densik.
#pragma once

#include <Eigen/Core>

namespace densik {

namespace internal {
double WrapAngleSlow(double angle);
inline constexpr double kPi = 3.14159265358979323846;
}  // namespace internal

/// Wraps an angle in radians to the half-open interval [-pi, pi).
inline double WrapAngle(double angle) {
  if (angle >= -internal::kPi && angle < internal::kPi) return angle;
  return internal::WrapAngleSlow(angle);
}

/// A rigid motion of the plane: rotation by `theta` followed by translation (x, y).
///
/// Used both as a pose (a frame expressed in a parent frame) and as a transform between
/// frames. Composition `a * b` means "b expressed in the frame a", like homogeneous
/// matrices: (a * b).matrix() == a.matrix() * b.matrix(). The cosine and sine of theta are
/// cached so that chains of compositions need no trigonometry; theta is kept wrapped.
class Pose2 {
 public:
  /// The identity motion.
  Pose2() = default;
  /// @param x, y translation in length units. @param theta rotation in radians (any value).
  Pose2(double x, double y, double theta);

  double x() const { return x_; }
  double y() const { return y_; }
  /// Rotation angle in radians, wrapped to [-pi, pi).
  double theta() const { return theta_; }
  double cos_theta() const { return cos_; }
  double sin_theta() const { return sin_; }
  Eigen::Vector2d translation() const { return {x_, y_}; }
  /// The 2x2 rotation matrix.
  Eigen::Matrix2d rotation() const;
  /// The 3x3 homogeneous matrix [R t; 0 0 1].
  Eigen::Matrix3d matrix() const;

  /// Composition: this motion followed, in its own frame, by `other`.
  Pose2 operator*(const Pose2& other) const {
    Pose2 out;
    out.x_ = x_ + cos_ * other.x_ - sin_ * other.y_;
    out.y_ = y_ + sin_ * other.x_ + cos_ * other.y_;
    out.cos_ = cos_ * other.cos_ - sin_ * other.sin_;
    out.sin_ = sin_ * other.cos_ + cos_ * other.sin_;
    out.theta_ = WrapSum(theta_, other.theta_);
    return out;
  }
  /// Applies the motion to a point.
  Eigen::Vector2d operator*(const Eigen::Vector2d& p) const {
    return {x_ + cos_ * p.x() - sin_ * p.y(), y_ + sin_ * p.x() + cos_ * p.y()};
  }
  /// The inverse motion.
  Pose2 inverse() const;
  /// `this->inverse() * other` without forming the inverse: `other` seen from this frame.
  Pose2 Between(const Pose2& other) const {
    const double dx = other.x_ - x_;
    const double dy = other.y_ - y_;
    Pose2 out;
    out.x_ = cos_ * dx + sin_ * dy;
    out.y_ = -sin_ * dx + cos_ * dy;
    out.cos_ = cos_ * other.cos_ + sin_ * other.sin_;
    out.sin_ = cos_ * other.sin_ - sin_ * other.cos_;
    out.theta_ = WrapSum(other.theta_, -theta_);
    return out;
  }

 private:
  // Sum of two angles in [-pi, pi] (Between passes -theta, which is pi for theta = -pi) or not
  // finite, wrapped into [-pi, pi) without fmod. One correction is enough, and exact: the
  // rounded sum lies in [-2 pi, 2 pi], and adding or subtracting 2 pi to a value within a
  // factor of two of it is exact (Sterbenz), so the result lies in [-pi, pi). Non-finite sums
  // stay non-finite, as WrapAngle would leave them.
  // No call to WrapAngle's slow path here: a call on this path, taken or not, made the
  // compiler keep the composed pose on the stack and read it back in halves that could not be
  // forwarded from its stores, a stall on every candidate of a solve.
  static double WrapSum(double a, double b) {
    double sum = a + b;
    if (sum >= internal::kPi) {
      sum -= 2.0 * internal::kPi;
    } else if (sum < -internal::kPi) {
      sum += 2.0 * internal::kPi;
    }
    return sum;
  }

  double x_ = 0.0;
  double y_ = 0.0;
  double theta_ = 0.0;
  double cos_ = 1.0;
  double sin_ = 0.0;
};

/// Length scale of eq. 15 of the paper: L^2 = 0.1 (in squared length units per radian^2).
inline constexpr double kDefaultLengthScaleSquared = 0.1;

/// End-effector error of eq. 15: sqrt(dx^2 + dy^2 + L^2 * dtheta^2), dtheta wrapped to
/// [-pi, pi).
/// @param reached the pose the manipulator reaches. @param target the desired pose.
/// @param length_scale_squared L^2.
double PoseError(const Pose2& reached, const Pose2& target,
                 double length_scale_squared = kDefaultLengthScaleSquared);

}  // namespace densik
