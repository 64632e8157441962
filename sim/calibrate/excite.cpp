#include "sim/calibrate/excite.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "sim/hardware/arcos/arcos_backend.hpp"
#include "sim/hardware/arcos/units.hpp"

namespace tracklab::calibrate {
namespace {

// The command as the robot receives it: over ARCOS, clamped and in VEL's mm/s and RVEL's deg/s
// (what a replay must send to reproduce the run); elsewhere as written.
Twist2 as_sent(const Backend& backend, const Twist2& c) {
  if (!dynamic_cast<const arcos::ArcosBackend*>(&backend)) return c;
  const RobotLimits l = backend.limits();
  const double v = std::clamp(c.v, -l.v_max, l.v_max), w = std::clamp(c.w, -l.w_max, l.w_max);
  return {arcos::units::mm_to_m(arcos::units::speed_mm(v)),
          arcos::units::deg_to_rad(arcos::units::speed_deg(w))};
}

}  // namespace

SafetyGate::SafetyGate(const CommandLimits& limits, std::optional<Fence> fence, double period,
                       double brake_timeout)
    : limiter_(limits), fence_(fence), period_(period), brake_timeout_(brake_timeout) {}

Twist2 SafetyGate::operator()(const Twist2& planned, const RobotReport& latest) {
  // The run loop's rest: under a wheel tick per report.
  constexpr double kRestV = 0.005, kRestW = 0.01;  // m/s, rad/s
  const double t = static_cast<double>(n_++) * period_;
  if (fence_) {
    const double margin = fence_->margin(latest.odom.x, latest.odom.y);
    if (braking_since_ < 0 && margin < 0) {
      braking_since_ = t;
      limiter_.reset();
      char buf[160];
      std::snprintf(buf, sizeof buf, "left the fence %s at t = %g s (margin %.3g m)",
                    format_fence(*fence_).c_str(), t, margin);
      why_ = buf;
      return {0, 0};  // the stop first: sent at once
    }
  }
  if (braking_since_ >= 0) {
    const bool at_rest = t > braking_since_ && std::abs(latest.twist.v) < kRestV &&
                         std::abs(latest.twist.w) < kRestW;
    if (at_rest || t - braking_since_ >= brake_timeout_)
      throw FenceExit(why_ + ": braked to rest and stopped");
    return {0, 0};
  }
  const Twist2 sent = limiter_.apply(t, period_, planned);
  saturation_.add(t, period_, limiter_.clamped());
  return sent;
}

RobotIdentity identify_backend(const Backend& backend, const std::string& robot) {
  RobotIdentity id;
  id.backend = backend.name();
  if (const auto* a = dynamic_cast<const arcos::ArcosBackend*>(&backend)) {
    id.name = a->identity().name;
    id.type = a->identity().robot_class;
    id.subtype = a->identity().subclass;
    const arcos::ConfigPacket& c = a->config();
    const double deg = 3.14159265358979323846 / 180;
    id.config = {{"sip_cycle", c.sip_cycle / 1000.0},
                 {"ticks_mm", static_cast<double>(c.ticks_mm)},
                 {"rev_count", static_cast<double>(c.rev_count)},
                 {"trans_vel_max", c.trans_vel_max / 1000.0},
                 {"rot_vel_max", c.rot_vel_max * deg},
                 {"trans_accel", c.trans_acc / 1000.0},
                 {"trans_decel", c.trans_decel / 1000.0},
                 {"rot_accel", c.rot_acc * deg},
                 {"rot_decel", c.rot_decel * deg},
                 {"watchdog", c.watchdog / 1000.0}};
  } else {
    id.name = robot;
    id.type = backend.name().substr(0, backend.name().find(':'));
    id.subtype = robot;
  }
  return id;
}

CommandLog record(Backend& backend, const ExcitePlan& plan, const RobotIdentity& robot,
                  const RecordOptions& options) {
  using clock = std::chrono::steady_clock;
  CommandLog log;
  log.period = plan.period;
  log.robot = robot;
  log.plan_yaml = plan.yaml;
  log.rows.reserve(plan.commands.size());
  const auto start = clock::now();
  auto since = [&] { return std::chrono::duration<double>(clock::now() - start).count(); };
  try {
    backend.activate();  // the motors: the last step before the first period
    for (std::size_t k = 0; k < plan.commands.size(); ++k) {
      if (options.stop.stop_requested())
        throw std::runtime_error("excite: stopped after " + std::to_string(k) + " of " +
                                 std::to_string(plan.commands.size()) + " periods");
      LogRow row;
      row.report = backend.read();
      row.t_host = since();
      row.t = row.report.t;
      if (const GroundTruth* g = backend.ground_truth()) {
        row.has_truth = true;
        row.true_pose = g->pose();
        row.true_twist = g->twist();
      }
      row.cmd = options.gate ? options.gate(plan.commands[k], row.report) : plan.commands[k];
      row.t_send = since();
      backend.write(row.cmd);
      row.cmd = as_sent(backend, row.cmd);
      log.rows.push_back(row);
      backend.advance(plan.period);
      if (options.progress) options.progress(k + 1, plan.commands.size());
    }
  } catch (...) {
    backend.stop();
    throw;
  }
  backend.stop();
  return log;
}

}  // namespace tracklab::calibrate
