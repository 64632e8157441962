// `lacr`: LACr on the reduced-order FOPDT model (controllers.md section 3), the paper's proposal:
// the kinematic layer's speed references go through two more Euler inversions of each speed
// channel's second-order (Pade-like lag) model.
//
// Options beside the paper's law (defaults: the paper's): how the accelerations x2, x4 are
// estimated (`accel_estimate`: the backward difference, the same through a first-order filter of
// time constant `accel_filter_tau`, or the FOPDT model's own prediction (k u(t - t0) - v) / tau
// from the commands sent), and `rate_limit`: the inversion asks for no more acceleration than the
// robot's firmware allows (`accel_v`, `accel_w`, the host fills them from the profile).
#include <algorithm>
#include <cmath>
#include <vector>

#include "controllers/builtin/kinematic_layer.hpp"
#include "controllers/builtin/plugin_glue.hpp"

namespace tracklab::builtin {
namespace {

enum Param {
  kX,
  kY,
  kTheta,
  kEstimate,
  k1,
  k2,
  k3,
  k4,
  kRefEstimate,
  kKv,
  kTauV,
  kT0V,
  kKw,
  kTauW,
  kT0W,
  kAccelEstimate,
  kAccelFilterTau,
  kRateLimit,
  kAccelV,
  kAccelW,
  kCount
};
enum AccelEstimate { kBackward = 0, kFilter = 1, kModel = 2 };

// Defaults chosen closed-loop on the design model (tests/controllers/ctl_closed_loop_test.cpp).
// The inner angular loop feeds back the measured acceleration (K_Aw/K_Bw = t0 + tau = 0.47 s),
// which with the real 0.32 s dead time leaves little phase margin: k3 = 0.7, k4 = 0.3 sit inside
// a broad well-behaved region under the shared kinematic defaults (plugin_glue.hpp; lacr used
// k_theta = 0.95 before) (k3 <= 0.4 or k4 >= 0.5 limit-cycle). k1 = 0.5, k2 = 0.3 for the linear
// channel likewise.
constexpr tl_param_info kParams[kCount] = {
    TRACKLAB_KINEMATIC_PARAMS,
    unit_gain("k1", 0.5, "fraction of the linear speed error e1 kept after one period"),
    unit_gain("k2", 0.3, "fraction of the linear acceleration error e2 kept after one period"),
    unit_gain("k3", 0.7, "fraction of the angular speed error e3 kept after one period"),
    unit_gain("k4", 0.3, "fraction of the angular acceleration error e4 kept after one period"),
    {"ref_estimate", 0, 0, 2, "1",
     "estimate of x1ez..x4ez(n+1): paper eq. 16 (hold), 17 (linear) or 18 (quadratic)", "16|17|18",
     0},
    TRACKLAB_FOPDT_MODEL_PARAMS,
    {"accel_estimate", 0, 0, 2, "1",
     "estimate of dv/dt, dw/dt: backward difference (the paper), filter (the same through a "
     "first-order lag of accel_filter_tau) or model (the FOPDT's (k u(t - t0) - v) / tau)",
     "backward|filter|model", 0},
    {"accel_filter_tau", 0.2, 0, 10, "s",
     "accel_estimate filter: time constant of the first-order lag on the backward difference",
     nullptr, TL_PARAM_MIN_OPEN},
    {"rate_limit", 0, 0, 1, "1",
     "off (the paper) or on: the acceleration references x2ez, x4ez held to +-accel_v, +-accel_w",
     "off|on", 0},
    {"accel_v", 0.3, 0, 100, "m/s^2",
     "rate_limit: the robot's linear acceleration limit (the profile's firmware.trans_accel)",
     nullptr, TL_PARAM_MIN_OPEN},
    {"accel_w", 1.7453292519943295, 0, 100, "rad/s^2",
     "rate_limit: the robot's angular acceleration limit (the profile's firmware.rot_accel)",
     nullptr, TL_PARAM_MIN_OPEN},
};

// How a channel estimates its acceleration from the measured speeds (and the commands sent).
struct AccelOptions {
  AccelEstimate estimate = kBackward;
  double filter_alpha = 1;  // 1 - exp(-T / accel_filter_tau): the lag's step per period
  double k = 1, tau = 1;    // the FOPDT, for kModel
  int delay = 0;            // periods between a command and its effect: ceil(t0 / T)
  double limit = 0;         // |acceleration reference| allowed; 0: none (the paper)
};

// One speed channel: x1ez -> (x1, x2) -> command, eqs. 35-40 of the paper as corrected.
class Channel {
 public:
  void configure(double k_a, double k_b, double gain, double k_speed, double k_accel,
                 const AccelOptions& accel) {
    k_a_ = k_a, k_b_ = k_b, gain_ = gain, k_speed_ = k_speed, k_accel_ = k_accel;
    accel_ = accel;
    sent_.assign(static_cast<std::size_t>(accel.delay) + 1, 0.0);
  }
  void reset() {
    first_ = true;
    filtered_ = 0;
    std::fill(sent_.begin(), sent_.end(), 0.0);
    head_ = 0;
    speed_ref_.reset();
    accel_ref_.reset();
  }
  // speed_ez: the kinematic layer's reference; speed: the measured speed. Unsaturated command.
  double step(double speed_ez, double speed, double T, Estimate estimate) {
    const double accel = estimate_accel(speed, T);
    const double e_speed = speed_ez - speed;
    const double speed_ez_next = speed_ref_.push(speed_ez, estimate);
    const double accel_ez = limit((speed_ez_next - k_speed_ * e_speed - speed) / T);
    const double e_accel = accel_ez - accel;
    const double accel_ez_next = limit(accel_ref_.push(accel_ez, estimate));
    return ((accel_ez_next - k_accel_ * e_accel - accel) / T + k_a_ * accel + k_b_ * speed) /
           (gain_ * k_b_);
  }
  // The command actually sent this period (after saturation), for the model estimate.
  void sent(double command) {
    head_ = (head_ + 1) % sent_.size();
    sent_[head_] = command;
  }

 private:
  double limit(double accel) const {
    return accel_.limit > 0 ? saturate(accel, accel_.limit) : accel;
  }
  double estimate_accel(double speed, double T) {
    const double backward = first_ ? 0.0 : (speed - last_speed_) / T;  // the paper's
    first_ = false;
    last_speed_ = speed;
    if (accel_.estimate == kFilter)
      return filtered_ += accel_.filter_alpha * (backward - filtered_);
    if (accel_.estimate == kModel) {
      // The input acting now is the command sent `delay` periods ago (ZOH from its period's
      // start, t0 later); sent_[head_] is the last one sent, one period ago (with no dead time,
      // the one acting until this period's command).
      const std::size_t back = static_cast<std::size_t>(std::max(accel_.delay, 1)) - 1;
      const double u = sent_[(head_ + sent_.size() - back) % sent_.size()];
      return (accel_.k * u - speed) / accel_.tau;
    }
    return backward;
  }

  double k_a_ = 0, k_b_ = 0, gain_ = 1, k_speed_ = 0, k_accel_ = 0;
  AccelOptions accel_;
  bool first_ = true;
  double last_speed_ = 0, filtered_ = 0;
  std::vector<double> sent_ = {0.0};  // the last commands sent, a ring ending at head_
  std::size_t head_ = 0;
  Predictor speed_ref_, accel_ref_;
};

class Lacr {
 public:
  void configure(const tl_controller_config& c) {
    check_config(c);
    const double* p = c.params;
    loops_.layer.configure({p[kX], p[kY], p[kTheta], to_estimate(p[kEstimate])}, c.T, c.v_max,
                           c.w_max);
    // e^(-t0 s) ~ 1/(t0 s + 1): K_A = (t0 + tau)/(t0 tau), K_B = 1/(t0 tau), eqs. 23-24.
    auto accel = [&](double k, double tau, double t0, double limit) {
      AccelOptions a;
      a.estimate = static_cast<AccelEstimate>(static_cast<int>(p[kAccelEstimate]));
      a.filter_alpha = 1 - std::exp(-c.T / p[kAccelFilterTau]);
      a.k = k, a.tau = tau;
      a.delay = static_cast<int>(std::ceil(t0 / c.T - 1e-9));
      a.limit = p[kRateLimit] != 0 ? limit : 0;
      return a;
    };
    loops_.linear.configure((p[kT0V] + p[kTauV]) / (p[kT0V] * p[kTauV]), 1 / (p[kT0V] * p[kTauV]),
                            p[kKv], p[k1], p[k2], accel(p[kKv], p[kTauV], p[kT0V], p[kAccelV]));
    loops_.angular.configure((p[kT0W] + p[kTauW]) / (p[kT0W] * p[kTauW]), 1 / (p[kT0W] * p[kTauW]),
                             p[kKw], p[k3], p[k4], accel(p[kKw], p[kTauW], p[kT0W], p[kAccelW]));
    ref_estimate_ = to_estimate(p[kRefEstimate]);
    T_ = c.T, loops_.v_max = c.v_max, loops_.w_max = c.w_max;
    reset();
  }
  void reset() { loops_.reset(); }
  void compute(const tl_controller_input& in, tl_controller_output& out) {
    loops_.compute(in, out, [&](Channel& loop, double ref, double measured, double limit) {
      const double command = saturate(loop.step(ref, measured, T_, ref_estimate_), limit);
      loop.sent(command);
      return command;
    });
  }

 private:
  static Estimate to_estimate(double index) {
    return static_cast<Estimate>(static_cast<int>(index));
  }
  SpeedLoops<Channel> loops_;
  Estimate ref_estimate_ = Estimate::eq16;
  double T_ = 0.1;
};

}  // namespace
}  // namespace tracklab::builtin

extern "C" TL_CONTROLLER_EXPORT const tl_controller_plugin* tracklab_controller_plugin(void) {
  using namespace tracklab::builtin;
  static constexpr tl_controller_plugin plugin = PluginGlue<Lacr>::table(
      "lacr", "LACr on the reduced-order FOPDT model of each speed channel (the paper's proposal)",
      kCount, kParams);
  return &plugin;
}
