// The kinematic layer shared by the built-in controllers (shared/docs/controllers.md section 1):
// the Euler inversion of the unicycle that turns the reference and the measured pose into the
// speed references v_ez (x1ez) and w_ez (x3ez).
#pragma once

#include "tracklab/controller.h"

namespace tracklab::builtin {

// Wraps an angle to (-pi, pi]. Plugins carry their own copy: they link nothing of the host.
double wrap_to_pi(double a);

// Paper Remark 1: how a signal's next sample is estimated from its history.
enum class Estimate { eq16 = 0, eq17 = 1, eq18 = 2 };

// One-step-ahead estimate of a signal from its last three samples, eqs. (16)-(18); falls back to
// (16) until the history an estimate needs exists.
class Predictor {
 public:
  explicit Predictor(bool angle = false) : angle_(angle) {}
  void reset() { count_ = 0; }
  // Records the sample at n and returns the estimate of the sample at n+1. An angle is unwrapped
  // first (each difference wrapped to (-pi, pi]) so the differences see no 2*pi jumps.
  double push(double value, Estimate estimate);
  double last() const { return h_[0]; }  // the latest sample, unwrapped if an angle
  double last_or(double fallback) const { return count_ > 0 ? h_[0] : fallback; }

 private:
  bool angle_;
  int count_ = 0;
  double h_[3] = {0, 0, 0};  // samples at n, n-1, n-2
};

struct KinematicGains {
  double k_x = 0, k_y = 0, k_theta = 0;  // fractions of the error kept after one period, (0, 1)
  Estimate theta_ez_estimate = Estimate::eq16;
};

// The layer's result for one period.
struct KinematicRefs {
  double v_ez = 0, w_ez = 0;  // speed references, m/s and rad/s, limited to +-v_max, +-w_max
  double theta_ez = 0;        // heading that makes the Euler step exact, rad, unwrapped
  double e_theta = 0;         // wrap(theta_ez - theta), rad
};

class KinematicLayer {
 public:
  void configure(const KinematicGains& gains, double T, double v_max, double w_max);
  void reset() { theta_ez_.reset(); }
  KinematicRefs step(const tl_controller_input& in);

 private:
  KinematicGains gains_;
  double T_ = 0.1, v_max_ = 0, w_max_ = 0;
  Predictor theta_ez_{true};
};

// Clamps x to [-limit, limit].
double saturate(double x, double limit);

// What lacr and pi share: the kinematic layer's references, then one speed loop per channel.
// `close(loop, reference, measured, limit)` is the channel's loop law, returning the command.
template <class Loop>
struct SpeedLoops {
  KinematicLayer layer;
  Loop linear, angular;
  double v_max = 0, w_max = 0;

  void reset() {
    layer.reset();
    linear.reset();
    angular.reset();
  }
  template <class Close>
  void compute(const tl_controller_input& in, tl_controller_output& out, Close close) {
    const KinematicRefs r = layer.step(in);
    out.v_ref = r.v_ez;
    out.w_ref = r.w_ez;
    out.v_cmd = close(linear, r.v_ez, in.v, v_max);
    out.w_cmd = close(angular, r.w_ez, in.w, w_max);
  }
};

}  // namespace tracklab::builtin
