// DC motor + gearbox driving one wheel: PWM duty and wheel speed in, wheel torque out. Armature
// inductance is left out (L/R is well under a 1 ms physics step for this class of motor).
#pragma once

#include "sim/robot/profile.hpp"

namespace tracklab {

class Motor {
 public:
  explicit Motor(const MotorParams& params);  // throws on a non-physical constant, naming it

  struct Output {
    double torque = 0;   // N m at the wheel, + drives the wheel forward
    double current = 0;  // A, after the drive's limit
    double voltage = 0;  // V at the terminals
  };
  // duty in [-1, 1] (clamped), wheel_speed in rad/s; battery_voltage overrides the pack's nominal
  // voltage when > 0.
  Output torque(double duty, double wheel_speed, double battery_voltage = 0) const;

  // Rotor inertia seen at the wheel (rotor_inertia x gear_ratio^2), kg m^2: the simulation adds it
  // to the wheel link's inertia about its axis.
  double reflected_inertia() const;
  const MotorParams& params() const { return params_; }

 private:
  MotorParams params_;
};

}  // namespace tracklab
