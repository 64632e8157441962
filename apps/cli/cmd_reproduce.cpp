// tracklab reproduce paper: the paper's Table 1 (lacr vs lacr-kinematic, square) and Table 2
// (pi vs lacr, square and circle), our numbers beside the paper's.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "apps/cli/commands.hpp"
#include "apps/cli/options.hpp"
#include "core/atomic_file.hpp"
#include "core/data_path.hpp"
#include "session/comparison.hpp"

namespace tracklab::cli {

using namespace tracklab::session;

namespace {

namespace fs = std::filesystem;

struct ReproduceArgs {
  std::string what = "paper", out = "runs/paper", models;
  std::vector<std::string> set;
  bool videos = false;
  RecordingOptions recording;
};

// Guevara et al. (2019), Tables 1 and 2, as printed.
const std::vector<ErrorComponents> kTable1Square = {{0.1157, 0.09316, 0.0993, 0.2551},
                                                    {0.1297, 0.0933, 0.1021, 0.2523}};
const std::vector<ErrorComponents> kTable2Square = {{1.1445, 0.0926, 1.3743, 0.4573},
                                                    {1.4014, 0.081, 1.3701, 0.1164}};
const std::vector<ErrorComponents> kTable2Circle = {{0.5829, 1.8225, 2.2751, 5.5697},
                                                    {0.5336, 1.7816, 2.2417, 5.1885}};

fs::path world(const char* name) {
  return data_root() / "worlds" / name;
}

int reproduce_command(const ReproduceArgs& a) {
  if (a.what != "paper")
    throw std::runtime_error("reproduce: unknown experiment '" + a.what + "' (expected: paper)");
  std::optional<fs::path> models;
  if (!a.models.empty()) models = a.models;
  const fs::path out = a.out;
  const Interrupts interrupts;

  struct Experiment {
    const char* title;
    const char* scenario;
    std::vector<std::string> controllers;
    const std::vector<ErrorComponents>* paper;
    const char* dir;
  };
  const Experiment experiments[] = {
      {"Table 1: square, LACr vs conventional LACr",
       "paper-square.yaml",
       {"lacr", "lacr-kinematic"},
       &kTable1Square,
       "table1-square"},
      {"Table 2: square, PI vs LACr",
       "paper-square.yaml",
       {"pi", "lacr"},
       &kTable2Square,
       "table2-square"},
      {"Table 2: circle, PI vs LACr",
       "paper-circle.yaml",
       {"pi", "lacr"},
       &kTable2Circle,
       "table2-circle"},
  };
  std::string report;
  std::vector<Comparison> results;
  for (const Experiment& e : experiments) {
    const Scenario s = load_scenario(world(e.scenario), a.set);
    RecordingOptions rec = a.recording;
    if (a.videos) rec.video = (out / e.dir / "race.mp4").string();
    ProgressBar bar(e.dir);
    results.push_back(run_comparison(e.title, s, e.controllers, models, out / e.dir, rec,
                                     run_control(interrupts, bar)));
    const std::string table = format_ise_table(results.back(), false, e.paper);
    std::fputs(table.c_str(), stdout);
    std::fputs("\n", stdout);
    report += table + "\n";
    if (interrupts.requested()) break;
  }

  // The shapes the paper's conclusions rest on, checked on our numbers.
  std::string checks;
  auto check = [&](bool ok, const std::string& what) {
    checks += std::string(ok ? "  [ok]   " : "  [DIFF] ") + what + "\n";
  };
  const bool all_complete =
      results.size() == 3 &&
      std::all_of(results.begin(), results.end(), [](const Comparison& c) { return c.complete(); });
  if (all_complete) {
    const auto& t1 = results[0].columns;
    const ErrorComponents &l = ise_of(t1[0].outcome.metrics, false),
                          &k = ise_of(t1[1].outcome.metrics, false);
    for (auto [name, f] : {std::pair{"e_x", &ErrorComponents::e_x},
                           {"e_y", &ErrorComponents::e_y},
                           {"e_v", &ErrorComponents::e_v},
                           {"e_w", &ErrorComponents::e_w}}) {
      const double rel = std::abs(l.*f - k.*f) / std::max(std::abs(k.*f), 1e-12);
      char buf[128];
      std::snprintf(buf, sizeof buf, "Table 1 %s: lacr and lacr-kinematic within 25 %% (%.1f %%)",
                    name, 100 * rel);
      check(rel <= 0.25, buf);
    }
    for (int i : {1, 2}) {
      const auto& cols = results[i].columns;
      const double pi_w = ise_of(cols[0].outcome.metrics, false).e_w;
      const double lacr_w = ise_of(cols[1].outcome.metrics, false).e_w;
      char buf[160];
      std::snprintf(buf, sizeof buf, "Table 2 %s: lacr's e_w ISE below pi's (%.4g vs %.4g)",
                    i == 1 ? "square" : "circle", lacr_w, pi_w);
      check(lacr_w < pi_w, buf);
    }
    std::printf("What the paper's conclusions rest on:\n%s", checks.c_str());
  }
  report += "checks:\n" + checks;
  write_file_atomically(out / "report.txt", report);
  std::printf("report: %s\n", (out / "report.txt").c_str());
  for (const auto& r : results)
    for (const auto& f : r.files)
      // The tables' own figures and videos; each run's folder has its figures too.
      if (fs::path(f).parent_path().parent_path() == out) std::printf("  %s\n", f.c_str());
  for (const auto& r : results)
    for (const auto& c : r.columns)
      if (c.outcome.status == RunStatus::failed) {
        std::fprintf(stderr, "tracklab: %s failed: %s\n", c.controller.c_str(),
                     c.outcome.error.c_str());
        return 1;
      }
  return interrupts.requested() ? 130 : 0;
}

}  // namespace

void add_reproduce_command(CLI::App& app) {
  auto a = std::make_shared<ReproduceArgs>();
  CLI::App* cmd = app.add_subcommand("reproduce", "Run a published experiment: `reproduce paper`");
  cmd->add_option("experiment", a->what, "paper: Guevara et al. 2019, Tables 1 and 2")->required();
  cmd->add_option("--out", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--set", a->set, "Override a scenario key in every run: a.b=value");
  cmd->add_option("--models", a->models, "FOPDT models YAML written by `tracklab identify`")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--videos", a->videos,
                "Record each table's race, all its controllers in one video: DIR/race.mp4");
  add_recording_options(*cmd, a->recording);
  cmd->callback([a] {
    if (!a->recording.video.empty())
      throw std::runtime_error("reproduce: use --videos (one video per table), not --video");
    const int rc = reproduce_command(*a);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace tracklab::cli
