// `tracklab replay`: the simulated robot under a recorded command stream (excite.csv, or a run's
// log.csv), the sim-to-real gap printed and both drawn.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "sim/calibrate/log.hpp"
#include "sim/calibrate/outputs.hpp"
#include "sim/calibrate/replay.hpp"
#include "sim/cli/commands.hpp"
#include "sim/core/data_path.hpp"
#include "sim/session/run_session.hpp"

namespace tracklab::cli {
namespace {

struct ReplayArgs {
  std::string log, profile, out;
};

void run(const ReplayArgs& a) {
  namespace fs = std::filesystem;
  const RobotProfile profile =
      load_profile(a.profile.empty() ? default_profile_path() : fs::path(a.profile));
  const calibrate::CommandLog log = calibrate::read_log(a.log);
  calibrate::check_log_matches(log, profile);
  const FolderLock lock = session::prepare_output_dir(a.out);
  const auto sim = calibrate::replay(profile, log, calibrate::Plant::bullet);
  const calibrate::Gap g = calibrate::sim_to_real_gap(log, sim);
  const double deg = 180 / 3.14159265358979323846;
  std::printf("sim-to-real gap of %s under %s (%zu reports):\n", log.file.string().c_str(),
              profile.file.string().c_str(), log.rows.size());
  std::printf("  position %.1f mm, heading %.2f deg, v %.1f mm/s, w %.2f deg/s (RMS)\n",
              g.position * 1000, g.heading * deg, g.v * 1000, g.w * deg);
  const auto files = calibrate::write_replay(a.out, log, profile, sim, g);
  std::printf("wrote %zu files in %s\n", files.size(), a.out.c_str());
}

}  // namespace

void add_replay_command(CLI::App& app) {
  auto a = std::make_shared<ReplayArgs>();
  CLI::App* cmd = app.add_subcommand(
      "replay", "Replay a recorded command stream on the simulated robot; print the gap");
  cmd->add_option("log", a->log, "excite folder (excite.csv) or a run's log.csv / folder")
      ->required();
  cmd->add_option("--profile", a->profile, "Robot profile (default: the Pioneer's)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "Folder for the figures, gap.json and index.html")->required();
  cmd->callback([a] { run(*a); });
}

}  // namespace tracklab::cli
