#include "sim/experiment/identify.hpp"

#include <cmath>
#include <cstdint>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "sim/core/atomic_file.hpp"

namespace tracklab {
namespace {

void check_options(const IdentifyOptions& o) {
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || !(v > 0))
      throw std::runtime_error(std::string("identify: ") + name + ": expected a positive number");
  };
  auto nonzero = [](double v, const char* name) {
    if (!std::isfinite(v) || v == 0)
      throw std::runtime_error(std::string("identify: ") + name + ": expected a nonzero number");
  };
  nonzero(o.v_step, "v_step");
  nonzero(o.w_step, "w_step");
  positive(o.settle, "settle");
  positive(o.record, "record");
  positive(o.period, "period");
}

std::int64_t cycles(double seconds, double period) {
  return std::max<std::int64_t>(1, std::llround(seconds / period));
}

// Holds zero, steps one channel, holds the step, and records every report; step.step_time is
// the time of the report after which the step was written (so the dead time includes the
// report's age, as the paper's does).
StepRecord run_step(Backend& b, const IdentifyOptions& o, bool angular) {
  StepRecord rec;
  rec.channel = angular ? "angular" : "linear";
  const double amplitude = angular ? o.w_step : o.v_step;
  auto measured = [angular](const RobotReport& r) { return angular ? r.twist.w : r.twist.v; };
  auto cycle = [&](double u) {
    RobotReport r = b.read();
    if (!std::isfinite(r.t) || !std::isfinite(measured(r)))
      throw std::runtime_error("identify: the backend reported NaN or inf");
    rec.t.push_back(r.t);
    rec.command.push_back(u);
    rec.response.push_back(measured(r));
    b.write(angular ? Twist2{0, u} : Twist2{u, 0});
    b.advance(o.period);
  };
  const std::int64_t n_settle = cycles(o.settle, o.period);
  const std::int64_t n_record = cycles(o.record, o.period);
  for (std::int64_t i = 0; i < n_settle; ++i) cycle(0);
  // The initial value: the mean over the last half of the settle time.
  std::size_t from =
      rec.t.size() - static_cast<std::size_t>(std::max<std::int64_t>(1, n_settle / 2));
  double y0 = 0;
  for (std::size_t i = from; i < rec.t.size(); ++i) y0 += rec.response[i];
  y0 /= static_cast<double>(rec.t.size() - from);
  for (std::int64_t i = 0; i < n_record; ++i) cycle(amplitude);
  // One last report closes the record; the step's first report is at index n_settle.
  RobotReport last = b.read();
  rec.t.push_back(last.t);
  rec.command.push_back(amplitude);
  rec.response.push_back(measured(last));

  rec.step.step_time = rec.t[static_cast<std::size_t>(n_settle)];
  rec.step.step_size = amplitude;
  rec.step.initial_value = y0;
  for (std::size_t i = 0; i < rec.t.size(); ++i) {
    if (i > 0 && !(rec.t[i] > rec.t[i - 1]))
      throw std::runtime_error(
          "identify: report times do not increase (report period longer "
          "than the control period?)");
  }
  rec.step.t = rec.t;
  rec.step.y = rec.response;
  rec.fit = fit_fopdt(rec.step);
  rec.model = o.method == FitMethod::two_point ? rec.fit.two_point : rec.fit.model;
  return rec;
}

std::string number(double v) {
  std::ostringstream os;
  os << std::setprecision(6) << v;
  return os.str();
}

}  // namespace

IdentifyResult identify(Backend& backend, const IdentifyOptions& options) {
  check_options(options);
  IdentifyResult r;
  r.linear = run_step(backend, options, false);
  r.angular = run_step(backend, options, true);
  // Settle back to rest so the robot is left as it was found.
  for (std::int64_t i = 0; i < cycles(options.settle, options.period); ++i) {
    backend.write({0, 0});
    backend.advance(options.period);
  }
  return r;
}

std::string models_yaml(const FopdtModel& linear, const FopdtModel& angular) {
  auto line = [](const char* name, const FopdtModel& m) {
    return std::string(name) + ": {k: " + number(m.k) + ", tau: " + number(m.tau) +
           ", t0: " + number(m.t0) + "}\n";
  };
  return line("linear", linear) + line("angular", angular);
}

void write_models_yaml(const std::filesystem::path& file, const IdentifyResult& result) {
  write_file_atomically(file, models_yaml(result.linear.model, result.angular.model));
}

std::string steps_csv(const IdentifyResult& result) {
  std::ostringstream os;
  os << std::setprecision(9) << "channel,t,t_from_step,command,response\n";
  for (const StepRecord* rec : {&result.linear, &result.angular}) {
    for (std::size_t i = 0; i < rec->t.size(); ++i) {
      os << rec->channel << ',' << rec->t[i] << ',' << rec->t[i] - rec->step.step_time << ','
         << rec->command[i] << ',' << rec->response[i] << '\n';
    }
  }
  return os.str();
}

void write_steps_csv(const std::filesystem::path& file, const IdentifyResult& result) {
  write_file_atomically(file, steps_csv(result));
}

}  // namespace tracklab
