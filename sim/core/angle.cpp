#include "sim/core/angle.hpp"

#include <cmath>
#include <numbers>

namespace tracklab {

double wrap_to_pi(double a) {
  double r = std::remainder(a, 2 * std::numbers::pi);  // [-pi, pi]
  return r <= -std::numbers::pi ? r + 2 * std::numbers::pi : r;
}

Pose2 compose(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.theta), s = std::sin(a.theta);
  return {a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, wrap_to_pi(a.theta + b.theta)};
}

}  // namespace tracklab
