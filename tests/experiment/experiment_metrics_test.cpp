// Metrics on signals whose integrals are known in closed form, sampled as a run samples them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <numbers>
#include <string>

#include "sim/experiment/metrics.hpp"

namespace tracklab {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kT = 0.1;  // s, the control period
// Sums of ~100 terms of O(1): 1e-12 is a few hundred ulps of accumulated rounding.
constexpr double kTol = 1e-12;

// Error signals in the order e_x, e_y, e_v, e_w; the reference carries them, the measured state
// is zero, so e = ref - 0.
struct Signals {
  std::function<double(double)> ex = [](double) { return 0.0; };
  std::function<double(double)> ey = [](double) { return 0.0; };
  std::function<double(double)> ev = [](double) { return 0.0; };
  std::function<double(double)> ew = [](double) { return 0.0; };
};

MetricsSample sample(double t, const Signals& s, bool truth = true) {
  MetricsSample m;
  m.t = t;
  m.ref = {s.ex(t), s.ey(t)};
  m.v_ref = s.ev(t);
  m.w_ref = s.ew(t);
  if (truth) m.truth = MeasuredState{};
  return m;
}

// Samples t = 0, T, ..., t_f (n_periods periods).
Metrics run(const Signals& s, int n_periods, bool truth = true) {
  MetricsAccumulator acc;
  for (int n = 0; n <= n_periods; ++n) acc.add(sample(n * kT, s, truth));
  return acc.result();
}

TEST(Metrics, ConstantErrors) {
  // e = c on [0, 10 s]: ISE = c^2, IAE = c t_f, ITAE = c t_f^2 / 2 (trapezoid exact: the
  // integrands are constant and linear).
  Signals s;
  s.ex = [](double) { return 1.0; };
  s.ey = [](double) { return -2.0; };
  s.ev = [](double) { return 3.0; };
  s.ew = [](double) { return 0.5; };
  Metrics m = run(s, 100);
  EXPECT_EQ(m.samples, 101u);
  EXPECT_NEAR(m.t_f, 10.0, kTol);
  const ErrorComponents& ise = m.odometry.ise;
  EXPECT_NEAR(ise.e_x, 1.0, kTol);
  EXPECT_NEAR(ise.e_y, 4.0, kTol);
  EXPECT_NEAR(ise.e_v, 9.0, kTol);
  EXPECT_NEAR(ise.e_w, 0.25, kTol);
  EXPECT_NEAR(m.odometry.iae.e_y, 20.0, 1e-11);
  EXPECT_NEAR(m.odometry.itae.e_v, 3.0 * 100 / 2, 1e-10);
  // Position error (1, -2): |e| = sqrt(5) throughout.
  EXPECT_NEAR(m.odometry.rms_position_error, std::sqrt(5.0), kTol);
  EXPECT_NEAR(m.odometry.max_position_error, std::sqrt(5.0), kTol);
  ASSERT_TRUE(m.truth.has_value());
  EXPECT_NEAR(m.truth->ise.e_v, 9.0, kTol);
}

TEST(Metrics, LinearRamp) {
  // e = a t on [0, t_f], a = 0.2, t_f = 10: exact ISE = a^2 t_f^2 / 3. The trapezoid on the
  // quadratic e^2 overshoots by (t_f h^2 / 12) (e^2)'' = t_f h^2 a^2 / 6, i.e. a^2 h^2 / 6 after
  // dividing by t_f -- exactly, since (e^2)'' is constant. IAE = a t_f^2 / 2 and is exact (linear).
  const double a = 0.2, tf = 10.0;
  Signals s;
  s.ex = [a](double t) { return a * t; };
  s.ew = [a](double t) { return -a * t; };
  Metrics m = run(s, 100);
  EXPECT_NEAR(m.odometry.ise.e_x, a * a * tf * tf / 3 + a * a * kT * kT / 6, kTol);
  EXPECT_NEAR(m.odometry.ise.e_x, a * a * tf * tf / 3, 1e-3);  // the paper's value, to O(h^2)
  EXPECT_NEAR(m.odometry.iae.e_x, a * tf * tf / 2, 1e-12);
  EXPECT_NEAR(m.odometry.iae.e_w, a * tf * tf / 2, 1e-12);
  // ITAE = int a t^2 dt = a t_f^3 / 3; trapezoid error (t_f h^2 / 12) 2a.
  EXPECT_NEAR(m.odometry.itae.e_x, a * tf * tf * tf / 3 + tf * kT * kT * a / 6, 1e-10);
  EXPECT_NEAR(m.odometry.max_position_error, a * tf, kTol);
  // rms = sqrt(ISE_x + ISE_y).
  EXPECT_NEAR(m.odometry.rms_position_error, std::sqrt(m.odometry.ise.e_x), kTol);
}

TEST(Metrics, TrapezoidIsExactOnLinearSignalsWithUnevenSteps) {
  // |e| = 2t + 1 >= 0 on [0, 1]: IAE = 1 + 1 = 2 whatever the steps.
  MetricsAccumulator acc;
  Signals s;
  s.ey = [](double t) { return 2 * t + 1; };
  for (double t : {0.0, 0.1, 0.35, 0.7, 1.0}) acc.add(sample(t, s));
  EXPECT_NEAR(acc.result().odometry.iae.e_y, 2.0, 1e-15);
}

TEST(Metrics, SineOverWholePeriods) {
  // e = A sin(2 pi t / P), P = 2 s, over 5 periods: ISE = A^2 / 2. Uniform samples over whole
  // periods integrate cos(4 pi t / P) to zero, so the trapezoid is exact here. IAE = 2 A t_f / pi
  // is not: on each of the 10 half-periods (kinks fall on samples) the trapezoid errs by
  // (h^2 / 12)(f'(b) - f'(a)) = -A w h^2 / 6, w = 2 pi / P; the next term, (h^4/720) 2 A w^3 per
  // half-period, bounds what remains below 1e-4.
  const double A = 0.7, P = 2.0, tf = 10.0;
  Signals s;
  s.ev = [&](double t) { return A * std::sin(2 * kPi * t / P); };
  Metrics m = run(s, 100);
  EXPECT_NEAR(m.odometry.ise.e_v, A * A / 2, kTol);
  const double w = 2 * kPi / P;
  EXPECT_NEAR(m.odometry.iae.e_v, 2 * A * tf / kPi - 10 * A * w * kT * kT / 6, 1e-4);
  EXPECT_NEAR(m.odometry.ise.e_x, 0.0, 0.0);
}

TEST(Metrics, TruthAndOdometryAreSeparate) {
  MetricsAccumulator acc;
  for (int n = 0; n <= 10; ++n) {
    MetricsSample m;
    m.t = n * kT;
    m.ref = {1, 0};
    m.seen.position = {0.5, 0};               // e_x = 0.5 as the controller saw it
    m.truth = MeasuredState{{0.8, 0}, 0, 0};  // e_x = 0.2 in truth
    acc.add(m);
  }
  Metrics r = acc.result();
  EXPECT_NEAR(r.odometry.ise.e_x, 0.25, kTol);
  ASSERT_TRUE(r.truth);
  EXPECT_NEAR(r.truth->ise.e_x, 0.04, kTol);
}

TEST(Metrics, ControlEffort) {
  // v_cmd = 0.3 constant: (1/t_f) int v^2 = 0.09. w_cmd = 0, 1, 0, 1, ... (10 steps on [0, 1]):
  // squared increments sum to 10; every trapezoid of w^2 is (0 + 1)/2 h, so (1/t_f) int = 0.5.
  MetricsAccumulator acc;
  for (int n = 0; n <= 10; ++n) {
    MetricsSample m;
    m.t = n * kT;
    m.v_cmd = 0.3;
    m.w_cmd = n % 2;
    acc.add(m);
  }
  Metrics r = acc.result();
  EXPECT_NEAR(r.effort_v, 0.09, kTol);
  EXPECT_NEAR(r.effort_w, 0.5, kTol);
  EXPECT_NEAR(r.effort_dv, 0.0, 0.0);
  EXPECT_NEAR(r.effort_dw, 10.0, kTol);
  EXPECT_FALSE(r.truth) << "no ground truth was given";
}

TEST(Metrics, MaxPositionErrorFindsTheWorstSample) {
  MetricsAccumulator acc;
  Signals s;
  s.ex = [](double t) { return std::abs(t - 0.3) < 1e-9 ? 3.0 : 0.0; };
  s.ey = [](double t) { return std::abs(t - 0.3) < 1e-9 ? -4.0 : 0.0; };
  Metrics m = run(s, 10);
  EXPECT_NEAR(m.odometry.max_position_error, 5.0, kTol);
  // One spike of 25 m^2 spread over two trapezoids of 0.1 s: int = 2.5 m^2 s over t_f = 1 s.
  EXPECT_NEAR(m.odometry.rms_position_error, std::sqrt(2.5), kTol);
}

TEST(Metrics, FewSamplesGiveNoNaN) {
  MetricsAccumulator empty;
  Metrics m0 = empty.result();
  EXPECT_EQ(m0.samples, 0u);
  EXPECT_EQ(m0.odometry.ise.e_x, 0.0);
  EXPECT_NO_THROW(metrics_to_json(m0));

  MetricsAccumulator one;
  Signals s;
  s.ex = [](double) { return 2.0; };
  one.add(sample(0, s));
  Metrics m1 = one.result();
  EXPECT_EQ(m1.t_f, 0.0);
  EXPECT_EQ(m1.odometry.ise.e_x, 4.0);  // the limit of (1/t_f) int e^2 as t_f -> 0
  EXPECT_EQ(m1.odometry.iae.e_x, 0.0);
  EXPECT_EQ(metrics_to_json(m1).find("nan"), std::string::npos);
}

TEST(Metrics, RejectsBadSamples) {
  MetricsAccumulator acc;
  acc.add(sample(0, {}));
  MetricsSample bad = sample(0.1, {});
  bad.seen.v = std::nan("");
  EXPECT_THROW(acc.add(bad), std::runtime_error);
  EXPECT_THROW(acc.add(sample(0.0, {})), std::runtime_error);         // t does not advance
  EXPECT_THROW(acc.add(sample(0.1, {}, false)), std::runtime_error);  // truth disappears
  EXPECT_NO_THROW(acc.add(sample(0.1, {})));
}

// The number after `"key": ` following `after` in the JSON text.
double json_number(const std::string& json, const std::string& after, const std::string& key) {
  std::size_t from = json.find(after);
  EXPECT_NE(from, std::string::npos) << after;
  std::size_t at = json.find("\"" + key + "\": ", from);
  EXPECT_NE(at, std::string::npos) << key;
  return std::strtod(json.c_str() + at + key.size() + 4, nullptr);
}

TEST(Metrics, HeadingErrorIsWrappedAndTruthSeparate) {
  // Reference heading 3 rad, the robot's (truth) -3 rad: the wrapped difference is
  // 6 - 2 pi = -0.2832 rad, not 6 rad; odometry heading 2.5 rad: 0.5 rad. Constant over 10 s,
  // so each RMS is its magnitude (trapezoid exact on constants).
  MetricsAccumulator acc;
  for (int n = 0; n <= 100; ++n) {
    MetricsSample m;
    m.t = n * kT;
    m.theta_ref = 3;
    m.seen.theta = 2.5;
    m.truth = MeasuredState{};
    m.truth->theta = -3;
    acc.add(m);
  }
  const Metrics m = acc.result();
  EXPECT_NEAR(m.odometry.rms_heading_error, 0.5, kTol);
  ASSERT_TRUE(m.truth.has_value());
  EXPECT_NEAR(m.truth->rms_heading_error, 2 * kPi - 6, kTol);
  EXPECT_NE(metrics_to_json(m).find("\"rms_heading_error\": {\"truth\": "), std::string::npos);
}

TEST(MetricsJson, ShapeValuesAndUnits) {
  Signals s;
  s.ex = [](double) { return 0.1; };
  s.ey = [](double) { return 3.0; };
  Metrics m = run(s, 10);
  m.interrupted = true;
  m.error = "plugin \"x\" threw";
  std::string j = metrics_to_json(m);
  // Full precision: the printed number reads back as the same double.
  EXPECT_EQ(json_number(j, "\"ise\": {\"truth\": {", "e_x"), m.truth->ise.e_x);
  EXPECT_EQ(json_number(j, "\"odometry\": {", "e_y"), m.odometry.ise.e_y);
  EXPECT_EQ(json_number(j, "\"iae\": {", "e_y"), m.odometry.iae.e_y);
  EXPECT_EQ(json_number(j, "\"rms_position_error\": {", "odometry"), m.odometry.rms_position_error);
  EXPECT_NE(j.find("\"units\": {\"ise\": {\"e_x\": \"m^2\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"e_w\": \"rad^2/s^2\""), std::string::npos);
  EXPECT_NE(j.find("\"interrupted\": true"), std::string::npos);
  EXPECT_NE(j.find("\"error\": \"plugin \\\"x\\\" threw\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"control_effort\": {\"v\": "), std::string::npos);

  Metrics hw = run(s, 10, false);  // no ground truth (hardware)
  std::string k = metrics_to_json(hw);
  EXPECT_NE(k.find("\"ise\": {\"truth\": null, \"odometry\": {"), std::string::npos) << k;
  EXPECT_NE(k.find("\"interrupted\": false"), std::string::npos);
  EXPECT_NE(k.find("\"error\": null"), std::string::npos);
}

}  // namespace
}  // namespace tracklab
