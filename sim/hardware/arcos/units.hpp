// Every conversion between the robot's wire units (mm, degrees, 2π/4096 angle units, 0.1 V, the
// 15-bit position counter) and SI lives here, so nothing else in the project sees a millimetre.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string_view>

namespace tracklab::arcos::units {

inline constexpr double kAngleUnit = 2 * std::numbers::pi / 4096;  // rad per THPOS unit
inline constexpr double kDiffConvFactor = 0.0056;  // P3-DX: w = (R - L) / 2 * this, R, L in mm/s
inline constexpr std::uint16_t kPosMask = 0x7FFF;  // clients keep 15 bits of XPOS/YPOS

// Rounds and saturates to what a 16-bit field can carry.
inline int saturate(double v, int lo, int hi) {
  if (!(v == v)) return 0;  // NaN commands become 0, never UB in the cast
  return static_cast<int>(
      std::lround(std::clamp(v, static_cast<double>(lo), static_cast<double>(hi))));
}

inline double mm_to_m(double mm) {
  return mm * 1e-3;
}
inline double m_to_mm(double m) {
  return m * 1e3;
}
inline double deg_to_rad(double deg) {
  return deg * std::numbers::pi / 180;
}
inline double rad_to_deg(double rad) {
  return rad * 180 / std::numbers::pi;
}

// Integer speeds as VEL/RVEL/SETV/SETA carry them (mm/s, deg/s, mm/s², deg/s²).
inline int speed_mm(double m_per_s) {
  return saturate(m_to_mm(m_per_s), -32767, 32767);
}
inline int speed_deg(double rad_per_s) {
  return saturate(rad_to_deg(rad_per_s), -32767, 32767);
}

// Distance per XPOS/YPOS unit: 1 mm for "p3dx-sh", 0.485 mm for the old "p3dx" subclass.
inline double distance_factor_mm(std::string_view subclass) {
  return subclass == "p3dx" ? 0.485 : 1.0;
}

// XPOS/YPOS on the wire: the position modulo 2^15 units.
inline std::uint16_t pos_to_wire(double m, double factor_mm = 1.0) {
  double u = std::round(m_to_mm(m) / factor_mm);
  if (!std::isfinite(u)) u = 0;
  auto wrapped = static_cast<std::int64_t>(std::fmod(u, 32768.0));
  return static_cast<std::uint16_t>(wrapped & kPosMask);
}

// Signed change between two 15-bit positions, unwrapped modulo 0x8000 into [-0x4000, 0x4000).
inline int pos_delta(std::uint16_t now, std::uint16_t prev) {
  int d = (static_cast<int>(now) - static_cast<int>(prev)) & kPosMask;
  return d >= 0x4000 ? d - 0x8000 : d;
}

inline double pos_units_to_m(double units, double factor_mm = 1.0) {
  return mm_to_m(units * factor_mm);
}

// THPOS: heading in angle units, wrapped to [-2048, 2047].
inline std::int16_t angle_to_wire(double rad) {
  double u = std::round(rad / kAngleUnit);
  if (!std::isfinite(u)) u = 0;
  auto w = static_cast<std::int64_t>(std::fmod(u, 4096.0));
  if (w >= 2048) w -= 4096;
  if (w < -2048) w += 4096;
  return static_cast<std::int16_t>(w);
}
inline double angle_from_wire(std::int16_t u) {
  return u * kAngleUnit;
}

// BATTERY (0.1 V in a byte) and BATTERYX10 (0.1 V in 16 bits).
inline std::uint8_t battery_to_wire(double volts) {
  return static_cast<std::uint8_t>(saturate(volts * 10, 0, 255));
}
inline std::uint16_t battery_x10_to_wire(double volts) {
  return static_cast<std::uint16_t>(saturate(volts * 10, 0, 65535));
}
inline double battery_from_wire(int tenths) {
  return tenths * 0.1;
}

// ROTVEL in the SIP's trailing fields: 0.1 deg/s.
inline std::int16_t rotvel_to_wire(double rad_per_s) {
  return static_cast<std::int16_t>(saturate(rad_to_deg(rad_per_s) * 10, -32767, 32767));
}
inline double rotvel_from_wire(std::int16_t tenth_deg) {
  // tenth_deg x (pi / 1800), not deg_to_rad(tenth_deg * 0.1): bit for bit the value the firmware
  // model (sim/robot/firmware.hpp, sip::rot_speed_step) reports, so a served run reads what a
  // direct one does.
  return tenth_deg * (std::numbers::pi / 1800);
}

// Wheel speeds (LVEL/RVEL), mm/s.
inline std::int16_t wheel_to_wire(double m_per_s) {
  return static_cast<std::int16_t>(saturate(m_to_mm(m_per_s), -32767, 32767));
}
inline double wheel_from_wire(int mm_per_s) {
  return mm_to_m(mm_per_s);
}

// VEL2 wheel bytes: signed, 20 mm/s per unit.
inline constexpr double kVel2Unit = 0.020;  // m/s

}  // namespace tracklab::arcos::units
