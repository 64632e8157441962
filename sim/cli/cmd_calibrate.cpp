// `tracklab calibrate`: fits the profile's physical parameters to a robot's excitation logs and
// prints the sim-to-real gap, nominal against calibrated, for the fit and the validation logs.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "sim/calibrate/fit.hpp"
#include "sim/calibrate/log.hpp"
#include "sim/calibrate/outputs.hpp"
#include "sim/cli/commands.hpp"
#include "sim/core/data_path.hpp"
#include "sim/core/format.hpp"
#include "sim/session/run_session.hpp"

namespace tracklab::cli {
namespace {

struct CalibrateArgs {
  std::string profile, logs, validate, truth, params, out, stages = "firmware,bullet";
  int firmware_evaluations = 400, bullet_evaluations = 30;
  unsigned jobs = 0;
};

void print_gap(const char* role, const calibrate::LogFit& l) {
  const double deg = 180 / 3.14159265358979323846;
  std::printf("%-10s %-28s %8.1f %8.1f  %8.2f %8.2f  %8.1f %8.1f  %8.2f %8.2f\n", role,
              l.log->file.parent_path().filename().string().c_str(), l.before.position * 1000,
              l.after.position * 1000, l.before.heading * deg, l.after.heading * deg,
              l.before.v * 1000, l.after.v * 1000, l.before.w * deg, l.after.w * deg);
}

void run(const CalibrateArgs& a) {
  namespace fs = std::filesystem;
  const RobotProfile nominal =
      load_profile(a.profile.empty() ? default_profile_path() : fs::path(a.profile));
  calibrate::FitOptions o;
  try {
    o.params = calibrate::parse_params(a.params);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(e.what());
  }
  o.firmware_stage = o.bullet_stage = false;
  for (const std::string& s : split(a.stages, ',')) {
    if (s == "firmware")
      o.firmware_stage = true;
    else if (s == "bullet")
      o.bullet_stage = true;
    else
      throw std::runtime_error("--stages: expected firmware and/or bullet, got '" + s + "'");
  }
  o.firmware_evaluations = a.firmware_evaluations;
  o.bullet_evaluations = a.bullet_evaluations;
  o.jobs = a.jobs;
  o.print = [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
  // Every log is read and checked before the output folder is touched.
  std::vector<calibrate::CommandLog> logs, held_out;
  for (const std::string& d : split(a.logs, ',')) logs.push_back(calibrate::read_log(d));
  if (logs.empty()) throw std::runtime_error("--logs: expected at least one log folder");
  if (!a.truth.empty()) {
    // One file per --logs folder, in order; "-" for a log without ground truth.
    const std::vector<std::string> files = split(a.truth, ',');
    if (files.size() != logs.size())
      throw std::runtime_error("--truth: " + std::to_string(files.size()) + " file(s) for " +
                               std::to_string(logs.size()) +
                               " --logs folder(s): expected one per log, in order ('-' for none)");
    for (std::size_t i = 0; i < files.size(); ++i)
      if (files[i] != "-") calibrate::read_truth(files[i], logs[i]);
  }
  if (!a.validate.empty())
    for (const std::string& d : split(a.validate, ',')) held_out.push_back(calibrate::read_log(d));
  for (const auto& l : logs) calibrate::check_moving(l);
  const FolderLock lock = session::prepare_output_dir(a.out);
  std::printf("calibrate: %zu parameter(s) of %s on %zu log(s), %zu held out\n", o.params.size(),
              nominal.file.string().c_str(), logs.size(), held_out.size());
  const calibrate::FitResult r = calibrate::fit(nominal, logs, held_out, o);

  std::printf("\n%-26s %12s %12s %10s  %s\n", "parameter", "nominal", "fitted", "SE",
              "identifiable");
  for (const auto& p : r.params)
    std::printf("%-26s %12.6g %12.6g %10.3g  %s\n", p.spec.key.c_str(), p.nominal, p.fitted, p.se,
                p.identifiable ? "yes" : ("no: " + p.why).c_str());
  std::printf("\nsim-to-real gap (RMS, nominal -> calibrated)\n");
  std::printf("%-10s %-28s %17s  %17s  %17s  %17s\n", "role", "log", "position [mm]",
              "heading [deg]", "v [mm/s]", "w [deg/s]");
  for (const auto& l : r.logs) print_gap(l.validation ? "validation" : "fit", l);
  for (const auto& l : r.logs)
    if (!l.log->truth.empty())
      std::printf("truth: %s: %zu measured poses, true position RMS %.1f -> %.1f mm\n",
                  l.log->truth_file.string().c_str(), l.log->truth.size(), l.truth_before * 1000,
                  l.truth_after * 1000);
  const auto files = calibrate::write_calibration(a.out, nominal, r);
  std::printf(
      "\nreplays: %d firmware, %d bullet (one Bullet replay %.2f s); wrote %zu files in %s\n",
      r.evaluations_firmware, r.evaluations_bullet, r.seconds_replay, files.size(), a.out.c_str());
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate", "Fit the robot profile to excitation logs (sim-to-real calibration)");
  cmd->add_option("--profile", a->profile, "Nominal robot profile (default: the Pioneer's)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--logs", a->logs, "Log folders (excite --out) to fit, comma-separated")
      ->required();
  cmd->add_option("--validate", a->validate, "Held-out log folders, comma-separated");
  cmd->add_option("--truth", a->truth,
                  "Measured poses, one CSV per --logs folder in order ('-' for none): t,x,y,theta "
                  "(motion capture) or lap,x,y,theta (UMBmark lap end poses), in the frame of the "
                  "robot's start");
  cmd->add_option("--params", a->params,
                  "Parameters to free, comma-separated: profile keys and body.* keys, default for "
                  "the default set (default: the default set)");
  cmd->add_option("--stages", a->stages, "firmware (fast plant) and/or bullet")
      ->capture_default_str();
  cmd->add_option("--firmware-evaluations", a->firmware_evaluations,
                  "Replay budget of the firmware stage")
      ->capture_default_str();
  cmd->add_option("--bullet-evaluations", a->bullet_evaluations,
                  "Replay budget of the Bullet stage")
      ->capture_default_str();
  cmd->add_option("--jobs,-j", a->jobs,
                  "Threads for independent replays; 0: one per core (the fit is the same for any)")
      ->capture_default_str();
  cmd->add_option("--out", a->out, "Folder for profile.yaml, calibration.json and index.html")
      ->required();
  cmd->callback([a] { run(*a); });
}

}  // namespace tracklab::cli
