// lacr's options beside the paper's law (rate_limit, accel_estimate filter/model) against values
// worked out by hand from shared/docs/controllers.md section 3, and the kinematic layer's one set
// of defaults across the three built-ins. T = 0.1 s, gains 0.5 (as ctl_builtin_test.cpp), so
// K_Av = 6.5454.., K_Bv = 1/0.11, K_Aw = 9.7916.., K_Bw = 1/0.048 unless a test changes a model.
// Tolerance 1e-12: a handful of products on numbers of order one.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "sim/experiment/controller_plugin.hpp"

namespace tracklab {
namespace {

constexpr double kTol = 1e-12;
constexpr double T = 0.1;
const RobotLimits kLimits{1.2, 5.0};

// Robot at (x, y, theta) with speeds (v, w), the reference at `ref0x` now moving +x by `step`.
tl_controller_input state(double x, double theta, double ref0x, double step, double v = 0,
                          double w = 0) {
  tl_controller_input in{};
  in.x = x, in.theta = theta, in.v = v, in.w = w;
  for (int k = 0; k < TRACKLAB_REF_HORIZON; ++k) in.x_ref[k] = ref0x + k * step;
  return in;
}

Controller lacr(const ControllerParams& extra) {
  Controller c = Controller::load("lacr");
  ControllerParams p{{"k_x", "0.5"}, {"k_y", "0.5"}, {"k_theta", "0.5"}, {"k1", "0.5"},
                     {"k2", "0.5"},  {"k3", "0.5"},  {"k4", "0.5"}};
  for (const auto& [k, v] : extra) p[k] = v;
  c.configure(p, T, kLimits);
  return c;
}

TEST(LacrOptions, RateLimitHoldsTheAccelerationReferenceToTheRobots) {
  Controller c = lacr({{"rate_limit", "on"}, {"accel_v", "0.3"}, {"accel_w", "1"}});
  // At rest on the reference, theta = -0.1: unlimited x2ez = (0.3 - 0.15)/0.1 = 1.5 (the paper's
  // law commands 0.825 m/s, ctl_builtin_test); held to 0.3: e2 = 0.3,
  // v_c = ((0.3 - 0.15 - 0)/0.1) * 0.11 = 0.165. Angular: x4ez = 2.5 held to 1, e4 = 1,
  // w_c = ((1 - 0.5)/0.1) * 0.048 = 0.24 (unlimited: 0.6).
  const auto out = c.compute(state(0, -0.1, 0, 0.03));
  EXPECT_NEAR(out.v_cmd, 0.165, kTol);
  EXPECT_NEAR(out.w_cmd, 0.24, kTol);
  // Off (the default) is the paper's law.
  Controller d = lacr({{"accel_v", "0.3"}});
  EXPECT_NEAR(d.compute(state(0, 0, 0, 0.03)).v_cmd, 0.825, kTol);
}

TEST(LacrOptions, FilteredAccelerationIsTheLaggedBackwardDifference) {
  // accel_filter_tau = T / ln 2: the lag moves half way each period.
  Controller c = lacr({{"accel_estimate", "filter"}, {"accel_filter_tau", "0.14426950408889634"}});
  EXPECT_NEAR(c.compute(state(0, 0, 0, 0.03)).v_cmd, 0.825, kTol);  // x2 = 0 as the paper's
  // n=1: x = 0.01 at 0.1 m/s: backward difference 1, filtered 0.5. x1ez = 0.4, e1 = 0.3,
  // x2ez = 1.5, e2 = 1.0; v_c = ((1.5 - 0.5 - 0.5)/0.1 + 6.5454.. * 0.5 + 9.0909.. * 0.1) * 0.11
  //                            = 0.55 + 0.36 + 0.1 = 1.01 (the paper's backward difference: 1.095).
  EXPECT_NEAR(c.compute(state(0.01, 0, 0.03, 0.03, 0.1)).v_cmd, 1.01, kTol);
}

TEST(LacrOptions, ModelAccelerationUsesTheCommandActingAfterTheDeadTime) {
  // t0_v = 0.1 s = T: the command sent one period ago acts now. K_Av = 0.6/0.05 = 12,
  // K_Bv = 20. n=0: v_c = ((1.5 - 0.75)/0.1)/20 = 0.375.
  Controller c = lacr({{"accel_estimate", "model"}, {"t0_v", "0.1"}});
  EXPECT_NEAR(c.compute(state(0, 0, 0, 0.03)).v_cmd, 0.375, kTol);
  // n=1, v = 0.1: x2 = (k u - v)/tau = (0.375 - 0.1)/0.5 = 0.55; x2ez = 1.5, e2 = 0.95;
  // v_c = ((1.5 - 0.475 - 0.55)/0.1 + 12 * 0.55 + 20 * 0.1)/20 = 13.35/20 = 0.6675.
  EXPECT_NEAR(c.compute(state(0.01, 0, 0.03, 0.03, 0.1)).v_cmd, 0.6675, kTol);
  // The paper's t0_v = 0.22 s: ceil(2.2) = 3 periods back, before any command: u = 0, so
  // x2 = -0.1/0.5 = -0.2, e2 = 1.7, v_c = ((1.5 - 0.85 + 0.2)/0.1 - 1.30909.. + 0.90909..) * 0.11
  //                                      = 8.1 * 0.11 = 0.891.
  Controller d = lacr({{"accel_estimate", "model"}});
  d.compute(state(0, 0, 0, 0.03));
  EXPECT_NEAR(d.compute(state(0.01, 0, 0.03, 0.03, 0.1)).v_cmd, 0.891, kTol);
}

TEST(KinematicDefaults, TheThreeBuiltInsShareOneSet) {
  std::map<std::string, double> first;
  for (const char* name : {"lacr", "lacr-kinematic", "pi"}) {
    const Controller c = Controller::load(name);
    std::map<std::string, double> mine;
    for (const auto& p : c.params())
      if (p.name == "k_x" || p.name == "k_y" || p.name == "k_theta" ||
          p.name == "theta_ez_estimate")
        mine[p.name] = p.default_value;
    ASSERT_EQ(mine.size(), 4u) << name;
    if (first.empty()) first = mine;
    EXPECT_EQ(mine, first) << name;
  }
  EXPECT_EQ(first["k_theta"], 0.9);
}

}  // namespace
}  // namespace tracklab
