#include "sim/robot/profile.hpp"

#include "sim/core/format.hpp"
#include "sim/core/yaml_keys.hpp"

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

// What a value outside `range` should have been ("a positive number"), or nullptr if inside.
const char* range_violation(double v, Range range) {
  switch (range) {
    case Range::any:
      return nullptr;
    case Range::positive:
      return v > 0 ? nullptr : "a positive number";
    case Range::non_negative:
      return v >= 0 ? nullptr : "a non-negative number";
    case Range::unit_interval:
      return v > 0 && v <= 1 ? nullptr : "a number in (0, 1]";
  }
  return nullptr;
}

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
    const char* want = range_violation(v, range);
    if (want)
      fail(n, where, std::string("expected ") + want + " (" + unit + "), got " + n.Scalar());
    return v;
  }

  bool has(const std::string& key) const {
    const YAML::Node n = node_[key];
    return n.IsDefined() && !n.IsNull();
  }

  // A non-empty list of non-empty strings.
  std::vector<std::string> strings(const std::string& key) {
    YAML::Node n = get(key);
    if (!n.IsSequence() || n.size() == 0) fail(n, join(key), "expected a non-empty list of names");
    std::vector<std::string> out;
    for (const auto& e : n) {
      if (!e.IsScalar() || e.Scalar().empty()) fail(e, join(key), "expected a non-empty string");
      out.push_back(e.Scalar());
    }
    return out;
  }

  // Every key of this map, in file order.
  std::vector<std::string> keys() const {
    std::vector<std::string> out;
    for (auto it = node_.begin(); it != node_.end(); ++it)
      out.push_back(it->first.as<std::string>());
    return out;
  }

  // Throws naming the file, the line of `key` (already read) and its path.
  [[noreturn]] void fail_key(const std::string& key, const std::string& what) const {
    fail(node_[key], join(key), what);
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

// Every numeric key of a profile: its section, name, sign rule, plausible range and unit, and
// where it lives. The one list both load_profile and set_profile_number read, so an override is
// checked as a file is. The ranges are wide (any wheeled robot from a toy to a warehouse cart
// fits) but finite: a value outside one is a typo or a unit slip, and would run with nonsense
// results (1e30 encoder ticks make every tick count overflow), so it is refused.
struct NumberKey {
  const char* section;  // "motor", "firmware", "models.linear", "models.angular"
  const char* key;
  Range range;
  double lo, hi;  // plausible values, inclusive, in `unit`
  const char* unit;
  double& (*ref)(RobotProfile&);
};

#define TRACKLAB_KEY(section, member, key, range, lo, hi, unit)                            \
  NumberKey {                                                                              \
    section, key, range, lo, hi, unit, [](RobotProfile& p) -> double& { return p.member; } \
  }

const std::vector<NumberKey>& number_keys() {
  static const std::vector<NumberKey> keys = {
      // Mobile-robot packs run from a 1-cell 3.7 V to 80 V industrial ones.
      TRACKLAB_KEY("motor", motor.battery_voltage, "battery_voltage", Range::positive, 1, 100, "V"),
      // Small DC windings: from milliohms (large motors) to tens of ohms (micro motors).
      TRACKLAB_KEY("motor", motor.resistance, "resistance", Range::positive, 1e-3, 100, "ohm"),
      // Micro motors ~1e-3 N m/A, large traction motors ~1 N m/A.
      TRACKLAB_KEY("motor", motor.torque_constant, "torque_constant", Range::positive, 1e-4, 10,
                   "N m/A"),
      // Direct drive (1) to a multi-stage reduction; a step-up gearbox would not drive a wheel.
      TRACKLAB_KEY("motor", motor.gear_ratio, "gear_ratio", Range::positive, 1, 1000,
                   "motor turns per wheel turn"),
      TRACKLAB_KEY("motor", motor.gear_efficiency, "gear_efficiency", Range::unit_interval, 0, 1,
                   "fraction"),
      // Drive electronics limit at a few A (hobby) to hundreds of A (carts).
      TRACKLAB_KEY("motor", motor.current_limit, "current_limit", Range::positive, 1e-3, 1000, "A"),
      // A motor rotor, not a flywheel: the 9236 frame is 7e-6 kg m^2; 0.1 is a large servo motor.
      TRACKLAB_KEY("motor", motor.rotor_inertia, "rotor_inertia", Range::non_negative, 0, 0.1,
                   "kg m^2"),
      // Bearing and gearbox drag at the wheel; 100 N m s/rad would stall any motor here.
      TRACKLAB_KEY("motor", motor.viscous_friction, "viscous_friction", Range::non_negative, 0, 100,
                   "N m s/rad"),
      // Wheels from 5 mm (micro robots) to 2 m.
      TRACKLAB_KEY("firmware", firmware.wheel_radius_left, "wheel_radius_left", Range::positive,
                   0.005, 2, "m"),
      TRACKLAB_KEY("firmware", firmware.wheel_radius_right, "wheel_radius_right", Range::positive,
                   0.005, 2, "m"),
      // Track width from 1 cm to 10 m.
      TRACKLAB_KEY("firmware", firmware.wheel_separation, "wheel_separation", Range::positive, 0.01,
                   10, "m"),
      // At least one tick per turn; 1e8 is a 24-bit encoder behind a 6:1 gear, below 1e-7 m of rim
      // per tick; beyond it the counts lose integer precision within a run.
      TRACKLAB_KEY("firmware", firmware.encoder_ticks_per_rev, "encoder_ticks_per_rev",
                   Range::positive, 1, 1e8, "ticks/rev"),
      // Motor-control loops run at 10 Hz (hobby) to 100 kHz (FOC drives).
      TRACKLAB_KEY("firmware", firmware.servo_rate, "servo_rate", Range::positive, 10, 1e5, "Hz"),
      // Wheel PID gains in duty per rim-speed error: 1e4 saturates the PWM on 0.1 mm/s of error.
      TRACKLAB_KEY("firmware", firmware.kp, "kp", Range::non_negative, 0, 1e4, "duty per m/s"),
      TRACKLAB_KEY("firmware", firmware.ki, "ki", Range::non_negative, 0, 1e5, "duty per m"),
      TRACKLAB_KEY("firmware", firmware.kd, "kd", Range::non_negative, 0, 1e3, "duty per m/s^2"),
      TRACKLAB_KEY("firmware", firmware.max_duty, "max_duty", Range::unit_interval, 0, 1,
                   "fraction of full PWM"),
      // Profile accelerations: 100 m/s^2 (10 g) is far beyond what tyre friction can transmit.
      TRACKLAB_KEY("firmware", firmware.trans_accel, "trans_accel", Range::positive, 1e-3, 100,
                   "m/s^2"),
      TRACKLAB_KEY("firmware", firmware.trans_decel, "trans_decel", Range::positive, 1e-3, 100,
                   "m/s^2"),
      TRACKLAB_KEY("firmware", firmware.rot_accel, "rot_accel", Range::positive, 1e-3, 1000,
                   "rad/s^2"),
      TRACKLAB_KEY("firmware", firmware.rot_decel, "rot_decel", Range::positive, 1e-3, 1000,
                   "rad/s^2"),
      // Ground robots: 20 m/s is 72 km/h; 100 rad/s spins a 0.3 m track at 15 m/s rim speed.
      TRACKLAB_KEY("firmware", firmware.trans_vel_max, "trans_vel_max", Range::positive, 1e-3, 20,
                   "m/s"),
      TRACKLAB_KEY("firmware", firmware.rot_vel_max, "rot_vel_max", Range::positive, 1e-3, 100,
                   "rad/s"),
      TRACKLAB_KEY("firmware", firmware.trans_vel_top, "trans_vel_top", Range::positive, 1e-3, 20,
                   "m/s"),
      TRACKLAB_KEY("firmware", firmware.rot_vel_top, "rot_vel_top", Range::positive, 1e-3, 100,
                   "rad/s"),
      // Command latency: milliseconds (serial) to seconds (a congested radio link); 10 s is lost.
      TRACKLAB_KEY("firmware", firmware.trans_latency, "trans_latency", Range::non_negative, 0, 10,
                   "s"),
      TRACKLAB_KEY("firmware", firmware.rot_latency, "rot_latency", Range::non_negative, 0, 10,
                   "s"),
      // Motor reports every millisecond to every few seconds (ARCOS: 0.1 s).
      TRACKLAB_KEY("firmware", firmware.report_period, "report_period", Range::positive, 1e-3, 10,
                   "s"),
      // Watchdogs from a report period to an hour.
      TRACKLAB_KEY("firmware", firmware.watchdog_timeout, "watchdog_timeout", Range::positive, 1e-3,
                   3600, "s"),
      TRACKLAB_KEY("firmware", firmware.stall_duty, "stall_duty", Range::unit_interval, 0, 1,
                   "fraction of full PWM"),
      TRACKLAB_KEY("firmware", firmware.stall_time, "stall_time", Range::positive, 1e-3, 3600, "s"),
      TRACKLAB_KEY("firmware", firmware.stall_speed, "stall_speed", Range::positive, 1e-6, 10,
                   "m/s"),
      // FOPDT models of a speed loop: gain near 1 (0.01-100 covers any miscalibration), time
      // constant and dead time under 100 s (a loop that slow is not a speed loop).
      TRACKLAB_KEY("models.linear", linear.k, "k", Range::positive, 0.01, 100,
                   "1, speed per commanded speed"),
      TRACKLAB_KEY("models.linear", linear.tau, "tau", Range::positive, 1e-6, 100, "s"),
      TRACKLAB_KEY("models.linear", linear.t0, "t0", Range::non_negative, 0, 100, "s"),
      TRACKLAB_KEY("models.angular", angular.k, "k", Range::positive, 0.01, 100,
                   "1, speed per commanded speed"),
      TRACKLAB_KEY("models.angular", angular.tau, "tau", Range::positive, 1e-6, 100, "s"),
      TRACKLAB_KEY("models.angular", angular.t0, "t0", Range::non_negative, 0, 100, "s"),
      // Physics steps: 100 Hz (the World's 10 ms ceiling) to 100 kHz.
      TRACKLAB_KEY("physics", physics.rate, "rate", Range::positive, 100, 1e5, "Hz"),
      TRACKLAB_KEY("physics", physics.solver_iterations, "solver_iterations", Range::positive, 1,
                   1000, "sweeps per step"),
      TRACKLAB_KEY("physics", physics.solver_residual, "solver_residual", Range::non_negative, 0, 1,
                   "squared impulse residual"),
      // A gap of 10 cm is no contact any step could close; 0 keeps Bullet's every-point rows.
      TRACKLAB_KEY("physics", physics.contact_threshold, "contact_threshold", Range::non_negative,
                   0, 0.1, "m"),
  };
  return keys;
}

// What a value outside the key's plausible range should have been, or "" if inside.
std::string plausibility(double v, const NumberKey& k) {
  if (v >= k.lo && v <= k.hi) return {};
  return "expected a value in the plausible range [" + format_number(k.lo) + ", " +
         format_number(k.hi) + "] " + k.unit + ", got " + format_number(v);
}

#undef TRACKLAB_KEY

// Reads every numeric key of one section from its map, then refuses any key left over.
void read_section(MapReader m, const std::string& section, RobotProfile& p) {
  for (const NumberKey& k : number_keys())
    if (section == k.section) {
      const double v = m.number(k.key, k.range, k.unit);
      if (const std::string why = plausibility(v, k); !why.empty()) m.fail_key(k.key, why);
      k.ref(p) = v;
    }
  m.finish();
}

// What is wrong with a physics section ("" if nothing), and the key it is about.
std::string physics_problem(const PhysicsParams& ph, const FirmwareParams& fw, std::string& key) {
  auto one_of = [&](const std::string& v, const char* k,
                    std::initializer_list<const char*> ok) -> std::string {
    std::string list;
    for (const char* o : ok) {
      if (v == o) return "";
      list += (list.empty() ? "" : ", ") + std::string(o);
    }
    key = k;
    return "expected one of " + list + ", got '" + v + "'";
  };
  if (!std::isfinite(ph.rate) || !(ph.rate >= 100))
    return key = "rate", "expected a number >= 100 (Hz)";
  if (!(ph.solver_iterations >= 1 && ph.solver_iterations <= 1000) ||
      ph.solver_iterations != std::floor(ph.solver_iterations))
    return key = "solver_iterations", "expected a whole number in [1, 1000]";
  if (!(ph.solver_residual >= 0) || !std::isfinite(ph.solver_residual))
    return key = "solver_residual", "expected a non-negative number";
  if (!(ph.contact_threshold >= 0) || !std::isfinite(ph.contact_threshold))
    return key = "contact_threshold", "expected a non-negative number (m)";
  for (const std::string& why :
       {one_of(ph.wheel_contact, "wheel_contact", {"cylinder", "sphere"}),
        one_of(ph.friction, "friction", {"cone", "box", "single"}),
        one_of(ph.caster_friction, "caster_friction", {"motor", "torque"})})
    if (!why.empty()) return why;
  // At least one physics step per servo tick; a rate that is no whole multiple (333 or 500 Hz
  // against 200 Hz) delays each tick to the end of its step (sim/physics/sim_robot.hpp).
  if (ph.rate < fw.servo_rate * (1 - 1e-9))
    return key = "rate", "expected at least firmware.servo_rate (" + format_number(fw.servo_rate) +
                             " Hz), got " + format_number(ph.rate) + " Hz";
  // The motor report (and a host's control period of the same length) must be whole steps:
  // 333 Hz makes 0.1 s 33.3 steps.
  const double r = ph.rate * fw.report_period;
  if (std::abs(r - std::round(r)) > 1e-9 * r)
    return key = "rate", "expected a whole number of steps per firmware.report_period (" +
                             format_number(fw.report_period) + " s), got " +
                             format_number(ph.rate) + " Hz";
  return "";
}

// The physics section: its numbers from the key table, then its three choices by name.
void read_physics(MapReader m, RobotProfile& p) {
  for (const NumberKey& k : number_keys())
    if (std::string("physics") == k.section) {
      // Optional in the section: a section written without it keeps Bullet's default.
      if (std::string("contact_threshold") == k.key && !m.has(k.key)) continue;
      const double v = m.number(k.key, k.range, k.unit);
      if (const std::string why = plausibility(v, k); !why.empty()) m.fail_key(k.key, why);
      k.ref(p) = v;
    }
  p.physics.wheel_contact = m.string("wheel_contact");
  p.physics.friction = m.string("friction");
  p.physics.caster_friction = m.string("caster_friction");
  std::string key;
  if (const std::string why = physics_problem(p.physics, p.firmware, key); !why.empty())
    m.fail_key(key, why);
  m.finish();
}

}  // namespace

void validate(const PhysicsParams& physics, const FirmwareParams& firmware,
              const std::string& where) {
  std::string key;
  if (const std::string why = physics_problem(physics, firmware, key); !why.empty())
    throw std::runtime_error(where + ": physics." + key + ": " + why);
}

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

std::vector<std::string> profile_number_keys() {
  std::vector<std::string> out;
  for (const NumberKey& k : number_keys()) out.push_back(std::string(k.section) + "." + k.key);
  return out;
}

void set_profile_number(RobotProfile& p, const std::string& path, double value) {
  auto bad = [&](const std::string& what) { throw std::invalid_argument(path + ": " + what); };
  const std::size_t dot = path.rfind('.');
  const std::string section = dot == std::string::npos ? "" : path.substr(0, dot);
  const std::string key = dot == std::string::npos ? path : path.substr(dot + 1);
  std::string section_keys, sections;
  for (const NumberKey& k : number_keys()) {
    if (section == k.section && key == k.key) {
      if (!std::isfinite(value)) bad("expected a finite number (" + std::string(k.unit) + ")");
      if (const char* want = range_violation(value, k.range))
        bad(std::string("expected ") + want + " (" + k.unit + "), got " + format_number(value));
      if (const std::string why = plausibility(value, k); !why.empty()) bad(why);
      k.ref(p) = value;
      if (&k.ref(p) == &p.motor.battery_voltage) p.firmware.battery_voltage = value;
      return;
    }
    if (section == k.section)
      section_keys += (section_keys.empty() ? "" : ", ") + std::string(k.key);
    if (sections.find(k.section) == std::string::npos)
      sections += (sections.empty() ? "" : ", ") + std::string(k.section);
  }
  if (!section_keys.empty())
    bad("unknown key of the robot profile's " + section + " (expected one of " + section_keys +
        ")");
  bad("unknown key of the robot profile (expected SECTION.KEY, SECTION one of " + sections + ")");
}

RobotProfile load_profile(const std::filesystem::path& file) {
  const std::string name = file.string();
  const std::optional<std::string> text = read_yaml_file(file);
  if (!text) throw std::runtime_error(name + ": cannot open robot profile");
  YAML::Node root;
  try {
    root = load_yaml(*text, name);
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
  // One drive joint per side (left_wheel_joint) or a group driven together (left_wheel_joints).
  for (const char* side : {"left", "right"}) {
    const std::string one = std::string(side) + "_wheel_joint", many = one + "s";
    if (top.has(one) && top.has(many))
      top.fail_key(many, "give " + one + " or " + many + ", not both");
    auto& list = side[0] == 'l' ? p.left_wheel_joints : p.right_wheel_joints;
    list = top.has(many) ? top.strings(many) : std::vector<std::string>{top.string(one)};
    for (size_t i = 0; i < list.size(); ++i)
      for (size_t k = 0; k < i; ++k)
        if (list[i] == list[k]) top.fail_key(many, "joint '" + list[i] + "' is listed twice");
    (side[0] == 'l' ? p.left_wheel_joint : p.right_wheel_joint) = list.front();
  }
  for (const auto& l : p.left_wheel_joints)
    for (const auto& r : p.right_wheel_joints)
      if (l == r)
        throw std::runtime_error(name + ": joint '" + l + "' drives both the left and right side");
  if (top.has("package_path"))
    for (const std::string& dir : top.strings("package_path"))
      p.package_path.push_back(file.parent_path() / dir);
  if (top.has("contact")) {
    MapReader contact = top.map("contact");
    for (const std::string& link : contact.keys()) {
      MapReader c = contact.map(link);
      LinkContact lc;
      auto opt = [&](const char* key, Range range, double hi, const char* unit) {
        std::optional<double> v;
        if (c.has(key)) {
          v = c.number(key, range, unit);
          if (*v > hi)
            c.fail_key(key, "expected at most " + format_number(hi) + " " + unit + ", got " +
                                format_number(*v));
        }
        return v;
      };
      lc.friction = opt("friction", Range::non_negative, 10, "Coulomb coefficient");
      lc.rolling_friction = opt("rolling_friction", Range::non_negative, 1, "m");
      lc.restitution = opt("restitution", Range::non_negative, 1, "0..1");
      lc.stiffness = opt("stiffness", Range::positive, 1e12, "N/m");
      lc.damping = opt("damping", Range::non_negative, 1e9, "N s/m");
      if (lc.damping && !lc.stiffness) c.fail_key("damping", "needs stiffness beside it");
      c.finish();
      p.contact[link] = lc;
    }
    contact.finish();
  }
  read_section(top.map("motor"), "motor", p);
  read_section(top.map("firmware"), "firmware", p);
  p.firmware.battery_voltage = p.motor.battery_voltage;
  MapReader models = top.map("models");
  read_section(models.map("linear"), "models.linear", p);
  read_section(models.map("angular"), "models.angular", p);
  models.finish();
  // physics: is optional: a profile written for another robot (`robot init`, robots/burger)
  // without one gets PhysicsParams' defaults, the most accurate settings (1 kHz, cone friction,
  // caster joint motors), which every physics test passes at.
  std::optional<MapReader> physics;
  if (top.has("physics")) physics.emplace(top.map("physics"));
  top.finish();
  validate(p.firmware, name);
  // After the firmware: the physics rate is checked against its servo rate (read_physics checks
  // a section it reads, naming the line; the defaults are checked here).
  if (physics)
    read_physics(*physics, p);
  else
    validate(p.physics, p.firmware, name);
  return p;
}

}  // namespace tracklab
