// The run loop: joins a backend, a controller and a reference, one control period at a time
// (read the report, compute, write the command, advance), and logs what happened.
#pragma once

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "sim/core/backend.hpp"
#include "sim/experiment/controller_plugin.hpp"
#include "sim/experiment/metrics.hpp"
#include "sim/experiment/safety.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/experiment/trajectory.hpp"

namespace tracklab {

struct RunConfig {
  double T = 0.1;       // s, control period
  double duration = 0;  // s; the run computes round(duration / T) + 1 periods
  std::size_t horizon = TRACKLAB_REF_HORIZON;  // reference points per compute(), >= 1
  PoseSource pose_source = PoseSource::odometry;
  Pose2 start_pose;  // where the odometry frame starts in the reference frame
  // What is sent is the controller's output clamped to these (sim/experiment/safety.hpp); the
  // caller fills in the robot's own top speeds (effective_limits).
  CommandLimits limits;
  // The floor cleared for the robot, in the frame of log.csv's x, y (odometry placed at the
  // start pose): leaving it brakes the robot to rest on zero commands and ends the run, fenced.
  std::optional<Fence> fence;
  double deadline = 0;          // s of wall time for one compute; 0: T
  int deadline_misses = 3;      // computes over it in a row that stop the robot
  bool deadline_stops = false;  // act on them (a real robot); otherwise they are only counted
  // s of the robot's time a fenced run may take to come to rest before it is stopped outright.
  double brake_timeout = 5;
};

// One row of log.csv: SI units; the *_true fields are NaN when the backend has no ground truth.
struct LogRow {
  static constexpr double none = std::numeric_limits<double>::quiet_NaN();
  double t = 0, x_ref = 0, y_ref = 0;
  double x = 0, y = 0, theta = 0, v = 0, w = 0;  // what the controller saw
  double v_ref = 0, w_ref = 0;                   // the kinematic layer's references
  double v_cmd = 0, w_cmd = 0;                   // what was sent (after the caps)
  double x_true = none, y_true = none, theta_true = none, v_true = none, w_true = none;
  double contact = none;  // 1 if the robot touched an obstacle during the period before, else 0
  // The controller's own output, before the caps; none while a fenced run brakes (the
  // controller is no longer asked). serve's log repeats the set-point the robot was given.
  double v_ctl = none, w_ctl = none;
};

// The header line of log.csv, and one row formatted for it (no trailing newline).
const char* log_csv_header();
std::string format_log_row(const LogRow& row);

// Ground truth for a log row, where the backend simulates it.
struct LogTruth {
  Pose2 pose;            // axle centre in the world frame
  Twist2 twist;          // body-frame v, w
  bool contact = false;  // touched an obstacle during the period before the row
};
// The measured part of a row at time t (run and serve share it): the odometry composed with
// start, the pose the robot was placed at, so x and x_true are in one frame; the truth if known.
// x_ref, y_ref and the references and commands are left at 0 for the caller.
LogRow make_log_row(double t, const Pose2& start, const RobotReport& report,
                    const std::optional<LogTruth>& truth);

// fenced: the robot left RunConfig::fence and was braked to rest; overrun: the controller missed
// its deadline RunConfig::deadline_misses times in a row and the robot was stopped.
enum class RunStatus { running, complete, interrupted, failed, fenced, overrun };
// Its name as logs, tables and the Python module print it: "running", "complete", ...
const char* status_name(RunStatus s);

class TrackingRun {
 public:
  // Checks T and duration (finite, positive) and resets the (configured) controller. Keeps
  // references: the backend, the controller and the reference must outlive the TrackingRun (a
  // session::PreparedRun owns all three). Not thread-safe; separate runs are independent.
  TrackingRun(Backend& backend, Controller& controller, const Trajectory& reference,
              const RunConfig& config);

  bool done() const { return status_ != RunStatus::running; }
  RunStatus status() const { return status_; }
  const std::string& error() const { return error_; }
  std::size_t period() const { return n_; }
  double time() const { return n_ * config_.T; }

  // The control half of a period: read the report, check the fence, compute, clamp, write the
  // command, log. Returns the row logged. On a controller or backend error the robot is
  // stopped, status becomes failed, and no row is returned. After the last period the robot is
  // stopped: complete. Outside the fence zero is written at once and the following periods
  // brake to rest (rows logged, the controller not asked), then the robot is stopped: fenced.
  // A deadline stop stops the robot before its row is returned: overrun.
  std::optional<LogRow> step();
  // The other half: lets the period pass (by default backend.advance(T); a recorder passes its
  // own, which splits the period into video frames). A backend error fails the run.
  void advance(const std::function<void(double)>& how = {});
  // Ends the run early (Ctrl-C): stops the robot; status interrupted.
  void interrupt();
  // Ends the run on an error found outside it (a recorder's shared advance): stops the robot.
  void fail(const std::string& what);

  Metrics metrics() const;

 private:
  LogRow brake(LogRow row);       // a period of a fenced run's braking
  void fill_reference(double t);  // ref_ over the horizon from t
  std::vector<tl_reference_point> ref_;
  Backend& backend_;
  Controller& controller_;
  const Trajectory& reference_;
  RunConfig config_;
  std::size_t n_ = 0, periods_ = 0;
  RunStatus status_ = RunStatus::running;
  std::string error_;
  MetricsAccumulator metrics_;
  CommandLimiter limiter_;
  SaturationWatch saturation_;
  DeadlineWatch deadline_;
  double peak_v_ = 0, peak_w_ = 0;
  std::optional<double> fence_margin_;  // the smallest seen
  double braking_since_ = -1;           // s: when the fence was left; < 0 while inside
  double heading_ref_ = 0;  // rad: the reference's direction of travel, held while it stands
};

}  // namespace tracklab
