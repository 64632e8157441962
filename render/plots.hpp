// The paper's figures (Figures 8-13) from runs' log.csv files, drawn with PLplot as PNG and SVG.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace tracklab::render {

// One run's log.csv, by column (SI units). Truth columns are NaN where the log left them empty.
struct RunLog {
  std::string label;  // legend text (controller name)
  std::vector<double> t, x_ref, y_ref, x, y, theta, v, w, v_ref, w_ref, v_cmd, w_cmd;
  std::vector<double> x_true, y_true, theta_true, v_true, w_true;
  bool has_truth = false;  // some row has ground truth (simulation)
};

// Reads a log.csv with a header naming at least t,x_ref,y_ref,x,y,theta,v,w,v_ref,w_ref,v_cmd,
// w_cmd (the *_true columns may be missing or empty). Throws std::runtime_error "FILE:LINE: why".
RunLog read_log_csv(const std::filesystem::path& file);

// A run folder's label: `controller: name:` in DIR/run.yaml if present, else the folder's name.
std::string run_label(const std::filesystem::path& dir);

struct PlotOptions {
  int width = 1200, height = 800;  // PNG pixels (SVG uses the same page size)
};

// Writes xy.{png,svg} (path against the reference), speeds.{png,svg} (v, w against v_ref,
// w_ref) and errors.{png,svg} (e_x, e_y, |e| against time) into out_dir, one curve per run.
// Errors use ground truth when a run has it. Returns the files written; throws
// std::runtime_error if out_dir cannot be written or runs is empty.
std::vector<std::filesystem::path> write_figures(const std::vector<RunLog>& runs,
                                                 const std::filesystem::path& out_dir,
                                                 const PlotOptions& options = {});

}  // namespace tracklab::render
