#include "sim/experiment/metrics.hpp"

#include "sim/core/angle.hpp"
#include "sim/core/format.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace tracklab {
namespace {

bool finite(const MeasuredState& m) {
  return m.position.allFinite() && std::isfinite(m.v) && std::isfinite(m.w) &&
         std::isfinite(m.theta);
}

ErrorComponents trapezoid(const ErrorComponents& a, const ErrorComponents& b, double dt) {
  return {0.5 * dt * (a.e_x + b.e_x), 0.5 * dt * (a.e_y + b.e_y), 0.5 * dt * (a.e_v + b.e_v),
          0.5 * dt * (a.e_w + b.e_w)};
}

ErrorComponents& operator+=(ErrorComponents& s, const ErrorComponents& d) {
  s.e_x += d.e_x, s.e_y += d.e_y, s.e_v += d.e_v, s.e_w += d.e_w;
  return s;
}

ErrorComponents map(const ErrorComponents& e, double (*f)(double, double), double arg) {
  return {f(e.e_x, arg), f(e.e_y, arg), f(e.e_v, arg), f(e.e_w, arg)};
}

double square(double e, double) {
  return e * e;
}
double absolute(double e, double) {
  return std::abs(e);
}
double time_abs(double e, double t) {
  return t * std::abs(e);
}
double divide(double e, double t) {
  return e / t;
}

}  // namespace

MetricsAccumulator::Errors MetricsAccumulator::errors(const MetricsSample& s,
                                                      const MeasuredState& m) {
  Errors r;
  r.e = {s.ref.x() - m.position.x(), s.ref.y() - m.position.y(), s.v_ref - m.v, s.w_ref - m.w};
  r.pos_sq = r.e.e_x * r.e.e_x + r.e.e_y * r.e.e_y;
  const double e_theta = wrap_to_pi(s.theta_ref - m.theta);
  r.heading_sq = e_theta * e_theta;
  return r;
}

void MetricsAccumulator::accumulate(Sums& sums, const Errors& prev, const Errors& cur, double t0,
                                    double t1, double dt) {
  sums.sq += trapezoid(map(prev.e, square, 0), map(cur.e, square, 0), dt);
  sums.abs += trapezoid(map(prev.e, absolute, 0), map(cur.e, absolute, 0), dt);
  sums.tabs += trapezoid(map(prev.e, time_abs, t0), map(cur.e, time_abs, t1), dt);
  sums.pos_sq += 0.5 * dt * (prev.pos_sq + cur.pos_sq);
  sums.heading_sq += 0.5 * dt * (prev.heading_sq + cur.heading_sq);
  sums.max_pos = std::max(sums.max_pos, std::sqrt(cur.pos_sq));
}

ErrorIndices MetricsAccumulator::finish(const Sums& sums, const Errors& first, double t_f,
                                        std::size_t n) {
  ErrorIndices r;
  if (n == 0) return r;
  r.max_position_error = sums.max_pos;
  if (t_f == 0) {  // a single sample: the averages' limit as t_f -> 0
    r.ise = map(first.e, square, 0);
    r.rms_position_error = std::sqrt(first.pos_sq);
    r.rms_heading_error = std::sqrt(first.heading_sq);
    return r;
  }
  r.ise = map(sums.sq, divide, t_f);
  r.iae = sums.abs;
  r.itae = sums.tabs;
  r.rms_position_error = std::sqrt(sums.pos_sq / t_f);
  r.rms_heading_error = std::sqrt(sums.heading_sq / t_f);
  return r;
}

void MetricsAccumulator::add(const MetricsSample& s) {
  const std::string where = "metrics: sample " + std::to_string(n_);
  if (!std::isfinite(s.t) || !s.ref.allFinite() || !std::isfinite(s.v_ref) ||
      !std::isfinite(s.w_ref) || !std::isfinite(s.theta_ref) || !std::isfinite(s.v_cmd) ||
      !std::isfinite(s.w_cmd) || !finite(s.seen) || (s.truth && !finite(*s.truth)))
    throw std::runtime_error(where + " (t = " + std::to_string(s.t) + "): non-finite value");
  if (n_ > 0 && !(s.t > prev_.t))
    throw std::runtime_error(where + ": t = " + std::to_string(s.t) +
                             " does not follow the previous t = " + std::to_string(prev_.t));
  if (n_ > 0 && s.truth.has_value() != prev_.truth.has_value())
    throw std::runtime_error(where + ": ground truth present in some samples only");

  Errors seen = errors(s, s.seen);
  Errors truth = s.truth ? errors(s, *s.truth) : Errors{};
  if (n_ == 0) {
    t_first_ = s.t;
    first_seen_ = seen;
    first_truth_ = truth;
    seen_.max_pos = std::sqrt(seen.pos_sq);
    truth_.max_pos = std::sqrt(truth.pos_sq);
  } else {
    double dt = s.t - prev_.t, t0 = prev_.t - t_first_, t1 = s.t - t_first_;
    accumulate(seen_, prev_seen_, seen, t0, t1, dt);
    if (s.truth) accumulate(truth_, prev_truth_, truth, t0, t1, dt);
    cmd_v_sq_ += 0.5 * dt * (prev_.v_cmd * prev_.v_cmd + s.v_cmd * s.v_cmd);
    cmd_w_sq_ += 0.5 * dt * (prev_.w_cmd * prev_.w_cmd + s.w_cmd * s.w_cmd);
    dv_sq_ += (s.v_cmd - prev_.v_cmd) * (s.v_cmd - prev_.v_cmd);
    dw_sq_ += (s.w_cmd - prev_.w_cmd) * (s.w_cmd - prev_.w_cmd);
  }
  if (s.contact && (n_ == 0 || !prev_.contact)) ++collisions_;
  prev_ = s;
  prev_seen_ = seen;
  prev_truth_ = truth;
  ++n_;
}

Metrics MetricsAccumulator::result() const {
  Metrics m;
  m.samples = n_;
  m.t_f = n_ > 0 ? prev_.t - t_first_ : 0;
  m.odometry = finish(seen_, first_seen_, m.t_f, n_);
  if (n_ > 0 && prev_.truth) m.truth = finish(truth_, first_truth_, m.t_f, n_);
  if (n_ == 1) {
    m.effort_v = prev_.v_cmd * prev_.v_cmd;
    m.effort_w = prev_.w_cmd * prev_.w_cmd;
  } else if (n_ > 1) {
    m.effort_v = cmd_v_sq_ / m.t_f;
    m.effort_w = cmd_w_sq_ / m.t_f;
  }
  m.effort_dv = dv_sq_;
  m.effort_dw = dw_sq_;
  m.collisions = collisions_;
  return m;
}

std::string metrics_to_json(const Metrics& m) {
  auto num = [](double x) {
    if (!std::isfinite(x)) throw std::runtime_error("metrics: non-finite value in the result");
    return format_number(x);
  };
  auto comps = [&](const ErrorComponents& e) {
    return "{\"e_x\": " + num(e.e_x) + ", \"e_y\": " + num(e.e_y) + ", \"e_v\": " + num(e.e_v) +
           ", \"e_w\": " + num(e.e_w) + "}";
  };
  // One entry per source: {"truth": X | null, "odometry": Y}.
  auto both = [&](auto field) {
    return std::string("{\"truth\": ") + (m.truth ? field(*m.truth) : std::string("null")) +
           ", \"odometry\": " + field(m.odometry) + "}";
  };
  auto units = [&](const char* x, const char* v, const char* w) {
    return std::string("{\"e_x\": \"") + x + "\", \"e_y\": \"" + x + "\", \"e_v\": \"" + v +
           "\", \"e_w\": \"" + w + "\"}";
  };
  std::string j = "{\n";
  j += "  \"ise\": " + both([&](const ErrorIndices& i) { return comps(i.ise); }) + ",\n";
  j += "  \"iae\": " + both([&](const ErrorIndices& i) { return comps(i.iae); }) + ",\n";
  j += "  \"itae\": " + both([&](const ErrorIndices& i) { return comps(i.itae); }) + ",\n";
  j += "  \"rms_position_error\": " +
       both([&](const ErrorIndices& i) { return num(i.rms_position_error); }) + ",\n";
  j += "  \"max_position_error\": " +
       both([&](const ErrorIndices& i) { return num(i.max_position_error); }) + ",\n";
  j += "  \"rms_heading_error\": " +
       both([&](const ErrorIndices& i) { return num(i.rms_heading_error); }) + ",\n";
  j += "  \"control_effort\": {\"v\": " + num(m.effort_v) + ", \"w\": " + num(m.effort_w) +
       ", \"dv\": " + num(m.effort_dv) + ", \"dw\": " + num(m.effort_dw) + "},\n";
  j += "  \"collisions\": " + std::to_string(m.collisions) + ",\n";
  // deadline_misses counts wall time: 0 for any controller well inside its period, so a
  // simulated run's file stays the same from run to run.
  j += "  \"safety\": {\"clamped_time\": " + num(m.clamped_time) +
       ", \"longest_clamped\": " + num(m.longest_clamped) +
       ", \"longest_clamped_from\": " + num(m.longest_clamped_from) +
       ", \"peak_v_cmd\": " + num(m.peak_v_cmd) + ", \"peak_w_cmd\": " + num(m.peak_w_cmd) +
       ", \"fence_margin\": " + (m.fence_margin ? num(*m.fence_margin) : std::string("null")) +
       ", \"deadline_misses\": " + std::to_string(m.deadline_misses) +
       ", \"stale_reports\": " + std::to_string(m.stale_reports) +
       ", \"most_behind\": " + num(m.most_behind) + ", \"stopped_by\": " +
       (m.stopped_by.empty() ? std::string("null") : json_quoted(m.stopped_by)) + "},\n";
  j += "  \"samples\": " + std::to_string(m.samples) + ",\n";
  j += "  \"t_f\": " + num(m.t_f) + ",\n";
  j += "  \"units\": {\"ise\": " + units("m^2", "m^2/s^2", "rad^2/s^2") +
       ", \"iae\": " + units("m s", "m", "rad") + ", \"itae\": " + units("m s^2", "m s", "rad s") +
       ", \"rms_position_error\": \"m\", \"max_position_error\": \"m\", \"rms_heading_error\": "
       "\"rad\", "
       "\"control_effort\": "
       "{\"v\": \"m^2/s^2\", \"w\": \"rad^2/s^2\", \"dv\": \"m^2/s^2\", \"dw\": \"rad^2/s^2\"}, "
       "\"collisions\": \"count\", \"t_f\": \"s\", \"safety\": {\"clamped_time\": \"s\", "
       "\"longest_clamped\": \"s\", \"longest_clamped_from\": \"s\", \"peak_v_cmd\": \"m/s\", "
       "\"peak_w_cmd\": \"rad/s\", \"fence_margin\": \"m\", \"deadline_misses\": \"count\", "
       "\"stale_reports\": "
       "\"count\", \"most_behind\": \"s\"}},\n";
  j += std::string("  \"interrupted\": ") + (m.interrupted ? "true" : "false") + ",\n";
  j += "  \"error\": " + (m.error.empty() ? std::string("null") : json_quoted(m.error)) + "\n";
  return j + "}\n";
}

}  // namespace tracklab
