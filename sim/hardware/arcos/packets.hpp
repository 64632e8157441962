// The robot-to-client packets in wire units: the motor report (SIP 0x32/0x33) with its optional
// trailing fields, the CONFIG packet (0x20), the encoder packet (0x90) and the SYNC2 identity.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sim/hardware/arcos/protocol.hpp"

namespace tracklab::arcos {

// FLAGS bits and STALL bits of the SIP.
inline constexpr std::uint16_t kFlagMotorsEnabled = 1u << 0, kFlagEStop = 1u << 5;
inline constexpr std::uint16_t kStallLeft = 1u << 0, kStallRight = 1u << 8;

// The trailing SIP fields, in wire order; `count` of them (0..12) are present.
struct SipExtras {
  static constexpr int kAll = 12;
  int count = 0;
  std::uint8_t grip_state = 0, anport = 0, analog = 0, digin = 0, digout = 0;
  std::uint16_t battery_x10 = 0;  // 0.1 V
  std::uint8_t charge_state = 0;
  std::int16_t rotvel = 0;  // 0.1 deg/s
  std::uint16_t fault_flags = 0;
  std::int16_t latvel = 0;
  std::int8_t temperature = -127;    // deg C, -127 = none
  std::uint8_t state_of_charge = 0;  // %
};

struct SonarReading {
  std::uint8_t number = 0;
  std::uint16_t range = 0;  // mm
};

// Standard motor report, raw wire values (units.hpp converts).
struct MotorReport {
  bool moving = false;                       // type 0x33 rather than 0x32
  std::uint16_t x = 0, y = 0;                // 15-bit position counters
  std::int16_t th = 0;                       // angle units
  std::int16_t vel_left = 0, vel_right = 0;  // mm/s
  std::uint8_t battery = 0;                  // 0.1 V
  std::uint16_t stall_bumpers = 0;
  std::int16_t control = 0;  // heading set-point, angle units
  std::uint16_t flags = 0;
  std::uint8_t compass = 0;  // 2 deg units
  std::vector<SonarReading> sonar;
  SipExtras extras;
};

std::vector<std::uint8_t> encode(const MotorReport& r);
// nullopt unless p is a 0x32/0x33 packet whose length covers the fixed part and the sonar list.
std::optional<MotorReport> decode_motor_report(const Packet& p);

// CONFIG packet (0x20). Fields after TransVelMax are optional when decoding (zero if absent).
struct ConfigPacket {
  std::string type = "Pioneer", subtype = "p3dx-sh", serial = "0";
  std::uint8_t reserved = 0;
  std::uint16_t rot_vel_top = 0, trans_vel_top = 0, rot_acc_top = 0, trans_acc_top = 0, pwm_max = 0;
  std::string name = "tracklab";
  std::uint8_t sip_cycle = 100, host_baud = 0, aux1_baud = 0;
  std::uint16_t has_gripper = 0, front_sonar = 0;
  std::uint8_t rear_sonar = 0;
  std::uint16_t low_battery = 0, rev_count = 0, watchdog = 0;
  std::uint8_t p2mpacs = 0;
  std::uint16_t stall_val = 0, stall_count = 0, joy_vel = 0, joy_rvel = 0;
  std::uint16_t rot_vel_max = 0, trans_vel_max = 0;  // deg/s, mm/s: the current maxima
  std::uint16_t rot_acc = 0, rot_decel = 0, rot_kp = 0, rot_kv = 0, rot_ki = 0;
  std::uint16_t trans_acc = 0, trans_decel = 0, trans_kp = 0, trans_kv = 0, trans_ki = 0;
  std::uint8_t front_bumps = 0, rear_bumps = 0, charger = 0, sonar_cycle = 0, auto_baud = 0,
               has_gyro = 0;
  std::int16_t drift_factor = 0;
  std::uint8_t aux2_baud = 0, aux3_baud = 0;
  std::uint16_t ticks_mm = 0, shutdown_voltage = 0;
  std::string firmware_version = "tracklab";
};

std::vector<std::uint8_t> encode(const ConfigPacket& c);
std::optional<ConfigPacket> decode_config(const Packet& p);

// Encoder packet (0x90): absolute left and right counts.
struct EncoderPacket {
  std::int32_t left = 0, right = 0;
};
std::vector<std::uint8_t> encode(const EncoderPacket& e);
std::optional<EncoderPacket> decode_encoder(const Packet& p);

// The SYNC2 reply: three NUL-terminated strings.
struct Identity {
  std::string name = "tracklab", robot_class = "Pioneer", subclass = "p3dx-sh";
};
std::vector<std::uint8_t> encode(const Identity& id);
std::optional<Identity> decode_identity(const Packet& p);

// One line describing any robot-to-client packet, for logs and --dry-run.
std::string describe_report(const Packet& p);

}  // namespace tracklab::arcos
