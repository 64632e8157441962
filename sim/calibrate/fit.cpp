#include "sim/calibrate/fit.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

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
    if (key.starts_with("firmware.wheel_radius") || key == "firmware.wheel_separation")
      throw std::invalid_argument(
          "--params: " + key +
          ": the wheel radii and track the robot really has show only against ground truth "
          "(measured poses), which calibrate does not take; odometry alone cannot tell them");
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

namespace {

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

// The problem over the free parameters, in scaled units (value / scale).
class Problem {
 public:
  Problem(const RobotProfile& nominal, const std::vector<CommandLog>& logs,
          const FitOptions& options)
      : nominal_(nominal), logs_(logs), opt_(options) {}

  RobotProfile profile_at(const std::vector<ParamSpec>& free, const Eigen::VectorXd& x) const {
    RobotProfile p = nominal_;
    for (std::size_t i = 0; i < free.size(); ++i)
      set_profile_number(p, free[i].key, x[static_cast<Eigen::Index>(i)] * free[i].scale);
    return p;
  }

  // Every log's whitened residuals at the profile, stacked.
  Eigen::VectorXd stacked(const RobotProfile& p, Plant plant) {
    std::vector<Eigen::VectorXd> parts;
    Eigen::Index m = 0;
    for (const CommandLog& log : logs_) {
      parts.push_back(residuals(log, replay(p, log, plant), opt_));
      m += parts.back().size();
    }
    Eigen::VectorXd r(m);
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
    } data{this, &free, &which, x0, plant, std::numeric_limits<double>::infinity(), {}};
    data.best_v.resize(n);
    for (unsigned i = 0; i < n; ++i)
      data.best_v[i] = std::clamp(x0[static_cast<Eigen::Index>(which[i])], lo[i], hi[i]);
    auto objective = [](const std::vector<double>& v, std::vector<double>&, void* d) {
      auto* data = static_cast<Data*>(d);
      Eigen::VectorXd xv = data->x;
      for (std::size_t i = 0; i < v.size(); ++i)
        xv[static_cast<Eigen::Index>((*data->which)[i])] = v[i];
      double c = 0;
      try {
        c = data->self->cost(
            data->self->stacked(data->self->profile_at(*data->free, xv), data->plant));
      } catch (const std::invalid_argument&) {
        c = 1e300;  // outside what the profile accepts: the search backs off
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
      const int before = evaluations_;
      std::vector<double> start = data.best_v;
      double f = 0;
      try {
        opt.optimize(start, f);
      } catch (const nlopt::roundoff_limited&) {
      } catch (const nlopt::forced_stop&) {
      }
      left -= evaluations_ - before;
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
      double best = std::numeric_limits<double>::infinity();
      Eigen::VectorXd best_x = x;
      for (long k = lo; k <= hi; k += stride) {
        Eigen::VectorXd xk = x;
        xk[c] = on_tick(k, tick, free[i]) / s;
        if (inner > 0) xk = minimise(free, xk, partners, plant, inner, 0.1);
        const double cst = cost(stacked(profile_at(free, xk), plant));
        if (cst < best) best = cst, best_x = xk;
      }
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
    for (std::size_t i = 0; i < free.size(); ++i) {
      const auto c = static_cast<Eigen::Index>(i);
      double h = std::max(0.02 * std::abs(x[c]), free[i].min_step / free[i].scale);
      // Step inward at an upper bound.
      if (x[c] + h > free[i].hi / free[i].scale) h = -h;
      Eigen::VectorXd xh = x;
      xh[c] += h;
      J.col(c) = (stacked(profile_at(free, xh), plant) - r0) / h;
    }
    return J;
  }

  int evaluations() const { return evaluations_; }
  void reset_evaluations() { evaluations_ = 0; }

 private:
  const RobotProfile& nominal_;
  const std::vector<CommandLog>& logs_;
  const FitOptions& opt_;
  int evaluations_ = 0;
};

}  // namespace

Eigen::VectorXd residuals(const CommandLog& log, const std::vector<RobotReport>& sim,
                          const FitOptions& o) {
  const std::size_t per = log.has_wheels ? 7 : 5;
  Eigen::VectorXd r(static_cast<Eigen::Index>(sim.size() * per));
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
  Problem problem(nominal, logs, o);
  const Plant first = o.firmware_stage ? Plant::firmware : Plant::bullet;
  const Plant last = o.bullet_stage ? Plant::bullet : Plant::firmware;

  for (const ParamSpec& s : o.params) {
    ParamResult pr;
    pr.spec = s;
    pr.nominal = pr.fitted = get_number(nominal, s.key);
    res.params.push_back(pr);
  }
  std::vector<ParamSpec> free = o.params;
  auto x_of = [&](const std::vector<ParamSpec>& f, const RobotProfile& p) {
    Eigen::VectorXd x(static_cast<Eigen::Index>(f.size()));
    for (std::size_t i = 0; i < f.size(); ++i)
      x[static_cast<Eigen::Index>(i)] = get_number(p, f[i].key) / f[i].scale;
    return x;
  };
  auto result_of = [&](const std::string& key) -> ParamResult& {
    for (ParamResult& p : res.params)
      if (p.spec.key == key) return p;
    throw std::logic_error("calibrate: lost " + key);
  };

  // Screen: a parameter whose change leaves every residual as it was is not excited by these
  // logs (no rotation in them, a current limit never reached): fixed at its prior, unfitted.
  {
    const auto t0 = clock_type::now();
    Eigen::VectorXd x = x_of(free, nominal);
    const Eigen::VectorXd r0 = problem.stacked(nominal, first);
    const Eigen::MatrixXd J = problem.jacobian(free, x, r0, first);
    std::vector<ParamSpec> kept;
    for (std::size_t i = 0; i < free.size(); ++i) {
      const double s = J.col(static_cast<Eigen::Index>(i)).norm();
      ParamResult& pr = result_of(free[i].key);
      pr.sensitivity = s;
      if (s < 1e-6) {
        pr.identifiable = false;
        pr.why = "not excited by the logs (no residual changes with it)";
        say("  " + free[i].key + ": " + pr.why + "; left at " + format_number(pr.nominal));
      } else {
        kept.push_back(free[i]);
      }
    }
    free = kept;
    if (first == Plant::firmware)
      res.seconds_firmware += seconds_since(t0);
    else
      res.seconds_bullet += seconds_since(t0);
  }

  const double tick = 1 / nominal.firmware.servo_rate;  // s: the latencies' resolution
  RobotProfile current = nominal;
  for (int round = 0; round < 3 && !free.empty(); ++round) {
    Eigen::VectorXd x = x_of(free, current);
    std::vector<std::size_t> smooth;  // every free parameter but the latencies
    for (std::size_t i = 0; i < free.size(); ++i) {
      const auto c = static_cast<Eigen::Index>(i);
      if (!Problem::is_latency(free[i]))
        smooth.push_back(i);
      else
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
      x = problem.minimise(free, x, smooth, Plant::firmware, o.firmware_evaluations / 2, 0.15);
      x = problem.scan_latencies(free, x, Plant::firmware, tick, 2, 15);
      x = problem.minimise(free, x, smooth, Plant::firmware, o.firmware_evaluations / 2, 0.05);
      res.evaluations_firmware += problem.evaluations();
      res.seconds_firmware += seconds_since(t0);
      char buf[160];
      std::snprintf(buf, sizeof buf, "  firmware stage: %d replays, %.1f s", problem.evaluations(),
                    seconds_since(t0));
      say(buf);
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
    current = problem.profile_at(free, x);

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
        // Of two parameters the logs cannot tell apart, the less certain one goes.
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
        set_profile_number(current, free[i].key, pr.nominal);
      } else {
        kept.push_back(free[i]);
      }
    }
    free = kept;
  }
  res.profile = current;
  for (ParamResult& pr : res.params)
    if (!pr.identifiable) pr.fitted = pr.nominal, pr.se = 0;

  // The gap, nominal against calibrated, on the Bullet robot for every log.
  auto report = [&](const CommandLog& log, bool held_out) {
    LogFit lf;
    lf.log = &log;
    lf.validation = held_out;
    const auto t0 = clock_type::now();
    lf.sim_before = replay(nominal, log, Plant::bullet);
    if (res.seconds_replay == 0) res.seconds_replay = seconds_since(t0);
    lf.sim_after = replay(res.profile, log, Plant::bullet);
    lf.before = sim_to_real_gap(log, lf.sim_before);
    lf.after = sim_to_real_gap(log, lf.sim_after);
    auto rms = [&](const std::vector<RobotReport>& s) {
      const Eigen::VectorXd r = residuals(log, s, o);
      return std::sqrt(r.squaredNorm() / static_cast<double>(std::max<Eigen::Index>(1, r.size())));
    };
    lf.rms_before = rms(lf.sim_before);
    lf.rms_after = rms(lf.sim_after);
    res.logs.push_back(std::move(lf));
  };
  for (const CommandLog& log : logs) report(log, false);
  for (const CommandLog& log : validation) report(log, true);
  return res;
}

}  // namespace tracklab::calibrate
