// The fit behind `tracklab calibrate`: the profile's physical parameters that make the simulated
// robot, replayed under the logs' own commands, reproduce what the robot reported. Nonlinear
// least squares (whitened residuals of wheel speeds, v, w and pose, a Huber loss against the
// odd outlier), solved derivative-free with NLopt's BOBYQA: the residuals come from a simulation
// whose command latency acts in whole servo ticks, so they are piecewise constant in it and
// finite-difference gradients would be zero or spikes. A first stage on the fast firmware plant,
// the last on the Bullet robot. Identifiability from the Jacobian at the optimum (secant steps of
// at least a servo tick): standard errors, correlations; a parameter the logs do not determine
// is reported and left at its prior. With ground truth (measured poses, read_truth), the
// residuals take in the simulated robot's true pose against them, and the parameters of the body
// odometry cannot see (the wheel radii and track the robot really has) can be freed.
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
// "body.*" keys are the Bullet robot's Body (replay.hpp), in SI: body.wheel_radius_left/right
// and body.wheel_separation in m (the geometry it really has), body.payload_mass (kg),
// body.payload_x (m), body.tyre_friction, body.caster_friction (N m).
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
  // A measured pose against the simulated robot's true one: what a motion-capture system or a
  // tape measure resolves, and a little slip the replay does not share.
  double sigma_truth_position = 0.005, sigma_truth_heading = 0.005;  // m, rad
  double huber = 3;  // whitened residual beyond which the loss grows linearly
  // A parameter is unidentifiable beyond these: standard error against its value, and the
  // largest |correlation| with another freed parameter.
  double max_relative_se = 0.25, max_correlation = 0.98;
  // Threads for the replays that do not depend on each other (a Jacobian's columns, a latency
  // scan's candidates, the gap's before and after); 0: one per core. The result is the same,
  // to the bit, for any number.
  unsigned jobs = 1;
  std::function<void(const std::string&)> print;  // progress lines; none when empty
};

struct ParamResult {
  ParamSpec spec;
  double nominal = 0, fitted = 0, se = 0;  // fitted == nominal when not identifiable
  bool identifiable = true;
  std::string why;         // why not ("not excited by the logs", "SE 40 % of the value", ...)
  double sensitivity = 0;  // whitened residual norm per unit of `scale`, at the optimum
};

// Whether a parameter is the Bullet robot's body ("body.*"), and whether only ground truth shows
// it (the drive geometry: odometry counts with the radii and track the firmware believes).
bool is_body_param(const std::string& key);
bool needs_truth(const std::string& key);

struct LogFit {
  const CommandLog* log = nullptr;
  bool validation = false;
  Gap before, after;  // the sim-to-real gap, nominal and calibrated (Bullet)
  // With ground truth: RMS of the simulated true position minus the measured one, m.
  double truth_before = 0, truth_after = 0;
  double rms_before = 0, rms_after = 0;  // whitened residual RMS
  std::vector<RobotReport> sim_before, sim_after;
};

struct FitResult {
  RobotProfile profile;  // the calibrated profile (identifiable parameters at their fit)
  Body body;             // the calibrated body (identity when no body.* key was freed)
  std::vector<ParamResult> params;
  std::vector<std::string> correlated;  // keys of the correlation matrix's rows, in order
  Eigen::MatrixXd correlation;
  std::vector<LogFit> logs;  // fit logs, then validation logs
  int evaluations_firmware = 0, evaluations_bullet = 0;
  double seconds_firmware = 0, seconds_bullet = 0, seconds_replay = 0;  // replay: one Bullet replay
};

// The whitened residuals of one replay against its log, as the fit sees them; with `truth` (the
// replay's true pose at each of log.truth's times, replay()'s) the measured poses against it too.
Eigen::VectorXd residuals(const CommandLog& log, const std::vector<RobotReport>& sim,
                          const FitOptions& options, const std::vector<Pose2>* truth = nullptr);

// Fits `options.params` of `nominal` to `logs` (each checked with check_moving first) and
// reports every log of `logs` and `validation` before and after. Throws std::runtime_error on a
// log at rest or a profile that cannot be simulated.
FitResult fit(const RobotProfile& nominal, const std::vector<CommandLog>& logs,
              const std::vector<CommandLog>& validation, const FitOptions& options);

}  // namespace tracklab::calibrate
