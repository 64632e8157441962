// The FOPDT model plant against closed forms: step responses with exact dead time (a multiple of
// the step or not), the rate limit's ramp, the window-mean report, a circle of radius v/w, and
// bit-identical noise for a seed.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "sim/robot/model_backend.hpp"

using namespace tracklab;

namespace {

RobotProfile profile(double t0_v = 0.22) {
  RobotProfile p;
  p.firmware.wheel_separation = 0.33;
  p.firmware.report_period = 0.1;
  p.firmware.trans_vel_max = 1.0;
  p.firmware.rot_vel_max = 2.0;
  p.firmware.trans_accel = p.firmware.trans_decel = 0.3;
  p.firmware.rot_accel = p.firmware.rot_decel = 1.75;
  p.firmware.battery_voltage = 12;
  p.linear = {1.0, 0.5, t0_v};
  p.angular = {1.0, 0.15, 0.32};
  return p;
}

// The FOPDT step response k u (1 - exp(-(t - t0) / tau)) for t > t0, else 0.
double step_value(const RobotProfile::Fopdt& m, double u, double t) {
  return t <= m.t0 ? 0.0 : m.k * u * (1 - std::exp(-(t - m.t0) / m.tau));
}

}  // namespace

TEST(ModelBackend, LinearStepIsTheClosedFormFopdtResponse) {
  const RobotProfile p = profile();
  ModelBackend b(p, {});
  b.write({0.3, 0});
  for (int i = 1; i <= 300; ++i) {
    b.advance(0.01);
    const double t = i * 0.01;
    // Zero up to the dead time, exactly; the closed form after it (to rounding).
    if (t <= 0.22 - 1e-9) {
      ASSERT_EQ(b.twist().v, 0.0) << t;
    }
    ASSERT_NEAR(b.twist().v, step_value(p.linear, 0.3, t), 1e-12) << t;
  }
  ModelBackend c(p, {});
  c.write({0.3, 0});
  c.advance(0.72);  // t0 + tau: 1 - 1/e = 63.2 % of k u
  EXPECT_NEAR(c.twist().v, 0.3 * (1 - std::exp(-1.0)), 1e-12);
  EXPECT_NEAR(c.twist().v / 0.3, 0.632, 5e-4);
}

TEST(ModelBackend, DeadTimeOffTheStepGridIsExact) {
  // t0 = 0.215 s lies halfway through a 10 ms step: the input changes inside the step.
  const RobotProfile p = profile(0.215);
  ModelBackend b(p, {});
  b.write({0.4, 0});
  b.advance(0.21);
  EXPECT_EQ(b.twist().v, 0.0);
  b.advance(0.01);  // 0.22 s: 5 ms of response
  EXPECT_NEAR(b.twist().v, 0.4 * (1 - std::exp(-0.005 / 0.5)), 1e-12);
  b.advance(0.5);  // 0.72 s
  EXPECT_NEAR(b.twist().v, 0.4 * (1 - std::exp(-(0.72 - 0.215) / 0.5)), 1e-12);
}

TEST(ModelBackend, AngularStepAndHeadingAreTheClosedForms) {
  const RobotProfile p = profile();
  ModelBackend b(p, {});
  b.write({0, 1.0});
  b.advance(2.0);
  EXPECT_NEAR(b.twist().w, step_value(p.angular, 1.0, 2.0), 1e-12);
  // heading = integral of the response: (t - t0) - tau (1 - exp(-(t - t0) / tau)).
  const double s = 2.0 - 0.32;
  EXPECT_NEAR(b.pose().theta, s - 0.15 * (1 - std::exp(-s / 0.15)), 1e-12);
}

TEST(ModelBackend, AccelLimitsRampTheSpeedAtTheFirmwaresRate) {
  ModelOptions o;
  o.accel_limits = true;
  ModelBackend b(profile(), o);
  b.write({1.0, 0});
  // The FOPDT would start at 1 / 0.5 = 2 m/s^2; the limit holds it to 0.3 m/s^2 until the
  // error is a tau = 0.15 m/s, at (1 - 0.15) / 0.3 = 2.83 s after the dead time.
  b.advance(0.22 + 1.0);
  EXPECT_NEAR(b.twist().v, 0.3, 1e-12);
  b.advance(1.5);
  EXPECT_NEAR(b.twist().v, 0.75, 1e-12);
  // Past the ramp, the exponential from 0.85 m/s: 1 - 0.15 exp(-(t - 3.05) / 0.5).
  b.advance(1.0);
  EXPECT_NEAR(b.twist().v, 1 - 0.15 * std::exp(-(3.72 - (0.22 + 0.85 / 0.3)) / 0.5), 1e-12);
  ModelBackend free_model(profile(), {});
  free_model.write({1.0, 0});
  free_model.advance(1.22);
  EXPECT_NEAR(free_model.twist().v, 1 - std::exp(-2.0), 1e-12);
}

TEST(ModelBackend, ReportIsTheWindowMeanEvery100ms) {
  ModelOptions o;
  o.report = true;
  const RobotProfile p = profile();
  ModelBackend b(p, o);
  b.write({0.3, 0});
  b.advance(0.95);
  RobotReport r = b.read();
  EXPECT_NEAR(r.t, 0.9, 1e-12);  // the latest report is the one of 0.9 s
  b.advance(0.05);
  r = b.read();
  EXPECT_NEAR(r.t, 1.0, 1e-12);
  // Mean of k u (1 - exp(-(t - t0)/tau)) over [0.9, 1.0]: u (1 - tau (e^-a - e^-b) / 0.1).
  const double a = (0.9 - 0.22) / 0.5, c = (1.0 - 0.22) / 0.5;
  const double mean = 0.3 * (1 - 0.5 * (std::exp(-a) - std::exp(-c)) / 0.1);
  EXPECT_NEAR(r.twist.v, mean, 1e-12);
  EXPECT_LT(r.twist.v, b.twist().v);  // a mean of a rising speed lags it
}

TEST(ModelBackend, QuantisedReportTakesTheSipSteps) {
  ModelOptions o;
  o.quantise = true;
  ModelBackend b(profile(), o);
  b.write({0.3, 0.4});
  b.advance(1.37);
  const RobotReport r = b.read();
  auto on_grid = [](double x, double step) {
    return std::abs(x / step - std::round(x / step)) < 1e-6;
  };
  EXPECT_TRUE(on_grid(r.v_left, 0.001)) << r.v_left;
  EXPECT_TRUE(on_grid(r.v_right, 0.001)) << r.v_right;
  EXPECT_TRUE(on_grid(r.odom.x, 0.001)) << r.odom.x;
  EXPECT_NEAR(r.v_left, b.twist().v - b.twist().w * 0.165, 0.0005 + 1e-12);
  EXPECT_DOUBLE_EQ(r.twist.v, (r.v_left + r.v_right) / 2);
}

TEST(ModelBackend, SteadyCommandsDriveACircleOfRadiusVOverW) {
  ModelBackend b(profile(), {}, {1.0, 2.0, 0.5});
  b.write({0.3, 0.5});  // radius 0.6 m
  b.advance(10.0);      // the speeds are within 0.3 exp(-19.6) of steady
  auto at = [&](double dt) {
    b.advance(dt);
    return b.pose();
  };
  const Pose2 p1 = b.pose(), p2 = at(2.0), p3 = at(2.0);
  // Circumradius of the three points: |a||b||c| / (4 area).
  const double ax = p2.x - p1.x, ay = p2.y - p1.y, bx = p3.x - p2.x, by = p3.y - p2.y;
  const double cx = p3.x - p1.x, cy = p3.y - p1.y;
  const double area = 0.5 * std::abs(ax * cy - ay * cx);
  const double r = std::hypot(ax, ay) * std::hypot(bx, by) * std::hypot(cx, cy) / (4 * area);
  EXPECT_NEAR(r, 0.6, 1e-9);
  // And it turns at w: 2 s more is 1 rad more heading.
  EXPECT_NEAR(std::remainder(p3.theta - p2.theta, 2 * M_PI), 1.0, 1e-9);
}

TEST(ModelBackend, OdometryNoiseIsSeededAndLeavesTheTruthAlone) {
  auto drive = [](std::uint64_t seed, double noise) {
    ModelOptions o;
    o.odometry_noise = noise;
    o.seed = seed;
    o.report = true;
    ModelBackend b(profile(), o);
    for (int i = 0; i < 100; ++i) {
      b.write({0.3, 0.2 * std::sin(0.1 * i)});
      b.advance(0.1);
    }
    return std::pair{b.read(), b.pose()};
  };
  const auto [r1, t1] = drive(7, 0.01);
  const auto [r2, t2] = drive(7, 0.01);
  const auto [r3, t3] = drive(8, 0.01);
  const auto [r0, t0] = drive(7, 0.0);
  EXPECT_EQ(r1.odom.x, r2.odom.x);  // bit-identical for a seed
  EXPECT_EQ(r1.odom.theta, r2.odom.theta);
  EXPECT_EQ(r1.twist.w, r2.twist.w);
  EXPECT_NE(r1.odom.x, r3.odom.x);  // another seed, other draws
  EXPECT_EQ(t1.x, t3.x);            // the truth does not depend on the odometry's noise
  EXPECT_EQ(t1.theta, t0.theta);
  // 3 m driven at 0.01 sqrt(m): ~1.7 cm per wheel; far more would mean a units slip.
  EXPECT_GT(std::abs(r1.odom.x - r0.odom.x) + std::abs(r1.odom.y - r0.odom.y), 1e-5);
  EXPECT_LT(std::hypot(r1.odom.x - r0.odom.x, r1.odom.y - r0.odom.y), 0.5);
  EXPECT_NEAR(r0.odom.x, t0.x, 1e-12);  // without noise the odometry is the truth
}

TEST(ModelBackend, RefusesWhatItCannotRun) {
  RobotProfile p = profile();
  ModelOptions o;
  o.report = true;
  o.step = 0.03;  // 100 ms is not a whole number of 30 ms steps
  EXPECT_THROW(ModelBackend(p, o), std::invalid_argument);
  p.linear.tau = 0;
  EXPECT_THROW(ModelBackend(p, {}), std::invalid_argument);
  ModelBackend b(profile(), {});
  EXPECT_THROW(b.write({NAN, 0}), std::runtime_error);
  b.write({5.0, -9.0});  // clamped to the limits
  b.advance(10.0);       // exp(-(10 - 0.22) / 0.5) = 3e-9 from steady
  EXPECT_NEAR(b.twist().v, 1.0, 1e-6);
  EXPECT_NEAR(b.twist().w, -2.0, 1e-6);
  b.stop();
  EXPECT_FALSE(b.read().motors_enabled);
  EXPECT_EQ(b.twist().v, 0.0);
  EXPECT_THROW(b.advance(0.1), std::runtime_error);
}
