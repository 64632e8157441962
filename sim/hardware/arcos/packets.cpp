#include "sim/hardware/arcos/packets.hpp"

#include <cstdio>
#include <type_traits>

namespace tracklab::arcos {

std::vector<std::uint8_t> encode(const MotorReport& r) {
  Writer w;
  w.u16(r.x);
  w.u16(r.y);
  w.i16(r.th);
  w.i16(r.vel_left);
  w.i16(r.vel_right);
  w.u8(r.battery);
  w.u16(r.stall_bumpers);
  w.i16(r.control);
  w.u16(r.flags);
  w.u8(r.compass);
  w.u8(static_cast<std::uint8_t>(r.sonar.size()));
  for (const auto& s : r.sonar) {
    w.u8(s.number);
    w.u16(s.range);
  }
  const SipExtras& e = r.extras;
  int k = 0;
  auto more = [&] { return k++ < e.count; };
  if (more()) w.u8(e.grip_state);
  if (more()) w.u8(e.anport);
  if (more()) w.u8(e.analog);
  if (more()) w.u8(e.digin);
  if (more()) w.u8(e.digout);
  if (more()) w.u16(e.battery_x10);
  if (more()) w.u8(e.charge_state);
  if (more()) w.i16(e.rotvel);
  if (more()) w.u16(e.fault_flags);
  if (more()) w.i16(e.latvel);
  if (more()) w.i8(e.temperature);
  if (more()) w.u8(e.state_of_charge);
  return frame(r.moving ? type::kSipMoving : type::kSipStopped, w.bytes());
}

std::optional<MotorReport> decode_motor_report(const Packet& p) {
  if (p.id() != type::kSipStopped && p.id() != type::kSipMoving) return std::nullopt;
  Reader rd(p.data());
  MotorReport r;
  r.moving = p.id() == type::kSipMoving;
  r.x = rd.u16();
  r.y = rd.u16();
  r.th = rd.i16();
  r.vel_left = rd.i16();
  r.vel_right = rd.i16();
  r.battery = rd.u8();
  r.stall_bumpers = rd.u16();
  r.control = rd.i16();
  r.flags = rd.u16();
  r.compass = rd.u8();
  int n = rd.u8();
  if (rd.failed()) return std::nullopt;
  if (rd.remaining() < 3u * n) return std::nullopt;
  r.sonar.resize(n);
  for (auto& s : r.sonar) {
    s.number = rd.u8();
    s.range = rd.u16();
  }
  // Each optional field is taken only if the packet's length covers all of it.
  SipExtras& e = r.extras;
  auto take8 = [&](auto& f) {
    if (rd.remaining() < 1) return false;
    f = static_cast<std::remove_reference_t<decltype(f)>>(rd.u8());
    ++e.count;
    return true;
  };
  auto take16 = [&](auto& f) {
    if (rd.remaining() < 2) return false;
    f = static_cast<std::remove_reference_t<decltype(f)>>(rd.u16());
    ++e.count;
    return true;
  };
  take8(e.grip_state) && take8(e.anport) && take8(e.analog) && take8(e.digin) && take8(e.digout) &&
      take16(e.battery_x10) && take8(e.charge_state) && take16(e.rotvel) && take16(e.fault_flags) &&
      take16(e.latvel) && take8(e.temperature) && take8(e.state_of_charge);
  return r;
}

std::vector<std::uint8_t> encode(const ConfigPacket& c) {
  Writer w;
  w.str(c.type);
  w.str(c.subtype);
  w.str(c.serial);
  w.u8(c.reserved);
  w.u16(c.rot_vel_top);
  w.u16(c.trans_vel_top);
  w.u16(c.rot_acc_top);
  w.u16(c.trans_acc_top);
  w.u16(c.pwm_max);
  w.str(c.name);
  w.u8(c.sip_cycle);
  w.u8(c.host_baud);
  w.u8(c.aux1_baud);
  w.u16(c.has_gripper);
  w.u16(c.front_sonar);
  w.u8(c.rear_sonar);
  w.u16(c.low_battery);
  w.u16(c.rev_count);
  w.u16(c.watchdog);
  w.u8(c.p2mpacs);
  w.u16(c.stall_val);
  w.u16(c.stall_count);
  w.u16(c.joy_vel);
  w.u16(c.joy_rvel);
  w.u16(c.rot_vel_max);
  w.u16(c.trans_vel_max);
  w.u16(c.rot_acc);
  w.u16(c.rot_decel);
  w.u16(c.rot_kp);
  w.u16(c.rot_kv);
  w.u16(c.rot_ki);
  w.u16(c.trans_acc);
  w.u16(c.trans_decel);
  w.u16(c.trans_kp);
  w.u16(c.trans_kv);
  w.u16(c.trans_ki);
  w.u8(c.front_bumps);
  w.u8(c.rear_bumps);
  w.u8(c.charger);
  w.u8(c.sonar_cycle);
  w.u8(c.auto_baud);
  w.u8(c.has_gyro);
  w.i16(c.drift_factor);
  w.u8(c.aux2_baud);
  w.u8(c.aux3_baud);
  w.u16(c.ticks_mm);
  w.u16(c.shutdown_voltage);
  w.str(c.firmware_version);
  return frame(type::kConfig, w.bytes());
}

std::optional<ConfigPacket> decode_config(const Packet& p) {
  if (p.id() != type::kConfig) return std::nullopt;
  Reader rd(p.data());
  ConfigPacket c;
  c.type = rd.str();
  c.subtype = rd.str();
  c.serial = rd.str();
  c.reserved = rd.u8();
  c.rot_vel_top = rd.u16();
  c.trans_vel_top = rd.u16();
  c.rot_acc_top = rd.u16();
  c.trans_acc_top = rd.u16();
  c.pwm_max = rd.u16();
  c.name = rd.str();
  c.sip_cycle = rd.u8();
  c.host_baud = rd.u8();
  c.aux1_baud = rd.u8();
  c.has_gripper = rd.u16();
  c.front_sonar = rd.u16();
  c.rear_sonar = rd.u8();
  c.low_battery = rd.u16();
  c.rev_count = rd.u16();
  c.watchdog = rd.u16();
  c.p2mpacs = rd.u8();
  c.stall_val = rd.u16();
  c.stall_count = rd.u16();
  c.joy_vel = rd.u16();
  c.joy_rvel = rd.u16();
  c.rot_vel_max = rd.u16();
  c.trans_vel_max = rd.u16();
  if (rd.failed()) return std::nullopt;
  // Older firmware stops early: keep what is there, leave the rest at zero.
  auto opt16 = [&](std::uint16_t& f) { f = rd.remaining() >= 2 ? rd.u16() : 0; };
  auto opt8 = [&](std::uint8_t& f) { f = rd.remaining() >= 1 ? rd.u8() : 0; };
  opt16(c.rot_acc);
  opt16(c.rot_decel);
  opt16(c.rot_kp);
  opt16(c.rot_kv);
  opt16(c.rot_ki);
  opt16(c.trans_acc);
  opt16(c.trans_decel);
  opt16(c.trans_kp);
  opt16(c.trans_kv);
  opt16(c.trans_ki);
  opt8(c.front_bumps);
  opt8(c.rear_bumps);
  opt8(c.charger);
  opt8(c.sonar_cycle);
  opt8(c.auto_baud);
  opt8(c.has_gyro);
  std::uint16_t drift = 0;
  opt16(drift);
  c.drift_factor = static_cast<std::int16_t>(drift);
  opt8(c.aux2_baud);
  opt8(c.aux3_baud);
  opt16(c.ticks_mm);
  opt16(c.shutdown_voltage);
  c.firmware_version = rd.remaining() > 0 ? rd.str() : std::string();
  return c;
}

std::vector<std::uint8_t> encode(const EncoderPacket& e) {
  Writer w;
  w.i32(e.left);
  w.i32(e.right);
  return frame(type::kEncoder, w.bytes());
}

std::optional<EncoderPacket> decode_encoder(const Packet& p) {
  if (p.id() != type::kEncoder) return std::nullopt;
  Reader rd(p.data());
  EncoderPacket e{rd.i32(), rd.i32()};
  if (rd.failed()) return std::nullopt;
  return e;
}

std::vector<std::uint8_t> encode(const Identity& id) {
  Writer w;
  w.str(id.name);
  w.str(id.robot_class);
  w.str(id.subclass);
  return frame(cmd::kSync2, w.bytes());
}

std::optional<Identity> decode_identity(const Packet& p) {
  if (p.id() != cmd::kSync2) return std::nullopt;
  Reader rd(p.data());
  Identity id;
  id.name = rd.str();
  id.robot_class = rd.str();
  id.subclass = rd.str();
  if (rd.failed()) return std::nullopt;
  return id;
}

std::string describe_report(const Packet& p) {
  char buf[200];
  if (auto r = decode_motor_report(p)) {
    std::snprintf(buf, sizeof buf,
                  "SIP %s x=%u y=%u th=%d lvel=%d rvel=%d battery=%u flags=0x%04x stall=0x%04x "
                  "sonar=%zu extras=%d",
                  r->moving ? "moving" : "stopped", r->x, r->y, r->th, r->vel_left, r->vel_right,
                  r->battery, r->flags, r->stall_bumpers, r->sonar.size(), r->extras.count);
    return buf;
  }
  if (auto c = decode_config(p)) {
    std::snprintf(buf, sizeof buf, "CONFIG %s/%s name=%s transvelmax=%u rotvelmax=%u autobaud=%u",
                  c->type.c_str(), c->subtype.c_str(), c->name.c_str(), c->trans_vel_max,
                  c->rot_vel_max, c->auto_baud);
    return buf;
  }
  if (auto e = decode_encoder(p)) {
    std::snprintf(buf, sizeof buf, "ENCODER left=%d right=%d", e->left, e->right);
    return buf;
  }
  if (auto id = decode_identity(p))
    return "SYNC2 " + id->name + " " + id->robot_class + " " + id->subclass;
  std::snprintf(buf, sizeof buf, "packet type 0x%02x, %zu data bytes", p.id(), p.data().size());
  return buf;
}

}  // namespace tracklab::arcos
