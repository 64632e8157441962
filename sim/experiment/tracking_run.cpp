#include "sim/experiment/tracking_run.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "sim/core/angle.hpp"

namespace tracklab {

const char* log_csv_header() {
  return "t,x_ref,y_ref,x,y,theta,v,w,v_ref,w_ref,v_cmd,w_cmd,x_true,y_true,theta_true,v_true,"
         "w_true,contact,v_ctl,w_ctl";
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
  const double f[] = {r.t,          r.x_ref,  r.y_ref,  r.x,       r.y,     r.theta,  r.v,
                      r.w,          r.v_ref,  r.w_ref,  r.v_cmd,   r.w_cmd, r.x_true, r.y_true,
                      r.theta_true, r.v_true, r.w_true, r.contact, r.v_ctl, r.w_ctl};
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
    case RunStatus::fenced:
      return "fenced";
    case RunStatus::overrun:
      return "overrun";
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
    : backend_(backend),
      controller_(controller),
      reference_(reference),
      config_(config),
      limiter_(config.limits),
      deadline_(config.deadline > 0 ? config.deadline : config.T, config.deadline_misses),
      heading_ref_(reference.initial_heading()) {
  if (!finite_positive(config.T))
    throw std::runtime_error("T: the control period must be a positive number of seconds");
  if (!finite_positive(config.duration))
    throw std::runtime_error("duration: must be a positive number of seconds");
  if (!(config.deadline >= 0) || config.deadline_misses < 1)
    throw std::runtime_error("deadline: expected a budget >= 0 s and at least 1 miss in a row");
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

void TrackingRun::fill_reference(double t) {
  // The turn rate as the heading's change over a short step ahead: right-sided like velocity(),
  // and exact to rounding on the built-ins' straight sides and arcs (constant rates).
  constexpr double h = 1e-6;
  const double T = config_.T;
  ref_.resize(std::max<std::size_t>(config_.horizon, 1));
  double held = reference_.initial_heading();
  for (std::size_t k = 0; k < ref_.size(); ++k) {
    const double tk = t + static_cast<double>(k) * T;
    const Eigen::Vector2d p = reference_.position(tk), u = reference_.velocity(tk);
    const Eigen::Vector2d u2 = reference_.velocity(tk + h);
    tl_reference_point& r = ref_[k];
    r.x = p.x(), r.y = p.y();
    r.v = u.norm();
    r.theta = r.v > 0 ? std::atan2(u.y(), u.x()) : held;
    held = r.theta;
    const double turn =
        r.v > 0 && u2.norm() > 0 ? std::atan2(u.x() * u2.y() - u.y() * u2.x(), u.dot(u2)) : 0;
    r.w = turn / h;
    r.kappa = r.v > 0 ? r.w / r.v : 0;
  }
}

std::optional<LogRow> TrackingRun::step() {
  if (done()) return std::nullopt;
  try {
    const double T = config_.T;
    const RobotReport report = backend_.read();
    // A robot that does not wait for the loop (arcos) may be whole periods ahead of it after a
    // slow compute: the backend's report is the newest, and the reference is taken at its time,
    // not at where the loop would have been. (Never in simulation: its time is the loop's.)
    if (report.t >= (static_cast<double>(n_) + 1) * T - 1e-9) {
      const auto now = static_cast<std::size_t>(std::llround(report.t / T));
      if (now >= periods_) {  // the robot's time passed the run's end while the loop was away
        backend_.stop();
        status_ = RunStatus::complete;
        return std::nullopt;
      }
      n_ = now;
    }
    const double t = n_ * T;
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
    const Eigen::Vector2d r0 = reference_.position(t);
    row.x_ref = r0.x(), row.y_ref = r0.y();

    if (config_.fence) {
      const double margin = config_.fence->margin(seen.x, seen.y);
      if (!fence_margin_ || margin < *fence_margin_) fence_margin_ = margin;
      if (braking_since_ < 0 && margin < 0) {
        // The stop first, before anything is logged: zero, braked by the robot's own profile.
        backend_.write({0, 0});
        limiter_.reset();
        braking_since_ = t;
      }
    }
    if (braking_since_ >= 0) return brake(row);

    tl_controller_input in{};
    in.n = n_;
    in.t = t;
    for (int k = 0; k < TRACKLAB_REF_HORIZON; ++k) {
      const Eigen::Vector2d r = reference_.position(t + k * T);
      in.x_ref[k] = r.x();
      in.y_ref[k] = r.y();
    }
    in.x = seen.x, in.y = seen.y, in.theta = seen.theta;
    in.v = seen_twist.v, in.w = seen_twist.w;
    fill_reference(t);
    in.horizon = ref_.size();
    in.ref = ref_.data();

    // Wall time, counted on every backend; acted on only where the robot does not wait for it.
    const auto t0 = std::chrono::steady_clock::now();
    const tl_controller_output out = controller_.compute(in);
    const double took =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (deadline_.record(took) && config_.deadline_stops) {
      backend_.stop();  // the late command is never sent
      status_ = RunStatus::overrun;
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "controller '%s' took longer than its deadline of %g s %zu periods in a row "
                    "(the last %.3g s, at t = %g s)",
                    controller_.name().c_str(), deadline_.budget(), deadline_.longest_run(), took,
                    t);
      error_ = buf;
      row.v_ctl = out.v_cmd, row.w_ctl = out.w_cmd;
      row.v_cmd = row.w_cmd = 0;
      row.v_ref = out.v_ref, row.w_ref = out.w_ref;
      ++n_;
      return row;
    }
    row.v_ref = out.v_ref, row.w_ref = out.w_ref;
    row.v_ctl = out.v_cmd, row.w_ctl = out.w_cmd;
    const Twist2 sent = limiter_.apply(t, T, {out.v_cmd, out.w_cmd});
    row.v_cmd = sent.v, row.w_cmd = sent.w;
    backend_.write(sent);
    saturation_.add(t, T, limiter_.clamped());
    if (std::isfinite(sent.v)) peak_v_ = std::max(peak_v_, std::abs(sent.v));
    if (std::isfinite(sent.w)) peak_w_ = std::max(peak_w_, std::abs(sent.w));

    MetricsSample s;
    s.t = t;
    s.ref = {row.x_ref, row.y_ref};
    s.v_ref = row.v_ref, s.w_ref = row.w_ref;
    s.v_cmd = row.v_cmd, s.w_cmd = row.w_cmd;
    s.seen = {Eigen::Vector2d(row.x, row.y), row.v, row.w, row.theta};
    if (truth)
      s.truth = MeasuredState{Eigen::Vector2d(row.x_true, row.y_true), row.v_true, row.w_true,
                              row.theta_true};
    const Eigen::Vector2d ref_velocity = reference_.velocity(t);
    if (ref_velocity.norm() > 1e-9) heading_ref_ = std::atan2(ref_velocity.y(), ref_velocity.x());
    s.theta_ref = heading_ref_;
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

LogRow TrackingRun::brake(LogRow row) {
  // Zero until the robot reports rest (or brake_timeout passes): the firmware's deceleration
  // brings it to a stop on its profile, with its motors still on. Then the robot is stopped.
  constexpr double kRestV = 0.005, kRestW = 0.01;  // m/s, rad/s: under a wheel tick per report
  row.v_ref = row.w_ref = LogRow::none;
  row.v_cmd = row.w_cmd = 0;
  const double t = row.t;
  const bool at_rest = t > braking_since_ && std::abs(row.v) < kRestV && std::abs(row.w) < kRestW;
  if (at_rest || t - braking_since_ >= config_.brake_timeout || n_ + 1 >= periods_) {
    backend_.stop();
    status_ = RunStatus::fenced;
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "left the fence %s at t = %g s (margin %.3g m): braked to rest and stopped",
                  format_fence(*config_.fence).c_str(), braking_since_, *fence_margin_);
    error_ = buf;
  } else if (t > braking_since_) {  // the crossing's own period wrote its zero already
    backend_.write({0, 0});
  }
  ++n_;
  return row;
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
  m.clamped_time = saturation_.total();
  m.longest_clamped = saturation_.longest();
  m.longest_clamped_from = saturation_.longest_from();
  m.peak_v_cmd = peak_v_, m.peak_w_cmd = peak_w_;
  m.fence_margin = fence_margin_;
  m.deadline_misses = deadline_.misses();
  const Backend::Lag lag = backend_.lag();
  m.stale_reports = lag.stale_reports;
  m.most_behind = lag.most_behind;
  if (status_ == RunStatus::fenced) m.stopped_by = "fence";
  if (status_ == RunStatus::overrun) m.stopped_by = "deadline";
  return m;
}

}  // namespace tracklab
