// The calibration target: the reaction-curve identification run on the simulated
// default Pioneer reproduces the paper's models G_v = e^(-0.22 s)/(0.5 s + 1) and
// G_w = e^(-0.32 s)/(0.15 s + 1), k within 5 %, tau and t0 within 15 % (the tolerances).
#include <gtest/gtest.h>

#include <string>

#include "sim/experiment/identify.hpp"
#include "sim/physics/sim_backend.hpp"
#include "tests/physics/physics_util.hpp"

namespace tracklab {
namespace {

void expect_model(const FopdtModel& got, const FopdtModel& paper, const std::string& channel) {
  EXPECT_NEAR(got.k, paper.k, 0.05 * paper.k) << channel << " k";
  EXPECT_NEAR(got.tau, paper.tau, 0.15 * paper.tau) << channel << " tau";
  EXPECT_NEAR(got.t0, paper.t0, 0.15 * paper.t0) << channel << " t0";
}

TEST(SimPhysicsIdentify, DefaultPioneerReproducesThePapersModels) {
  SimBackend sim(test::pioneer_profile());
  // The paper's reaction-curve method: the two-point 28.3 % / 63.2 % estimate. (The least-squares
  // refinement fits the firmware's acceleration ramp, which is no exponential, with a shorter tau
  // and a longer t0, so it is not what the paper's numbers describe.)
  IdentifyOptions opt;
  opt.method = FitMethod::two_point;
  const IdentifyResult r = identify(sim, opt);
  for (const auto* rec : {&r.linear, &r.angular}) {
    RecordProperty(rec->channel + "_k", std::to_string(rec->model.k));
    RecordProperty(rec->channel + "_tau", std::to_string(rec->model.tau));
    RecordProperty(rec->channel + "_t0", std::to_string(rec->model.t0));
  }
  expect_model(r.linear.model, {1.0, 0.5, 0.22}, "linear");
  expect_model(r.angular.model, {1.0, 0.15, 0.32}, "angular");
  // Identification leaves the robot at rest (it settles at zero command). The PID sees speed in
  // encoder steps of 8 um per 5 ms = 1.6 mm/s per wheel, 0.01 rad/s of body rate: that is "rest".
  EXPECT_NEAR(sim.twist().v, 0, 2e-3);
  EXPECT_NEAR(sim.twist().w, 0, 1e-2);
}

}  // namespace
}  // namespace tracklab
