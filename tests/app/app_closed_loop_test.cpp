// Closed loop on the simulated Pioneer: every built-in controller, started 0.5 m and 30 degrees
// off the first reference point, converges onto every trajectory.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/scenario.hpp"
#include "sim/sim_backend.hpp"
#include "sim/tracking_run.hpp"

namespace tracklab {
namespace {

struct Case {
  const char* controller;
  const char* trajectory;
};

class ClosedLoop : public ::testing::TestWithParam<Case> {};

TEST_P(ClosedLoop, ConvergesFromOffset) {
  const Case c = GetParam();
  const Scenario s = load_scenario(
      {}, {std::string("controller.name=") + c.controller,
           std::string("trajectory.name=") + c.trajectory, "duration=40",
           // 0.5 m to the side and 30 degrees off the reference's heading.
           "initial_offset.y=-0.5", "initial_offset.theta=" + std::to_string(std::numbers::pi / 6)});
  Controller controller = Controller::load(s.controller.name);
  auto reference = make_trajectory(s.trajectory.name, s.trajectory.params);
  RunConfig config;
  config.T = s.T;
  config.duration = s.duration;
  config.start_pose = {0, -0.5, std::numbers::pi / 6};  // the reference starts at 0 heading +x
  SimOptions options;
  options.robot.start = config.start_pose;
  SimBackend sim(load_profile(s.robot.profile), options);
  controller.configure({}, s.T, sim.limits());
  TrackingRun run(sim, controller, *reference, config);

  double first = NAN, late_max = 0, late_sq = 0;
  int late_n = 0;
  while (!run.done()) {
    auto row = run.step();
    ASSERT_TRUE(row) << run.error();
    const double e = std::hypot(row->x_ref - row->x_true, row->y_ref - row->y_true);
    if (std::isnan(first)) first = e;
    // After 20 s the robot has had time to close the offset (at 0.3 m/s the reference moves
    // 6 m); from then on it stays near the reference, corners included.
    if (row->t >= 20) late_max = std::max(late_max, e), late_sq += e * e, ++late_n;
    run.advance();
  }
  EXPECT_EQ(run.status(), RunStatus::complete);
  EXPECT_NEAR(first, 0.5, 1e-3);  // the start really was offset
  const double late_rms = std::sqrt(late_sq / late_n);
  RecordProperty("late_max_error_m", std::to_string(late_max));
  RecordProperty("late_rms_error_m", std::to_string(late_rms));
  // Converged: the RMS error is well inside the 0.5 m start offset. The square's corners are
  // taken with a lag (the reference turns 90 degrees at once while the firmware limits the
  // rotational acceleration to 100 deg/s^2), so its peak error is bounded by the offset itself;
  // the smooth curves stay close everywhere.
  EXPECT_LT(late_rms, 0.2) << c.controller << " on " << c.trajectory;
  const double peak = std::string(c.trajectory) == "square" ? 0.6 : 0.25;
  EXPECT_LT(late_max, peak) << c.controller << " on " << c.trajectory;
}

std::vector<Case> cases() {
  std::vector<Case> out;
  for (const char* ctl : {"lacr", "lacr-kinematic", "pi"})
    for (const char* traj : {"square", "circle", "lemniscate", "figure-eight", "line"})
      out.push_back({ctl, traj});
  return out;
}

INSTANTIATE_TEST_SUITE_P(AllControllers, ClosedLoop, ::testing::ValuesIn(cases()),
                         [](const auto& info) {
                           std::string n =
                               std::string(info.param.controller) + "_" + info.param.trajectory;
                           for (char& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

}  // namespace
}  // namespace tracklab
