// The second robot (robots/burger, a TurtleBot3 Burger-class two-wheel + ball-caster robot) in
// closed loop: every built-in controller tracks a 1 m square at 0.1 m/s on it, chosen by
// robot.profile alone (its URDF follows), and the reaction-curve test identifies it.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "sim/experiment/identify.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/experiment/tracking_run.hpp"
#include "sim/physics/sim_backend.hpp"
#include "sim/session/run_session.hpp"

namespace tracklab {
namespace {

const std::string kBurger = std::string(TRACKLAB_SOURCE_DIR) + "/robots/burger/profile.yaml";

class BurgerClosedLoop : public ::testing::TestWithParam<const char*> {};

TEST_P(BurgerClosedLoop, TracksASquareWithinItsLag) {
  const Scenario s =
      load_scenario({}, {"robot.profile=" + kBurger, std::string("controller.name=") + GetParam(),
                         "trajectory.name=square", "trajectory.size=1", "trajectory.speed=0.1"});
  ASSERT_EQ(s.robot.urdf.filename(), "burger.urdf");  // the profile brought its own body
  // As `tracklab run` prepares it: the controllers' model parameters from the burger's profile.
  session::PreparedRun p = session::prepare_run(s, std::nullopt, {});
  TrackingRun run(*p.backend, *p.controller, *p.reference, p.config);
  double ise_x = 0, ise_y = 0, t_last = 0;
  int n = 0;
  while (!run.done()) {
    auto row = run.step();
    ASSERT_TRUE(row) << run.error();
    ise_x += std::pow(row->x_ref - row->x_true, 2) * s.T;
    ise_y += std::pow(row->y_ref - row->y_true, 2) * s.T;
    t_last = row->t;
    ++n;
    run.advance();
  }
  ASSERT_GT(n, 350);  // one lap: 4 m at 0.1 m/s, 40 s of 0.1 s periods
  ise_x /= t_last;
  ise_y /= t_last;
  RecordProperty("ise_x_m2", std::to_string(ise_x));
  RecordProperty("ise_y_m2", std::to_string(ise_y));
  // At 0.1 m/s the robot trails its reference by about v (tau + t0 + T) = 0.1 x (0.135 + 0.087 +
  // 0.1) = 0.03 m, and each corner adds a transient of that order: an RMS error per axis under
  // 5 cm (ISE 0.0025 m^2) is tracking; losing the square (1 m) would be 0.1 m^2 and more.
  EXPECT_LT(ise_x, 0.0025) << GetParam();
  EXPECT_LT(ise_y, 0.0025) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Builtins, BurgerClosedLoop,
                         ::testing::Values("lacr", "lacr-kinematic", "pi"), [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(BurgerIdentify, ModelsFollowFromItsProfile) {
  const RobotProfile p = load_profile(kBurger);
  SimBackend sim(p);
  IdentifyOptions o;
  o.v_step = 0.1;
  o.w_step = 1.0;
  o.period = p.firmware.report_period;
  const IdentifyResult r = identify(sim, o);
  // The wheel loops are PI: no steady-state error, k = 1 within the encoder's 0.005 m/s per tick.
  EXPECT_NEAR(r.linear.model.k, 1, 0.05);
  EXPECT_NEAR(r.angular.model.k, 1, 0.05);
  // The step is a ramp of T = step / accel (0.1 / 0.5 = 0.2 s; 1.0 / 3.0 = 0.33 s), which the
  // two-point reading sees as tau = 0.52 T (0.104 s; 0.173 s) plus the wheel loop's lag (under
  // 0.1 s), and as dead time the latency 0.02 s + half the 0.1 s report window + 0.11 T
  // (0.092 s; 0.107 s), within a report period's reading error of 0.05 s.
  EXPECT_GT(r.linear.model.tau, 0.52 * 0.2 - 0.015);
  EXPECT_LT(r.linear.model.tau, 0.52 * 0.2 + 0.1);
  EXPECT_GT(r.angular.model.tau, 0.52 / 3 - 0.025);
  EXPECT_LT(r.angular.model.tau, 0.52 / 3 + 0.1);
  EXPECT_NEAR(r.linear.model.t0, 0.02 + 0.05 + 0.11 * 0.2, 0.05);
  EXPECT_NEAR(r.angular.model.t0, 0.02 + 0.05 + 0.11 / 3, 0.05);
}

}  // namespace
}  // namespace tracklab
