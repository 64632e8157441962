// `lacr`: LACr on the reduced-order FOPDT model (controllers.md section 3), the paper's proposal:
// the kinematic layer's speed references go through two more Euler inversions of each speed
// channel's second-order (Pade-like lag) model.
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
  kCount
};

// Defaults chosen closed-loop on the design model (tests/controllers/ctl_closed_loop_test.cpp).
// The inner angular loop feeds back the measured acceleration (K_Aw/K_Bw = t0 + tau = 0.47 s),
// which with the real 0.32 s dead time leaves little phase margin: k_theta = 0.95 keeps the
// angular references slow, and k3 = 0.7, k4 = 0.3 sit inside a broad well-behaved region
// (k3 <= 0.4 or k4 >= 0.5 limit-cycle). k1 = 0.5, k2 = 0.3 for the linear channel likewise.
constexpr tl_param_info kParams[kCount] = {
    unit_gain("k_x", 0.9, "fraction of the x position error kept after one period"),
    unit_gain("k_y", 0.9, "fraction of the y position error kept after one period"),
    unit_gain("k_theta", 0.95, "fraction of the heading error kept after one period"),
    theta_ez_estimate_param(),
    unit_gain("k1", 0.5, "fraction of the linear speed error e1 kept after one period"),
    unit_gain("k2", 0.3, "fraction of the linear acceleration error e2 kept after one period"),
    unit_gain("k3", 0.7, "fraction of the angular speed error e3 kept after one period"),
    unit_gain("k4", 0.3, "fraction of the angular acceleration error e4 kept after one period"),
    {"ref_estimate", 0, 0, 2, "1",
     "estimate of x1ez..x4ez(n+1): paper eq. 16 (hold), 17 (linear) or 18 (quadratic)", "16|17|18",
     0},
    TRACKLAB_FOPDT_MODEL_PARAMS,
};

// One speed channel: x1ez -> (x1, x2) -> command, eqs. 35-40 of the paper as corrected.
class Channel {
 public:
  void configure(double k_a, double k_b, double gain, double k_speed, double k_accel) {
    k_a_ = k_a, k_b_ = k_b, gain_ = gain, k_speed_ = k_speed, k_accel_ = k_accel;
  }
  void reset() {
    first_ = true;
    speed_ref_.reset();
    accel_ref_.reset();
  }
  // speed_ez: the kinematic layer's reference; speed: the measured speed. Unsaturated command.
  double step(double speed_ez, double speed, double T, Estimate estimate) {
    const double accel = first_ ? 0.0 : (speed - last_speed_) / T;  // backward difference
    first_ = false;
    last_speed_ = speed;
    const double e_speed = speed_ez - speed;
    const double speed_ez_next = speed_ref_.push(speed_ez, estimate);
    const double accel_ez = (speed_ez_next - k_speed_ * e_speed - speed) / T;
    const double e_accel = accel_ez - accel;
    const double accel_ez_next = accel_ref_.push(accel_ez, estimate);
    return ((accel_ez_next - k_accel_ * e_accel - accel) / T + k_a_ * accel + k_b_ * speed) /
           (gain_ * k_b_);
  }

 private:
  double k_a_ = 0, k_b_ = 0, gain_ = 1, k_speed_ = 0, k_accel_ = 0;
  bool first_ = true;
  double last_speed_ = 0;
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
    loops_.linear.configure((p[kT0V] + p[kTauV]) / (p[kT0V] * p[kTauV]), 1 / (p[kT0V] * p[kTauV]),
                            p[kKv], p[k1], p[k2]);
    loops_.angular.configure((p[kT0W] + p[kTauW]) / (p[kT0W] * p[kTauW]), 1 / (p[kT0W] * p[kTauW]),
                             p[kKw], p[k3], p[k4]);
    ref_estimate_ = to_estimate(p[kRefEstimate]);
    T_ = c.T, loops_.v_max = c.v_max, loops_.w_max = c.w_max;
    reset();
  }
  void reset() { loops_.reset(); }
  void compute(const tl_controller_input& in, tl_controller_output& out) {
    loops_.compute(in, out, [&](Channel& loop, double ref, double measured, double limit) {
      return saturate(loop.step(ref, measured, T_, ref_estimate_), limit);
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
