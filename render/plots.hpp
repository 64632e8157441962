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

// A polyline: x and y of its points.
struct PlotLine {
  std::vector<double> x, y;
};

// What a time series can show across `columns` pixel columns of [x0, x1]: per column its first,
// lowest, highest and last point, in their order (x ascending). At most 4 points a column
// whatever the length of the run, and every peak and trough is kept.
PlotLine decimate_series(const PlotLine& line, double x0, double x1, int columns);

// What a path (x not ordered: the XY plane) can show on a columns x rows pixel grid over
// [x0, x1] x [y0, y1]: a point only when it enters another pixel than the last kept one, and a
// step between two pixels only the first time it is drawn (a path retracing its laps adds
// nothing). Split into polylines where a retraced step is left out.
std::vector<PlotLine> decimate_path(const PlotLine& line, double x0, double x1, double y0,
                                    double y1, int columns, int rows);

// Writes xy.{png,svg} (path against the reference), speeds.{png,svg} (v, w against v_ref,
// w_ref) and errors.{png,svg} (e_x, e_y, |e| against time) into out_dir, one curve per run,
// each decimated to what the figure's pixels can show (decimate_series, decimate_path).
// Errors use ground truth when a run has it. Returns the files written; throws
// std::runtime_error if out_dir cannot be written or runs is empty.
std::vector<std::filesystem::path> write_figures(const std::vector<RunLog>& runs,
                                                 const std::filesystem::path& out_dir,
                                                 const PlotOptions& options = {});

// A metric over a 2-D grid: one cell per (x, y) pair, the colour on a log scale.
struct HeatMap {
  std::string title, x_label, y_label, value_label;
  std::vector<double> x, y;    // cell centres, ascending or not: cells are drawn in order
  std::vector<double> values;  // values[iy * x.size() + ix]; NaN: no value (drawn grey)
  std::vector<bool> failed;    // same layout: a cell with a failed run gets a cross
};

// Writes <stem>.png and <stem>.svg. Returns the files; throws std::runtime_error on a size
// mismatch or an unwritable folder.
std::vector<std::filesystem::path> write_heat_map(const HeatMap& map,
                                                  const std::filesystem::path& stem,
                                                  const PlotOptions& options = {});

// One group of values (a controller's runs) of a distribution panel.
struct Distribution {
  std::string label;
  std::vector<double> values;  // non-finite values are left out
};

// One metric: a box per group (box from the 25th to the 75th percentile, median line,
// whiskers from the 5th to the 95th, each value beyond them a point).
struct DistributionPanel {
  std::string title, y_label;
  std::vector<Distribution> groups;
};

// Writes <stem>.png and <stem>.svg, one panel per entry stacked. Returns the files.
std::vector<std::filesystem::path> write_distributions(const std::vector<DistributionPanel>& panels,
                                                       const std::filesystem::path& stem,
                                                       const PlotOptions& options = {});

// One curve of a line plot: (x, y) pairs, a line through them or, with `points`, a marker each.
struct PlotCurve {
  std::string label;
  std::vector<double> x, y;  // non-finite pairs are left out (and split a line)
  bool points = false;
};

// Curves against one x axis, e.g. a tuner's objective per evaluation.
struct LinePlot {
  std::string title, xlabel, ylabel;
  std::vector<PlotCurve> curves;
  bool log_y = false;  // logarithmic y axis; values <= 0 are then left out
};

// Writes <stem>.png and <stem>.svg. Returns the files; throws std::runtime_error when no curve
// has a point or the folder cannot be written.
std::vector<std::filesystem::path> write_line_plot(const LinePlot& plot,
                                                   const std::filesystem::path& stem,
                                                   const PlotOptions& options = {});

}  // namespace tracklab::render
