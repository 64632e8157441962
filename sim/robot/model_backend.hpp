// The paper's own plant (Guevara et al. 2019, section 4.1): a unicycle whose v and w each follow a
// first-order-plus-dead-time response to the commanded v and w, G(s) = k e^(-t0 s) / (tau s + 1),
// with the profile's (or `tracklab identify`'s) models. No physics engine: it lives in robot/
// beside the firmware and the FOPDT it is made of, and links only core.
//
// Exactness. Each command takes effect exactly t0 after it was written (an event queue, not a
// delay line of whole steps, so any dead time is exact). Between events the input is constant and
// the FOPDT is integrated in closed form (the exponential, and its integral for the distance and
// the heading turned). The heading is exact; the position advances along the arc of the step's
// mean v and w, exact whenever v and w are constant over the step (a circle, a straight) and
// within O(step^2 |dv/dt| |w|) otherwise.
//
// Switches, all off by default (the paper's ideal model), add what the real robot has:
//   accel_limits   the firmware's acceleration limits on the speeds (trans/rot accel and decel)
//   report         the motor report every firmware.report_period: pose sampled then, speeds the
//                  mean wheel speeds over the last report window, as encoder differences are
//   quantise       the SIP's resolution: 1 mm, 2 pi/4096 rad, 1 mm/s wheel speeds, 0.1 deg/s w
//   odometry_noise each wheel's travel error, normal with a standard deviation of
//                  odometry_noise * sqrt(distance) (variance grows with distance), seeded
#pragma once

#include <cstdint>
#include <deque>
#include <string>

#include "sim/core/backend.hpp"
#include "sim/robot/profile.hpp"

namespace tracklab {

// The model plant's switches (scenario keys model.*).
struct ModelOptions {
  bool accel_limits = false;  // speeds change no faster than the firmware's accel/decel
  bool report = false;        // the 100 ms motor report: sampled pose, window-mean speeds
  bool quantise = false;      // the SIP's 1 mm, 2 pi/4096 rad, 1 mm/s and 0.1 deg/s steps
  double odometry_noise = 0;  // sqrt(m): wheel-travel error per sqrt(m) travelled, 1 sigma
  std::uint64_t seed = 1;     // the odometry noise's seed
  double step = 0.01;         // s, the backend's step
};

bool operator==(const ModelOptions& a, const ModelOptions& b);

// One FOPDT speed channel with an exact dead time and an optional rate limit.
class FopdtChannel {
 public:
  // Throws std::invalid_argument unless tau > 0, t0 >= 0, k finite and the limits >= 0
  // (0: no limit).
  FopdtChannel(const RobotProfile::Fopdt& model, double accel = 0, double decel = 0);
  // The input u, written at time t, reaches the model at t + t0.
  void command(double t, double u);
  // Lets time pass from t to t + h; returns the output's integral over that interval.
  double advance(double t, double h);
  double output() const { return y_; }
  void halt();  // output and input to zero at once (motors off)

 private:
  double piece(double u, double h);  // advance by h at input u; returns the integral
  RobotProfile::Fopdt m_;
  double accel_ = 0, decel_ = 0;
  double y_ = 0, u_ = 0;
  std::deque<std::pair<double, double>> queue_;  // (time it takes effect, input)
};

class ModelBackend : public Backend, public GroundTruth {
 public:
  // profile.linear / profile.angular are the plant; firmware gives the wheel separation, the
  // speed limits, the accelerations, the report period and the battery voltage. The robot starts
  // at rest at `start` (truth), its odometry at the origin. Throws std::invalid_argument on a bad
  // model, step or report period (not a whole number of steps).
  ModelBackend(const RobotProfile& profile, const ModelOptions& options, const Pose2& start = {});

  // Backend
  std::string name() const override { return "model:fopdt"; }
  RobotLimits limits() const override;
  double step_period() const override { return options_.step; }
  std::string step_name() const override { return "model steps"; }
  RobotReport read() override;
  void write(const Twist2& command) override;  // clamped to limits(); NaN throws
  void advance(double period) override;        // round(period / step) steps; period > 0
  void stop() noexcept override;
  const GroundTruth* ground_truth() const override { return this; }

  // GroundTruth
  Pose2 pose() const override { return truth_; }
  Twist2 twist() const override { return {v_.output(), w_.output()}; }

  double time() const { return static_cast<double>(steps_) * options_.step; }  // s

 private:
  void step_once();
  RobotReport make_report(double window) const;
  double gaussian();

  FirmwareParams fw_;
  ModelOptions options_;
  FopdtChannel v_, w_;
  std::int64_t steps_ = 0, report_steps_ = 1;
  Pose2 truth_, odom_;
  double travel_left_ = 0, travel_right_ = 0;  // odometry's wheel travel since the last report
  RobotReport last_report_;
  bool stopped_ = false;
  std::uint64_t rng_ = 0;
};

}  // namespace tracklab
