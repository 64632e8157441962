// Video, snapshots and figures of runs: the app's bridge from the simulation to render/. Opened
// (and every option checked) before the robots move; finished on every exit path, so an
// interrupted run still leaves a playable video.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <filesystem>
#include "sim/experiment/tracking_run.hpp"

namespace tracklab::session {

struct PreparedRun;

struct RecordingOptions {
  std::string video;                    // --video FILE.mp4
  std::vector<std::string> snapshots;   // --snapshot T:FILE.png
  std::string camera = "top-down";      // --camera top-down | follow | chase | fixed:P:T
  std::string resolution = "1280x720";  // --resolution WxH
  int fps = 30;                         // --fps
  bool plots = true;                    // figures beside the logs (--no-plots to skip)
};

class Recording {
 public:
  // Validates every option and opens the video; throws before any run starts. The runs must
  // outlive the recording.
  Recording(const RecordingOptions& options, std::vector<PreparedRun*> runs);
  ~Recording();
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;

  // Whether the runs' periods must pass through advance() (video or snapshots asked for).
  bool captures() const;
  // Notes run i's row (trails, HUD).
  void on_row(std::size_t i, const LogRow& row);
  // Lets one control period pass on every run's backend together, in physics steps, taking the
  // frames and snapshots that fall inside it.
  void advance(double period);
  // Flushes and finalises the video; idempotent.
  void finish();
  // Figures of finished runs written into each run's folder (and `compare_dir` for several).
  void plot(const std::vector<std::filesystem::path>& run_dirs,
            const std::filesystem::path& compare_dir);
  std::vector<std::string> files() const;  // what was written, for the user
  // Figures plot() drew but could not write (a full disk), each naming its file: the run itself
  // went as it went, but the command must not end as if every output were there.
  std::vector<std::string> figure_errors() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The list of figures Recording::plot drew into a folder, one file name a line: a rerun removes
// those and no others (a user's own xy.png in the folder is not tracklab's to delete).
inline constexpr const char* kFigureManifest = ".tracklab-figures";

// Removes the figures an earlier Recording::plot drew into dir, as its manifest lists them (only
// names plot draws: xy, speeds, errors; PNG and SVG), and the manifest.
void remove_figures(const std::filesystem::path& dir);

}  // namespace tracklab::session
