// `tracklab identify`: the reaction-curve test (the paper's section 4.1) on the simulated robot,
// a table of the fitted FOPDT models beside the profile's (the paper's), and optional files.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "sim/cli/commands.hpp"
#include "sim/core/atomic_file.hpp"
#include "sim/core/data_path.hpp"
#include "sim/core/folder_lock.hpp"
#include "sim/experiment/identify.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/robot/profile.hpp"
#include "sim/session/backends.hpp"

namespace tracklab::cli {

namespace {

struct IdentifyArgs {
  std::string profile;           // default_profile_path()
  std::string config;            // a scenario: its robot.* keys (and world.floor_friction)
  std::vector<std::string> set;  // scenario overrides, after --profile
  std::string out;
  // The paper reads its models off the reaction curve: the two-point method is that reading.
  // Least squares fits an exponential to what is really a rate-limited ramp (the firmware's
  // acceleration profile) and reads a shorter tau and a longer t0; it is shown beside.
  std::string method = "two-point";
  IdentifyOptions options;
  double floor_friction = 0.9;  // Coulomb, wheel-floor: sim/physics/world.hpp's default floor
  bool floor_friction_given = false;
  bool v_step_given = false, w_step_given = false;
};

// FILE.yaml -> FILE-steps.csv beside it (FILE.csv could be mistaken for the models).
std::filesystem::path steps_path(const std::filesystem::path& out) {
  std::filesystem::path p = out;
  p.replace_extension();
  return p.string() + "-steps.csv";
}

void print_row(const char* channel, const StepRecord& r, const FopdtModel& other,
               const FopdtModel& paper) {
  std::printf("%-8s  %7.3f %7.3f %7.3f   %7.3f %7.3f %7.3f   %7.3f %7.3f %7.3f\n", channel,
              r.model.k, r.model.tau, r.model.t0, other.k, other.tau, other.t0, paper.k, paper.tau,
              paper.t0);
}

void run(const IdentifyArgs& a) {
  // With --config or --set, the robot is the scenario's (robot.urdf, robot.profile, robot.<section>
  // .<key>, as run takes it), --profile being robot.profile before the --set ones.
  const bool scenario = !a.config.empty() || !a.set.empty();
  double floor_friction = a.floor_friction;
  RobotProfile profile;
  if (scenario) {
    std::vector<std::string> set;
    if (!a.profile.empty()) set.push_back("robot.profile=" + a.profile);
    set.insert(set.end(), a.set.begin(), a.set.end());
    const Scenario s = load_scenario(a.config, set);
    profile = load_robot_profile(s);
    if (!a.floor_friction_given) floor_friction = s.world.floor_friction;
  } else {
    profile =
        load_profile(a.profile.empty() ? default_profile_path() : std::filesystem::path(a.profile));
  }
  IdentifyOptions options = a.options;
  options.period = profile.firmware.report_period;  // one control cycle per motor report
  // The paper's steps (0.3 m/s, 0.5 rad/s) are beyond a small robot's settable maxima: without
  // --v-step / --w-step, such a robot is stepped at half of them.
  if (!a.v_step_given && options.v_step > profile.firmware.trans_vel_max)
    options.v_step = 0.5 * profile.firmware.trans_vel_max;
  if (!a.w_step_given && options.w_step > profile.firmware.rot_vel_max)
    options.w_step = 0.5 * profile.firmware.rot_vel_max;
  if (a.method == "least-squares") {
    options.method = FitMethod::least_squares;
  } else if (a.method == "two-point") {
    options.method = FitMethod::two_point;
  } else {
    throw std::runtime_error("--method: expected least-squares or two-point, got " + a.method);
  }
  if (!std::isfinite(floor_friction) || !(floor_friction > 0))
    throw std::runtime_error("--floor-friction: expected a positive number");
  // The output files are opened (as temporaries) before the experiment, so a bad --out fails
  // at once and a failure later leaves neither file behind.
  FolderLock lock;  // declared first: released after the files are in place
  std::unique_ptr<AtomicFile> yaml, steps;
  std::filesystem::path out = a.out, csv;
  if (!a.out.empty()) {
    if (std::filesystem::is_directory(out))
      throw std::runtime_error("--out " + a.out + ": is a folder; expected FILE.yaml");
    csv = steps_path(out);
    // The folder the two files go into, as every command's output folder: one writer at a time.
    lock = FolderLock(out.parent_path().empty() ? std::filesystem::path(".") : out.parent_path());
    yaml = std::make_unique<AtomicFile>(out);
    steps = std::make_unique<AtomicFile>(csv);
  }
  const std::unique_ptr<Backend> backend = session::make_sim_backend(profile, floor_friction);
  IdentifyResult result = identify(*backend, options);
  backend->stop();

  std::printf("FOPDT models of %s (steps: v %.3g m/s, w %.3g rad/s; method %s)\n",
              backend->name().c_str(), options.v_step, options.w_step, a.method.c_str());
  const bool two_point = options.method == FitMethod::two_point;
  std::printf("%-8s  %-23s   %-23s   %-23s\n", "", ("identified (" + a.method + ")").c_str(),
              two_point ? "least squares" : "two-point reading", "profile (paper)");
  std::printf("%-8s  %7s %7s %7s   %7s %7s %7s   %7s %7s %7s\n", "channel", "k", "tau [s]",
              "t0 [s]", "k", "tau [s]", "t0 [s]", "k", "tau [s]", "t0 [s]");
  auto other = [&](const StepRecord& r) { return two_point ? r.fit.model : r.fit.two_point; };
  print_row("linear", result.linear, other(result.linear), profile.linear);
  print_row("angular", result.angular, other(result.angular), profile.angular);

  if (yaml) {
    yaml->write(models_yaml(result.linear.model, result.angular.model));
    steps->write(steps_csv(result));
    steps->commit();
    yaml->commit();
    std::printf("wrote %s and %s\n", out.string().c_str(), csv.string().c_str());
  }
}

}  // namespace

void add_identify_command(CLI::App& app) {
  auto args = std::make_shared<IdentifyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "identify", "Reaction-curve FOPDT identification of the simulated robot (paper, 4.1)");
  cmd->add_option("--profile", args->profile, "Robot profile YAML")->capture_default_str();
  cmd->add_option("--out", args->out,
                  "Write the models to FILE.yaml and the raw steps to FILE-steps.csv");
  cmd->add_option("--v-step", args->options.v_step,
                  "Linear speed step, m/s (half firmware.trans_vel_max if that is lower)")
      ->capture_default_str()
      ->each([args](const std::string&) { args->v_step_given = true; });
  cmd->add_option("--w-step", args->options.w_step,
                  "Angular speed step, rad/s (half firmware.rot_vel_max if that is lower)")
      ->capture_default_str()
      ->each([args](const std::string&) { args->w_step_given = true; });
  cmd->add_option("--settle", args->options.settle, "Rest before each step, s")
      ->capture_default_str();
  cmd->add_option("--record", args->options.record, "Recorded time after each step, s")
      ->capture_default_str();
  cmd->add_option("--floor-friction", args->floor_friction, "Floor Coulomb friction coefficient")
      ->capture_default_str()
      ->each([args](const std::string&) { args->floor_friction_given = true; });
  cmd->add_option("--config", args->config,
                  "Scenario YAML whose robot (robot.urdf, robot.profile, overrides) to identify")
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", args->set, "Override a scenario key: a.b=value (repeatable)");
  cmd->add_option("--method", args->method,
                  "two-point (the reaction-curve reading, default) or least-squares")
      ->capture_default_str();
  cmd->callback([args] { run(*args); });
}

}  // namespace tracklab::cli
