// The Pioneer's microcontroller as a model: command latency, trapezoidal (v, w) profiles, a
// velocity PID per wheel at the servo rate, encoder odometry, the motor report, the watchdog and
// stall detection. Pure C++, no physics: it sees encoder counts and returns PWM duties.
#pragma once

#include <cstdint>
#include <memory>

#include "sim/profile.hpp"
#include "sim/types.hpp"

namespace tracklab {

struct EncoderCounts {
  std::int64_t left = 0, right = 0;  // absolute ticks since start, + forward
};

struct WheelDuty {
  double left = 0, right = 0;  // PWM duty, -max_duty..max_duty
};

class Firmware {
 public:
  explicit Firmware(const FirmwareParams& params);

  // A host speed command (VEL + RVEL) arriving at time t; feeds the watchdog.
  void command(double t, const Twist2& cmd);
  // A keep-alive (PULSE) at time t: feeds the watchdog without changing the set-point.
  void keepalive(double t);
  void enable(bool on);
  void set_max_speeds(double v_max, double w_max);  // SETV / SETRV, clamped to the tops
  void set_accelerations(double trans_accel, double trans_decel, double rot_accel,
                         double rot_decel);
  void reset_odometry();  // SETO

  // One servo period ending at time t, given the wheels' encoder counts: the PWM duties to apply
  // until the next call. Called every servo_period() by the simulation.
  WheelDuty servo(double t, const EncoderCounts& counts);
  double servo_period() const { return 1.0 / params_.servo_rate; }

  // The motor report as the robot would send it at time t (odometry quantised as the SIP is).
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
