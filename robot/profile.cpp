#include "robot/profile.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace tracklab {
namespace {

enum class Range { any, positive, non_negative, unit_interval };

// Reads one YAML map, remembering which keys were consumed so the rest can be reported as
// unknown; every error carries the file, the line and the dotted key path.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string path, const std::string& file)
      : node_(node), path_(std::move(path)), file_(file) {
    if (!node_.IsMap()) fail(node_, path_.empty() ? "(document)" : path_, "expected a mapping");
  }

  MapReader map(const std::string& key) { return MapReader(get(key), join(key), file_); }

  std::string string(const std::string& key) {
    YAML::Node n = get(key);
    if (!n.IsScalar() || n.Scalar().empty()) fail(n, join(key), "expected a non-empty string");
    return n.Scalar();
  }

  double number(const std::string& key, Range range, const char* unit) {
    YAML::Node n = get(key);
    std::string where = join(key);
    if (!n.IsScalar()) fail(n, where, std::string("expected a number (") + unit + ")");
    double v = 0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, where, std::string("expected a number (") + unit + "), got '" + n.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(n, where, "expected a finite number, got '" + n.Scalar() + "'");
    const char* want = nullptr;
    switch (range) {
      case Range::any:
        break;
      case Range::positive:
        if (!(v > 0)) want = "a positive number";
        break;
      case Range::non_negative:
        if (!(v >= 0)) want = "a non-negative number";
        break;
      case Range::unit_interval:
        if (!(v > 0 && v <= 1)) want = "a number in (0, 1]";
        break;
    }
    if (want)
      fail(n, where, std::string("expected ") + want + " (" + unit + "), got " + n.Scalar());
    return v;
  }

  // Throws on the first key that no one asked for.
  void finish() const {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      std::string key = it->first.as<std::string>();
      if (!used_.count(key)) fail(it->first, join(key), "unknown key");
    }
  }

  [[noreturn]] void fail(const YAML::Node& n, const std::string& where,
                         const std::string& what) const {
    std::ostringstream os;
    os << file_;
    YAML::Mark m = n.Mark();
    if (!m.is_null()) os << ':' << m.line + 1 << ':' << m.column + 1;
    os << ": " << where << ": " << what;
    throw std::runtime_error(os.str());
  }

 private:
  std::string join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  YAML::Node get(const std::string& key) {
    YAML::Node n = node_[key];
    if (!n.IsDefined() || n.IsNull()) fail(node_, join(key), "missing required key");
    used_.insert(key);
    return n;
  }

  YAML::Node node_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> used_;
};

RobotProfile::Fopdt read_model(MapReader m) {
  RobotProfile::Fopdt f;
  f.k = m.number("k", Range::positive, "1, speed per commanded speed");
  f.tau = m.number("tau", Range::positive, "s");
  f.t0 = m.number("t0", Range::non_negative, "s");
  m.finish();
  return f;
}

MotorParams read_motor(MapReader m) {
  MotorParams p;
  p.battery_voltage = m.number("battery_voltage", Range::positive, "V");
  p.resistance = m.number("resistance", Range::positive, "ohm");
  p.torque_constant = m.number("torque_constant", Range::positive, "N m/A");
  p.gear_ratio = m.number("gear_ratio", Range::positive, "motor turns per wheel turn");
  p.gear_efficiency = m.number("gear_efficiency", Range::unit_interval, "fraction");
  p.current_limit = m.number("current_limit", Range::positive, "A");
  p.rotor_inertia = m.number("rotor_inertia", Range::non_negative, "kg m^2");
  p.viscous_friction = m.number("viscous_friction", Range::non_negative, "N m s/rad");
  m.finish();
  return p;
}

FirmwareParams read_firmware(MapReader m) {
  FirmwareParams p;
  p.wheel_radius_left = m.number("wheel_radius_left", Range::positive, "m");
  p.wheel_radius_right = m.number("wheel_radius_right", Range::positive, "m");
  p.wheel_separation = m.number("wheel_separation", Range::positive, "m");
  p.encoder_ticks_per_rev = m.number("encoder_ticks_per_rev", Range::positive, "ticks/rev");
  p.servo_rate = m.number("servo_rate", Range::positive, "Hz");
  p.kp = m.number("kp", Range::non_negative, "duty per m/s");
  p.ki = m.number("ki", Range::non_negative, "duty per m");
  p.kd = m.number("kd", Range::non_negative, "duty per m/s^2");
  p.max_duty = m.number("max_duty", Range::unit_interval, "fraction of full PWM");
  p.trans_accel = m.number("trans_accel", Range::positive, "m/s^2");
  p.trans_decel = m.number("trans_decel", Range::positive, "m/s^2");
  p.rot_accel = m.number("rot_accel", Range::positive, "rad/s^2");
  p.rot_decel = m.number("rot_decel", Range::positive, "rad/s^2");
  p.trans_vel_max = m.number("trans_vel_max", Range::positive, "m/s");
  p.rot_vel_max = m.number("rot_vel_max", Range::positive, "rad/s");
  p.trans_vel_top = m.number("trans_vel_top", Range::positive, "m/s");
  p.rot_vel_top = m.number("rot_vel_top", Range::positive, "rad/s");
  p.trans_latency = m.number("trans_latency", Range::non_negative, "s");
  p.rot_latency = m.number("rot_latency", Range::non_negative, "s");
  p.report_period = m.number("report_period", Range::positive, "s");
  p.watchdog_timeout = m.number("watchdog_timeout", Range::positive, "s");
  p.stall_duty = m.number("stall_duty", Range::unit_interval, "fraction of full PWM");
  p.stall_time = m.number("stall_time", Range::positive, "s");
  p.stall_speed = m.number("stall_speed", Range::positive, "m/s");
  m.finish();
  return p;
}

}  // namespace

void validate(const FirmwareParams& p, const std::string& where) {
  auto bad = [&](const std::string& what) { throw std::runtime_error(where + ": " + what); };
  auto finite_pos = [&](double v, const char* key) {
    if (!std::isfinite(v) || !(v > 0)) bad(std::string(key) + ": expected a positive number");
  };
  finite_pos(p.wheel_radius_left, "firmware.wheel_radius_left");
  finite_pos(p.wheel_radius_right, "firmware.wheel_radius_right");
  finite_pos(p.wheel_separation, "firmware.wheel_separation");
  finite_pos(p.encoder_ticks_per_rev, "firmware.encoder_ticks_per_rev");
  finite_pos(p.servo_rate, "firmware.servo_rate");
  finite_pos(p.trans_accel, "firmware.trans_accel");
  finite_pos(p.trans_decel, "firmware.trans_decel");
  finite_pos(p.rot_accel, "firmware.rot_accel");
  finite_pos(p.rot_decel, "firmware.rot_decel");
  finite_pos(p.trans_vel_top, "firmware.trans_vel_top");
  finite_pos(p.rot_vel_top, "firmware.rot_vel_top");
  finite_pos(p.report_period, "firmware.report_period");
  finite_pos(p.watchdog_timeout, "firmware.watchdog_timeout");
  finite_pos(p.stall_time, "firmware.stall_time");
  finite_pos(p.stall_speed, "firmware.stall_speed");
  finite_pos(p.battery_voltage, "firmware.battery_voltage");
  for (auto [v, key] : std::initializer_list<std::pair<double, const char*>>{
           {p.kp, "firmware.kp"},
           {p.ki, "firmware.ki"},
           {p.kd, "firmware.kd"},
           {p.trans_latency, "firmware.trans_latency"},
           {p.rot_latency, "firmware.rot_latency"},
           {p.trans_vel_max, "firmware.trans_vel_max"},
           {p.rot_vel_max, "firmware.rot_vel_max"}}) {
    if (!std::isfinite(v) || v < 0) bad(std::string(key) + ": expected a non-negative number");
  }
  if (!(p.max_duty > 0 && p.max_duty <= 1)) bad("firmware.max_duty: expected a number in (0, 1]");
  if (!(p.stall_duty > 0 && p.stall_duty <= p.max_duty))
    bad("firmware.stall_duty: expected a number in (0, firmware.max_duty]");
  if (p.trans_vel_max > p.trans_vel_top)
    bad("firmware.trans_vel_max: expected at most firmware.trans_vel_top");
  if (p.rot_vel_max > p.rot_vel_top)
    bad("firmware.rot_vel_max: expected at most firmware.rot_vel_top");
  // The report is scheduled by counting servo periods, so it must be a whole number of them.
  double n = p.report_period * p.servo_rate;
  if (std::round(n) < 1 || std::abs(n - std::round(n)) > 1e-9 * n)
    bad("firmware.report_period: expected a whole number of servo periods (1/servo_rate)");
}

RobotProfile load_profile(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::ifstream in(file);
  if (!in) throw std::runtime_error(name + ": cannot open robot profile");
  YAML::Node root;
  try {
    root = YAML::Load(in);
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << name;
    if (!e.mark.is_null()) os << ':' << e.mark.line + 1 << ':' << e.mark.column + 1;
    os << ": malformed YAML: " << e.msg;
    throw std::runtime_error(os.str());
  }
  if (!root.IsDefined() || root.IsNull()) throw std::runtime_error(name + ": empty robot profile");

  RobotProfile p;
  p.file = file;
  MapReader top(root, "", name);
  p.urdf = file.parent_path() / top.string("urdf");
  p.left_wheel_joint = top.string("left_wheel_joint");
  p.right_wheel_joint = top.string("right_wheel_joint");
  p.motor = read_motor(top.map("motor"));
  p.firmware = read_firmware(top.map("firmware"));
  p.firmware.battery_voltage = p.motor.battery_voltage;
  MapReader models = top.map("models");
  p.linear = read_model(models.map("linear"));
  p.angular = read_model(models.map("angular"));
  models.finish();
  top.finish();
  if (p.left_wheel_joint == p.right_wheel_joint)
    throw std::runtime_error(name + ": right_wheel_joint: expected a joint other than the left's");
  validate(p.firmware, name);
  return p;
}

}  // namespace tracklab
