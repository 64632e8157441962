#include "sim/calibrate/fit.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <limits>
#include <stdexcept>
#include <thread>

#include "sim/core/angle.hpp"
#include "sim/core/format.hpp"

namespace tracklab::calibrate {

const std::vector<ParamSpec>& parameter_specs() {
  // Bounds: the physically plausible span for a Pioneer-class robot, wide enough for a worn or
  // reconfigured one (accelerations a third to ten times the defaults, latencies to half a
  // second). min_step: a latency acts in whole servo ticks (5 ms at 200 Hz), so its secant step
  // spans two.
  static const std::vector<ParamSpec> specs = {
      {"firmware.trans_latency", 0, 0.5, 0.1, 0.01, "s", true},
      {"firmware.rot_latency", 0, 0.5, 0.1, 0.01, "s", true},
      {"firmware.trans_accel", 0.05, 3, 0.3, 0.003, "m/s^2", true},
      {"firmware.trans_decel", 0.05, 3, 0.3, 0.003, "m/s^2", true},
      {"firmware.rot_accel", 0.2, 15, 1.75, 0.02, "rad/s^2", true},
      {"firmware.rot_decel", 0.2, 15, 1.75, 0.02, "rad/s^2", true},
      // The wheel loop and the motor behind it: freed only on request. At the 10 Hz report they
      // act on the traces by a few mm/s, and the firmware plant (no body) fits them to its own
      // missing inertia; bench/calibrate shows them off their truth with the traces matched.
      {"firmware.kp", 0.2, 40, 4, 0.04, "duty per m/s", false},
      {"firmware.ki", 1, 400, 40, 0.4, "duty per m", false},
      {"motor.torque_constant", 0.005, 0.1, 0.023, 0.0002, "N m/A", false},
      {"motor.current_limit", 0.5, 40, 4, 0.04, "A", true},
      {"firmware.kd", 0, 1, 0.01, 0.001, "duty per m/s^2", false},
      {"motor.resistance", 0.1, 5, 0.7, 0.007, "ohm", false},
      {"motor.viscous_friction", 0, 0.1, 0.002, 0.0001, "N m s/rad", false},
      {"motor.gear_efficiency", 0.3, 1, 0.73, 0.007, "fraction", false},
      // The body, Bullet stage only. The drive geometry shows in ground truth alone, and its
      // secant step is min_step (0.1 %) alone: 2 % of a tyre would leave the other one in the
      // air (the robot's drive wheels stand level within 2 mm).
      {"body.wheel_radius_left", 0.05, 0.2, 0.01, 1e-4, "m", false},
      {"body.wheel_radius_right", 0.05, 0.2, 0.01, 1e-4, "m", false},
      {"body.wheel_separation", 0.1, 1, 0.03, 3e-4, "m", false},
      // Mass, payload offset and friction act through dynamics the wheel loop hides: on the
      // reports (whole mm/s, a tenth of a degree) a staircase in them, whose slope a 2 % secant
      // misreads as a sharp optimum (a 5 kg payload fitted as 2.1 kg, SE 0.1 kg, on a short
      // plan). The secant step is half their scale: the staircase's true slope.
      {"body.payload_mass", 0, 30, 2, 1, "kg", false},
      {"body.payload_x", -0.25, 0.25, 0.05, 0.025, "m", false},
      {"body.tyre_friction", 0.1, 2, 0.5, 0.25, "coefficient", false},
      {"body.caster_friction", 0, 0.3, 0.01, 0.005, "N m", false},
  };
  return specs;
}

std::vector<ParamSpec> parse_params(const std::string& list) {
  std::vector<ParamSpec> out;
  std::string known;
  for (const ParamSpec& s : parameter_specs()) {
    known += (known.empty() ? "" : ", ") + s.key;
    if ((list.empty() || list == "default") && s.by_default) out.push_back(s);
  }
  if (list.empty() || list == "default") return out;
  for (const std::string& key : split(list, ',')) {
    if (key == "default") {  // the default set among other keys
      for (const ParamSpec& s : parameter_specs())
        if (s.by_default) out.push_back(s);
      continue;
    }
    if (key.starts_with("firmware.wheel_radius") || key == "firmware.wheel_separation")
      throw std::invalid_argument(
          "--params: " + key +
          ": what the firmware believes is the robot's configuration (its odometry counts with "
          "it), not a fit; the radii and track the robot really has are body.wheel_radius_left, "
          "body.wheel_radius_right and body.wheel_separation, fitted against ground truth "
          "(--truth)");
    bool found = false;
    for (const ParamSpec& s : parameter_specs())
      if (s.key == key) {
        for (const ParamSpec& o : out)
          if (o.key == key) throw std::invalid_argument("--params: " + key + " is given twice");
        out.push_back(s);
        found = true;
      }
    if (!found)
      throw std::invalid_argument("--params: unknown parameter '" + key + "' (expected some of " +
                                  known + ", or default)");
  }
  if (out.empty()) throw std::invalid_argument("--params: expected at least one parameter");
  return out;
}

bool is_body_param(const std::string& key) {
  return key.starts_with("body.");
}
bool needs_truth(const std::string& key) {
  return key.starts_with("body.wheel_radius") || key == "body.wheel_separation";
}

namespace {

// A simulated robot as the fit varies it: the profile and the body.
struct Model {
  RobotProfile profile;
  Body body;
};

// The body keys in SI against the URDF's geometry `g`.
double get_body(const Body& b, const DriveGeometry& g, const std::string& key) {
  if (key == "body.wheel_radius_left") return g.wheel_radius_left * b.wheel_radius_scale_left;
  if (key == "body.wheel_radius_right") return g.wheel_radius_right * b.wheel_radius_scale_right;
  if (key == "body.wheel_separation") return g.wheel_separation * b.track_scale;
  if (key == "body.payload_mass") return b.payload_mass;
  if (key == "body.payload_x") return b.payload_x;
  if (key == "body.tyre_friction") return b.tyre_friction;
  if (key == "body.caster_friction")
    return b.caster_friction < 0 ? g.caster_friction : b.caster_friction;
  throw std::invalid_argument("calibrate: no parameter " + key);
}

void set_body(Body& b, const DriveGeometry& g, const std::string& key, double v) {
  if (key == "body.wheel_radius_left")
    b.wheel_radius_scale_left = v / g.wheel_radius_left;
  else if (key == "body.wheel_radius_right")
    b.wheel_radius_scale_right = v / g.wheel_radius_right;
  else if (key == "body.wheel_separation")
    b.track_scale = v / g.wheel_separation;
  else if (key == "body.payload_mass")
    b.payload_mass = v;
  else if (key == "body.payload_x")
    b.payload_x = v;
  else if (key == "body.tyre_friction")
    b.tyre_friction = v;
  else if (key == "body.caster_friction")
    b.caster_friction = v;
  else
    throw std::invalid_argument("calibrate: no parameter " + key);
}

double get_number(const RobotProfile& p, const std::string& key) {
  // The keys of parameter_specs(); set_profile_number writes them.
  if (key == "firmware.trans_latency") return p.firmware.trans_latency;
  if (key == "firmware.rot_latency") return p.firmware.rot_latency;
  if (key == "firmware.trans_accel") return p.firmware.trans_accel;
  if (key == "firmware.trans_decel") return p.firmware.trans_decel;
  if (key == "firmware.rot_accel") return p.firmware.rot_accel;
  if (key == "firmware.rot_decel") return p.firmware.rot_decel;
  if (key == "firmware.kp") return p.firmware.kp;
  if (key == "firmware.ki") return p.firmware.ki;
  if (key == "firmware.kd") return p.firmware.kd;
  if (key == "motor.torque_constant") return p.motor.torque_constant;
  if (key == "motor.current_limit") return p.motor.current_limit;
  if (key == "motor.resistance") return p.motor.resistance;
  if (key == "motor.viscous_friction") return p.motor.viscous_friction;
  if (key == "motor.gear_efficiency") return p.motor.gear_efficiency;
  throw std::invalid_argument("calibrate: no parameter " + key);
}

double huber(double r, double d) {
  const double a = std::abs(r);
  return a <= d ? 0.5 * r * r : d * (a - 0.5 * d);
}

using clock_type = std::chrono::steady_clock;
double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

// f(0) ... f(n - 1) on `jobs` threads (0: one per core; at most n), each index on its own: the
// results (written by f to its own index's slot) do not depend on the thread count. The first
// exception by index is rethrown once all are done.
void parallel_for(unsigned jobs, std::size_t n, const std::function<void(std::size_t)>& f) {
  if (jobs == 0) jobs = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t threads = std::min<std::size_t>(jobs, n);
  std::vector<std::exception_ptr> errors(n);
  auto work = [&](std::atomic<std::size_t>& next) {
    for (std::size_t i = next++; i < n; i = next++) {
      try {
        f(i);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  std::atomic<std::size_t> next = 0;
  if (threads <= 1) {
    work(next);
  } else {
    std::vector<std::jthread> pool;
    for (std::size_t t = 0; t < threads; ++t) pool.emplace_back([&] { work(next); });
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

// The problem over the free parameters, in scaled units (value / scale).
class Problem {
 public:
  Problem(const Model& nominal, const DriveGeometry& urdf, const std::vector<CommandLog>& logs,
          const FitOptions& options)
      : nominal_(nominal), urdf_(urdf), logs_(logs), opt_(options) {}

  double value(const Model& m, const std::string& key) const {
    return is_body_param(key) ? get_body(m.body, urdf_, key) : get_number(m.profile, key);
  }
  void set(Model& m, const std::string& key, double v) const {
    if (is_body_param(key))
      set_body(m.body, urdf_, key, v);
    else
      set_profile_number(m.profile, key, v);
  }

  Model model_at(const std::vector<ParamSpec>& free, const Eigen::VectorXd& x) const {
    Model m = nominal_;
    for (std::size_t i = 0; i < free.size(); ++i)
      set(m, free[i].key, x[static_cast<Eigen::Index>(i)] * free[i].scale);
    return m;
  }

  // Every log's whitened residuals at the model, stacked.
  Eigen::VectorXd stacked(const Model& m, Plant plant) {
    std::vector<Eigen::VectorXd> parts;
    Eigen::Index n = 0;
    for (const CommandLog& log : logs_) {
      std::vector<Pose2> truth;
      const bool with_truth = plant == Plant::bullet && !log.truth.empty();
      const auto sim = replay(m.profile, log, plant, m.body, with_truth ? &truth : nullptr);
      parts.push_back(residuals(log, sim, opt_, with_truth ? &truth : nullptr));
      n += parts.back().size();
    }
    Eigen::VectorXd r(n);
    Eigen::Index at = 0;
    for (const auto& part : parts) r.segment(at, part.size()) = part, at += part.size();
    ++evaluations_;
    return r;
  }

  double cost(const Eigen::VectorXd& r) const {
    double c = 0;
    for (Eigen::Index i = 0; i < r.size(); ++i) c += huber(r[i], opt_.huber);
    return c;
  }

  // BOBYQA over the parameters `which` (indices into `free`; the others held) from x on
  // `plant`; returns x with them at the best point seen.
  Eigen::VectorXd minimise(const std::vector<ParamSpec>& free, const Eigen::VectorXd& x0,
                           const std::vector<std::size_t>& which, Plant plant, int budget,
                           double initial_step) {
    const unsigned n = static_cast<unsigned>(which.size());
    if (n == 0 || budget <= 0) return x0;
    std::vector<double> lo(n), hi(n), step(n);
    for (unsigned i = 0; i < n; ++i) {
      lo[i] = free[which[i]].lo / free[which[i]].scale;
      hi[i] = free[which[i]].hi / free[which[i]].scale;
    }
    struct Data {
      Problem* self;
      const std::vector<ParamSpec>* free;
      const std::vector<std::size_t>* which;
      Eigen::VectorXd x;  // the full point; `which` entries overwritten per evaluation
      Plant plant;
      double best;
      std::vector<double> best_v;
      int evaluations;  // this search's own (others may run beside it on other threads)
    } data{this, &free, &which, x0, plant, std::numeric_limits<double>::infinity(), {}, 0};
    data.best_v.resize(n);
    for (unsigned i = 0; i < n; ++i)
      data.best_v[i] = std::clamp(x0[static_cast<Eigen::Index>(which[i])], lo[i], hi[i]);
    auto objective = [](const std::vector<double>& v, std::vector<double>&, void* d) {
      auto* data = static_cast<Data*>(d);
      ++data->evaluations;
      Eigen::VectorXd xv = data->x;
      for (std::size_t i = 0; i < v.size(); ++i)
        xv[static_cast<Eigen::Index>((*data->which)[i])] = v[i];
      double c = 0;
      try {
        c = data->self->cost(
            data->self->stacked(data->self->model_at(*data->free, xv), data->plant));
      } catch (const std::invalid_argument&) {
        c = 1e300;  // outside what the profile accepts: the search backs off
      } catch (const std::runtime_error&) {
        c = 1e300;  // a body that cannot stand (one tyre far larger than the other): likewise
      }
      if (c < data->best) data->best = c, data->best_v = v;
      return c;
    };
    // No tolerance on the cost (a plateau would stop the search): BOBYQA stops when its trust
    // region has shrunk, and is restarted from the best point with a smaller fresh region while
    // that still improves, within the budget.
    int left = budget;
    double last_best = std::numeric_limits<double>::infinity();
    for (int restart = 0; restart < 6 && left > static_cast<int>(2 * n + 2); ++restart) {
      nlopt::opt opt(n >= 2 ? nlopt::LN_BOBYQA : nlopt::LN_COBYLA, n);
      opt.set_lower_bounds(lo);
      opt.set_upper_bounds(hi);
      opt.set_maxeval(left);
      opt.set_xtol_rel(1e-4);
      for (unsigned i = 0; i < n; ++i)
        step[i] = std::min(initial_step, 0.45 * (hi[i] - lo[i])) * std::pow(0.6, restart);
      opt.set_initial_step(step);
      opt.set_min_objective(objective, &data);
      const int before = data.evaluations;
      std::vector<double> start = data.best_v;
      double f = 0;
      try {
        opt.optimize(start, f);
      } catch (const nlopt::roundoff_limited&) {
      } catch (const nlopt::forced_stop&) {
      }
      left -= data.evaluations - before;
      if (!(data.best < last_best * (1 - 1e-6))) break;
      last_best = data.best;
    }
    Eigen::VectorXd out = x0;
    for (unsigned i = 0; i < n; ++i) out[static_cast<Eigen::Index>(which[i])] = data.best_v[i];
    return out;
  }

  // A latency acts in whole servo ticks: the cost is a staircase in it, which a local search
  // cannot climb out of, and along its channel a longer latency trades against faster ramps. So
  // the latencies live on the tick grid (the middle of each tick's plateau) and are searched
  // there, the classic dead-time scan: each candidate tick within `reach` of the current one
  // (every `stride`-th tick of the range when reach is 0) scored after its own channel's
  // accelerations are refitted to it with `inner` evaluations (none: scored as it is). Returns x
  // at the best ticks.
  Eigen::VectorXd scan_latencies(const std::vector<ParamSpec>& free, Eigen::VectorXd x, Plant plant,
                                 double tick, int reach, int inner, int stride = 1) {
    for (std::size_t i = 0; i < free.size(); ++i) {
      if (!is_latency(free[i])) continue;
      const auto c = static_cast<Eigen::Index>(i);
      const double s = free[i].scale;
      // The channel's other firmware parameters: firmware.trans_* or firmware.rot_*.
      const std::string channel = free[i].key.substr(0, free[i].key.find('_') + 1);
      std::vector<std::size_t> partners;
      for (std::size_t j = 0; j < free.size(); ++j)
        if (j != i && !is_latency(free[j]) && free[j].key.starts_with(channel))
          partners.push_back(j);
      const long here = std::lround(std::floor(x[c] * s / tick));
      const long top = static_cast<long>(std::floor(free[i].hi / tick - 0.5));
      const long lo = reach > 0 ? std::max(0L, here - reach) : 0;
      const long hi = reach > 0 ? std::min(top, here + reach) : top;
      // Each candidate on its own (in parallel), the best taken in tick order.
      std::vector<long> ticks;
      for (long k = lo; k <= hi; k += stride) ticks.push_back(k);
      std::vector<Eigen::VectorXd> xs(ticks.size(), x);
      std::vector<double> costs(ticks.size());
      parallel_for(opt_.jobs, ticks.size(), [&](std::size_t n) {
        xs[n][c] = on_tick(ticks[n], tick, free[i]) / s;
        if (inner > 0) xs[n] = minimise(free, xs[n], partners, plant, inner, 0.1);
        costs[n] = cost(stacked(model_at(free, xs[n]), plant));
      });
      double best = std::numeric_limits<double>::infinity();
      Eigen::VectorXd best_x = x;
      for (std::size_t n = 0; n < ticks.size(); ++n)
        if (costs[n] < best) best = costs[n], best_x = xs[n];
      x = best_x;
    }
    return x;
  }

  static bool is_latency(const ParamSpec& s) { return s.key.ends_with("_latency"); }
  // The middle of tick k's plateau: every latency in (k tick, (k + 1) tick] acts on one tick.
  static double on_tick(long k, double tick, const ParamSpec& s) {
    return std::clamp((static_cast<double>(k) + 0.5) * tick, s.lo, s.hi);
  }

  // Secant Jacobian of the stacked residuals at x (forward steps of at least min_step).
  Eigen::MatrixXd jacobian(const std::vector<ParamSpec>& free, const Eigen::VectorXd& x,
                           const Eigen::VectorXd& r0, Plant plant) {
    Eigen::MatrixXd J(r0.size(), static_cast<Eigen::Index>(free.size()));
    parallel_for(opt_.jobs, free.size(), [&](std::size_t i) {
      const auto c = static_cast<Eigen::Index>(i);
      double h = std::max(needs_truth(free[i].key) ? 0 : 0.02 * std::abs(x[c]),
                          free[i].min_step / free[i].scale);
      // Step inward at an upper bound.
      if (x[c] + h > free[i].hi / free[i].scale) h = -h;
      Eigen::VectorXd xh = x;
      xh[c] += h;
      J.col(c) = (stacked(model_at(free, xh), plant) - r0) / h;
    });
    return J;
  }

  int evaluations() const { return evaluations_; }
  void reset_evaluations() { evaluations_ = 0; }

 private:
  const Model& nominal_;
  const DriveGeometry& urdf_;
  const std::vector<CommandLog>& logs_;
  const FitOptions& opt_;
  std::atomic<int> evaluations_ = 0;
};

// A path of one pose per row at robot time t, linear between the rows around it (the heading
// along its shorter way): the kinematic recount's, read at the measured poses' times.
Pose2 simulated_truth_at(const CommandLog& log, const std::vector<Pose2>& truth, double t) {
  const auto& rows = log.rows;
  auto it = std::upper_bound(rows.begin(), rows.end(), t,
                             [](double v, const LogRow& r) { return v < r.t; });
  const std::size_t k1 =
      std::min<std::size_t>(static_cast<std::size_t>(it - rows.begin()), rows.size() - 1);
  const std::size_t k0 = k1 == 0 ? 0 : k1 - 1;
  if (k0 == k1 || !(rows[k1].t > rows[k0].t)) return truth[k1];
  const double a = std::clamp((t - rows[k0].t) / (rows[k1].t - rows[k0].t), 0.0, 1.0);
  const Pose2& p = truth[k0];
  const Pose2& q = truth[k1];
  return {p.x + a * (q.x - p.x), p.y + a * (q.y - p.y),
          wrap_to_pi(p.theta + a * wrap_to_pi(q.theta - p.theta))};
}

// The true path the recorded odometry implies for a robot whose wheels have radii rl, rr and
// whose track is b (m) while its firmware believes f's: each report's increment split into the
// wheels' believed travel, each scaled by its true radius, recombined on the true track. One
// pose per row, from the origin.
std::vector<Pose2> recount(const CommandLog& log, const FirmwareParams& f, double rl, double rr,
                           double b) {
  std::vector<Pose2> out;
  out.reserve(log.rows.size());
  Pose2 p;
  out.push_back(p);
  for (std::size_t k = 1; k < log.rows.size(); ++k) {
    const Pose2& a = log.rows[k - 1].report.odom;
    const Pose2& c = log.rows[k].report.odom;
    const double dth = wrap_to_pi(c.theta - a.theta), mid = a.theta + dth / 2;
    const double ds = (c.x - a.x) * std::cos(mid) + (c.y - a.y) * std::sin(mid);
    const double dl = (ds - dth * f.wheel_separation / 2) * rl / f.wheel_radius_left;
    const double dr = (ds + dth * f.wheel_separation / 2) * rr / f.wheel_radius_right;
    const double s = (dl + dr) / 2, th = (dr - dl) / b;
    p.x += s * std::cos(p.theta + th / 2);
    p.y += s * std::sin(p.theta + th / 2);
    p.theta = wrap_to_pi(p.theta + th);
    out.push_back(p);
  }
  return out;
}

// The drive geometry (`which` of `free`, all needs_truth keys) that best explains the measured
// poses by recount(): BOBYQA on the whitened truth residuals, from x.
Eigen::VectorXd kinematic_geometry(const std::vector<CommandLog>& logs, const FirmwareParams& f,
                                   const std::vector<ParamSpec>& free, Eigen::VectorXd x,
                                   const std::vector<std::size_t>& which, const FitOptions& o) {
  struct Data {
    const std::vector<CommandLog>* logs;
    const FirmwareParams* f;
    const std::vector<ParamSpec>* free;
    const std::vector<std::size_t>* which;
    Eigen::VectorXd x;
    const FitOptions* o;
  } data{&logs, &f, &free, &which, x, &o};
  auto objective = [](const std::vector<double>& v, std::vector<double>&, void* p) {
    const Data& d = *static_cast<Data*>(p);
    const auto g = [&] {
      double r[3] = {d.f->wheel_radius_left, d.f->wheel_radius_right, d.f->wheel_separation};
      for (std::size_t j = 0; j < d.which->size(); ++j) {
        const ParamSpec& s = (*d.free)[(*d.which)[j]];
        r[s.key == "body.wheel_radius_left"    ? 0
          : s.key == "body.wheel_radius_right" ? 1
                                               : 2] = v[j] * s.scale;
      }
      return std::array<double, 3>{r[0], r[1], r[2]};
    }();
    double c = 0;
    for (const CommandLog& log : *d.logs) {
      if (log.truth.empty()) continue;
      const std::vector<Pose2> path = recount(log, *d.f, g[0], g[1], g[2]);
      for (const TruthPose& m : log.truth) {
        const Pose2 q = simulated_truth_at(log, path, log.rows.front().t + m.t);
        c += huber((q.x - m.pose.x) / d.o->sigma_truth_position, d.o->huber) +
             huber((q.y - m.pose.y) / d.o->sigma_truth_position, d.o->huber) +
             huber(wrap_to_pi(q.theta - m.pose.theta) / d.o->sigma_truth_heading, d.o->huber);
      }
    }
    return c;
  };
  const unsigned n = static_cast<unsigned>(which.size());
  std::vector<double> v(n), lo(n), hi(n), step(n);
  for (unsigned j = 0; j < n; ++j) {
    const ParamSpec& s = free[which[j]];
    v[j] = x[static_cast<Eigen::Index>(which[j])];
    lo[j] = s.lo / s.scale, hi[j] = s.hi / s.scale;
    step[j] = 0.01 * v[j];  // a percent of the value: the plausible error of a tyre or a track
  }
  nlopt::opt opt(n >= 2 ? nlopt::LN_BOBYQA : nlopt::LN_COBYLA, n);
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  opt.set_initial_step(step);
  opt.set_xtol_rel(1e-7);
  opt.set_maxeval(2000);
  opt.set_min_objective(objective, &data);
  double f_min = 0;
  try {
    opt.optimize(v, f_min);
  } catch (const nlopt::roundoff_limited&) {
  }
  for (unsigned j = 0; j < n; ++j) x[static_cast<Eigen::Index>(which[j])] = v[j];
  return x;
}

// RMS of the simulated true position (replay's `truth`, at log.truth's times) against the
// measured one, m (0 without truth).
double truth_rms(const CommandLog& log, const std::vector<Pose2>& truth) {
  if (log.truth.empty() || truth.size() != log.truth.size()) return 0;
  double s = 0;
  for (std::size_t j = 0; j < log.truth.size(); ++j) {
    const TruthPose& m = log.truth[j];
    const Pose2& p = truth[j];
    s += std::pow(p.x - m.pose.x, 2) + std::pow(p.y - m.pose.y, 2);
  }
  return std::sqrt(s / static_cast<double>(log.truth.size()));
}

}  // namespace

Eigen::VectorXd residuals(const CommandLog& log, const std::vector<RobotReport>& sim,
                          const FitOptions& o, const std::vector<Pose2>* truth) {
  const std::size_t per = log.has_wheels ? 7 : 5;
  const bool with_truth = truth && !log.truth.empty() && truth->size() == log.truth.size();
  Eigen::VectorXd r(
      static_cast<Eigen::Index>(sim.size() * per + (with_truth ? 3 * log.truth.size() : 0)));
  Eigen::Index i = 0;
  for (std::size_t k = 0; k < sim.size(); ++k) {
    const RobotReport& a = sim[k];
    const RobotReport& b = log.rows[k].report;
    if (log.has_wheels) {
      r[i++] = (a.v_left - b.v_left) / o.sigma_wheel;
      r[i++] = (a.v_right - b.v_right) / o.sigma_wheel;
    }
    r[i++] = (a.twist.v - b.twist.v) / o.sigma_v;
    r[i++] = (a.twist.w - b.twist.w) / o.sigma_w;
    r[i++] = (a.odom.x - b.odom.x) / o.sigma_position;
    r[i++] = (a.odom.y - b.odom.y) / o.sigma_position;
    r[i++] = wrap_to_pi(a.odom.theta - b.odom.theta) / o.sigma_heading;
  }
  if (with_truth) {
    for (std::size_t j = 0; j < log.truth.size(); ++j) {
      const TruthPose& m = log.truth[j];
      const Pose2& p = (*truth)[j];
      r[i++] = (p.x - m.pose.x) / o.sigma_truth_position;
      r[i++] = (p.y - m.pose.y) / o.sigma_truth_position;
      r[i++] = wrap_to_pi(p.theta - m.pose.theta) / o.sigma_truth_heading;
    }
  }
  return r;
}

FitResult fit(const RobotProfile& nominal, const std::vector<CommandLog>& logs,
              const std::vector<CommandLog>& validation, const FitOptions& o) {
  if (logs.empty()) throw std::runtime_error("calibrate: no log to fit");
  for (const CommandLog& log : logs) check_log_matches(log, nominal), check_moving(log);
  for (const CommandLog& log : validation) check_log_matches(log, nominal);
  if (o.params.empty()) throw std::runtime_error("calibrate: no parameter to fit");
  if (!o.firmware_stage && !o.bullet_stage)
    throw std::runtime_error("calibrate: neither the firmware nor the Bullet stage is on");
  auto say = [&](const std::string& s) {
    if (o.print) o.print(s);
  };
  FitResult res;
  const DriveGeometry urdf = drive_geometry(nominal);
  const Model nominal_model{nominal, {}};
  Problem problem(nominal_model, urdf, logs, o);
  const Plant first = o.firmware_stage ? Plant::firmware : Plant::bullet;
  const Plant last = o.bullet_stage ? Plant::bullet : Plant::firmware;
  const bool have_truth =
      std::any_of(logs.begin(), logs.end(), [](const CommandLog& l) { return !l.truth.empty(); });

  for (const ParamSpec& s : o.params) {
    ParamResult pr;
    pr.spec = s;
    pr.nominal = pr.fitted = problem.value(nominal_model, s.key);
    res.params.push_back(pr);
  }
  auto x_of = [&](const std::vector<ParamSpec>& f, const Model& m) {
    Eigen::VectorXd x(static_cast<Eigen::Index>(f.size()));
    for (std::size_t i = 0; i < f.size(); ++i)
      x[static_cast<Eigen::Index>(i)] = problem.value(m, f[i].key) / f[i].scale;
    return x;
  };
  auto result_of = [&](const std::string& key) -> ParamResult& {
    for (ParamResult& p : res.params)
      if (p.spec.key == key) return p;
    throw std::logic_error("calibrate: lost " + key);
  };
  auto leave = [&](const std::string& key, const std::string& why) {
    ParamResult& pr = result_of(key);
    pr.identifiable = false;
    pr.why = why;
    say("  " + key + ": " + why + "; left at " + format_number(pr.nominal));
  };

  // What the logs cannot show at all: the drive geometry without ground truth (the robot counts
  // with what its firmware believes), the body without the Bullet stage (the firmware plant has
  // none).
  std::vector<ParamSpec> free;
  for (const ParamSpec& s : o.params) {
    if (needs_truth(s.key) && !have_truth)
      leave(s.key,
            "needs ground truth (--truth): odometry counts with the radii and track the firmware "
            "believes, so the robot's reports cannot show them");
    else if (is_body_param(s.key) && !o.bullet_stage)
      leave(s.key, "acts on the Bullet robot's body only, and the Bullet stage is off");
    else
      free.push_back(s);
  }

  // Screen: a parameter whose change leaves every residual as it was is not excited by these
  // logs (no rotation in them, a current limit never reached): fixed at its prior, unfitted. The
  // body on the Bullet plant, the rest on the first stage's.
  {
    std::vector<ParamSpec> kept;
    for (const bool body : {false, true}) {
      std::vector<ParamSpec> part;
      for (const ParamSpec& s : free)
        if (is_body_param(s.key) == body) part.push_back(s);
      if (part.empty()) continue;
      const Plant plant = body ? Plant::bullet : first;
      const auto t0 = clock_type::now();
      const Eigen::VectorXd x = x_of(part, nominal_model);
      const Eigen::VectorXd r0 = problem.stacked(nominal_model, plant);
      const Eigen::MatrixXd J = problem.jacobian(part, x, r0, plant);
      for (std::size_t i = 0; i < part.size(); ++i) {
        const double sens = J.col(static_cast<Eigen::Index>(i)).norm();
        result_of(part[i].key).sensitivity = sens;
        if (sens < 1e-6)
          leave(part[i].key, "not excited by the logs (no residual changes with it)");
        else
          kept.push_back(part[i]);
      }
      (plant == Plant::firmware ? res.seconds_firmware : res.seconds_bullet) += seconds_since(t0);
    }
    // In the order given.
    std::vector<ParamSpec> ordered;
    for (const ParamSpec& s : free)
      for (const ParamSpec& k : kept)
        if (k.key == s.key) ordered.push_back(s);
    free = ordered;
  }

  const double tick = 1 / nominal.firmware.servo_rate;  // s: the latencies' resolution
  Model current = nominal_model;
  for (int round = 0; round < 3 && !free.empty(); ++round) {
    Eigen::VectorXd x = x_of(free, current);
    std::vector<std::size_t> smooth;    // every free parameter but the latencies
    std::vector<std::size_t> firmware;  // of those, the ones the firmware plant has
    std::vector<std::size_t> geometry;  // the drive geometry
    for (std::size_t i = 0; i < free.size(); ++i) {
      const auto c = static_cast<Eigen::Index>(i);
      if (needs_truth(free[i].key)) geometry.push_back(i);
      if (!Problem::is_latency(free[i])) {
        smooth.push_back(i);
        if (!is_body_param(free[i].key)) firmware.push_back(i);
      } else
        x[c] =
            Problem::on_tick(std::lround(std::floor(x[c] * free[i].scale / tick)), tick, free[i]) /
            free[i].scale;
    }
    if (o.firmware_stage && round == 0) {
      const auto t0 = clock_type::now();
      problem.reset_evaluations();
      // Dead time first over the whole range every 5 ticks, each against its channel's refitted
      // ramps (a wrong deceleration reads as a wrong latency otherwise), then tick by tick
      // nearby; the smooth parameters by BOBYQA; once more, finer.
      x = problem.scan_latencies(free, x, Plant::firmware, tick, 0, 15, 5);
      x = problem.scan_latencies(free, x, Plant::firmware, tick, 3, 20);
      x = problem.minimise(free, x, firmware, Plant::firmware, o.firmware_evaluations / 2, 0.15);
      x = problem.scan_latencies(free, x, Plant::firmware, tick, 2, 15);
      x = problem.minimise(free, x, firmware, Plant::firmware, o.firmware_evaluations / 2, 0.05);
      res.evaluations_firmware += problem.evaluations();
      res.seconds_firmware += seconds_since(t0);
      char buf[160];
      std::snprintf(buf, sizeof buf, "  firmware stage: %d replays, %.1f s", problem.evaluations(),
                    seconds_since(t0));
      say(buf);
    }
    if (!geometry.empty() && round == 0) {
      // The geometry first on the kinematic plant: the recorded odometry re-counted with the
      // radii and track the robot really has, against the measured poses. The Bullet stage then
      // refines it with the slip the tyres add.
      x = kinematic_geometry(logs, nominal.firmware, free, x, geometry, o);
      char buf[200];
      std::string line = "  kinematic stage:";
      for (std::size_t i : geometry) {
        std::snprintf(buf, sizeof buf, " %s %.5g %s", free[i].key.c_str(),
                      x[static_cast<Eigen::Index>(i)] * free[i].scale, free[i].unit);
        line += buf;
      }
      say(line);
    }
    if (o.bullet_stage) {
      const auto t0 = clock_type::now();
      problem.reset_evaluations();
      // From a fitted start (the firmware stage's, or an earlier round's) the latencies move by
      // a tick at most; from the nominal profile they are scanned as the firmware stage does,
      // without the inner refits a Bullet replay makes too dear.
      const bool started = o.firmware_stage || round > 0;
      if (started) {
        x = problem.scan_latencies(free, x, Plant::bullet, tick, 1, 0);
      } else {
        x = problem.scan_latencies(free, x, Plant::bullet, tick, 0, 0, 5);
        x = problem.scan_latencies(free, x, Plant::bullet, tick, 3, 0);
      }
      x = problem.minimise(free, x, smooth, Plant::bullet, o.bullet_evaluations,
                           started ? 0.05 : 0.15);
      res.evaluations_bullet += problem.evaluations();
      res.seconds_bullet += seconds_since(t0);
      char buf[160];
      std::snprintf(buf, sizeof buf, "  bullet stage: %d replays, %.1f s", problem.evaluations(),
                    seconds_since(t0));
      say(buf);
    }
    current = problem.model_at(free, x);

    // Identifiability at the optimum: J of the whitened residuals; their variance from the fit,
    // but never below the whitening's own (a fit closer than the report's noise is no evidence
    // that a parameter is known better than that noise allows).
    const auto t0 = clock_type::now();
    const Eigen::VectorXd r = problem.stacked(current, last);
    const Eigen::MatrixXd J = problem.jacobian(free, x, r, last);
    (last == Plant::bullet ? res.seconds_bullet : res.seconds_firmware) += seconds_since(t0);
    const auto m = static_cast<double>(r.size()), n = static_cast<double>(free.size());
    const double s2 = std::max(1.0, r.squaredNorm() / std::max(1.0, m - n));
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(JtJ);
    const Eigen::VectorXd ev = eig.eigenvalues();
    const double cutoff = ev.maxCoeff() * 1e-12;
    Eigen::VectorXd inv = ev;
    for (Eigen::Index i = 0; i < ev.size(); ++i) inv[i] = ev[i] > cutoff ? 1 / ev[i] : 1e30;
    const Eigen::MatrixXd cov =
        s2 * eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
    const Eigen::VectorXd sd = cov.diagonal().cwiseMax(0).cwiseSqrt();
    Eigen::MatrixXd corr = cov;
    for (Eigen::Index i = 0; i < corr.rows(); ++i)
      for (Eigen::Index j = 0; j < corr.cols(); ++j)
        corr(i, j) = sd[i] > 0 && sd[j] > 0 ? cov(i, j) / (sd[i] * sd[j]) : (i == j ? 1 : 0);
    res.correlated.clear();
    for (const ParamSpec& s : free) res.correlated.push_back(s.key);
    res.correlation = corr;

    std::vector<bool> drop(free.size(), false);
    for (std::size_t i = 0; i < free.size(); ++i) {
      const auto c = static_cast<Eigen::Index>(i);
      ParamResult& pr = result_of(free[i].key);
      pr.fitted = x[c] * free[i].scale;
      pr.se = sd[c] * free[i].scale;
      pr.sensitivity = J.col(c).norm();
      const double rel = pr.se / std::max(std::abs(pr.fitted), 1e-12);
      char buf[200];
      if (!(rel <= o.max_relative_se)) {
        std::snprintf(buf, sizeof buf, "standard error %.3g %s, %.0f %% of the value", pr.se,
                      free[i].unit, 100 * rel);
        pr.why = buf;
        drop[i] = true;
      }
      for (std::size_t j = 0; j < free.size(); ++j) {
        if (j == i) continue;
        const double cij = corr(c, static_cast<Eigen::Index>(j));
        const double rel_j =
            sd[static_cast<Eigen::Index>(j)] * free[j].scale /
            std::max(std::abs(x[static_cast<Eigen::Index>(j)] * free[j].scale), 1e-12);
        // Of two parameters the logs cannot tell apart, the less certain one goes. Not among the
        // drive geometry: its radii are correlated by construction (truth shows their mean and
        // their ratio), and the geometry acts on the true pose kinematically, so the standard
        // errors, which carry the correlation, are what tells.
        if (needs_truth(free[i].key) && needs_truth(free[j].key)) continue;
        if (std::abs(cij) > o.max_correlation && rel >= rel_j && !drop[i]) {
          std::snprintf(buf, sizeof buf, "correlation %.3f with %s", cij, free[j].key.c_str());
          pr.why = buf;
          drop[i] = true;
        }
      }
    }
    if (std::none_of(drop.begin(), drop.end(), [](bool b) { return b; })) break;
    std::vector<ParamSpec> kept;
    for (std::size_t i = 0; i < free.size(); ++i) {
      ParamResult& pr = result_of(free[i].key);
      if (drop[i]) {
        pr.identifiable = false;
        say("  " + free[i].key + ": unidentifiable (" + pr.why + "); left at its prior " +
            format_number(pr.nominal));
        pr.fitted = pr.nominal;
        problem.set(current, free[i].key, pr.nominal);
      } else {
        kept.push_back(free[i]);
      }
    }
    free = kept;
  }
  res.profile = current.profile;
  res.body = current.body;
  for (ParamResult& pr : res.params)
    if (!pr.identifiable) pr.fitted = pr.nominal, pr.se = 0;

  // The gap, nominal against calibrated, on the Bullet robot for every log.
  auto report = [&](const CommandLog& log, bool held_out) {
    LogFit lf;
    lf.log = &log;
    lf.validation = held_out;
    std::vector<Pose2> truth_before, truth_after;
    double seconds = 0;
    parallel_for(o.jobs, 2, [&](std::size_t k) {
      const auto t0 = clock_type::now();
      if (k == 0)
        lf.sim_before = replay(nominal, log, Plant::bullet, {}, &truth_before),
        seconds = seconds_since(t0);
      else
        lf.sim_after = replay(res.profile, log, Plant::bullet, res.body, &truth_after);
    });
    if (res.seconds_replay == 0) res.seconds_replay = seconds;
    lf.truth_before = truth_rms(log, truth_before);
    lf.truth_after = truth_rms(log, truth_after);
    lf.before = sim_to_real_gap(log, lf.sim_before);
    lf.after = sim_to_real_gap(log, lf.sim_after);
    auto rms = [&](const std::vector<RobotReport>& s, const std::vector<Pose2>& truth) {
      const Eigen::VectorXd r = residuals(log, s, o, &truth);
      return std::sqrt(r.squaredNorm() / static_cast<double>(std::max<Eigen::Index>(1, r.size())));
    };
    lf.rms_before = rms(lf.sim_before, truth_before);
    lf.rms_after = rms(lf.sim_after, truth_after);
    res.logs.push_back(std::move(lf));
  };
  for (const CommandLog& log : logs) report(log, false);
  for (const CommandLog& log : validation) report(log, true);
  return res;
}

}  // namespace tracklab::calibrate
