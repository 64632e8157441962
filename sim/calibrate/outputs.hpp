// What calibrate and replay leave in their output folders: the calibrated profile (commented with
// nominal, fitted and standard error), calibration.json, the figures and index.html.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sim/calibrate/fit.hpp"

namespace tracklab::calibrate {

// The nominal profile file's text with each identifiable parameter's number replaced by its fit
// and commented "nominal N, fitted F, SE S"; urdf: (and package_path:) made absolute so the file
// loads from any folder. Throws std::runtime_error naming the key a line cannot be found for.
std::string calibrated_profile_yaml(const RobotProfile& nominal, const FitResult& result);

// calibration.json: per parameter nominal, fitted, SE, identifiable (and why not); the
// correlation matrix; per log the residual RMS and the gap before and after; the timings.
std::string calibration_json(const FitResult& result);

// The figures of one log (recorded, simulated before and, when `after` is given, after):
// <stem>-speeds (v, w), <stem>-wheels (left and right rim speeds), <stem>-xy, <stem>-residuals.
std::vector<std::filesystem::path> log_figures(const CommandLog& log,
                                               const std::vector<RobotReport>& before,
                                               const std::vector<RobotReport>* after,
                                               const std::filesystem::path& stem,
                                               const std::string& before_label);

// Writes OUT/profile.yaml, OUT/calibration.json, the figures and OUT/index.html; the profile is
// read back with load_profile before anything is written. Returns the files.
std::vector<std::filesystem::path> write_calibration(const std::filesystem::path& out,
                                                     const RobotProfile& nominal,
                                                     const FitResult& result);

// replay's folder: the figures, gap.json and index.html for one log and its replay.
std::vector<std::filesystem::path> write_replay(const std::filesystem::path& out,
                                                const CommandLog& log, const RobotProfile& profile,
                                                const std::vector<RobotReport>& sim,
                                                const Gap& gap);

}  // namespace tracklab::calibrate
