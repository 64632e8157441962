// Tracking performance of a run, from the signals sampled once per control period.
//
// Definitions (t_f = t_last - t_first, integrals by the trapezoidal rule on the samples, time
// measured from the first sample; e_x = x_ref - x, e_y = y_ref - y, e_v = v_ref - v,
// e_w = w_ref - w with v_ref, w_ref the kinematic layer's references x1ez, x3ez):
//   ise  (1/t_f) int e^2 dt   the paper's eq. 43     m^2, m^2, m^2/s^2, rad^2/s^2
//   iae  int |e| dt                                  m s, m s, m, rad
//   itae int t |e| dt                                m s^2, m s^2, m s, rad s
//   rms_position_error  sqrt((1/t_f) int (e_x^2 + e_y^2) dt)   m
//   max_position_error  max over samples of |(e_x, e_y)|       m
//   rms_heading_error   sqrt((1/t_f) int wrap(theta_ref - theta)^2 dt)   rad, theta_ref the
//                       reference's direction of travel, the difference wrapped to (-pi, pi]
//   control_effort  v, w: (1/t_f) int v_cmd^2 dt, (1/t_f) int w_cmd^2 dt  (m^2/s^2, rad^2/s^2)
//                   dv, dw: sum over samples of (v_cmd(n) - v_cmd(n-1))^2  (m^2/s^2, rad^2/s^2)
// With a single sample (t_f = 0) the averages are that sample's values (their limit); integrals
// are 0. Each is computed twice: against ground truth (simulation only) and against what the
// controller saw (odometry or truth, as the run chose).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>

namespace tracklab {

// The measured side of one sample: a pose's position and the body speeds.
struct MeasuredState {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // m
  double v = 0, w = 0;                                 // m/s, rad/s
  double theta = 0;                                    // rad, heading
};

// One control period's signals.
struct MetricsSample {
  double t = 0;                                   // s
  Eigen::Vector2d ref = Eigen::Vector2d::Zero();  // x_ref, y_ref, m
  double v_ref = 0, w_ref = 0;                    // x1ez, x3ez: m/s, rad/s
  double theta_ref = 0;                           // rad, the reference's direction of travel
  double v_cmd = 0, w_cmd = 0;                    // commands sent: m/s, rad/s
  MeasuredState seen;                             // what the controller saw
  std::optional<MeasuredState> truth;             // ground truth, when the backend has it
  bool contact = false;                           // touching an obstacle (simulation only)
};

// One value per error component.
struct ErrorComponents {
  double e_x = 0, e_y = 0, e_v = 0, e_w = 0;
};

// All indices against one source of the measured state.
struct ErrorIndices {
  ErrorComponents ise, iae, itae;
  double rms_position_error = 0;  // m
  double max_position_error = 0;  // m
  double rms_heading_error = 0;   // rad
};

// The result written to metrics.json.
struct Metrics {
  std::size_t samples = 0;
  double t_f = 0;                       // s, span of the samples
  ErrorIndices odometry;                // against what the controller saw
  std::optional<ErrorIndices> truth;    // against ground truth; absent without one
  double effort_v = 0, effort_w = 0;    // (1/t_f) int v_cmd^2, w_cmd^2 dt
  double effort_dv = 0, effort_dw = 0;  // sum of squared command increments
  std::size_t collisions = 0;           // contacts with obstacles begun (samples 0 -> 1)
  bool interrupted = false;             // the run stopped early (Ctrl-C)
  // The host's guard (sim/experiment/safety.hpp), filled by the run loop.
  double clamped_time = 0;                // s with the command sent changed by the caps
  double longest_clamped = 0;             // s, the longest of those stretches
  double longest_clamped_from = 0;        // s, where it began
  double peak_v_cmd = 0, peak_w_cmd = 0;  // max |v|, |w| sent, m/s, rad/s
  std::optional<double> fence_margin;     // m, the smallest distance to the fence (< 0: left it)
  std::size_t deadline_misses = 0;        // computes over their budget (wall time)
  std::size_t stale_reports = 0;          // motor reports skipped: the loop fell behind the robot
  double most_behind = 0;                 // s of robot time, the most skipped in one period
  std::string stopped_by;                 // "fence", "deadline" or empty
  std::string error;                      // why the run failed, empty if it did not
};

// Fed one sample per control period, in increasing t; keeps O(1) state.
class MetricsAccumulator {
 public:
  // Throws std::runtime_error on a non-finite value, a t not after the previous one, or truth
  // present in some samples and absent in others.
  void add(const MetricsSample& sample);
  Metrics result() const;
  std::size_t samples() const { return n_; }

 private:
  struct Sums {
    ErrorComponents sq, abs, tabs;
    double pos_sq = 0, max_pos = 0, heading_sq = 0;
  };
  struct Errors {
    ErrorComponents e;
    double pos_sq = 0, heading_sq = 0;
  };
  static Errors errors(const MetricsSample& s, const MeasuredState& m);
  static void accumulate(Sums& sums, const Errors& prev, const Errors& cur, double t0, double t1,
                         double dt);
  static ErrorIndices finish(const Sums& sums, const Errors& first, double t_f, std::size_t n);

  std::size_t n_ = 0;
  double t_first_ = 0;
  MetricsSample prev_;
  Errors prev_seen_, prev_truth_, first_seen_, first_truth_;
  Sums seen_, truth_;
  double cmd_v_sq_ = 0, cmd_w_sq_ = 0, dv_sq_ = 0, dw_sq_ = 0;
  std::size_t collisions_ = 0;
};

// metrics.json: {"ise": {"truth": {...} | null, "odometry": {...}}, "iae": ..., "itae": ...,
// "rms_position_error": {...}, "max_position_error": {...}, "control_effort": {...},
// "samples", "t_f", "safety": {...}, "units": {...}, "interrupted", "error"}; numbers with 17
// digits.
std::string metrics_to_json(const Metrics& metrics);

}  // namespace tracklab
