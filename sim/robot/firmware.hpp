// The Pioneer's microcontroller as a model: command latency, trapezoidal (v, w) profiles, a
// velocity PID per wheel at the servo rate, encoder odometry, the motor report, the watchdog and
// stall detection. Pure C++, no physics: it sees encoder counts and returns PWM duties.
#pragma once

#include <cstdint>
#include <memory>
#include <numbers>

#include "sim/core/types.hpp"
#include "sim/robot/profile.hpp"

namespace tracklab {

// The resolution of the motor report (SIP, ARCOS "p3dx-sh"): the one place these steps live.
namespace sip {
inline constexpr double position_step = 0.001;                     // m: XPOS/YPOS in mm
inline constexpr double angle_step = 2 * std::numbers::pi / 4096;  // rad: THPOS units
inline constexpr double speed_step = 0.001;                        // m/s: LVEL/RVEL in mm/s
inline constexpr double rot_speed_step = std::numbers::pi / 1800;  // rad/s: ROTVEL in 0.1 deg/s
inline constexpr double battery_step = 0.1;                        // V: BATTERY in 0.1 V
double quantise(double value, double step);                        // nearest multiple of step
double quantise_angle(double theta);  // to angle_step, wrapped to (-pi, pi]
}  // namespace sip

struct EncoderCounts {
  std::int64_t left = 0, right = 0;  // absolute ticks since start, + forward
};

struct WheelDuty {
  double left = 0, right = 0;  // PWM duty, -max_duty..max_duty
};

class Firmware {
 public:
  // Starts enabled (as after the host's ENABLE 1), at rest, odometry at the origin. Throws
  // std::runtime_error on invalid params (see validate()).
  explicit Firmware(const FirmwareParams& params);

  // A host speed command (VEL + RVEL) arriving at time t; feeds the watchdog. Each channel takes
  // effect after its latency; speeds are clamped to the current maxima. NaN throws.
  void command(double t, const Twist2& cmd);
  // A keep-alive (PULSE) at time t: feeds the watchdog without changing the set-point.
  void keepalive(double t);
  void enable(bool on);
  void set_max_speeds(double v_max, double w_max);  // SETV / SETRV, clamped to the tops
  void set_accelerations(double trans_accel, double trans_decel, double rot_accel,
                         double rot_decel);
  // SETO: odometry to the origin, in the next reports and in the latest one already made (a host
  // reading report() right after SETO sees (0, 0, 0), not the pose of up to a cycle ago).
  void reset_odometry();
  // ESTOP: set-points and targets to 0 at once, pending commands dropped, overriding the
  // deceleration; the PID stays on and brakes the wheels to rest (unlike enable(false)).
  void emergency_stop();
  void set_battery(double volts);  // pack voltage the firmware measures (starts at params')

  // One servo period ending at time t, given the wheels' encoder counts: the PWM duties to apply
  // until the next call. Called every servo_period() by the simulation.
  WheelDuty servo(double t, const EncoderCounts& counts);
  double servo_period() const { return 1.0 / params_.servo_rate; }

  // The latest motor report sent by time t (one per report_period, counted in servo periods;
  // its t is when it was produced): odometry quantised as the SIP is, wheel speeds from the tick
  // differences over the last report window, body v = (L+R)/2 and w = (R-L)/separation (to
  // ROTVEL's 0.1 deg/s).
  RobotReport report(double t) const;

  const FirmwareParams& params() const { return params_; }

 private:
  FirmwareParams params_;
  // Implementation state is the implementer's choice; keep it all here, nothing static.
  struct State;
  struct StateDeleter {
    void operator()(State*) const;
  };
  std::unique_ptr<State, StateDeleter> state_;
};

}  // namespace tracklab
