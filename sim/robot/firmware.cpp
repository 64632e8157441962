#include "sim/robot/firmware.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <stdexcept>
#include <string>

#include "sim/core/angle.hpp"

namespace tracklab {

namespace sip {

double quantise(double value, double step) {
  return std::round(value / step) * step;
}

double quantise_angle(double theta) {
  // THPOS is a signed count of angle_step; +2048 and -2048 units are the same heading.
  return wrap_to_pi(std::round(wrap_to_pi(theta) / angle_step) * angle_step);
}

}  // namespace sip

namespace {

// Times come from integer servo counts on the caller's side; this absorbs their rounding.
constexpr double kTimeEps = 1e-9;

void require_finite(double v, const char* what) {
  if (!std::isfinite(v))
    throw std::runtime_error(std::string("Firmware: ") + what + " is not finite");
}

// One channel of the trapezoidal profile: moves the set-point toward the target by at most
// accel*dt when speeding up and decel*dt when slowing down; a sign change first brakes to zero.
double profile_step(double sp, double target, double accel, double decel, double dt) {
  if (sp == target) return sp;
  bool toward_zero = (sp > 0 && target < sp) || (sp < 0 && target > sp);
  if (toward_zero) {
    double stop_at = (sp > 0) == (target > 0) ? target : 0.0;  // brake to zero before reversing
    double next = sp > 0 ? std::max(stop_at, sp - decel * dt) : std::min(stop_at, sp + decel * dt);
    return next;
  }
  return target > sp ? std::min(target, sp + accel * dt) : std::max(target, sp - accel * dt);
}

struct Pending {
  double t_effect;
  double value;
};

struct Wheel {
  std::int64_t ticks = 0;         // at the last servo period
  std::int64_t report_ticks = 0;  // at the last report
  double integral = 0;            // duty
  double speed = 0;               // m/s, rim, measured over the last servo period
  double prev_speed = 0;          // m/s, the period before
  int stall_count = 0;            // consecutive servo periods pushing hard without turning
  bool stalled = false;
};

}  // namespace

struct Firmware::State {
  bool enabled = true;
  double battery = 0;
  std::deque<Pending> v_queue, w_queue;
  double v_target = 0, w_target = 0;  // after latency, before the profile
  double v_sp = 0, w_sp = 0;          // profile output
  bool fed = false;                   // a command or keep-alive has arrived
  double last_feed = 0;
  bool watchdog_tripped = false;
  Wheel left, right;
  double x = 0, y = 0, theta = 0;  // odometry, theta unwrapped
  std::int64_t servo_count = 0;
  std::int64_t report_every = 1;  // servo periods per report
  int stall_periods = 1;          // servo periods pushing without turning -> stall
  RobotReport last_report;
};

void Firmware::StateDeleter::operator()(State* s) const {
  delete s;
}

Firmware::Firmware(const FirmwareParams& params) : params_(params), state_(new State) {
  validate(params_, "Firmware");
  State& s = *state_;
  s.battery = params_.battery_voltage;
  s.report_every = std::llround(params_.report_period * params_.servo_rate);
  s.stall_periods =
      std::max(1, static_cast<int>(std::ceil(params_.stall_time * params_.servo_rate - kTimeEps)));
  s.last_report.motors_enabled = true;
  s.last_report.battery = sip::quantise(s.battery, sip::battery_step);
}

void Firmware::command(double t, const Twist2& cmd) {
  require_finite(t, "command time");
  require_finite(cmd.v, "command v");
  require_finite(cmd.w, "command w");
  State& s = *state_;
  s.v_queue.push_back({t + params_.trans_latency, cmd.v});
  s.w_queue.push_back({t + params_.rot_latency, cmd.w});
  keepalive(t);
}

void Firmware::keepalive(double t) {
  require_finite(t, "keep-alive time");
  State& s = *state_;
  s.last_feed = s.fed ? std::max(s.last_feed, t) : t;
  s.fed = true;
  s.watchdog_tripped = false;
}

void Firmware::enable(bool on) {
  State& s = *state_;
  if (on == s.enabled) return;
  s.enabled = on;
  // Both ways the wheels start from rest in the firmware's mind: no stale integral or set-point.
  s.v_sp = s.w_sp = 0;
  s.v_target = s.w_target = 0;
  s.v_queue.clear();
  s.w_queue.clear();
  for (Wheel* w : {&s.left, &s.right}) {
    w->integral = 0;
    w->stall_count = 0;
    w->stalled = false;
  }
}

void Firmware::set_max_speeds(double v_max, double w_max) {
  require_finite(v_max, "maximum speed");
  require_finite(w_max, "maximum rotational speed");
  params_.trans_vel_max = std::clamp(v_max, 0.0, params_.trans_vel_top);
  params_.rot_vel_max = std::clamp(w_max, 0.0, params_.rot_vel_top);
}

void Firmware::set_accelerations(double trans_accel, double trans_decel, double rot_accel,
                                 double rot_decel) {
  for (double a : {trans_accel, trans_decel, rot_accel, rot_decel}) {
    if (!std::isfinite(a) || !(a > 0))
      throw std::runtime_error("Firmware::set_accelerations: expected positive finite values");
  }
  params_.trans_accel = trans_accel;
  params_.trans_decel = trans_decel;
  params_.rot_accel = rot_accel;
  params_.rot_decel = rot_decel;
}

void Firmware::reset_odometry() {
  State& s = *state_;
  s.x = s.y = s.theta = 0;
  s.last_report.odom = {};
}

void Firmware::emergency_stop() {
  State& s = *state_;
  s.v_sp = s.w_sp = 0;
  s.v_target = s.w_target = 0;
  s.v_queue.clear();
  s.w_queue.clear();
}

void Firmware::set_battery(double volts) {
  require_finite(volts, "battery voltage");
  state_->battery = volts;
}

WheelDuty Firmware::servo(double t, const EncoderCounts& counts) {
  require_finite(t, "servo time");
  State& s = *state_;
  const FirmwareParams& p = params_;
  const double dt = servo_period();

  // Commands whose latency has passed reach the profile generator.
  auto drain = [t](std::deque<Pending>& q, double& target) {
    while (!q.empty() && q.front().t_effect <= t + kTimeEps) {
      target = q.front().value;
      q.pop_front();
    }
  };
  drain(s.v_queue, s.v_target);
  drain(s.w_queue, s.w_target);

  if (s.fed && !s.watchdog_tripped && t - s.last_feed >= p.watchdog_timeout - kTimeEps) {
    s.watchdog_tripped = true;
    s.v_target = s.w_target = 0;
    s.v_queue.clear();
    s.w_queue.clear();
  }

  if (s.enabled) {
    double v_goal = std::clamp(s.v_target, -p.trans_vel_max, p.trans_vel_max);
    double w_goal = std::clamp(s.w_target, -p.rot_vel_max, p.rot_vel_max);
    s.v_sp = profile_step(s.v_sp, v_goal, p.trans_accel, p.trans_decel, dt);
    s.w_sp = profile_step(s.w_sp, w_goal, p.rot_accel, p.rot_decel, dt);
  }

  // Encoders: integer tick differences are all the firmware knows of the wheels.
  const double m_per_tick_l = 2 * std::numbers::pi * p.wheel_radius_left / p.encoder_ticks_per_rev;
  const double m_per_tick_r = 2 * std::numbers::pi * p.wheel_radius_right / p.encoder_ticks_per_rev;
  double d_l = static_cast<double>(counts.left - s.left.ticks) * m_per_tick_l;
  double d_r = static_cast<double>(counts.right - s.right.ticks) * m_per_tick_r;
  s.left.ticks = counts.left;
  s.right.ticks = counts.right;
  s.left.prev_speed = s.left.speed;
  s.right.prev_speed = s.right.speed;
  s.left.speed = d_l / dt;
  s.right.speed = d_r / dt;

  // Odometry: each servo period is an arc of constant curvature; its chord is exact for it.
  double ds = 0.5 * (d_l + d_r);
  double dth = (d_r - d_l) / p.wheel_separation;
  double chord = std::abs(dth) < 1e-12 ? ds : ds * std::sin(0.5 * dth) / (0.5 * dth);
  s.x += chord * std::cos(s.theta + 0.5 * dth);
  s.y += chord * std::sin(s.theta + 0.5 * dth);
  s.theta += dth;

  WheelDuty out;
  const double half_b = 0.5 * p.wheel_separation;
  auto pid = [&](Wheel& w, double setpoint) {
    if (!s.enabled) return 0.0;
    double e = setpoint - w.speed;
    // Derivative on the measurement, so set-point steps do not kick the duty.
    double u_pd = p.kp * e - p.kd * (w.speed - w.prev_speed) / dt;
    double integral = std::clamp(w.integral + p.ki * e * dt, -p.max_duty, p.max_duty);
    double u = u_pd + integral;
    // Anti-windup: while saturated, the integral does not grow further into the saturation.
    bool saturated = std::abs(u) > p.max_duty;
    if (!(saturated && (u > 0) == (e > 0))) w.integral = integral;
    return std::clamp(u_pd + w.integral, -p.max_duty, p.max_duty);
  };
  out.left = pid(s.left, s.v_sp - s.w_sp * half_b);
  out.right = pid(s.right, s.v_sp + s.w_sp * half_b);

  auto stall = [&](Wheel& w, double duty) {
    bool pushing = std::abs(duty) >= p.stall_duty - kTimeEps;
    bool turning = std::abs(w.speed) >= p.stall_speed;
    w.stall_count = pushing && !turning ? w.stall_count + 1 : 0;
    w.stalled = w.stall_count >= s.stall_periods;
  };
  stall(s.left, out.left);
  stall(s.right, out.right);

  if (++s.servo_count % s.report_every == 0) {
    RobotReport& r = s.last_report;
    const double window = static_cast<double>(s.report_every) * dt;
    r.t = t;
    r.odom.x = sip::quantise(s.x, sip::position_step);
    r.odom.y = sip::quantise(s.y, sip::position_step);
    r.odom.theta = sip::quantise_angle(s.theta);
    r.v_left = sip::quantise(
        static_cast<double>(s.left.ticks - s.left.report_ticks) * m_per_tick_l / window,
        sip::speed_step);
    r.v_right = sip::quantise(
        static_cast<double>(s.right.ticks - s.right.report_ticks) * m_per_tick_r / window,
        sip::speed_step);
    s.left.report_ticks = s.left.ticks;
    s.right.report_ticks = s.right.ticks;
    r.twist.v = 0.5 * (r.v_left + r.v_right);
    // The SIP carries w itself (ROTVEL, 0.1 deg/s) and a client reads that, not (R - L) / b: the
    // report says what the wire can, or a served run reads another w than the direct one.
    r.twist.w = sip::quantise((r.v_right - r.v_left) / p.wheel_separation, sip::rot_speed_step);
    r.battery = sip::quantise(s.battery, sip::battery_step);
    r.stall_left = s.left.stalled;
    r.stall_right = s.right.stalled;
    r.motors_enabled = s.enabled;
  }
  return out;
}

RobotReport Firmware::report(double t) const {
  (void)t;  // the report is produced on the servo schedule; t is when the host asks
  return state_->last_report;
}

}  // namespace tracklab
