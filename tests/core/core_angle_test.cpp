// wrap_to_pi and compose against values worked by hand.
#include <gtest/gtest.h>

#include <numbers>

#include "sim/core/angle.hpp"

namespace tracklab {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Angle, WrapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrap_to_pi(kPi), kPi);   // (-pi, pi]: pi stays
  EXPECT_DOUBLE_EQ(wrap_to_pi(-kPi), kPi);  // -pi maps to pi
  EXPECT_NEAR(wrap_to_pi(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(wrap_to_pi(2 * kPi - 0.2), -0.2, 1e-15);
  EXPECT_NEAR(wrap_to_pi(-7 * kPi / 2), kPi / 2, 1e-14);
}

TEST(Angle, ComposeMovesThenTurns) {
  // A robot at (1, 2) facing +y (pi/2) that moved 0.5 m forward and 0.1 m to its left, turning
  // by pi/2 more: forward is +y, left is -x, so (1 - 0.1, 2 + 0.5), heading pi.
  const Pose2 p = compose({1, 2, kPi / 2}, {0.5, 0.1, kPi / 2});
  EXPECT_NEAR(p.x, 0.9, 1e-15);
  EXPECT_NEAR(p.y, 2.5, 1e-15);
  EXPECT_NEAR(p.theta, kPi, 1e-15);
  // The heading is wrapped: 3 pi / 4 + 3 pi / 4 = 3 pi / 2 -> -pi / 2.
  EXPECT_NEAR(compose({0, 0, 3 * kPi / 4}, {0, 0, 3 * kPi / 4}).theta, -kPi / 2, 1e-15);
}

}  // namespace
}  // namespace tracklab
