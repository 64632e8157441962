// A robot profile (robots/<robot>/profile.yaml): which joints drive, the drive train and the
// firmware's parameters, all in SI. Loading validates every key; errors name the key path.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace tracklab {

// DC motor + gearbox of one wheel (both wheels share it).
struct MotorParams {
  double battery_voltage = 12.0;  // V, nominal pack voltage
  double resistance = 0;          // ohm, armature
  double torque_constant = 0;     // N m / A (= back-EMF constant in V s / rad)
  double gear_ratio = 0;          // motor turns per wheel turn
  double gear_efficiency = 1;     // 0..1
  double current_limit = 0;       // A, the drive's limit
  double rotor_inertia = 0;       // kg m^2 at the motor shaft (reflected through gear_ratio^2)
  double viscous_friction = 0;    // N m s / rad at the wheel
};

// The microcontroller: velocity loops, profiles, timing, odometry, safety.
struct FirmwareParams {
  // What the firmware believes of the geometry (may differ from the URDF: systematic odometry
  // error).
  double wheel_radius_left = 0, wheel_radius_right = 0;  // m
  double wheel_separation = 0;                           // m
  double encoder_ticks_per_rev = 0;  // ticks per wheel revolution (encoder lines x 4 x gearing)

  double servo_rate = 0;          // Hz, per-wheel PID rate
  double kp = 0, ki = 0, kd = 0;  // PID on wheel rim speed: duty per m/s, per m, per m/s^2
  double max_duty = 1.0;          // PWM limit, 0..1

  double trans_accel = 0, trans_decel = 0;  // m/s^2, profile limits
  double rot_accel = 0, rot_decel = 0;      // rad/s^2
  double trans_vel_max = 0;                 // m/s, settable maximum (SETV)
  double rot_vel_max = 0;                   // rad/s, settable maximum (SETRV)
  double trans_vel_top = 0;                 // m/s, absolute maximum
  double rot_vel_top = 0;                   // rad/s, absolute maximum

  double trans_latency = 0;       // s, command arrival to the profile generator, linear channel
  double rot_latency = 0;         // s, same for the rotational channel
  double report_period = 0.1;     // s, motor report cycle
  double watchdog_timeout = 2.0;  // s, no command for this long halts motion

  double stall_duty = 1.0;    // duty magnitude counted as pushing hard (StallVal)
  double stall_time = 0.5;    // s at stall_duty with the wheel not turning -> stall flag
  double stall_speed = 0.01;  // m/s, rim speed below which a pushed wheel counts as not turning

  double battery_voltage = 12.0;  // V reported until Firmware::set_battery (loader: motor's)
};

// A link's contact material (profile `contact: {LINK: {...}}`), over the URDF's <gazebo> values.
struct LinkContact {
  std::optional<double> friction;          // Coulomb coefficient, times the floor's
  std::optional<double> rolling_friction;  // m
  std::optional<double> restitution;       // 0..1
  std::optional<double> stiffness;         // N/m
  std::optional<double> damping;           // N s/m (with stiffness)
};

// How the robot is simulated: the physics step and the contact solver's settings,
// chosen by bench_physics_accuracy so every physics test's figure stays inside its tolerance.
struct PhysicsParams {
  double rate = 1000;             // Hz, physics steps per second; at least servo_rate
  double solver_iterations = 10;  // sequential-impulse sweeps per step, a whole number >= 1
  double solver_residual = 0;     // stop sweeping below this squared residual (0: never early)
  // m: contact points farther apart than this get no solver rows (0: every point, Bullet's way)
  double contact_threshold = 0;
  std::string wheel_contact = "cylinder";  // drive and caster wheels: cylinder | sphere
  std::string friction = "cone";           // cone | box (two directions) | single (one direction)
  std::string caster_friction = "motor";   // motor (a joint-motor row) | torque (explicit)
};

struct RobotProfile {
  std::filesystem::path file;  // where it was loaded from
  std::filesystem::path urdf;  // resolved against the profile's folder
  // The first drive joint of each side (left_wheel_joint, or left_wheel_joints' first).
  std::string left_wheel_joint, right_wheel_joint;
  // Every drive joint of each side, driven together (skid steer: `left_wheel_joints: [a, b]`).
  std::vector<std::string> left_wheel_joints, right_wheel_joints;
  std::map<std::string, LinkContact> contact;  // optional `contact:` by link name
  // Optional `package_path:` folders for package:// meshes, resolved against the profile's folder.
  std::vector<std::filesystem::path> package_path;
  MotorParams motor;
  FirmwareParams firmware;
  // The robot's reduced-order models, as the controllers read them (identified defaults).
  struct Fopdt {
    double k = 1, tau = 0, t0 = 0;  // 1, s, s
  } linear, angular;
  PhysicsParams physics;  // the profile's physics: section; without one, the defaults above
};

// Throws std::runtime_error "FILE:LINE:COL: KEY.PATH: what was expected" on any bad input
// (unknown or missing key, wrong type, NaN/inf, out of range, missing file, malformed YAML).
RobotProfile load_profile(const std::filesystem::path& file);

// Checks the physics section's choices and that its rate is at least the servo rate;
// throws "WHERE: physics.KEY: ...".
void validate(const PhysicsParams& physics, const FirmwareParams& firmware,
              const std::string& where);

// Checks ranges and consistency of firmware parameters built in code; throws "WHERE: KEY: ...".
void validate(const FirmwareParams& params, const std::string& where);

// The dotted path of every numeric key a profile file holds, in file order: "motor.<key>",
// "firmware.<key>", "models.linear.<key>", "models.angular.<key>", "physics.<key>".
std::vector<std::string> profile_number_keys();

// Sets one numeric key of a loaded profile with the range check load_profile applies to the file
// (motor.battery_voltage also sets the voltage the firmware reports). Cross-key consistency is
// left to validate() once every override is in. Throws std::invalid_argument "PATH: what": an
// unknown path lists the keys of its section (or the sections), a bad value the expected range.
void set_profile_number(RobotProfile& profile, const std::string& path, double value);

}  // namespace tracklab
