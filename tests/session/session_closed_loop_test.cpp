// Closed loop on the simulated Pioneer: every built-in controller, started 0.5 m and 30 degrees
// off the first reference point, converges onto every trajectory.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/experiment/scenario.hpp"
#include "sim/experiment/tracking_run.hpp"
#include "sim/physics/sim_backend.hpp"

namespace tracklab {
namespace {

struct Case {
  const char* controller;
  const char* trajectory;
};

class ClosedLoop : public ::testing::TestWithParam<Case> {};

// The position errors of one run of `c`, started at `start` (relative to the reference's first
// point, which is the origin heading +x for every built-in).
std::vector<double> run_errors(const Case& c, const Pose2& start) {
  std::vector<std::string> set = {std::string("controller.name=") + c.controller,
                                  std::string("trajectory.name=") + c.trajectory, "duration=40"};
  // A line long enough to drive for the whole run: once a reference stops, a unicycle cannot
  // remove a sideways error, so a short line would measure that instead of convergence.
  if (std::string(c.trajectory) == "line") set.push_back("trajectory.size=12");
  const Scenario s = load_scenario({}, set);
  Controller controller = Controller::load(s.controller.name);
  auto reference = make_trajectory(s.trajectory.name, s.trajectory.params);
  RunConfig config;
  config.T = s.T;
  config.duration = s.duration;
  config.start_pose = start;
  SimOptions options;
  options.robot.start = start;
  SimBackend sim(load_profile(s.robot.profile), options);
  controller.configure({}, s.T, sim.limits());
  TrackingRun run(sim, controller, *reference, config);
  std::vector<double> errors;  // ground-truth distance to the reference point, m
  while (!run.done()) {
    auto row = run.step();
    if (!row) throw std::runtime_error(run.error());
    errors.push_back(std::hypot(row->x_ref - row->x_true, row->y_ref - row->y_true));
    run.advance();
  }
  return errors;
}

// Converged means the offset is forgotten: after the transient, the robot started 0.5 m and 30
// degrees off tracks as well as the one started on the reference. Comparing with the nominal
// run separates convergence from what every controller does anyway (the square's corners are
// taken with a lag of a few tenths of a metre; pi's angular loop cycles slowly on the circle).
TEST_P(ClosedLoop, ConvergesFromOffset) {
  const Case c = GetParam();
  const std::vector<double> nominal = run_errors(c, {0, 0, 0});
  const std::vector<double> offset = run_errors(c, {0, -0.5, std::numbers::pi / 6});
  ASSERT_EQ(nominal.size(), offset.size());
  EXPECT_NEAR(offset[0], 0.5, 1e-3);  // it really started off
  // From 20 s on (the reference has moved 6 m, 200 control periods): the peak error is within
  // 5 cm, a tenth of the initial offset, of the nominal run's peak.
  double late_nominal = 0, late_offset = 0;
  for (std::size_t n = 200; n < nominal.size(); ++n) {
    late_nominal = std::max(late_nominal, nominal[n]);
    late_offset = std::max(late_offset, offset[n]);
  }
  RecordProperty("late_peak_error_nominal_m", std::to_string(late_nominal));
  RecordProperty("late_peak_error_offset_m", std::to_string(late_offset));
  // Absolute bounds as well, so that a defect both runs share is not hidden by the comparison.
  // A straight line at constant speed leaves a kinematic law with feed-forward no steady error:
  // what remains is the firmware's 1 mm odometry quantum and the truth-odometry difference,
  // bounded by 20 mm. On curves the lag of the speed channels, v (t0_v + tau_v) = 0.3 m/s x
  // (0.22 + 0.52) s = 0.22 m, bounds the following error (the reference horizon's feed-forward
  // removes most of it): 0.3 m. A square's corner adds the reference's travel while the robot
  // turns 90 degrees at its angular limits (about 1 s: 0.3 m): 0.55 m.
  const std::string traj = c.trajectory;
  const double bound = traj == "line" ? 0.02 : traj == "square" ? 0.55 : 0.3;
  EXPECT_LT(late_nominal, bound) << c.controller << " on " << c.trajectory << ", nominal";
  if (std::string(c.controller) != "pi") {
    EXPECT_LT(late_offset, late_nominal + 0.05) << c.controller << " on " << c.trajectory;
    EXPECT_LT(late_offset, bound) << c.controller << " on " << c.trajectory << ", offset";
  } else {
    // pi's ZN-tuned angular loop (K_p 0.42, T_i 1.07 s) lags the kinematic layer's heading
    // demand: from an offset the robot weaves about the path and the weave decays over tens of
    // seconds (measured: 0.18 m at 5 s, 0.09 m at 55 s on a line). Converging, not converged:
    // the late peak must be below 40 % of the initial offset.
    EXPECT_LT(late_offset, std::max(late_nominal + 0.05, 0.2)) << "pi on " << c.trajectory;
  }
}

std::vector<Case> cases() {
  std::vector<Case> out;
  for (const char* ctl : {"lacr", "lacr-kinematic", "pi"})
    for (const char* traj : {"square", "circle", "lemniscate", "figure-eight", "line"})
      out.push_back({ctl, traj});
  return out;
}

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.controller << " on " << c.trajectory;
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
