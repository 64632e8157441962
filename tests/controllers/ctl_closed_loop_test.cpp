// Each built-in with its defaults, closed around the model it is designed on (unicycle + FOPDT
// speed channels with the paper's dead times, tests/controllers/closed_loop.hpp), following the
// paper's trajectories: a 4 m square and a 4 m-radius circle at 0.3 m/s. Prints the ISEs (eq. 43).
#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>

#include "tests/controllers/closed_loop.hpp"

namespace tracklab {
namespace {

const RobotLimits kLimits{1.2, 300 * std::numbers::pi / 180};  // pioneer3dx.md: 1.2 m/s, 300 deg/s

struct Case {
  const char* controller;
  bool circle;
};

class ClosedLoop : public ::testing::TestWithParam<Case> {};

TEST_P(ClosedLoop, TracksThePapersTrajectories) {
  const Case c = GetParam();
  Controller ctl = Controller::load(c.controller);
  ctl.configure({}, 0.1, kLimits);
  test::ClosedLoop model;
  // One lap: 16 m or 8 pi m at 0.3 m/s, plus a few seconds for the robot to arrive.
  const double duration = c.circle ? 90 : 60;
  const auto r = model.run(ctl, c.circle ? test::circle() : test::square(), duration);
  const double ex = r.ise(test::e_x), ey = r.ise(test::e_y), ev = r.ise(test::e_v),
               ew = r.ise(test::e_w);
  std::printf("%-15s %-6s ISE e_x %.5f m^2  e_y %.5f m^2  e_v %.5f m^2/s^2  e_w %.5f rad^2/s^2\n",
              c.controller, c.circle ? "circle" : "square", ex, ey, ev, ew);
  std::printf("%-15s %-6s max position error after 10 s %.3f m, after 30 s %.3f m\n", c.controller,
              c.circle ? "circle" : "square", r.max_position_error(10), r.max_position_error(30));
  // RMS position error per axis under 0.22 m (ISE 0.05 m^2): well inside the robot's 0.19 m
  // half-width on average over the lap, which an unstable or drifting loop cannot meet.
  EXPECT_LT(ex, 0.05);
  EXPECT_LT(ey, 0.05);
  // The lap is completed: the robot ends within 0.1 m of the reference's end point, 4 % of the
  // 4 m side.
  const auto& end = r.samples.back();
  EXPECT_LT(std::hypot(end.x_ref - end.x, end.y_ref - end.y), 0.1);
  if (c.circle) {
    // After the start-up transient (10 s = 0.75 rad of arc) the error is the steady following
    // error of a proportional position loop around lagging speed channels, of the order of
    // v (t0_v + tau_v) = 0.3 * 0.72 = 0.22 m; 0.25 m bounds that while any divergence or limit
    // cycle (errors of metres) fails.
    EXPECT_LT(r.max_position_error(10), 0.25);
  }
}

TEST_P(ClosedLoop, ConvergesFromAnOffsetStart) {
  const Case c = GetParam();
  Controller ctl = Controller::load(c.controller);
  ctl.configure({}, 0.1, kLimits);
  test::ClosedLoop model;
  model.y0 = -0.5;                      // 0.5 m off the start point
  model.theta0 = std::numbers::pi / 6;  // and 30 degrees off the heading
  // The square's first corner comes at 13.3 s: judge it at 12 s, on the straight first side.
  const auto r = model.run(ctl, c.circle ? test::circle() : test::square(), c.circle ? 20 : 12);
  // By then the initial 0.5 m error has shrunk to the steady following error (< 0.25 m, above).
  EXPECT_LT(std::hypot(r.samples.back().x_ref - r.samples.back().x,
                       r.samples.back().y_ref - r.samples.back().y),
            0.25);
}

INSTANTIATE_TEST_SUITE_P(Builtins, ClosedLoop,
                         ::testing::Values(Case{"lacr-kinematic", false},
                                           Case{"lacr-kinematic", true}, Case{"lacr", false},
                                           Case{"lacr", true}, Case{"pi", false}, Case{"pi", true}),
                         [](const auto& info) {
                           std::string n = info.param.controller;
                           for (char& ch : n)
                             if (ch == '-') ch = '_';
                           return n + (info.param.circle ? "_circle" : "_square");
                         });

}  // namespace
}  // namespace tracklab
