#include "sim/angle.hpp"

#include <cmath>
#include <numbers>

namespace tracklab {

double wrap_to_pi(double a) {
  double r = std::remainder(a, 2 * std::numbers::pi);  // [-pi, pi]
  return r <= -std::numbers::pi ? r + 2 * std::numbers::pi : r;
}

}  // namespace tracklab
