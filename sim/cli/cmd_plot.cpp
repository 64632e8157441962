// tracklab plot: redraws the paper's figures (path, speeds, errors) from runs' log.csv files.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "render/plots.hpp"
#include "sim/cli/commands.hpp"
#include "sim/cli/options.hpp"
#include "sim/core/atomic_file.hpp"

namespace tracklab::cli {

namespace {

namespace fs = std::filesystem;

struct PlotArgs {
  std::vector<std::string> dirs;
  std::string out;
  int width = 1200, height = 800;
};

// Where a comparison's overlay goes by default: the runs' common parent folder, which is where
// `tracklab compare` puts its runs.
fs::path common_parent(const std::vector<fs::path>& dirs) {
  fs::path parent = fs::absolute(dirs.front()).lexically_normal().parent_path();
  for (const auto& d : dirs) {
    if (fs::absolute(d).lexically_normal().parent_path() != parent) return dirs.front();
  }
  return parent;
}

// A run killed before its end (SIGKILL, a power cut) leaves its log under a temporary name only:
// say so and name it, rather than "cannot open" a file that was never meant to be there yet.
void check_log_present(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir / "log.csv", ec)) return;
  std::vector<std::string> temps;
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (is_temporary_of(entry.path().filename().string(), "log.csv"))
      temps.push_back(entry.path().string());
  if (temps.empty()) return;  // read_log_csv says it cannot open log.csv
  std::sort(temps.begin(), temps.end());
  std::string list;
  for (const auto& t : temps) list += (list.empty() ? "" : ", ") + t;
  throw std::runtime_error((dir / "log.csv").string() +
                           ": not there: the run did not end (it was killed?); its log up to "
                           "then is " +
                           list + " (copy it to log.csv, its last row may be cut, to plot it)");
}

void plot_command(const PlotArgs& a) {
  // Every input is read (and every error reported) before any figure is drawn.
  std::vector<render::RunLog> logs;
  std::vector<fs::path> dirs;
  for (const std::string& d : a.dirs) {
    const fs::path dir(d);
    if (!fs::is_directory(dir)) throw std::runtime_error(d + ": not a run folder");
    check_log_present(dir);
    render::RunLog log = render::read_log_csv(dir / "log.csv");
    log.label = render::run_label(dir);
    logs.push_back(std::move(log));
    dirs.push_back(dir);
  }
  const fs::path out = !a.out.empty()     ? fs::path(a.out)
                       : dirs.size() == 1 ? dirs.front()
                                          : common_parent(dirs);
  render::PlotOptions options;
  options.width = a.width, options.height = a.height;
  for (const auto& f : render::write_figures(logs, out, options)) {
    std::printf("%s\n", f.string().c_str());
  }
}

}  // namespace

void add_plot_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "plot", "Redraw a run's figures (XY path, v/w, e_x/e_y/|e|) from DIR/log.csv as PNG and SVG");
  auto args = std::make_shared<PlotArgs>();
  cmd->add_option("dirs", args->dirs,
                  "Run folders (with log.csv); several make a comparison overlay, labelled by "
                  "each run.yaml's controller name (else the folder name)")
      ->required();
  cmd->add_option("--out", args->out,
                  "Folder for the figures (default: DIR for one run, the runs' common parent "
                  "for several)");
  cmd->add_option("--width", args->width, "PNG width in pixels")->check(whole_number_in(400, 8000));
  // PLplot cannot lay out three stacked panels with their labels in less than ~300 px.
  cmd->add_option("--height", args->height, "PNG height in pixels")
      ->check(whole_number_in(400, 8000));
  cmd->callback([args] { plot_command(*args); });
}

}  // namespace tracklab::cli
