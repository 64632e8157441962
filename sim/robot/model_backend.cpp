#include "sim/robot/model_backend.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/core/angle.hpp"
#include "sim/robot/firmware.hpp"

namespace tracklab {
namespace {

// Times closer than this (s) are the same instant: commands and steps fall on step boundaries,
// computed as step counts times the step, so only rounding separates them.
constexpr double kSameTime = 1e-9;

// Advances a pose along the arc of constant speeds that covers distance ds and turns dtheta.
void arc(Pose2& p, double ds, double dtheta) {
  if (std::abs(dtheta) > 1e-9) {
    const double r = ds / dtheta;
    p.x += r * (std::sin(p.theta + dtheta) - std::sin(p.theta));
    p.y -= r * (std::cos(p.theta + dtheta) - std::cos(p.theta));
  } else {  // the chord at the mean heading: the arc's limit, without 0/0
    p.x += ds * std::cos(p.theta + dtheta / 2);
    p.y += ds * std::sin(p.theta + dtheta / 2);
  }
  p.theta = wrap_to_pi(p.theta + dtheta);
}

void check_model(const RobotProfile::Fopdt& m) {
  if (!std::isfinite(m.k) || !(m.tau > 0) || !std::isfinite(m.tau) || !(m.t0 >= 0) ||
      !std::isfinite(m.t0))
    throw std::invalid_argument(
        "model backend: a FOPDT model needs a finite k, tau > 0 and t0 >= 0");
}

}  // namespace

bool operator==(const ModelOptions& a, const ModelOptions& b) {
  return a.accel_limits == b.accel_limits && a.report == b.report && a.quantise == b.quantise &&
         a.odometry_noise == b.odometry_noise && a.seed == b.seed && a.step == b.step;
}

FopdtChannel::FopdtChannel(const RobotProfile::Fopdt& model, double accel, double decel)
    : m_(model), accel_(accel), decel_(decel) {
  check_model(model);
  if (!(accel >= 0) || !(decel >= 0))
    throw std::invalid_argument("model backend: acceleration limits must be >= 0");
}

void FopdtChannel::command(double t, double u) {
  // Later commands take effect later (same dead time): the queue stays sorted by time.
  queue_.emplace_back(t + m_.t0, u);
}

void FopdtChannel::halt() {
  queue_.clear();
  y_ = u_ = 0;
}

double FopdtChannel::piece(double u, double h) {
  const double target = m_.k * u;
  double integral = 0;
  const double e = target - y_;
  // The rate of an FOPDT is e / tau; a limit a holds it to a until |e| = a tau, then the
  // exponential takes over. Which limit applies (speeding up or slowing down) is decided at the
  // start of the piece.
  const bool speeding_up = y_ == 0 || (e > 0) == (y_ > 0);
  const double a = speeding_up ? accel_ : decel_;
  if (a > 0 && std::abs(e) > a * m_.tau) {
    const double s = e > 0 ? 1.0 : -1.0;
    const double ramp = (std::abs(e) - a * m_.tau) / a;  // s until the rate limit lets go
    if (ramp >= h) {
      integral = y_ * h + 0.5 * s * a * h * h;
      y_ += s * a * h;
      return integral;
    }
    integral = y_ * ramp + 0.5 * s * a * ramp * ramp;
    y_ = target - s * a * m_.tau;
    h -= ramp;
  }
  const double decay = std::exp(-h / m_.tau);
  integral += target * h + (y_ - target) * m_.tau * (1 - decay);
  y_ = target + (y_ - target) * decay;
  return integral;
}

double FopdtChannel::advance(double t, double h) {
  double integral = 0, at = t;
  const double end = t + h;
  while (true) {
    while (!queue_.empty() && queue_.front().first <= at + kSameTime) {
      u_ = queue_.front().second;
      queue_.pop_front();
    }
    const double next = queue_.empty() ? end : std::min(end, queue_.front().first);
    if (next > at + kSameTime) integral += piece(u_, next - at);
    at = next;
    if (at >= end - kSameTime) break;
  }
  // A change due exactly at the end belongs to the next interval; it is applied there.
  return integral;
}

ModelBackend::ModelBackend(const RobotProfile& profile, const ModelOptions& options,
                           const Pose2& start)
    : fw_(profile.firmware),
      options_(options),
      v_(profile.linear, options.accel_limits ? fw_.trans_accel : 0,
         options.accel_limits ? fw_.trans_decel : 0),
      w_(profile.angular, options.accel_limits ? fw_.rot_accel : 0,
         options.accel_limits ? fw_.rot_decel : 0),
      truth_(start),
      rng_(options.seed) {
  if (!(options.step > 0) || !std::isfinite(options.step))
    throw std::invalid_argument("model.step: expected a step > 0 s");
  if (!(options.odometry_noise >= 0) || !std::isfinite(options.odometry_noise))
    throw std::invalid_argument("model.odometry_noise: expected a number >= 0");
  if (!(fw_.wheel_separation > 0))
    throw std::invalid_argument("model backend: firmware.wheel_separation must be > 0");
  const double n = fw_.report_period / options.step;
  report_steps_ = std::llround(n);
  if (options.report && (report_steps_ < 1 || std::abs(n - report_steps_) > 1e-6))
    throw std::invalid_argument(
        "model.report: firmware.report_period is not a whole number of "
        "model steps (model.step)");
  last_report_ = make_report(fw_.report_period);
}

RobotLimits ModelBackend::limits() const {
  return {fw_.trans_vel_max, fw_.rot_vel_max};
}

RobotReport ModelBackend::read() {
  if (!options_.report) last_report_ = make_report(0);
  return last_report_;
}

void ModelBackend::write(const Twist2& command) {
  if (stopped_) throw std::runtime_error("model backend: write after stop");
  if (!std::isfinite(command.v) || !std::isfinite(command.w))
    throw std::runtime_error("model backend: command is not finite");
  const RobotLimits l = limits();
  v_.command(time(), std::clamp(command.v, -l.v_max, l.v_max));
  w_.command(time(), std::clamp(command.w, -l.w_max, l.w_max));
}

void ModelBackend::advance(double period) {
  if (stopped_) throw std::runtime_error("model backend: advance after stop");
  if (!std::isfinite(period) || period <= 0)
    throw std::runtime_error("model backend: advance needs a period > 0");
  const std::int64_t n = std::llround(period / options_.step);
  for (std::int64_t i = 0; i < n; ++i) step_once();
}

void ModelBackend::stop() noexcept {
  if (stopped_) return;
  stopped_ = true;
  v_.halt();
  w_.halt();
  last_report_.motors_enabled = false;
  last_report_.twist = {};
  last_report_.v_left = last_report_.v_right = 0;
}

void ModelBackend::step_once() {
  const double t = time(), h = options_.step;
  const double ds = v_.advance(t, h);
  const double dtheta = w_.advance(t, h);
  arc(truth_, ds, dtheta);
  const double half = fw_.wheel_separation / 2;
  double left = ds - dtheta * half, right = ds + dtheta * half;
  if (options_.odometry_noise > 0) {
    left += options_.odometry_noise * std::sqrt(std::abs(left)) * gaussian();
    right += options_.odometry_noise * std::sqrt(std::abs(right)) * gaussian();
    arc(odom_, (left + right) / 2, (right - left) / fw_.wheel_separation);
  } else {
    arc(odom_, ds, dtheta);  // the same increments as the truth: odometry is exact
  }
  travel_left_ += left;
  travel_right_ += right;
  ++steps_;
  if (options_.report && steps_ % report_steps_ == 0) {
    last_report_ = make_report(fw_.report_period);
    travel_left_ = travel_right_ = 0;
  }
}

RobotReport ModelBackend::make_report(double window) const {
  RobotReport r;
  r.t = time();
  r.odom = odom_;
  if (window > 0) {  // encoder differences over the report window
    r.v_left = travel_left_ / window;
    r.v_right = travel_right_ / window;
  } else {  // the speeds now
    const double half = fw_.wheel_separation / 2;
    r.v_left = v_.output() - w_.output() * half;
    r.v_right = v_.output() + w_.output() * half;
  }
  if (options_.quantise) {
    r.odom.x = sip::quantise(r.odom.x, sip::position_step);
    r.odom.y = sip::quantise(r.odom.y, sip::position_step);
    r.odom.theta = sip::quantise_angle(r.odom.theta);
    r.v_left = sip::quantise(r.v_left, sip::speed_step);
    r.v_right = sip::quantise(r.v_right, sip::speed_step);
  }
  if (options_.quantise || window > 0) {  // what the firmware reports: speeds from the wheels
    r.twist.v = 0.5 * (r.v_left + r.v_right);
    r.twist.w = (r.v_right - r.v_left) / fw_.wheel_separation;
    if (options_.quantise) r.twist.w = sip::quantise(r.twist.w, sip::rot_speed_step);  // ROTVEL
  } else {
    r.twist = {v_.output(), w_.output()};
  }
  r.battery = fw_.battery_voltage;
  r.motors_enabled = !stopped_;
  return r;
}

double ModelBackend::gaussian() {
  // splitmix64 (a fixed, portable generator: the same seed gives the same draws everywhere)
  // and the Box-Muller transform's cosine branch.
  auto next = [this] {
    std::uint64_t z = (rng_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;  // (0, 1)
  };
  const double u1 = next(), u2 = next();
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
}

}  // namespace tracklab
