// The fit behind `tracklab calibrate`: the profile's physical parameters that make the simulated
// robot, replayed under the logs' own commands, reproduce what the robot reported. Nonlinear
// least squares (whitened residuals of wheel speeds, v, w and pose, a Huber loss against the
// odd outlier), solved derivative-free with NLopt's BOBYQA: the residuals come from a simulation
// whose command latency acts in whole servo ticks, so they are piecewise constant in it and
// finite-difference gradients would be zero or spikes. A first stage on the fast firmware plant,
// the last on the Bullet robot. Identifiability from the Jacobian at the optimum (secant steps of
// at least a servo tick): standard errors, correlations; a parameter the logs do not determine
// is reported and left at its prior.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "sim/calibrate/log.hpp"
#include "sim/calibrate/replay.hpp"
#include "sim/robot/profile.hpp"

namespace tracklab::calibrate {

// A parameter the fit may free: a numeric key of the profile (profile_number_keys()).
struct ParamSpec {
  std::string key;  // "firmware.trans_latency"
  double lo, hi;    // bounds of the search, in the key's unit
  double scale;     // its typical size: the search's unit step
  double min_step;  // smallest secant step that changes the simulation (a servo tick for a
                    // latency), in the key's unit
  const char* unit;
  bool by_default;  // freed when --params is not given
};

// Every parameter the fit knows, in the order reports list them.
const std::vector<ParamSpec>& parameter_specs();
// "a,b,c" -> the specs; "default" or "" -> the by_default ones. Throws std::invalid_argument
// naming --params and listing the known keys on an unknown one.
std::vector<ParamSpec> parse_params(const std::string& list);

struct FitOptions {
  std::vector<ParamSpec> params;   // freed; every other number stays the profile's
  bool firmware_stage = true;      // the fast first stage
  bool bullet_stage = true;        // the final stage on the Bullet robot
  int firmware_evaluations = 400;  // BOBYQA's budget per stage
  int bullet_evaluations = 30;
  // Whitening: the residual one standard deviation stands for (the report's resolution and a
  // little slip), per channel.
  double sigma_wheel = 0.01, sigma_v = 0.01, sigma_w = 0.02;  // m/s, m/s, rad/s
  double sigma_position = 0.05, sigma_heading = 0.05;         // m, rad
  double huber = 3;  // whitened residual beyond which the loss grows linearly
  // A parameter is unidentifiable beyond these: standard error against its value, and the
  // largest |correlation| with another freed parameter.
  double max_relative_se = 0.25, max_correlation = 0.98;
  std::function<void(const std::string&)> print;  // progress lines; none when empty
};

struct ParamResult {
  ParamSpec spec;
  double nominal = 0, fitted = 0, se = 0;  // fitted == nominal when not identifiable
  bool identifiable = true;
  std::string why;         // why not ("not excited by the logs", "SE 40 % of the value", ...)
  double sensitivity = 0;  // whitened residual norm per unit of `scale`, at the optimum
};

struct LogFit {
  const CommandLog* log = nullptr;
  bool validation = false;
  Gap before, after;                     // the sim-to-real gap, nominal and calibrated (Bullet)
  double rms_before = 0, rms_after = 0;  // whitened residual RMS
  std::vector<RobotReport> sim_before, sim_after;
};

struct FitResult {
  RobotProfile profile;  // the calibrated profile (identifiable parameters at their fit)
  std::vector<ParamResult> params;
  std::vector<std::string> correlated;  // keys of the correlation matrix's rows, in order
  Eigen::MatrixXd correlation;
  std::vector<LogFit> logs;  // fit logs, then validation logs
  int evaluations_firmware = 0, evaluations_bullet = 0;
  double seconds_firmware = 0, seconds_bullet = 0, seconds_replay = 0;  // replay: one Bullet replay
};

// The whitened residuals of one replay against its log, as the fit sees them.
Eigen::VectorXd residuals(const CommandLog& log, const std::vector<RobotReport>& sim,
                          const FitOptions& options);

// Fits `options.params` of `nominal` to `logs` (each checked with check_moving first) and
// reports every log of `logs` and `validation` before and after. Throws std::runtime_error on a
// log at rest or a profile that cannot be simulated.
FitResult fit(const RobotProfile& nominal, const std::vector<CommandLog>& logs,
              const std::vector<CommandLog>& validation, const FitOptions& options);

}  // namespace tracklab::calibrate
