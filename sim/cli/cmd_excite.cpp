// `tracklab excite`: drives a robot (sim, model or a real one over ARCOS) through an excitation
// plan and records every report with the command sent after it, for `tracklab calibrate`.
#include <cstdio>
#include <filesystem>
#include <memory>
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

struct ExciteArgs {
  std::string backend = "sim", serial, connect, plan, space = "3x3", out, profile;
  bool lockstep = false;
};

void run(const ExciteArgs& a) {
  namespace fs = std::filesystem;
  // Every check comes before a robot is connected (and its motors enabled).
  const fs::path plan_file =
      a.plan.empty() ? data_root() / "worlds/excite/default.yaml" : fs::path(a.plan);
  const calibrate::ExcitePlan plan = calibrate::load_plan(plan_file);
  const auto [w, h] = calibrate::parse_space(a.space, "--space");
  calibrate::check_space(plan, w, h, calibrate::kBodyMargin);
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
    backend = std::make_unique<arcos::ArcosBackend>(ao);
  } else {
    throw std::runtime_error("--backend: expected sim, model or arcos, got '" + a.backend + "'");
  }
  try {
    session::check_period(*backend, plan.period);
  } catch (const std::exception& e) {
    backend->stop();
    throw std::runtime_error(plan_file.string() + ": period: " + e.what());
  }
  const Interrupts interrupts;
  calibrate::RecordOptions ro;
  ro.stop = interrupts.token();
  std::printf("excite: %s, plan %s (%zu segments, %.0f s)\n", backend->name().c_str(),
              plan.name.c_str(), plan.segments.size(), plan.duration());
  std::fflush(stdout);
  const calibrate::RobotIdentity id = calibrate::identify_backend(*backend, robot);
  calibrate::CommandLog log = calibrate::record(*backend, plan, id, ro);  // stops the robot
  if (const std::string why = backend->stop_error(); !why.empty())
    std::fprintf(stderr, "excite: the stop did not reach the robot: %s\n", why.c_str());
  log.file = fs::path(a.out) / "excite.csv";
  write_file_atomically(fs::path(a.out) / "excite.yaml", calibrate::excite_yaml(log));
  write_file_atomically(log.file, calibrate::excite_csv(log));
  std::printf("wrote %s (%zu reports) and %s\n", log.file.string().c_str(), log.rows.size(),
              (fs::path(a.out) / "excite.yaml").string().c_str());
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
  cmd->callback([a] { run(*a); });
}

}  // namespace tracklab::cli
