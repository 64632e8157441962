#include "sim/experiment/safety.hpp"

#include <algorithm>
#include <charconv>
#include <limits>
#include <stdexcept>
#include <vector>

#include "sim/core/format.hpp"
#include "sim/experiment/trajectory.hpp"

namespace tracklab {

namespace {

bool positive_or_none(double x) {
  return x > 0 && !std::isnan(x);
}

std::string num(double x) {
  return std::isfinite(x) ? format_number(x) : std::string(x > 0 ? "inf" : "-inf");
}

// |x| <= cap, the sign kept.
double clamp_abs(double x, double cap) {
  return std::clamp(x, -cap, cap);
}

}  // namespace

void check_limits(const CommandLimits& l, const RobotLimits& robot) {
  const struct {
    const char* key;
    double value;
    const char* unit;
  } caps[] = {{"limits.max_v", l.v_max, "m/s"},
              {"limits.max_w", l.w_max, "rad/s"},
              {"limits.max_accel", l.accel, "m/s^2"},
              {"limits.max_alpha", l.alpha, "rad/s^2"}};
  for (const auto& c : caps)
    if (!positive_or_none(c.value))
      throw std::runtime_error(std::string(c.key) + ": expected a number > 0 " + c.unit + ", got " +
                               num(c.value));
  if (!(l.soft_start >= 0) || !std::isfinite(l.soft_start))
    throw std::runtime_error("limits.soft_start: expected a number >= 0 s, got " +
                             num(l.soft_start));
  // A cap the robot cannot reach is a mistake in the units or the number, not a cap.
  if (std::isfinite(l.v_max) && l.v_max > robot.v_max)
    throw std::runtime_error("limits.max_v: " + num(l.v_max) +
                             " m/s is above the robot's top speed " + num(robot.v_max) +
                             " m/s (expected a cap at or below it)");
  if (std::isfinite(l.w_max) && l.w_max > robot.w_max)
    throw std::runtime_error("limits.max_w: " + num(l.w_max) +
                             " rad/s is above the robot's top rotational speed " +
                             num(robot.w_max) + " rad/s (expected a cap at or below it)");
}

CommandLimits effective_limits(const CommandLimits& l, const RobotLimits& robot) {
  CommandLimits e = l;
  if (robot.v_max > 0) e.v_max = std::min(e.v_max, robot.v_max);
  if (robot.w_max > 0) e.w_max = std::min(e.w_max, robot.w_max);
  return e;
}

RobotLimits capped(const RobotLimits& robot, const CommandLimits& l) {
  return {std::min(robot.v_max, l.v_max), std::min(robot.w_max, l.w_max)};
}

CommandLimiter::CommandLimiter(const CommandLimits& limits) : limits_(limits) {}

Twist2 CommandLimiter::caps_at(double t) const {
  // The ramp scales finite caps only: an unset cap stays unset (0 * inf is no cap of 0).
  const double f = limits_.soft_start > 0 ? std::clamp(t / limits_.soft_start, 0.0, 1.0) : 1.0;
  auto ramp = [f](double cap) { return std::isfinite(cap) ? f * cap : cap; };
  return {ramp(limits_.v_max), ramp(limits_.w_max)};
}

Twist2 CommandLimiter::apply(double t, double dt, const Twist2& wanted) {
  if (!std::isfinite(wanted.v) || !std::isfinite(wanted.w)) {
    clamped_ = false;
    return wanted;
  }
  const Twist2 cap = caps_at(t);
  Twist2 out{clamp_abs(wanted.v, cap.v), clamp_abs(wanted.w, cap.w)};
  // Only a step beyond the rate is changed: within it the command goes out bit for bit.
  auto rate = [dt](double& x, double last, double per_s) {
    const double step = per_s * dt;
    if (dt > 0 && std::abs(x - last) > step) x = last + clamp_abs(x - last, step);
  };
  rate(out.v, last_.v, limits_.accel);
  rate(out.w, last_.w, limits_.alpha);
  // Held at a speed cap counts too: a controller configured with the caps as its limits sits
  // on them rather than asking for more.
  auto at_cap = [](double x, double c) { return c > 0 && std::isfinite(c) && std::abs(x) >= c; };
  clamped_ = out.v != wanted.v || out.w != wanted.w || at_cap(out.v, cap.v) || at_cap(out.w, cap.w);
  last_ = out;
  return out;
}

void SaturationWatch::add(double t, double dt, bool clamped) {
  if (!clamped) {
    run_ = 0;
    return;
  }
  if (run_ == 0) run_from_ = t;
  run_ += dt;
  total_ += dt;
  if (run_ > longest_) {
    longest_ = run_;
    longest_from_ = run_from_;
  }
}

double Fence::margin(double x, double y) const {
  return std::min({x - x0, x1 - x, y - y0, y1 - y});
}

Fence parse_fence(const std::string& text, const std::string& what) {
  std::vector<double> v;
  const char* p = text.data();
  const char* end = p + text.size();
  while (p <= end) {
    const char* comma = std::find(p, end, ',');
    double x = 0;
    const char* b = p;
    if (b != comma && *b == '+') ++b;
    const auto [stop, ec] = std::from_chars(b, comma, x);
    if (b == comma || ec != std::errc() || stop != comma || !std::isfinite(x))
      throw std::runtime_error(what + ": expected X0,Y0,X1,Y1 (four numbers, m), got '" + text +
                               "'");
    v.push_back(x);
    p = comma + 1;
  }
  if (v.size() != 4)
    throw std::runtime_error(what + ": expected X0,Y0,X1,Y1 (four numbers, m), got '" + text + "'");
  const Fence f{v[0], v[1], v[2], v[3]};
  if (!(f.x0 < f.x1) || !(f.y0 < f.y1))
    throw std::runtime_error(what + ": expected X0 < X1 and Y0 < Y1, got '" + text + "'");
  return f;
}

std::string format_fence(const Fence& f) {
  return format_number(f.x0) + "," + format_number(f.y0) + "," + format_number(f.x1) + "," +
         format_number(f.y1);
}

Fence fence_around(const Trajectory& reference, double duration, double step, double margin) {
  double x0 = HUGE_VAL, y0 = HUGE_VAL, x1 = -HUGE_VAL, y1 = -HUGE_VAL;
  const auto n = static_cast<long long>(std::ceil(duration / step - 1e-9));
  for (long long k = 0; k <= n; ++k) {
    const Eigen::Vector2d p = reference.position(std::min(duration, static_cast<double>(k) * step));
    x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
  }
  return {x0 - margin, y0 - margin, x1 + margin, y1 + margin};
}

DeadlineWatch::DeadlineWatch(double budget, int in_a_row)
    : budget_(budget), in_a_row_(static_cast<std::size_t>(std::max(1, in_a_row))) {}

bool DeadlineWatch::record(double seconds) {
  worst_ = std::max(worst_, seconds);
  if (seconds > budget_) {
    ++misses_;
    longest_run_ = std::max(longest_run_, ++run_);
  } else {
    run_ = 0;
  }
  return stop();
}

}  // namespace tracklab
