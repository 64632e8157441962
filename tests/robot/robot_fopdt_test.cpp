// FOPDT fitting: hand-worked two-point cases and recovery of known models from analytic
// responses, clean and with seeded noise.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "sim/robot/fopdt.hpp"

using namespace tracklab;

namespace {

// The analytic FOPDT step response, sampled every dt from 0 to t_end.
StepResponse analytic(const FopdtModel& m, double du, double y0, double step_time, double dt,
                      double t_end) {
  StepResponse s;
  s.step_time = step_time;
  s.step_size = du;
  s.initial_value = y0;
  for (int i = 0; i * dt <= t_end + 1e-9; ++i) {
    double t = i * dt;
    s.t.push_back(t);
    s.y.push_back(fopdt_step_value(m, s, t));
  }
  return s;
}

}  // namespace

TEST(Fopdt, TwoPointOnALinearRampByHand) {
  // Output ramps linearly from 0 to 0.27 between 0.1 s and 1.1 s after a 0.3 step at 1 s, then
  // holds. By hand: r = (t' - 0.1) / 1.0, so t28 = 0.383 s and t63 = 0.732 s after the step;
  // tau = 1.5 (0.732 - 0.383) = 0.5235 s, t0 = 0.732 - 0.5235 = 0.2085 s, k = 0.27 / 0.3 = 0.9.
  StepResponse s;
  s.step_time = 1.0;
  s.step_size = 0.3;
  s.initial_value = 0;
  for (int i = 0; i <= 600; ++i) {  // 10 ms samples to 6 s
    double t = i * 0.01, tp = t - 1.0;
    s.t.push_back(t);
    s.y.push_back(tp <= 0.1 ? 0.0 : tp >= 1.1 ? 0.27 : 0.27 * (tp - 0.1));
  }
  FopdtModel m = fit_two_point(s);
  // Linear interpolation on a linear segment is exact; 1e-9 is floating-point headroom.
  EXPECT_NEAR(m.k, 0.9, 1e-9);
  EXPECT_NEAR(m.tau, 0.5235, 1e-9);
  EXPECT_NEAR(m.t0, 0.2085, 1e-9);
}

TEST(Fopdt, TwoPointOnDenseExactFopdt) {
  // On a true FOPDT the crossings are t0 + tau ln(1/0.717) = t0 + 0.33268 tau and
  // t0 + tau ln(1/0.368) = t0 + 0.99967 tau, so the method returns tau' = 1.00048 tau and
  // t0' = t0 - 0.00081 tau; at 1 ms sampling interpolation adds < 1e-5 s.
  FopdtModel truth{1.0, 0.5, 0.22};
  StepResponse s = analytic(truth, 0.3, 0.0, 1.0, 0.001, 8.0);
  FopdtModel m = fit_two_point(s);
  EXPECT_NEAR(m.k, 1.0, 1e-4);  // tail at t' > 5.6 s = 11 tau: e^-11 ~ 2e-5 short of final
  EXPECT_NEAR(m.tau, 1.00048 * 0.5, 2e-4);
  EXPECT_NEAR(m.t0, 0.22 - 0.00081 * 0.5, 2e-4);
}

TEST(Fopdt, LeastSquaresRecoversLinearModelAt100ms) {
  FopdtModel truth{1.0, 0.5, 0.22};  // the paper's G_v
  StepResponse s = analytic(truth, 0.3, 0.0, 1.0, 0.1, 6.0);
  FopdtFit f = fit_fopdt(s);
  // Noise-free and the model class is exact: the optimum is the truth; 1e-6 is solver tolerance.
  EXPECT_NEAR(f.model.k, 1.0, 1e-6);
  EXPECT_NEAR(f.model.tau, 0.5, 1e-6);
  EXPECT_NEAR(f.model.t0, 0.22, 1e-6);
  EXPECT_LT(f.rms_residual, 1e-8);
  // The coarse two-point start is off (interpolating at 100 ms) but in the right region.
  EXPECT_NEAR(f.two_point.tau, 0.5, 0.1);
}

TEST(Fopdt, LeastSquaresRecoversAngularModelAt100ms) {
  FopdtModel truth{1.0, 0.15, 0.32};  // the paper's G_w: only ~2 samples in its rise
  StepResponse s = analytic(truth, 0.5, 0.0, 2.0, 0.1, 6.0);
  FopdtFit f = fit_fopdt(s);
  EXPECT_NEAR(f.model.k, 1.0, 1e-6);
  EXPECT_NEAR(f.model.tau, 0.15, 1e-6);
  EXPECT_NEAR(f.model.t0, 0.32, 1e-6);
}

TEST(Fopdt, NonUnitGainNegativeStepAndOffset) {
  FopdtModel truth{0.8, 0.4, 0.15};
  StepResponse s = analytic(truth, -0.2, 0.05, 0.5, 0.1, 5.0);
  FopdtFit f = fit_fopdt(s);
  EXPECT_NEAR(f.model.k, 0.8, 1e-6);
  EXPECT_NEAR(f.model.tau, 0.4, 1e-6);
  EXPECT_NEAR(f.model.t0, 0.15, 1e-6);
}

TEST(Fopdt, LeastSquaresWithSeededNoise) {
  FopdtModel truth{1.0, 0.5, 0.22};
  StepResponse s = analytic(truth, 0.3, 0.0, 1.0, 0.1, 6.0);
  std::mt19937 gen(20240601);                          // fixed seed: the same noise every run
  std::normal_distribution<double> noise(0.0, 0.003);  // 1 % of the 0.3 m/s step
  for (double& y : s.y) y += noise(gen);
  FopdtFit f = fit_fopdt(s);
  // ~45 post-rise samples pin k to ~sigma/sqrt(45)/0.3 = 0.15 % (1 sigma); the rise holds ~5
  // samples, giving tau and t0 a ~1 % / ~5 ms standard error. Bounds are about 5 sigma.
  EXPECT_NEAR(f.model.k, 1.0, 0.01);
  EXPECT_NEAR(f.model.tau, 0.5, 0.05);
  EXPECT_NEAR(f.model.t0, 0.22, 0.03);
  // A right fit leaves residuals of the noise's size (sigma 0.003).
  EXPECT_NEAR(f.rms_residual, 0.003, 0.0012);
}

TEST(Fopdt, BadRecordsAreErrors) {
  FopdtModel truth{1.0, 0.5, 0.22};
  StepResponse s = analytic(truth, 0.3, 0.0, 1.0, 0.1, 6.0);
  StepResponse nan = s;
  nan.y[20] = std::nan("");
  EXPECT_THROW(fit_fopdt(nan), std::runtime_error);
  StepResponse zero = s;
  zero.step_size = 0;
  EXPECT_THROW(fit_fopdt(zero), std::runtime_error);
  StepResponse flat = s;
  for (double& y : flat.y) y = 0;
  EXPECT_THROW(fit_fopdt(flat), std::runtime_error);
  StepResponse ragged = s;
  ragged.y.pop_back();
  EXPECT_THROW(fit_fopdt(ragged), std::runtime_error);
  StepResponse unordered = s;
  std::swap(unordered.t[3], unordered.t[4]);
  EXPECT_THROW(fit_fopdt(unordered), std::runtime_error);
}
