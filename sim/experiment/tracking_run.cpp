#include "sim/experiment/tracking_run.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "sim/core/angle.hpp"

namespace tracklab {

const char* log_csv_header() {
  return "t,x_ref,y_ref,x,y,theta,v,w,v_ref,w_ref,v_cmd,w_cmd,x_true,y_true,theta_true,v_true,"
         "w_true,contact";
}

LogRow make_log_row(double t, const Pose2& start, const RobotReport& report,
                    const std::optional<LogTruth>& truth) {
  LogRow row;
  row.t = t;
  // Odometry is reported in the frame the robot started in; the reference and the truth live in
  // the frame where the robot was placed at start.
  const Pose2 odom = compose(start, report.odom);
  row.x = odom.x, row.y = odom.y, row.theta = odom.theta;
  row.v = report.twist.v, row.w = report.twist.w;
  if (truth) {
    row.x_true = truth->pose.x, row.y_true = truth->pose.y, row.theta_true = truth->pose.theta;
    row.v_true = truth->twist.v, row.w_true = truth->twist.w;
    row.contact = truth->contact ? 1 : 0;
  }
  return row;
}

std::string format_log_row(const LogRow& r) {
  const double f[] = {r.t,      r.x_ref,  r.y_ref,      r.x,      r.y,      r.theta,
                      r.v,      r.w,      r.v_ref,      r.w_ref,  r.v_cmd,  r.w_cmd,
                      r.x_true, r.y_true, r.theta_true, r.v_true, r.w_true, r.contact};
  std::string line;
  char buf[32];
  for (std::size_t i = 0; i < std::size(f); ++i) {
    if (i) line += ',';
    if (std::isnan(f[i])) continue;  // empty field: no ground truth on hardware
    std::snprintf(buf, sizeof buf, "%.12g", f[i]);
    line += buf;
  }
  return line;
}

const char* status_name(RunStatus s) {
  switch (s) {
    case RunStatus::running:
      return "running";
    case RunStatus::complete:
      return "complete";
    case RunStatus::interrupted:
      return "interrupted";
    case RunStatus::failed:
      return "failed";
  }
  return "unknown";
}

namespace {

bool finite_positive(double v) {
  return std::isfinite(v) && v > 0;
}

}  // namespace

TrackingRun::TrackingRun(Backend& backend, Controller& controller, const Trajectory& reference,
                         const RunConfig& config)
    : backend_(backend), controller_(controller), reference_(reference), config_(config) {
  if (!finite_positive(config.T))
    throw std::runtime_error("T: the control period must be a positive number of seconds");
  if (!finite_positive(config.duration))
    throw std::runtime_error("duration: must be a positive number of seconds");
  if (config.pose_source == PoseSource::truth && !backend.ground_truth())
    throw std::runtime_error("pose_source: truth asked for, but backend '" + backend.name() +
                             "' has no ground truth");
  periods_ = static_cast<std::size_t>(std::llround(config.duration / config.T)) + 1;
  controller_.reset();
}

void TrackingRun::fail(const std::string& what) {
  backend_.stop();
  status_ = RunStatus::failed;
  error_ = what;
}

void TrackingRun::interrupt() {
  if (done()) return;
  backend_.stop();
  status_ = RunStatus::interrupted;
}

std::optional<LogRow> TrackingRun::step() {
  if (done()) return std::nullopt;
  try {
    const double T = config_.T;
    const double t = n_ * T;
    const RobotReport report = backend_.read();
    const GroundTruth* truth = backend_.ground_truth();

    std::optional<LogTruth> known;
    if (truth) known = LogTruth{truth->pose(), truth->twist(), truth->in_contact()};
    LogRow row = make_log_row(t, config_.start_pose, report, known);
    if (truth && config_.pose_source == PoseSource::truth) {
      row.x = row.x_true, row.y = row.y_true, row.theta = row.theta_true;
      row.v = row.v_true, row.w = row.w_true;
    }
    const Pose2 seen{row.x, row.y, row.theta};
    const Twist2 seen_twist{row.v, row.w};

    tl_controller_input in{};
    in.n = n_;
    in.t = t;
    for (int k = 0; k < TRACKLAB_REF_HORIZON; ++k) {
      const Eigen::Vector2d r = reference_.position(t + k * T);
      in.x_ref[k] = r.x();
      in.y_ref[k] = r.y();
    }
    row.x_ref = in.x_ref[0], row.y_ref = in.y_ref[0];
    in.x = seen.x, in.y = seen.y, in.theta = seen.theta;
    in.v = seen_twist.v, in.w = seen_twist.w;

    const tl_controller_output out = controller_.compute(in);
    row.v_ref = out.v_ref, row.w_ref = out.w_ref;
    row.v_cmd = out.v_cmd, row.w_cmd = out.w_cmd;
    backend_.write({out.v_cmd, out.w_cmd});

    MetricsSample s;
    s.t = t;
    s.ref = {row.x_ref, row.y_ref};
    s.v_ref = row.v_ref, s.w_ref = row.w_ref;
    s.v_cmd = row.v_cmd, s.w_cmd = row.w_cmd;
    s.seen = {Eigen::Vector2d(row.x, row.y), row.v, row.w};
    if (truth)
      s.truth = MeasuredState{Eigen::Vector2d(row.x_true, row.y_true), row.v_true, row.w_true};
    s.contact = row.contact == 1;
    metrics_.add(s);

    ++n_;
    if (n_ == periods_) {
      backend_.stop();
      status_ = RunStatus::complete;
    }
    return row;
  } catch (const std::exception& e) {
    fail(e.what());
    return std::nullopt;
  }
}

void TrackingRun::advance(const std::function<void(double)>& how) {
  if (done()) return;
  try {
    how ? how(config_.T) : backend_.advance(config_.T);
  } catch (const std::exception& e) {
    fail(e.what());
  }
}

Metrics TrackingRun::metrics() const {
  Metrics m = metrics_.result();
  m.interrupted = status_ == RunStatus::interrupted;
  m.error = error_;
  return m;
}

}  // namespace tracklab
