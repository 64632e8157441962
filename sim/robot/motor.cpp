#include "sim/robot/motor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tracklab {

namespace {

void check(double v, bool ok, const char* key, const char* expected) {
  if (!std::isfinite(v) || !ok)
    throw std::runtime_error(std::string("motor: ") + key + " must be " + expected + ", got " +
                             std::to_string(v));
}

}  // namespace

Motor::Motor(const MotorParams& p) : params_(p) {
  check(p.battery_voltage, p.battery_voltage > 0, "battery_voltage", "> 0 V");
  check(p.resistance, p.resistance > 0, "resistance", "> 0 ohm");
  check(p.torque_constant, p.torque_constant > 0, "torque_constant", "> 0 N m/A");
  check(p.gear_ratio, p.gear_ratio > 0, "gear_ratio", "> 0");
  check(p.gear_efficiency, p.gear_efficiency > 0 && p.gear_efficiency <= 1, "gear_efficiency",
        "in (0, 1]");
  check(p.current_limit, p.current_limit > 0, "current_limit", "> 0 A");
  check(p.rotor_inertia, p.rotor_inertia >= 0, "rotor_inertia", ">= 0 kg m^2");
  check(p.viscous_friction, p.viscous_friction >= 0, "viscous_friction", ">= 0 N m s/rad");
}

Motor::Output Motor::torque(double duty, double wheel_speed, double battery_voltage) const {
  const MotorParams& p = params_;
  Output out;
  const double battery = battery_voltage > 0 ? battery_voltage : p.battery_voltage;
  out.voltage = std::clamp(duty, -1.0, 1.0) * battery;
  const double back_emf = p.torque_constant * p.gear_ratio * wheel_speed;  // k_e = k_t in SI
  out.current =
      std::clamp((out.voltage - back_emf) / p.resistance, -p.current_limit, p.current_limit);
  // Efficiency taken as a plain factor in both power directions: the gearbox is back-drivable and
  // the loss model only has to be right in magnitude.
  out.torque = p.torque_constant * out.current * p.gear_ratio * p.gear_efficiency -
               p.viscous_friction * wheel_speed;
  return out;
}

double Motor::reflected_inertia() const {
  return params_.rotor_inertia * params_.gear_ratio * params_.gear_ratio;
}

}  // namespace tracklab
