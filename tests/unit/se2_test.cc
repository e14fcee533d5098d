#include "densik/se2.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/LU>

namespace densik {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(WrapAngleTest, MapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(WrapAngle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), -kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), -kPi);
  EXPECT_NEAR(WrapAngle(3 * kPi + 0.25), -kPi + 0.25, 1e-12);
  EXPECT_NEAR(WrapAngle(-7 * kPi / 2), kPi / 2, 1e-12);
  for (double a = -50.0; a < 50.0; a += 0.37) {
    const double w = WrapAngle(a);
    EXPECT_GE(w, -kPi);
    EXPECT_LT(w, kPi);
    EXPECT_NEAR(std::cos(w), std::cos(a), 1e-9);
    EXPECT_NEAR(std::sin(w), std::sin(a), 1e-9);
  }
}

TEST(Pose2Test, CompositionMatchesHomogeneousMatrices) {
  const Pose2 a(1.0, -2.0, 0.7);
  const Pose2 b(-0.3, 0.5, -2.9);
  const Eigen::Matrix3d ab = a.matrix() * b.matrix();
  const Pose2 c = a * b;
  EXPECT_TRUE(c.matrix().isApprox(ab, 1e-12));
  EXPECT_NEAR(c.theta(), WrapAngle(0.7 - 2.9), 1e-12);
}

TEST(Pose2Test, InverseAndBetween) {
  const Pose2 a(3.0, 1.0, 2.5);
  const Pose2 b(-1.0, 4.0, -1.0);
  EXPECT_TRUE((a * a.inverse()).matrix().isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_TRUE(a.Between(b).matrix().isApprox(a.matrix().inverse() * b.matrix(), 1e-12));
  const Eigen::Vector2d p(0.25, -0.5);
  const Eigen::Vector3d h = a.matrix() * Eigen::Vector3d(p.x(), p.y(), 1.0);
  EXPECT_TRUE((a * p).isApprox(h.head<2>(), 1e-12));
}

// Composition wraps the angle sum with one correction and without WrapAngle's slow path. It
// must give what the wrap with that path as a fallback gives, bit for bit, and stay within
// [-pi, pi), at the interval's edges too (Between adds -theta, which is +pi for theta = -pi).
double OneCorrectionThenWrapAngle(double a, double b) {
  double sum = a + b;
  if (sum >= kPi) {
    sum -= 2.0 * kPi;
  } else if (sum < -kPi) {
    sum += 2.0 * kPi;
  }
  return WrapAngle(sum);
}

TEST(Pose2Test, ComposedAnglesNeedNoSecondWrapAtTheEdges) {
  const double below_pi = std::nextafter(kPi, 0.0);
  const double above_minus_pi = std::nextafter(-kPi, 0.0);
  const double edges[] = {-kPi,      above_minus_pi, -kPi / 2, -1e-300, 0.0,
                          1e-300,    kPi / 2,        below_pi, -3.0,    3.0,
                          kPi - 1.0, -kPi + 1.0,     2.0,      -2.0};
  for (const double a : edges) {
    for (const double b : edges) {
      const Pose2 pa(0.0, 0.0, a);
      const Pose2 pb(0.0, 0.0, b);
      ASSERT_EQ(pa.theta(), a);
      const double composed = (pa * pb).theta();
      EXPECT_EQ(composed, OneCorrectionThenWrapAngle(a, b)) << a << " + " << b;
      EXPECT_GE(composed, -kPi);
      EXPECT_LT(composed, kPi);
      const double between = pa.Between(pb).theta();
      EXPECT_EQ(between, OneCorrectionThenWrapAngle(b, -a)) << b << " - " << a;
      EXPECT_GE(between, -kPi);
      EXPECT_LT(between, kPi);
    }
  }
  // Non-finite angles stay non-finite.
  EXPECT_TRUE(std::isnan((Pose2(0.0, 0.0, std::nan("")) * Pose2(0.0, 0.0, 1.0)).theta()));
}

TEST(PoseErrorTest, Equation15WithWrappedAngle) {
  const Pose2 target(1.0, 2.0, kPi - 0.1);
  const Pose2 reached(1.3, 1.6, -kPi + 0.1);  // 0.2 rad apart across the wrap
  const double expected = std::sqrt(0.09 + 0.16 + 0.1 * 0.04);
  EXPECT_NEAR(PoseError(reached, target), expected, 1e-12);
  EXPECT_NEAR(PoseError(reached, target, 1.0), std::sqrt(0.09 + 0.16 + 0.04), 1e-12);
}

// Found by tests/fuzz (put_obstacle_map): the squares overflowed and a far, finite target got an
// infinite error.
TEST(PoseErrorTest, FiniteForFarTargets) {
  const Pose2 reached(3.0, -1.0, 0.5);
  const Pose2 far(1e200, 3e200, 0.5);
  EXPECT_DOUBLE_EQ(PoseError(reached, far), std::hypot(1e200, 3e200));
  EXPECT_DOUBLE_EQ(PoseError(reached, Pose2(-1.5e308, 0.0, 0.5)), 1.5e308 + 3.0);
}

}  // namespace
}  // namespace densik
