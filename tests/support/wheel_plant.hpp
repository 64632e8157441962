// An ideal first-order wheel, w' = (K duty - w) / tau, integrated exactly over each step of
// constant duty: a plant for testing the firmware's speed loop against (not the physics).
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace tracklab::test {

struct WheelPlant {
  double K = 13.7;    // rad/s per unit duty: 12 V / (k_e N) of the profile's motor
  double tau = 0.06;  // s: loaded mechanical time constant of the order of the real drive
  double omega = 0;   // rad/s
  double angle = 0;   // rad
  bool held = false;  // a hand on the wheel: it cannot turn
  void step(double duty, double h) {
    if (held) {
      omega = 0;
      return;
    }
    const double target = K * duty, e = std::exp(-h / tau);
    angle += target * h + (omega - target) * tau * (1 - e);
    omega = target + (omega - target) * e;
  }
  // The encoder count for `ticks_per_rev` ticks a revolution (whole ticks passed).
  std::int64_t ticks(double ticks_per_rev) const {
    return static_cast<std::int64_t>(std::floor(angle * ticks_per_rev / (2 * std::numbers::pi)));
  }
};

}  // namespace tracklab::test
