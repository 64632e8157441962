// The reaction-curve identification (the paper's section 4.1) on any robot behind a Backend: a
// step in the commanded linear speed, then one in the angular speed, each fitted as an FOPDT.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sim/core/backend.hpp"
#include "sim/robot/fopdt.hpp"

namespace tracklab {

// Which estimate becomes the model: the two-point reaction-curve reading (default: the paper's
// method) or its least-squares refinement. The firmware's acceleration profile makes the step
// response a ramp, which least squares reads with a shorter tau and longer t0 than the paper.
enum class FitMethod { least_squares, two_point };

struct IdentifyOptions {
  double v_step = 0.3;  // m/s: the paper's experiment speed
  // rad/s: at 100 deg/s^2 the firmware ramps to it in 0.29 s, the time scale the paper's
  // tau_w = 0.15 s reflects; the report's 3 mm/s / 0.33 m = 0.009 rad/s step is < 2 % of it; the
  // rims turn at 0.08 m/s, far from any limit.
  double w_step = 0.5;
  double settle = 2.0;  // s at zero command before each step (and after the last)
  double record = 4.0;  // s recorded after each step: 8 tau of the slower (linear) channel
  double period = 0.1;  // s per control cycle: the Pioneer's report period
  FitMethod method = FitMethod::two_point;
};

// One channel's experiment: what was commanded and what the robot reported, per cycle.
struct StepRecord {
  std::string channel;           // "linear" or "angular"
  std::vector<double> t;         // s, report times (backend clock)
  std::vector<double> command;   // m/s or rad/s, commanded after the report at t
  std::vector<double> response;  // m/s or rad/s, the report's body speed at t
  StepResponse step;             // what was fitted
  FopdtFit fit;
  FopdtModel model;  // the chosen estimate (IdentifyOptions::method)
};

struct IdentifyResult {
  StepRecord linear, angular;
};

// Runs both steps on the backend (leaves it commanded to zero) and fits them.
IdentifyResult identify(Backend& backend, const IdentifyOptions& options = {});

// "linear: {k: ..., tau: ..., t0: ...}\nangular: {...}\n" in SI, the shape profiles and the
// controllers read.
std::string models_yaml(const FopdtModel& linear, const FopdtModel& angular);

// The raw steps as CSV text: channel,t,t_from_step,command,response (SI), one row per report.
std::string steps_csv(const IdentifyResult& result);

// Writes the models as YAML and the raw steps as CSV (channel,t,t_from_step,command,response);
// each file atomically, so a failure never leaves a half-written one.
void write_models_yaml(const std::filesystem::path& file, const IdentifyResult& result);
void write_steps_csv(const std::filesystem::path& file, const IdentifyResult& result);

}  // namespace tracklab
