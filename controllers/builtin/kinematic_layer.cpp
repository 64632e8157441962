#include "controllers/builtin/kinematic_layer.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace tracklab::builtin {

double wrap_to_pi(double a) {
  double r = std::remainder(a, 2 * std::numbers::pi);  // [-pi, pi]
  return r <= -std::numbers::pi ? r + 2 * std::numbers::pi : r;
}

double saturate(double x, double limit) {
  return std::clamp(x, -limit, limit);
}

double Predictor::push(double value, Estimate estimate) {
  if (angle_ && count_ > 0) value = h_[0] + wrap_to_pi(value - h_[0]);
  h_[2] = h_[1];
  h_[1] = h_[0];
  h_[0] = value;
  if (count_ < 3) ++count_;
  const double x0 = h_[0], x1 = h_[1], x2 = h_[2];
  if (estimate == Estimate::eq17 && count_ >= 2) return 2 * x0 - x1;
  if (estimate == Estimate::eq18 && count_ >= 3) return x0 + (x0 - x1) + (x0 - 2 * x1 + x2) / 2;
  return x0;
}

void KinematicLayer::configure(const KinematicGains& gains, double T, double v_max, double w_max) {
  gains_ = gains;
  T_ = T;
  v_max_ = v_max;
  w_max_ = w_max;
  reset();
}

KinematicRefs KinematicLayer::step(const tl_controller_input& in) {
  const double e_x = in.x_ref[0] - in.x;
  const double e_y = in.y_ref[0] - in.y;
  const double dx = in.x_ref[1] - gains_.k_x * e_x - in.x;
  const double dy = in.y_ref[1] - gains_.k_y * e_y - in.y;
  // atan2(0, 0) would turn a robot that is exactly where it must be towards +x; hold the last
  // heading instead (or the robot's own before any history).
  double theta_ez = std::atan2(dy, dx);
  if (std::hypot(dx, dy) < 1e-12) theta_ez = theta_ez_.last_or(in.theta);
  KinematicRefs r;
  const double next = theta_ez_.push(theta_ez, gains_.theta_ez_estimate);
  r.theta_ez = theta_ez_.last();
  r.e_theta = wrap_to_pi(r.theta_ez - in.theta);
  const double c = std::cos(in.theta), s = std::sin(in.theta);
  r.v_ez = saturate((dx * c + dy * s) / T_, v_max_);
  r.w_ez = saturate(wrap_to_pi(next - gains_.k_theta * r.e_theta - in.theta) / T_, w_max_);
  return r;
}

}  // namespace tracklab::builtin
