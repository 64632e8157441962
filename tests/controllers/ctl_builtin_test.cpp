// The three built-ins against values worked out by hand from shared/docs/controllers.md, loaded
// through the host loader like any plugin. T = 0.1 s throughout; gains are set explicitly so the
// expectations do not depend on the defaults.
//
// Tolerance 1e-12: each expectation is a handful of products and one atan2 on numbers of order
// one, so double rounding stays below ~1e-15; 1e-12 leaves margin yet catches any formula slip.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "sim/experiment/controller_plugin.hpp"
#include "tests/controllers/closed_loop.hpp"

namespace tracklab {
namespace {

constexpr double kTol = 1e-12;
constexpr double T = 0.1;
const RobotLimits kLimits{1.2, 5.0};

// Robot at (x, y, theta) with speeds (v, w); the reference is at `ref0` now and `ref1` next.
tl_controller_input state(double x, double y, double theta, double ref0x, double ref0y,
                          double ref1x, double ref1y, double v = 0, double w = 0) {
  tl_controller_input in{};
  in.x = x, in.y = y, in.theta = theta, in.v = v, in.w = w;
  in.x_ref[0] = ref0x, in.y_ref[0] = ref0y;
  for (int k = 1; k < TRACKLAB_REF_HORIZON; ++k) {  // straight on at the same step beyond n+1
    in.x_ref[k] = ref0x + k * (ref1x - ref0x);
    in.y_ref[k] = ref0y + k * (ref1y - ref0y);
  }
  return in;
}

// The reference step seen from the origin points along `a` (so theta_ez(n) = a), length 0.03 m.
tl_controller_input heading_step(double a, double theta) {
  return state(0, 0, theta, 0, 0, 0.03 * std::cos(a), 0.03 * std::sin(a));
}

Controller kinematic(const ControllerParams& extra = {}) {
  Controller c = Controller::load("lacr-kinematic");
  ControllerParams p{{"k_x", "0.5"}, {"k_y", "0.5"}, {"k_theta", "0.8"}};
  for (const auto& [k, v] : extra) p[k] = v;
  c.configure(p, T, kLimits);
  return c;
}

TEST(LacrKinematic, OnTheReferenceMovesAtTheReferenceSpeed) {
  Controller c = kinematic();
  // dx = 0.03, dy = 0: theta_ez = 0, e_theta = 0; v = 0.03/0.1 = 0.3, w = 0.
  const auto out = c.compute(state(0, 0, 0, 0, 0, 0.03, 0));
  EXPECT_NEAR(out.v_cmd, 0.3, kTol);
  EXPECT_NEAR(out.w_cmd, 0.0, kTol);
  EXPECT_EQ(out.v_ref, out.v_cmd);  // conventional LACr: the references are the commands
  EXPECT_EQ(out.w_ref, out.w_cmd);
}

TEST(LacrKinematic, LateralErrorTurnsTowardsTheReference) {
  Controller c = kinematic();
  // Robot 0.1 m right of the path: e_y = 0.1; dx = 0.03, dy = 0 - 0.5*0.1 + 0.1 = 0.05.
  // theta_ez = atan2(0.05, 0.03) = 1.0303768265243125; v = (0.03*1 + 0.05*0)/0.1 = 0.3;
  // (16): w = (1 - 0.8) * 1.0303768265243125 / 0.1 = 2.060753653048625.
  const auto out = c.compute(state(0, -0.1, 0, 0, 0, 0.03, 0));
  EXPECT_NEAR(out.v_cmd, 0.3, kTol);
  EXPECT_NEAR(out.w_cmd, 2.060753653048625, kTol);
}

TEST(LacrKinematic, HeadingBeyondPiIsWrapped) {
  Controller c = kinematic();
  // theta = 2*pi - 0.2 (odometry that has turned once): e_theta = wrap(0 - theta) = 0.2;
  // v = 0.03 cos(theta)/0.1 = 0.3 cos(0.2) = 0.29401997335237; w = 0.2 * 0.2 / 0.1 = 0.4.
  auto out = c.compute(state(0, 0, 2 * std::numbers::pi - 0.2, 0, 0, 0.03, 0));
  EXPECT_NEAR(out.v_cmd, 0.3 * std::cos(0.2), kTol);
  EXPECT_NEAR(out.w_cmd, 0.4, kTol);
  c.reset();
  // Robot heading 3 rad, reference going at -3 rad: the short way is +0.2831853 (left), not -6:
  // e_theta = -6 + 2 pi = 0.28318530717958645; w = 0.2 * e_theta / 0.1 = 0.5663706143591729;
  // v = 0.03 cos(-3 - 3)/0.1 = 0.3 cos(6) = 0.28805112052.
  out = c.compute(heading_step(-3.0, 3.0));
  EXPECT_NEAR(out.w_cmd, 0.5663706143591729, kTol);
  EXPECT_NEAR(out.v_cmd, 0.3 * std::cos(6.0), kTol);
}

TEST(LacrKinematic, FacingAwayBacksUp) {
  Controller c = kinematic({{"k_theta", "0.9"}});
  // Reference ahead along +x, robot heading pi: v = 0.03 cos(pi)/0.1 = -0.3 (eq. 13 projects the
  // displacement on the heading); e_theta = wrap(0 - pi) = pi (the (-pi, pi] end), w = 0.1 pi/0.1.
  const auto out = c.compute(state(0, 0, std::numbers::pi, 0, 0, 0.03, 0));
  EXPECT_NEAR(out.v_cmd, -0.3, kTol);
  EXPECT_NEAR(out.w_cmd, std::numbers::pi, kTol);
}

TEST(LacrKinematic, Estimate17ExtrapolatesLinearly) {
  Controller c = kinematic({{"theta_ez_estimate", "17"}});
  // theta_ez = 0.1, 0.3, 0.6 with the robot at theta = 0, k_theta = 0.8:
  // n=0 no history, (16): w = (0.1 - 0.08)/0.1 = 0.2
  // n=1 next = 2*0.3 - 0.1 = 0.5: w = (0.5 - 0.8*0.3)/0.1 = 2.6
  // n=2 next = 2*0.6 - 0.3 = 0.9: w = (0.9 - 0.8*0.6)/0.1 = 4.2
  EXPECT_NEAR(c.compute(heading_step(0.1, 0)).w_cmd, 0.2, kTol);
  EXPECT_NEAR(c.compute(heading_step(0.3, 0)).w_cmd, 2.6, kTol);
  EXPECT_NEAR(c.compute(heading_step(0.6, 0)).w_cmd, 4.2, kTol);
}

TEST(LacrKinematic, Estimate18ExtrapolatesQuadratically) {
  Controller c = kinematic({{"theta_ez_estimate", "18"}});
  // Same sequence; (18) needs n >= 2, so n = 0 and 1 use (16):
  // n=0 w = 0.2; n=1 w = (0.3 - 0.24)/0.1 = 0.6
  // n=2 next = 0.6 + 0.3 + (0.6 - 0.6 + 0.1)/2 = 0.95: w = (0.95 - 0.48)/0.1 = 4.7
  EXPECT_NEAR(c.compute(heading_step(0.1, 0)).w_cmd, 0.2, kTol);
  EXPECT_NEAR(c.compute(heading_step(0.3, 0)).w_cmd, 0.6, kTol);
  EXPECT_NEAR(c.compute(heading_step(0.6, 0)).w_cmd, 4.7, kTol);
}

TEST(LacrKinematic, Estimate18WorksOnTheUnwrappedAngle) {
  Controller c = kinematic({{"theta_ez_estimate", "18"}});
  // theta_ez = 2.9, 3.1, then -3.0 (= 3.2831853071795862 unwrapped), robot at theta = 3:
  // n=0 e = -0.1: w = (2.9 + 0.08 - 3)/0.1 = -0.2;  n=1 (16): w = (3.1 - 0.08 - 3)/0.1 = 0.2
  // n=2 next = x0 + (x0 - 3.1) + (x0 - 6.2 + 2.9)/2 = 3.4579632679489657 with x0 = 3.28318...;
  //     e_theta = 0.28318530717958623; w = (0.45796327 - 0.22654825)/0.1 = 2.3141502...
  //     (on the wrapped value -3.0 the same formula gives next = -12.25, a different angle).
  EXPECT_NEAR(c.compute(heading_step(2.9, 3)).w_cmd, -0.2, kTol);
  EXPECT_NEAR(c.compute(heading_step(3.1, 3)).w_cmd, 0.2, kTol);
  // The plugin's answer against the hand calculation above (to its 16 digits; the / 0.1
  // amplifies the rounding of the angles to about 1e-14).
  EXPECT_NEAR(c.compute(heading_step(-3.0, 3)).w_cmd, 2.314150222052964, 1e-11);
}

TEST(LacrKinematic, CommandsSaturateAtTheRobotLimits) {
  Controller c = kinematic();
  // 1 m behind: dx = 1.03 - 0.5 = 0.53 m in one period -> 5.3 m/s, limited to 1.2.
  auto out = c.compute(state(-1, 0, 0, 0, 0, 0.03, 0));
  EXPECT_EQ(out.v_cmd, 1.2);
  // Reference straight to the left, e_theta = pi/2: w = 0.2 (pi/2)/0.1 = 3.14 < 5; with
  // k_theta = 0.1 it is 0.9 (pi/2)/0.1 = 14.1 rad/s, limited to 5.
  c = kinematic({{"k_theta", "0.1"}});
  out = c.compute(heading_step(std::numbers::pi / 2, 0));
  EXPECT_EQ(out.w_cmd, 5.0);
  EXPECT_EQ(out.w_ref, 5.0);
}

// lacr with the paper's models: K_Av = (0.22 + 0.5)/(0.22*0.5) = 6.5454..., K_Bv = 1/0.11;
// K_Aw = (0.32 + 0.15)/(0.32*0.15) = 9.7916..., K_Bw = 1/0.048.
Controller lacr(const ControllerParams& extra = {}) {
  Controller c = Controller::load("lacr");
  ControllerParams p{{"k_x", "0.5"}, {"k_y", "0.5"}, {"k_theta", "0.5"}, {"k1", "0.5"},
                     {"k2", "0.5"},  {"k3", "0.5"},  {"k4", "0.5"}};
  for (const auto& [k, v] : extra) p[k] = v;
  c.configure(p, T, kLimits);
  return c;
}

TEST(Lacr, SteadyStateIsTheStaticInverseOfTheModel) {
  // Robot turned -0.1 rad from a +x reference it sits on, already moving at exactly the speeds
  // the kinematic layer asks for: v = v_ez = 0.3 cos(0.1), w = w_ez = (1 - 0.5)*0.1/0.1 = 0.5.
  // n = 0, so x2 = x4 = 0; e1 = e3 = 0 -> x2ez = x4ez = 0 -> e2 = e4 = 0, and eqs. 39-40 reduce
  // to v_c = K_Bv v / (k_v K_Bv) = v / k_v and w_c = w / k_w.
  Controller c = lacr({{"k_v", "2"}, {"k_w", "0.5"}});
  const double v = 0.3 * std::cos(0.1), w = 0.5;
  const auto out = c.compute(state(0, 0, -0.1, 0, 0, 0.03, 0, v, w));
  EXPECT_NEAR(out.v_ref, v, kTol);
  EXPECT_NEAR(out.w_ref, w, kTol);
  EXPECT_NEAR(out.v_cmd, v / 2, kTol);
  EXPECT_NEAR(out.w_cmd, w / 0.5, kTol);
}

TEST(Lacr, LinearChannelOverTwoPeriods) {
  Controller c = lacr();
  // n=0: at rest on the reference: x1ez = 0.3, e1 = 0.3, x2ez = (0.3 - 0.15 - 0)/0.1 = 1.5,
  //      x2 = 0, e2 = 1.5; v_c = ((1.5 - 0.75 - 0)/0.1 + 0 + 0)/K_Bv = 7.5 * 0.11 = 0.825.
  auto out = c.compute(state(0, 0, 0, 0, 0, 0.03, 0));
  EXPECT_NEAR(out.v_ref, 0.3, kTol);
  EXPECT_NEAR(out.v_cmd, 0.825, kTol);
  EXPECT_NEAR(out.w_cmd, 0.0, kTol);
  // n=1: robot at x = 0.01 moving at 0.1 m/s; reference at 0.03, next 0.06: e_x = 0.02,
  //      dx = 0.06 - 0.01 - 0.01 = 0.04 -> x1ez = 0.4; x2 = (0.1 - 0)/0.1 = 1, e1 = 0.3,
  //      x2ez = (0.4 - 0.15 - 0.1)/0.1 = 1.5, e2 = 0.5;
  //      v_c = ((1.5 - 0.25 - 1)/0.1 + 6.5454.. * 1 + 9.0909.. * 0.1) * 0.11
  //          = 0.275 + 0.72 + 0.1 = 1.095.
  out = c.compute(state(0.01, 0, 0, 0.03, 0, 0.06, 0, 0.1, 0));
  EXPECT_NEAR(out.v_ref, 0.4, kTol);
  EXPECT_NEAR(out.v_cmd, 1.095, kTol);
}

TEST(Lacr, AngularChannelOverTwoPeriods) {
  Controller c = lacr();
  // n=0: theta = -0.1 on a +x reference at rest: x3ez = 0.5*0.1/0.1 = 0.5, e3 = 0.5,
  //      x4ez = (0.5 - 0.25 - 0)/0.1 = 2.5, e4 = 2.5; w_c = ((2.5 - 1.25)/0.1)/K_Bw
  //      = 12.5 * 0.048 = 0.6.
  auto out = c.compute(state(0, 0, -0.1, 0, 0, 0.03, 0));
  EXPECT_NEAR(out.w_ref, 0.5, kTol);
  EXPECT_NEAR(out.w_cmd, 0.6, kTol);
  // n=1: same pose, now turning at w = 0.2: x4 = 2, e3 = 0.3, x4ez = (0.5 - 0.15 - 0.2)/0.1
  //      = 1.5, e4 = -0.5; w_c = ((1.5 + 0.25 - 2)/0.1 + 9.7916.. * 2 + 20.8333.. * 0.2) * 0.048
  //      = -0.12 + 0.94 + 0.2 = 1.02.
  out = c.compute(state(0, 0, -0.1, 0, 0, 0.03, 0, 0, 0.2));
  EXPECT_NEAR(out.w_cmd, 1.02, kTol);
}

TEST(Lacr, CommandsSaturate) {
  Controller c = lacr();
  // n=0 at rest, 0.5 m behind: x1ez = (0.53 - 0.25)/0.1 = 2.8 -> limited to 1.2 (v_ref), and
  // v_c = ((1.2 - 0.6)/0.1 - 0.5 * 6)/0.1 * 0.11 = 3.3 -> limited to 1.2.
  const auto out = c.compute(state(-0.5, 0, 0, 0, 0, 0.03, 0));
  EXPECT_EQ(out.v_ref, 1.2);
  EXPECT_EQ(out.v_cmd, 1.2);
}

Controller pi(const ControllerParams& extra = {}) {
  Controller c = Controller::load("pi");
  ControllerParams p{{"k_theta", "0.5"}};
  for (const auto& [k, v] : extra) p[k] = v;
  c.configure(p, T, kLimits);
  return c;
}

struct PiGains {
  double kp, ti;
};

// Recovers a channel's K_p and T_i from two periods of constant error e: u(0) = Kp (1 + T/Ti) e,
// u(1) - u(0) = Kp (T/Ti) e. The robot sits at rest on a +x reference turned by -0.1 rad, so
// e_v = x1ez = 0.3 cos(0.1) and e_w = x3ez = (1 - 0.5) 0.1/0.1 = 0.5 every period.
std::pair<PiGains, PiGains> measure_gains(Controller& c) {
  const auto in = state(0, 0, -0.1, 0, 0, 0.03, 0);
  const auto a = c.compute(in), b = c.compute(in);
  const double ev = 0.3 * std::cos(0.1), ew = 0.5;
  const double iv = (b.v_cmd - a.v_cmd) / ev, iw = (b.w_cmd - a.w_cmd) / ew;  // Kp T / Ti
  const PiGains v{a.v_cmd / ev - iv, (a.v_cmd / ev - iv) * T / iv};
  const PiGains w{a.w_cmd / ew - iw, (a.w_cmd / ew - iw) * T / iw};
  return {v, w};
}

TEST(Pi, ZieglerNicholsGainsMatchControllersMd) {
  Controller c = pi();
  const auto [v, w] = measure_gains(c);
  // controllers.md, rounded to two decimals there (hence 0.005): 2.05 / 0.73 s, 0.42 / 1.07 s.
  EXPECT_NEAR(v.kp, 2.05, 0.005);
  EXPECT_NEAR(v.ti, 0.73, 0.005);
  EXPECT_NEAR(w.kp, 0.42, 0.005);
  EXPECT_NEAR(w.ti, 1.07, 0.005);
  // and exactly: 0.9*0.5/0.22, 3.33*0.22; 0.9*0.15/0.32, 3.33*0.32 (1e-9: two divisions of
  // differences of order-one numbers recover the gains).
  EXPECT_NEAR(v.kp, 0.9 * 0.5 / 0.22, 1e-9);
  EXPECT_NEAR(v.ti, 3.33 * 0.22, 1e-9);
  EXPECT_NEAR(w.kp, 0.9 * 0.15 / 0.32, 1e-9);
  EXPECT_NEAR(w.ti, 3.33 * 0.32, 1e-9);
}

TEST(Pi, SimcGains) {
  Controller c = pi({{"rule", "simc"}});
  const auto [v, w] = measure_gains(c);
  // tau/(2 k t0), min(tau, 8 t0): 0.5/0.44 = 1.13636, 0.5 s; 0.15/0.64 = 0.234375, 0.15 s.
  EXPECT_NEAR(v.kp, 0.5 / 0.44, 1e-9);
  EXPECT_NEAR(v.ti, 0.5, 1e-9);
  EXPECT_NEAR(w.kp, 0.234375, 1e-9);
  EXPECT_NEAR(w.ti, 0.15, 1e-9);
  // With a 10x slower lag the integral time switches to 8 t0 = 1.76 s (k_v = 20 keeps
  // Kp = 5/(2*20*0.22) = 0.57 small enough not to saturate the measurement).
  Controller slow = pi({{"rule", "simc"}, {"tau_v", "5"}, {"k_v", "20"}});
  EXPECT_NEAR(measure_gains(slow).first.ti, 8 * 0.22, 1e-9);
}

TEST(Pi, ExplicitGainsAndOverrides) {
  Controller c =
      pi({{"rule", "explicit"}, {"kp_v", "1"}, {"ti_v", "2"}, {"kp_w", "0.3"}, {"ti_w", "0.6"}});
  auto [v, w] = measure_gains(c);
  EXPECT_NEAR(v.kp, 1, 1e-9);
  EXPECT_NEAR(v.ti, 2, 1e-9);
  EXPECT_NEAR(w.kp, 0.3, 1e-9);
  EXPECT_NEAR(w.ti, 0.6, 1e-9);
  // One override under zn keeps the rule's other gains.
  Controller o = pi({{"kp_w", "0.3"}});
  std::tie(v, w) = measure_gains(o);
  EXPECT_NEAR(w.kp, 0.3, 1e-9);
  EXPECT_NEAR(w.ti, 3.33 * 0.32, 1e-9);
  EXPECT_NEAR(v.kp, 0.9 * 0.5 / 0.22, 1e-9);
  // explicit without every gain is a configuration error naming the missing one.
  Controller bad = Controller::load("pi");
  try {
    bad.configure({{"rule", "explicit"}, {"kp_v", "1"}, {"ti_v", "2"}, {"kp_w", "0.3"}}, T,
                  kLimits);
    ADD_FAILURE() << "no error";
  } catch (const ControllerError& e) {
    EXPECT_NE(std::string(e.what()).find("ti_w"), std::string::npos) << e.what();
  }
}

TEST(Pi, AntiWindupKeepsTheClampedCommand) {
  // Kp = 1, Ti = T: u(n) = u(n-1) + (e(n) - e(n-1)) + e(n). At rest on the reference, e_v = 0.3:
  // u = 0.6, 0.9, 1.2, then 1.5 -> clamped to 1.2, and it stays 1.2 for ten more periods.
  Controller c = pi({{"rule", "explicit"},
                     {"kp_v", "1"},
                     {"ti_v", "0.1"},
                     {"kp_w", "1"},
                     {"ti_w", "0.1"},
                     {"k_theta", "0.5"}});
  const auto rest = state(0, 0, 0, 0, 0, 0.03, 0);
  EXPECT_NEAR(c.compute(rest).v_cmd, 0.6, kTol);
  EXPECT_NEAR(c.compute(rest).v_cmd, 0.9, kTol);
  EXPECT_NEAR(c.compute(rest).v_cmd, 1.2, kTol);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(c.compute(rest).v_cmd, 1.2);
  // The robot now overshoots at 0.5 m/s: e = -0.2, u = 1.2 + (-0.2 - 0.3) + (-0.2) = 0.5 at
  // once. A PI that kept integrating while clamped would still hold 1.2 + 10*0.3 of windup.
  EXPECT_NEAR(c.compute(state(0, 0, 0, 0, 0, 0.03, 0, 0.5)).v_cmd, 0.5, kTol);
}

// reset() returns every built-in to its configured state: two closed-loop runs, bit for bit.
TEST(AllBuiltins, ResetRepeatsRunsBitForBit) {
  for (const char* name : {"lacr-kinematic", "lacr", "pi"}) {
    SCOPED_TRACE(name);
    Controller c = Controller::load(name);
    c.configure({{"theta_ez_estimate", "18"}}, T, {1.2, 5.236});
    test::ClosedLoop model;
    const auto a = model.run(c, test::square(), 20);
    c.reset();
    const auto b = model.run(c, test::square(), 20);
    ASSERT_EQ(a.samples.size(), b.samples.size());
    for (size_t i = 0; i < a.samples.size(); ++i)
      ASSERT_EQ(std::memcmp(&a.samples[i].out, &b.samples[i].out, sizeof(tl_controller_output)), 0)
          << "period " << i;
    // and the run did something: the robot moved along the first side.
    EXPECT_GT(a.samples.back().x, 3.0);
  }
}

}  // namespace
}  // namespace tracklab
