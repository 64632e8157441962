// First-order-plus-dead-time (FOPDT) models, G(s) = k e^(-t0 s) / (tau s + 1), and their fit to a
// recorded step response (the reaction-curve test, the paper's section 4.1).
//
// Method. (1) Two-point reaction curve (Smith's method): the final value is the mean of the
// response's tail; the response normalised to r = (y - y0) / (y_final - y0) is interpolated
// linearly between samples for its first crossings of 28.3 % and 63.2 % (t28, t63, measured from
// the step). For an FOPDT those are t0 + tau ln(1/0.717) = t0 + tau/3 and t0 + tau, hence
//   tau = 1.5 (t63 - t28),  t0 = t63 - tau,  k = (y_final - y0) / step_size.
// (2) Least-squares refinement: Levenberg-Marquardt on (k, tau, t0) minimising the squared error
// between the samples after the step and the FOPDT step response
//   y(t) = y0 + k du (1 - exp(-(t - ts - t0) / tau)) for t > ts + t0, else y0,
// started from the two-point estimate, with tau > 0 and t0 >= 0 kept throughout.
#pragma once

#include <vector>

#include "sim/robot/profile.hpp"

namespace tracklab {

using FopdtModel = RobotProfile::Fopdt;  // k (output per input), tau (s), t0 (s)

// A recorded step of the input from u0 to u0 + step_size at step_time.
struct StepResponse {
  std::vector<double> t;       // s, strictly increasing
  std::vector<double> y;       // output at t
  double step_time = 0;        // s
  double step_size = 0;        // input change, nonzero
  double initial_value = 0;    // output before the step (y0)
  double tail_fraction = 0.2;  // share of the post-step record averaged for the final value
};

struct FopdtFit {
  FopdtModel two_point;     // the reaction-curve estimate
  FopdtModel model;         // after least squares (the answer)
  double rms_residual = 0;  // of the refined model over the post-step samples
  int iterations = 0;       // Levenberg-Marquardt iterations taken
};

// The FOPDT's output at time t for the step described by `step` (its times, size, y0).
double fopdt_step_value(const FopdtModel& m, const StepResponse& step, double t);

// Two-point 28.3 % / 63.2 % estimate. Throws std::runtime_error on bad or flat records.
FopdtModel fit_two_point(const StepResponse& step);

// Two-point estimate refined by Levenberg-Marquardt. Throws std::runtime_error on bad records.
FopdtFit fit_fopdt(const StepResponse& step);

}  // namespace tracklab
