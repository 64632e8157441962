// One scenario run once per controller, and the ISE table in the paper's shape (rows e_x, e_y,
// e_v, e_w; a column per controller), printed and written as CSV and JSON.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "sim/session/recording.hpp"
#include "sim/session/run_session.hpp"

namespace tracklab::session {

// The ISE table's rows, in the paper's order, with their units: the one list every table and
// page of a comparison prints.
struct IseRow {
  const char* name;
  const char* unit;
  double ErrorComponents::*field;
};
inline constexpr IseRow kIseRows[] = {{"e_x", "m^2", &ErrorComponents::e_x},
                                      {"e_y", "m^2", &ErrorComponents::e_y},
                                      {"e_v", "m^2/s^2", &ErrorComponents::e_v},
                                      {"e_w", "rad^2/s^2", &ErrorComponents::e_w}};

struct ComparisonColumn {
  std::string controller;
  RunOutcome outcome;
  std::filesystem::path dir;  // its log.csv, metrics.json, run.yaml
};

struct Comparison {
  std::string title;
  std::vector<ComparisonColumn> columns;
  std::vector<std::string> files;          // the video and the figures written for it
  std::vector<std::string> warnings;       // run_warnings() of its runs, each once
  std::vector<std::string> figure_errors;  // figures that could not be written, each named
  bool complete() const;                   // every run ran to its end
};

// Runs `base` with controller.name set to each of `controllers` into out_dir/<controller>/,
// writes out_dir/{ise.csv,ise.json}. With recording.video set, all robots race in one video.
// `factory` makes each controller by name, as for prepare_run(). own_params[name] (--params
// FILE) are set on that controller only, over base's.
Comparison run_comparison(const std::string& title, const Scenario& base,
                          const std::vector<std::string>& controllers,
                          const std::optional<std::filesystem::path>& models,
                          const std::filesystem::path& out_dir, const RecordingOptions& recording,
                          const RunControl& control = {}, const ControllerFactory& factory = {},
                          const std::map<std::string, ControllerParams>& own_params = {});

// ISE against the pose the controller saw (odometry, as the paper measured) or ground truth.
const ErrorComponents& ise_of(const Metrics& m, bool truth);

// The table as text; `paper` (one ErrorComponents per column, same order) is printed beside it.
std::string format_ise_table(const Comparison& c, bool truth,
                             const std::vector<ErrorComponents>* paper = nullptr);

}  // namespace tracklab::session
