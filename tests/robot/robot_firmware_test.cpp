// The firmware model against an ideal first-order wheel plant integrated here (a plant for
// testing the controller, not a stand-in for the physics): w' = (K duty - w) / tau_m per wheel.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "sim/robot/firmware.hpp"
#include "sim/robot/profile.hpp"
#include "tests/support/wheel_plant.hpp"

using namespace tracklab;

namespace {

constexpr double kPi = std::numbers::pi;

// The shipped profile's firmware; tests change what they are about.
FirmwareParams base_params() {
  FirmwareParams p =
      load_profile(std::string(TRACKLAB_SOURCE_DIR) + "/robots/pioneer3dx/profile.yaml").firmware;
  p.trans_latency = 0;
  p.rot_latency = 0;
  return p;
}

using test::WheelPlant;

// Firmware + two wheels, advanced one servo period at a time on an integer count.
struct Rig {
  explicit Rig(const FirmwareParams& p) : fw(p), params(p) {}
  Firmware fw;
  FirmwareParams params;
  WheelPlant left, right;
  WheelDuty duty;
  std::int64_t k = 0;  // servo periods elapsed
  bool pulse = true;   // the host sends a keep-alive every 0.5 s, as ARIA does when idle

  double t() const { return static_cast<double>(k) * fw.servo_period(); }
  std::int64_t ticks(const WheelPlant& w) const { return w.ticks(params.encoder_ticks_per_rev); }
  void step() {
    double h = fw.servo_period();
    left.step(duty.left, h);
    right.step(duty.right, h);
    ++k;
    if (pulse && k % 100 == 0) fw.keepalive(t());
    duty = fw.servo(t(), {ticks(left), ticks(right)});
  }
  // Runs until time `until` (s), calling `each` after every servo period.
  void run_until(double until, const std::function<void()>& each = {}) {
    std::int64_t n = std::llround(until / fw.servo_period());
    while (k < n) {
      step();
      if (each) each();
    }
  }
  double v_true() const {  // body speed from the true wheel rates (plant radius = belief)
    return 0.5 * (left.omega * params.wheel_radius_left + right.omega * params.wheel_radius_right);
  }
  double w_true() const {
    return (right.omega * params.wheel_radius_right - left.omega * params.wheel_radius_left) /
           params.wheel_separation;
  }
};

}  // namespace

TEST(Firmware, AccelerationAndDecelerationFollowTheProfileLimits) {
  FirmwareParams p = base_params();
  p.trans_accel = 0.3;  // 0 -> 0.3 m/s in 1.0 s
  p.trans_decel = 0.6;  // 0.3 -> 0 m/s in 0.5 s: decel, not accel, is used toward zero
  Rig rig(p);
  rig.fw.command(0, {0.3, 0});
  double v_04 = 0, v_08 = 0;
  rig.run_until(0.4);
  v_04 = rig.v_true();
  rig.run_until(0.8);
  v_08 = rig.v_true();
  // Mid-ramp the wheel loop tracks the ramp with a constant lag (type-1 loop: lag = a / (K_rim ki)
  // ~ 20 ms), so the slope equals the profile's acceleration; 3 % covers tick noise on the slope.
  EXPECT_NEAR((v_08 - v_04) / 0.4, 0.3, 0.3 * 0.03);
  // Ramp ends at 1.0 s; the lag ~20 ms and the loop's settling put 99 % of 0.3 before 1.15 s.
  rig.run_until(0.95);
  EXPECT_LT(rig.v_true(), 0.3 * 0.99);
  rig.run_until(1.15);
  EXPECT_GT(rig.v_true(), 0.3 * 0.99);
  rig.run_until(3.0);
  rig.fw.command(3.0, {0, 0});
  rig.run_until(3.2);
  double v_32 = rig.v_true();
  rig.run_until(3.4);
  EXPECT_NEAR((rig.v_true() - v_32) / 0.2, -0.6, 0.6 * 0.03);
  rig.run_until(3.65);
  EXPECT_NEAR(rig.v_true(), 0.0, 0.006);  // 0.5 s ramp + 20 ms lag: within one lag of zero
}

TEST(Firmware, RotationalProfileUsesRadiansPerSecondSquared) {
  FirmwareParams p = base_params();  // rot_accel = 100 deg/s^2
  Rig rig(p);
  rig.fw.command(0, {0, 0.5});
  rig.run_until(0.1);
  double w1 = rig.w_true();
  rig.run_until(0.2);
  // Slope 100 deg/s^2 = 1.745 rad/s^2 while ramping to 0.5 rad/s (ends at 0.286 s); 5 % for ticks.
  EXPECT_NEAR((rig.w_true() - w1) / 0.1, 100 * kPi / 180, 100 * kPi / 180 * 0.05);
  rig.run_until(1.0);
  EXPECT_NEAR(rig.w_true(), 0.5, 0.5 * 0.01);
  EXPECT_NEAR(rig.v_true(), 0.0, 1e-3);
}

TEST(Firmware, LatencyDelaysEachChannelByItsTime) {
  FirmwareParams p = base_params();
  Rig prompt(p);
  p.trans_latency = 0.2;  // 40 servo periods
  p.rot_latency = 0.3;    // 60 servo periods
  Rig late(p);
  std::vector<double> v_prompt, v_late;
  prompt.fw.command(0.5, {0.3, 0});
  late.fw.command(0.5, {0.3, 0});
  prompt.run_until(2.5, [&] { v_prompt.push_back(prompt.v_true()); });
  late.run_until(2.5, [&] { v_late.push_back(late.v_true()); });
  // The delayed run is the prompt run shifted by exactly 40 periods; all else is deterministic.
  for (std::size_t i = 40; i < v_late.size(); ++i) EXPECT_EQ(v_late[i], v_prompt[i - 40]) << i;
  EXPECT_EQ(late.v_true() > 0.29, true);
  for (std::size_t i = 0; i < 139; ++i) EXPECT_EQ(v_late[i], 0.0) << i;  // until 0.5 + 0.2 s

  // Rotational channel on its own latency.
  Rig prompt_w(base_params()), late_w(p);
  std::vector<double> w_prompt, w_late;
  prompt_w.fw.command(0.5, {0, 0.5});
  late_w.fw.command(0.5, {0, 0.5});
  prompt_w.run_until(2.0, [&] { w_prompt.push_back(prompt_w.w_true()); });
  late_w.run_until(2.0, [&] { w_late.push_back(late_w.w_true()); });
  for (std::size_t i = 60; i < w_late.size(); ++i) EXPECT_EQ(w_late[i], w_prompt[i - 60]) << i;
}

TEST(Firmware, PidSettlesDifferentWheelsOnTheSetPoint) {
  FirmwareParams p = base_params();
  Rig rig(p);
  rig.left.K = 11.0;  // unequal motors: only the closed loop makes them agree
  rig.right.K = 15.0;
  rig.right.tau = 0.09;
  rig.fw.command(0, {0.5, 0});
  rig.run_until(4.0);
  // A tick is 8 um; at 5 ms the measured speed moves in 1.6 mm/s steps and the PI dithers
  // between neighbouring counts, so the true speed sits within ~2 steps (0.64 %); allow 1 %.
  EXPECT_NEAR(rig.left.omega * p.wheel_radius_left, 0.5, 0.005);
  EXPECT_NEAR(rig.right.omega * p.wheel_radius_right, 0.5, 0.005);
  // The report averages over 100 ms (160 ticks a window: +-1 tick is 0.08 mm/s) and rounds to
  // 1 mm/s, so it reads 0.500 +- 0.001.
  RobotReport r = rig.fw.report(rig.t());
  EXPECT_NEAR(r.v_left, 0.5, 0.0015);
  EXPECT_NEAR(r.v_right, 0.5, 0.0015);
  EXPECT_NEAR(r.twist.v, 0.5, 0.0015);
  EXPECT_NEAR(r.twist.w, 0.0, 0.003 / p.wheel_separation);
}

TEST(Firmware, WatchdogStopsAfterTimeoutAndNextCommandResumes) {
  FirmwareParams p = base_params();
  ASSERT_DOUBLE_EQ(p.watchdog_timeout, 2.0);
  Rig rig(p);
  rig.pulse = false;
  rig.fw.command(0, {0.3, 0});
  rig.run_until(1.99);
  EXPECT_NEAR(rig.v_true(), 0.3, 0.003);  // still moving just before the timeout
  // At 2.0 s the set-point goes to zero through the 0.3 m/s^2 deceleration: 0.15 m/s at 2.5 s
  // (less the ~20 ms tracking lag, so a little above), zero after 3.0 s.
  rig.run_until(2.5);
  EXPECT_NEAR(rig.v_true(), 0.15, 0.015);
  rig.run_until(3.3);
  EXPECT_NEAR(rig.v_true(), 0.0, 0.002);
  rig.run_until(5.0);
  EXPECT_NEAR(rig.v_true(), 0.0, 0.002);
  rig.fw.command(5.0, {0.3, 0});  // resumes on the next command
  rig.run_until(6.5);
  EXPECT_NEAR(rig.v_true(), 0.3, 0.003);
}

TEST(Firmware, KeepAliveHoldsOffTheWatchdog) {
  Rig rig(base_params());
  rig.pulse = false;
  rig.fw.command(0, {0.3, 0});
  for (int i = 1; i <= 10; ++i) {
    rig.run_until(0.5 * i);
    rig.fw.keepalive(rig.t());
  }
  EXPECT_NEAR(rig.v_true(), 0.3, 0.003);
}

TEST(Firmware, OdometryIntegratesAQuarterCircleFromTicks) {
  FirmwareParams p = base_params();
  Firmware fw(p);
  // A quarter circle of radius R = 1 m, counter-clockwise from the origin facing +x, ends at
  // (1, 1, pi/2). The wheels travel (R -+ b/2) pi/2; ticks sampled over 1000 servo periods.
  const double R = 1.0, b = p.wheel_separation;
  const double ticks_per_m = p.encoder_ticks_per_rev / (2 * kPi * p.wheel_radius_left);
  const double s_l = (R - b / 2) * kPi / 2, s_r = (R + b / 2) * kPi / 2;
  const int n = 1000;
  for (int i = 1; i <= n; ++i) {
    double f = static_cast<double>(i) / n;
    fw.servo(i * fw.servo_period(),
             {std::llround(f * s_l * ticks_per_m), std::llround(f * s_r * ticks_per_m)});
  }
  RobotReport r = fw.report(n * fw.servo_period());
  // Reported to 1 mm and 2 pi/4096 rad: the exact pose is within half a step of the report,
  // plus tick rounding (8 um a tick, ~3e-5 rad of heading), far below the steps.
  EXPECT_NEAR(r.odom.x, 1.0, 0.0005 + 1e-4);
  EXPECT_NEAR(r.odom.y, 1.0, 0.0005 + 1e-4);
  EXPECT_NEAR(r.odom.theta, kPi / 2, kPi / 4096 + 1e-4);
}

TEST(Firmware, BelievedRadiusErrorBendsTheOdometry) {
  FirmwareParams p = base_params();
  p.wheel_radius_right = 1.01 * p.wheel_radius_left;  // the firmware thinks the right is 1 % big
  Firmware fw(p);
  // Equal ticks on both wheels: the robot drives 1 m straight (left's believed distance), but the
  // firmware sees the right travel 1.01 m, so it believes it turned (1.01 - 1) / b rad.
  const double ticks_per_m = p.encoder_ticks_per_rev / (2 * kPi * p.wheel_radius_left);
  const std::int64_t ticks = std::llround(1.0 * ticks_per_m);
  for (int i = 1; i <= 200; ++i) {
    std::int64_t c = ticks * i / 200;
    fw.servo(i * fw.servo_period(), {c, c});
  }
  RobotReport r = fw.report(1.0);
  EXPECT_NEAR(r.odom.theta, 0.01 / p.wheel_separation, kPi / 4096);
  // Arc of length 1.005 m through 0.0303 rad: chord ~1.005 m, y = chord sin(theta/2) ~ 15 mm.
  double th = 0.01 / p.wheel_separation;
  EXPECT_NEAR(r.odom.y, 1.005 * std::sin(th / 2), 0.001);
}

TEST(Firmware, ReportQuantisesLikeTheSip) {
  EXPECT_NEAR(sip::quantise(1.2345, sip::position_step), 1.2345, 0.0005 + 1e-12);
  double q = sip::quantise(1.2345, sip::position_step);
  EXPECT_TRUE(std::abs(q - 1.234) < 1e-12 || std::abs(q - 1.235) < 1e-12) << q;
  EXPECT_NEAR(sip::quantise_angle(kPi), kPi, 1e-12);  // +-2048 units are the same heading
  EXPECT_NEAR(sip::quantise_angle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(sip::quantise_angle(0.0008), 2 * kPi / 4096, 1e-15);  // 0.52 units -> 1

  FirmwareParams p = base_params();
  Firmware fw(p);
  const double ticks_per_m = p.encoder_ticks_per_rev / (2 * kPi * p.wheel_radius_left);
  // Straight to x = 1.2345 m in 100 ms (one report window): 12.345 m/s at the rims.
  const std::int64_t c = std::llround(1.2345 * ticks_per_m);
  const int per_report = static_cast<int>(std::llround(p.report_period * p.servo_rate));
  for (int i = 1; i <= per_report; ++i) {
    std::int64_t ci = c * i / per_report;
    fw.servo(i * fw.servo_period(), {ci, ci});
    if (i < per_report) {
      EXPECT_EQ(fw.report(0).t, 0.0);  // no report before the window ends
    }
  }
  RobotReport r = fw.report(0.1);
  EXPECT_NEAR(r.t, 0.1, 1e-12);
  EXPECT_TRUE(std::abs(r.odom.x - 1.234) < 1e-12 || std::abs(r.odom.x - 1.235) < 1e-12) << r.odom.x;
  EXPECT_EQ(r.odom.y, 0.0);
  EXPECT_EQ(r.odom.theta, 0.0);
  // Speeds over the window in whole mm/s: 12.345 m/s -> 12.345 (or a tick off, 12.344/12.346).
  EXPECT_NEAR(r.v_left, 12.345, 0.0015);
  EXPECT_NEAR(r.v_left * 1000, std::round(r.v_left * 1000), 1e-9);
  EXPECT_NEAR(r.battery, 12.0, 1e-12);
  fw.set_battery(12.34);
  for (int i = per_report + 1; i <= 2 * per_report; ++i) fw.servo(i * fw.servo_period(), {c, c});
  r = fw.report(0.2);
  EXPECT_NEAR(r.battery, 12.3, 1e-12);  // 0.1 V steps
  EXPECT_EQ(r.v_left, 0.0);             // no ticks in the second window
}

// The SIP carries w as ROTVEL in 0.1 deg/s, and a client reads that: the report gives w on that
// grid, so a direct run sees the w a served one does. The right wheel 13 ticks (0.104 mm at
// 125040 ticks/m) in one report window, the left still: 1 mm/s against 0, (R - L) / b =
// 0.001 / 0.33 = 0.00303 rad/s = 0.174 deg/s, which ROTVEL carries as 0.2 deg/s.
TEST(Firmware, ReportGivesWToRotvelsTenthOfADegree) {
  FirmwareParams p = base_params();
  ASSERT_DOUBLE_EQ(p.wheel_separation, 0.33);
  Firmware fw(p);
  const int per_report = static_cast<int>(std::llround(p.report_period * p.servo_rate));
  for (int i = 1; i <= per_report; ++i)
    fw.servo(i * fw.servo_period(), {0, i == per_report ? 13 : 0});
  const RobotReport r = fw.report(p.report_period);
  EXPECT_EQ(r.v_left, 0);
  EXPECT_NEAR(r.v_right, 0.001, 1e-15);
  EXPECT_NEAR(r.twist.w, 0.2 * kPi / 180, 1e-15);
  EXPECT_NEAR(sip::quantise(-0.0013, sip::rot_speed_step), -0.1 * kPi / 180, 1e-15);
}

TEST(Firmware, StallFlagWhenTheWheelIsHeld) {
  FirmwareParams p = base_params();
  Rig rig(p);
  rig.right.held = true;
  rig.fw.command(0, {0.3, 0});
  // Held, the right duty is kp e + ki int e with e = 0.3 t: 1.2 t + 6 t^2 reaches stall_duty 0.95
  // at 0.31 s; the flag follows stall_time = 0.5 s later, at ~0.81 s.
  rig.run_until(0.7);
  EXPECT_FALSE(rig.fw.report(rig.t()).stall_right);
  rig.run_until(1.0);
  RobotReport r = rig.fw.report(rig.t());
  EXPECT_TRUE(r.stall_right);
  EXPECT_FALSE(r.stall_left);
  EXPECT_NEAR(rig.duty.right, p.max_duty, 1e-12);  // saturated, clamped at the PWM limit
  rig.right.held = false;                          // let go: the wheel turns and the flag clears
  rig.run_until(2.0);
  EXPECT_FALSE(rig.fw.report(rig.t()).stall_right);
}

TEST(Firmware, DisableZeroesDuties) {
  Rig rig(base_params());
  rig.fw.command(0, {0.3, 0});
  rig.run_until(1.0);
  EXPECT_GT(std::abs(rig.duty.left), 0.05);
  rig.fw.enable(false);
  rig.run_until(1.1);
  EXPECT_EQ(rig.duty.left, 0.0);
  EXPECT_EQ(rig.duty.right, 0.0);
  EXPECT_FALSE(rig.fw.report(rig.t()).motors_enabled);
  rig.fw.enable(true);
  rig.fw.command(1.1, {0.3, 0});
  rig.run_until(3.0);
  EXPECT_NEAR(rig.v_true(), 0.3, 0.003);
  EXPECT_TRUE(rig.fw.report(rig.t()).motors_enabled);
}

TEST(Firmware, MaxSpeedsClampCommandsAndTops) {
  FirmwareParams p = base_params();
  Rig rig(p);
  rig.fw.set_max_speeds(0.2, 100.0);  // the rotational one is clamped to rot_vel_top
  EXPECT_DOUBLE_EQ(rig.fw.params().rot_vel_max, p.rot_vel_top);
  rig.fw.command(0, {0.5, 0});
  rig.run_until(2.0);
  EXPECT_NEAR(rig.v_true(), 0.2, 0.002);
}

TEST(Firmware, RejectsNanAndBadParameters) {
  Firmware fw(base_params());
  EXPECT_THROW(fw.command(0, {std::nan(""), 0}), std::runtime_error);
  EXPECT_THROW(fw.servo(std::nan(""), {}), std::runtime_error);
  EXPECT_THROW(fw.set_accelerations(0.3, -1, 1, 1), std::runtime_error);
  FirmwareParams p = base_params();
  p.servo_rate = 0;
  EXPECT_THROW(Firmware{p}, std::runtime_error);
  p = base_params();
  p.report_period = std::nan("");
  EXPECT_THROW(Firmware{p}, std::runtime_error);
}

TEST(Firmware, SetoResetsTheLatestReportToo) {
  // SETO between two reports: the host reading report() at once sees the origin, not the pose of
  // the last report (made up to 100 ms before).
  Rig rig(base_params());
  rig.fw.command(0, {0.3, 0});
  rig.run_until(2.05);  // 50 ms after the report at 2.0 s
  ASSERT_GT(rig.fw.report(rig.t()).odom.x, 0.2);
  rig.fw.reset_odometry();
  RobotReport r = rig.fw.report(rig.t());
  EXPECT_EQ(r.odom.x, 0.0);
  EXPECT_EQ(r.odom.y, 0.0);
  EXPECT_EQ(r.odom.theta, 0.0);
  // The next report counts from the origin: 50 ms of 0.3 m/s, 15 mm, give or take the SIP's mm.
  rig.run_until(2.1);
  EXPECT_NEAR(rig.fw.report(rig.t()).odom.x, 0.015, 0.002);
}

TEST(Firmware, EmergencyStopOverridesTheDeceleration) {
  // From 0.3 m/s at TransDecel 0.3 m/s^2 a STOP takes 1 s and 0.15 m; an ESTOP drops the
  // set-point at once and the PID brakes the wheels in a few of the plant's 60 ms time constants.
  Rig rig(base_params());
  rig.fw.command(0, {0.3, 0});
  rig.run_until(2.0);
  ASSERT_NEAR(rig.v_true(), 0.3, 0.003);
  const double a0 = rig.left.angle;
  rig.fw.emergency_stop();
  rig.run_until(2.5);
  EXPECT_NEAR(rig.v_true(), 0, 0.005);
  const double travel = (rig.left.angle - a0) * rig.params.wheel_radius_left;
  EXPECT_LT(travel, 0.05);  // a third of the 0.15 m the profile's deceleration would need
  EXPECT_TRUE(rig.fw.report(rig.t()).motors_enabled);
  // Commands after it drive again (the session decides when they are allowed).
  rig.fw.command(2.5, {0.2, 0});
  rig.run_until(4.5);
  EXPECT_NEAR(rig.v_true(), 0.2, 0.003);
}
