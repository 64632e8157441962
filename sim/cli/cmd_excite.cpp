// `tracklab excite`: drives a robot (sim, model or a real one over ARCOS) through an excitation
// plan and records every report with the command sent after it, for `tracklab calibrate`.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "sim/calibrate/excite.hpp"
#include "sim/calibrate/plan.hpp"
#include "sim/cli/commands.hpp"
#include "sim/cli/options.hpp"
#include "sim/core/atomic_file.hpp"
#include "sim/core/data_path.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/hardware/arcos/arcos_backend.hpp"
#include "sim/robot/model_backend.hpp"
#include "sim/robot/profile.hpp"
#include "sim/session/backends.hpp"
#include "sim/session/run_session.hpp"

namespace tracklab::cli {
namespace {

// The exit codes `run` gives the same stops (docs/real-robot.md).
constexpr int kExitFenced = 3;
constexpr int kExitInterrupted = 130;

constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

struct ExciteArgs {
  std::string backend = "sim", serial, connect, plan, space = "3x3", out, profile, fence;
  bool lockstep = false;
  double max_v = kUnset, max_w = kUnset, max_accel = kUnset, max_alpha = kUnset;
  double soft_start = kUnset;
};

// The caps from the flags, each none unless given; the soft start 1 s on a real robot.
CommandLimits limit_flags(const ExciteArgs& a) {
  CommandLimits l;
  auto set = [](double flag, double& cap) {
    if (!std::isnan(flag)) cap = flag;
  };
  set(a.max_v, l.v_max);
  set(a.max_w, l.w_max);
  set(a.max_accel, l.accel);
  set(a.max_alpha, l.alpha);
  l.soft_start = std::isnan(a.soft_start) ? (a.backend == "arcos" ? 1.0 : 0.0) : a.soft_start;
  return l;
}

// check_limits with its messages naming this command's flags rather than the scenario keys.
void check_limit_flags(const CommandLimits& limits, const RobotLimits& robot) {
  try {
    check_limits(limits, robot);
  } catch (const std::exception& e) {
    std::string m = e.what();
    const std::pair<const char*, const char*> names[] = {{"limits.max_v", "--max-v"},
                                                         {"limits.max_w", "--max-w"},
                                                         {"limits.max_accel", "--max-accel"},
                                                         {"limits.max_alpha", "--max-alpha"},
                                                         {"limits.soft_start", "--soft-start"}};
    for (const auto& [key, flag] : names)
      if (m.rfind(key, 0) == 0) m = flag + m.substr(std::string(key).size());
    throw std::runtime_error(m);
  }
}

// --fence: a box, none, or (unset) on a real robot the plan's footprint grown by 1 m. The plan
// starts at the odometry's origin (reset at activate), so the box must hold (0, 0).
std::optional<Fence> fence_flag(const ExciteArgs& a, const calibrate::ExcitePlan& plan) {
  if (a.fence == "none") return std::nullopt;
  if (a.fence.empty()) {
    if (a.backend != "arcos") return std::nullopt;
    const calibrate::Footprint f = calibrate::footprint(plan, 0);
    return Fence{f.x_min - 1, f.y_min - 1, f.x_max + 1, f.y_max + 1};
  }
  const Fence fence = parse_fence(a.fence, "--fence");
  if (!fence.contains(0, 0))
    throw std::runtime_error("--fence " + format_fence(fence) +
                             ": the plan starts at (0, 0), outside it");
  return fence;
}

int run(const ExciteArgs& a) {
  namespace fs = std::filesystem;
  Interrupts interrupts;  // before a real robot is connected and enabled
  // Every check comes before the robot's motors are enabled (record() does that, first).
  const fs::path plan_file =
      a.plan.empty() ? data_root() / "worlds/excite/default.yaml" : fs::path(a.plan);
  const calibrate::ExcitePlan plan = calibrate::load_plan(plan_file);
  const auto [w, h] = calibrate::parse_space(a.space, "--space");
  calibrate::check_space(plan, w, h, calibrate::kBodyMargin);
  const CommandLimits asked = limit_flags(a);
  const std::optional<Fence> fence = fence_flag(a, plan);
  if (a.out.empty()) throw std::runtime_error("--out: expected the folder to record into");
  if (a.backend != "arcos" && (!a.serial.empty() || !a.connect.empty() || a.lockstep))
    throw std::runtime_error("--serial, --connect and --lockstep are for --backend arcos");
  if (a.backend == "arcos" && !a.profile.empty())
    throw std::runtime_error("--profile is for --backend sim or model: a real robot is itself");
  const RobotProfile profile =
      load_profile(a.profile.empty() ? default_profile_path() : fs::path(a.profile));
  const FolderLock lock = session::prepare_output_dir(a.out);
  for (const char* f : {"excite.csv", "excite.yaml"})
    if (fs::exists(fs::path(a.out) / f))
      throw std::runtime_error(a.out + ": already holds " + f + "; record into an empty folder");

  std::unique_ptr<Backend> backend;
  const std::string robot = profile.urdf.stem().string();
  if (a.backend == "sim") {
    backend = session::make_sim_backend(profile, Scenario::World{}.floor_friction);
  } else if (a.backend == "model") {
    ModelOptions mo;
    mo.accel_limits = mo.report = mo.quantise = true;
    mo.step = profile.firmware.servo_rate > 0 ? 1 / profile.firmware.servo_rate : 0.005;
    backend = std::make_unique<ModelBackend>(profile, mo);
  } else if (a.backend == "arcos") {
    arcos::ArcosOptions ao;
    if (!a.connect.empty()) ao.connect = a.connect;
    ao.serial = a.serial;
    ao.lockstep = a.lockstep;
    // The caps for the firmware too (SETV, SETRV, SETA, SETRA at activate, restored at the
    // stop), so it holds the robot to them if the host stalls.
    auto cap = [](double c) { return std::isfinite(c) ? c : 0.0; };
    ao.firmware = {cap(asked.v_max), cap(asked.w_max), cap(asked.accel), cap(asked.alpha)};
    backend = std::make_unique<arcos::ArcosBackend>(ao);
  } else {
    throw std::runtime_error("--backend: expected sim, model or arcos, got '" + a.backend + "'");
  }
  // Connected, motors off: the checks against the robot itself.
  try {
    session::check_period(*backend, plan.period);
  } catch (const std::exception& e) {
    backend->stop();
    throw std::runtime_error(plan_file.string() + ": period: " + e.what());
  }
  CommandLimits limits;
  try {
    check_limit_flags(asked, backend->limits());
    limits = effective_limits(asked, backend->limits());
  } catch (...) {
    backend->stop();
    throw;
  }
  calibrate::SafetyGate gate(limits, fence, plan.period);
  calibrate::RecordOptions ro;
  ro.stop = interrupts.token();
  ro.gate = gate.gate();
  std::printf("excite: %s, plan %s (%zu segments, %.0f s)\n", backend->name().c_str(),
              plan.name.c_str(), plan.segments.size(), plan.duration());
  if (fence) std::printf("excite: fence %s\n", format_fence(*fence).c_str());
  std::fflush(stdout);
  const calibrate::RobotIdentity id = calibrate::identify_backend(*backend, robot);
  std::optional<calibrate::CommandLog> recorded;
  std::string stopped_early;
  {
    // From here to the robot's stop, a key on the terminal stops it as Ctrl-C does.
    const StopKey key(interrupts);
    if (key.active()) std::fprintf(stderr, "excite: any key stops the robot\n");
    try {
      recorded = calibrate::record(*backend, plan, id, ro);  // stops the robot on every path
    } catch (const calibrate::FenceExit& e) {
      stopped_early = e.what();
    } catch (const std::exception& e) {
      if (!interrupts.requested()) throw;
      stopped_early = e.what();
    }
  }
  // Only a stop that reached the robot is reported as one.
  const std::string stop_error = backend->stop_error();
  const std::string stopped = stop_error.empty() ? std::string("the robot was stopped")
                                                 : "the robot may still be moving: " + stop_error;
  if (!stop_error.empty())
    std::fprintf(stderr, "excite: the stop did not reach the robot: %s\n", stop_error.c_str());
  // A plan that ends while the robot brakes outside the fence is fenced all the same.
  if (gate.fenced()) {
    std::fprintf(stderr, "excite: %s; %s; nothing recorded\n",
                 stopped_early.empty() ? gate.why().c_str() : stopped_early.c_str(),
                 stopped.c_str());
    return kExitFenced;
  }
  if (!recorded) {
    std::fprintf(stderr, "excite: interrupted (%s); %s; nothing recorded\n", stopped_early.c_str(),
                 stopped.c_str());
    return kExitInterrupted;
  }
  calibrate::CommandLog& log = *recorded;
  if (gate.clamped_time() > 0)
    std::fprintf(stderr, "excite: the caps held the plan's commands for %.1f s\n",
                 gate.clamped_time());
  log.file = fs::path(a.out) / "excite.csv";
  write_file_atomically(fs::path(a.out) / "excite.yaml", calibrate::excite_yaml(log));
  write_file_atomically(log.file, calibrate::excite_csv(log));
  std::printf("wrote %s (%zu reports) and %s\n", log.file.string().c_str(), log.rows.size(),
              (fs::path(a.out) / "excite.yaml").string().c_str());
  return 0;
}

}  // namespace

void add_excite_command(CLI::App& app) {
  auto a = std::make_shared<ExciteArgs>();
  CLI::App* cmd = app.add_subcommand(
      "excite", "Drive a robot through an excitation plan and record it (for calibrate)");
  cmd->add_option("--backend", a->backend, "sim, model or arcos")->capture_default_str();
  cmd->add_option("--serial", a->serial, "Serial device of the robot (--backend arcos)");
  cmd->add_option("--connect", a->connect, "HOST:PORT of the robot (--backend arcos)");
  cmd->add_flag("--lockstep", a->lockstep, "Against `tracklab serve --lockstep` (--backend arcos)");
  cmd->add_option("--profile", a->profile, "Robot profile of --backend sim or model")
      ->check(CLI::ExistingFile);
  cmd->add_option("--plan", a->plan, "Excitation plan YAML (default worlds/excite/default.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--space", a->space, "Free floor WxH in metres; a larger plan is refused")
      ->capture_default_str();
  cmd->add_option("--out", a->out, "Folder for excite.csv and excite.yaml")->required();
  cmd->add_option("--max-v", a->max_v, "Cap on |v| sent, m/s, on every backend")
      ->check(number_in(0, HUGE_VAL, true));
  cmd->add_option("--max-w", a->max_w, "Cap on |w| sent, rad/s")
      ->check(number_in(0, HUGE_VAL, true));
  cmd->add_option("--max-accel", a->max_accel, "Cap on the command's change, m/s^2")
      ->check(number_in(0, HUGE_VAL, true));
  cmd->add_option("--max-alpha", a->max_alpha, "Cap on the command's rotational change, rad/s^2")
      ->check(number_in(0, HUGE_VAL, true));
  cmd->add_option("--soft-start", a->soft_start,
                  "Seconds over which the speed caps ramp from zero (default 1 on arcos, 0 "
                  "elsewhere)")
      ->check(number_in(0));
  cmd->add_option("--fence", a->fence,
                  "X0,Y0,X1,Y1: the box (m, odometry frame, the plan starting at 0,0) the robot "
                  "must stay in, or none (default on arcos: the plan's footprint grown by 1 m)");
  cmd->callback([a] {
    const int rc = run(*a);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace tracklab::cli
