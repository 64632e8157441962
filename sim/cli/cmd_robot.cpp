// `tracklab robot init URDF --out PROFILE.yaml` and `tracklab robot check PROFILE.yaml`: from a
// published URDF to a profile, and what the robot does when set on the floor.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "sim/cli/commands.hpp"
#include "sim/cli/options.hpp"
#include "sim/core/atomic_file.hpp"
#include "sim/experiment/identify.hpp"
#include "sim/physics/robot_setup.hpp"
#include "sim/robot/profile.hpp"
#include "sim/session/backends.hpp"
#include "sim/session/robot_check.hpp"

namespace tracklab::cli {

namespace {

namespace fs = std::filesystem;

struct InitArgs {
  std::string urdf, out;
  double top_speed = 0.5;
  bool force = false;
};

struct CheckArgs {
  std::string profile;
  double floor_friction = 0.9;
  bool identify = true;
  double lap_side = 1.0;  // m
};

void init(const InitArgs& a) {
  if (a.out.empty()) throw std::runtime_error("--out: expected the profile file to write");
  const fs::path out(a.out);
  if (fs::is_directory(out))
    throw std::runtime_error("--out " + a.out + ": is a folder; expected FILE.yaml");
  if (fs::exists(out) && !a.force)
    throw std::runtime_error("--out " + a.out + ": exists (give --force to replace it)");
  const UrdfModel model = load_urdf(a.urdf);
  const DriveGeometry g = find_drive_wheels(model);
  // The profile names its URDF relative to its own folder, as the shipped ones do.
  const fs::path dir = fs::absolute(out).parent_path();
  std::error_code ec;
  fs::path ref = fs::relative(fs::absolute(a.urdf), dir, ec);
  if (ec || ref.empty()) ref = fs::absolute(a.urdf);
  AtomicFile file(out);
  file.write(profile_skeleton(model, g, ref.string(), a.top_speed));
  std::printf("%s: robot '%s', %.4g kg\n", a.urdf.c_str(), model.name.c_str(), model.total_mass());
  for (const auto* side : {&g.left, &g.right})
    for (const DriveWheel& w : *side)
      std::printf("  drive wheel %-24s link %-24s radius %.4g m at (%.4g, %.4g, %.4g) m\n",
                  w.joint.c_str(), w.link.c_str(), w.radius, w.x, w.y, w.z);
  std::printf("  wheel radius left %.4g m, right %.4g m, separation %.4g m\n", g.radius_left,
              g.radius_right, g.separation);
  file.commit();
  std::printf("wrote %s (fill in the FILL IN values, then `tracklab robot check %s`)\n",
              a.out.c_str(), a.out.c_str());
}

void check(const CheckArgs& a) {
  if (!std::isfinite(a.floor_friction) || !(a.floor_friction > 0))
    throw std::runtime_error("--floor-friction: expected a number > 0");
  const RobotProfile profile = load_profile(a.profile);
  const StanceReport r = check_stance(profile, a.floor_friction);
  UrdfLoadOptions lo;
  lo.package_path = profile.package_path;
  const DriveGeometry g = find_drive_wheels(load_urdf(profile.urdf, lo));
  int warnings = 0;
  auto warn = [&](const std::string& what) {
    std::printf("warning: %s\n", what.c_str());
    ++warnings;
  };
  std::printf("%s: %s\n", a.profile.c_str(), profile.urdf.string().c_str());
  std::printf("mass       %.4g kg (URDF links summed), %.4g kg in the simulation\n", r.urdf_mass,
              r.bullet_mass);
  std::printf(
      "wheels     radius left %.4g m, right %.4g m, separation %.4g m (URDF); the "
      "firmware believes %.4g, %.4g, %.4g m\n",
      g.radius_left, g.radius_right, g.separation, profile.firmware.wheel_radius_left,
      profile.firmware.wheel_radius_right, profile.firmware.wheel_separation);
  const double deg = 180 / std::numbers::pi;
  std::printf("stance     roll %.2f deg, pitch %.2f deg after settling: %s\n", r.roll * deg,
              r.pitch * deg,
              r.tipped ? "TIPPED (not standing on its wheels)" : "stands on its wheels");
  std::string touching;
  for (const auto& l : r.touching) touching += (touching.empty() ? "" : ", ") + l;
  std::printf("touching   %s\n", touching.empty() ? "(nothing)" : touching.c_str());
  if (r.tipped) {
    std::string off;
    for (const auto& l : r.wheels_off) off += (off.empty() ? "" : ", ") + l;
    throw std::runtime_error(a.profile + ": the robot does not stand on its wheels" +
                             (off.empty() ? std::string() : " (off the floor: " + off + ")") +
                             "; expected every drive wheel on the floor and the body level");
  }
  const double rim = r.no_load_rim_speed;
  if (profile.firmware.trans_vel_top > 0.95 * rim)
    warn("firmware.trans_vel_top " + std::to_string(profile.firmware.trans_vel_top) +
         " m/s: the motor turns the wheel rim at most " + std::to_string(rim) +
         " m/s unloaded (battery / (torque_constant x gear_ratio) x radius): the robot cannot "
         "reach it with the wheel loop in control");
  const double w_rim = profile.firmware.rot_vel_top * 0.5 * profile.firmware.wheel_separation;
  if (w_rim > 0.95 * rim)
    warn("firmware.rot_vel_top " + std::to_string(profile.firmware.rot_vel_top) + " rad/s needs " +
         std::to_string(w_rim) + " m/s at each rim, the motor gives at most " +
         std::to_string(rim) + " m/s");
  std::printf(
      "straight   %.3g s at %.3g m/s: odometry %.4f m ahead, %.4f m aside, %.2f deg; "
      "ground truth %.4f m, %.4f m, %.2f deg\n",
      r.drive_time, 0.5 * profile.firmware.trans_vel_max, r.odom_forward, r.odom_lateral,
      r.odom_heading * deg, r.true_forward, r.true_lateral, r.true_heading * deg);
  std::printf("turn       %.3g s at %.3g rad/s: odometry %.2f deg, ground truth %.2f deg\n",
              r.turn_time, 0.5 * profile.firmware.rot_vel_max, r.odom_turn * deg,
              r.true_turn * deg);
  if (std::abs(r.true_turn - r.odom_turn) > 0.03 * std::abs(r.odom_turn) + 0.01)
    warn("turning on the spot the robot turned " + std::to_string(r.true_turn * deg) +
         " deg where its odometry says " + std::to_string(r.odom_turn * deg) +
         " deg: a caster drags it (the wheels slip); give the caster link a lower friction "
         "in the profile's contact: block (Gazebo's TurtleBot3 uses mu 0.1)");
  const double d_head = std::abs(r.true_heading - r.odom_heading);
  const double d_lat = std::abs(r.true_lateral - r.odom_lateral);
  const double d_fwd = std::abs(r.true_forward - r.odom_forward);
  if (d_head > 0.02 || d_lat > 0.01 || d_fwd > 0.02 * std::abs(r.true_forward) + 0.005)
    warn("on a straight drive the robot went " + std::to_string(d_fwd) + " m further/shorter, " +
         std::to_string(d_lat) + " m aside and turned " + std::to_string(d_head * deg) +
         " deg off what its odometry reports: a caster or a skidding wheel drags it "
         "(see the profile's contact: friction, or the wheel radii)");
  // What the tyres can transmit: the floor's coefficient times the drive tyre's (the profile's
  // contact: block over the URDF's <gazebo> mu, else Bullet's 1), with all the weight on the
  // drive wheels, a bound no profile acceleration may pass without the wheels spinning.
  const UrdfModel urdf = load_urdf(profile.urdf, lo);
  double tyre = 1.0;
  const std::string tyre_link = g.left.front().link;
  if (const int l = urdf.link_index(tyre_link); l >= 0 && urdf.links[l].contact.friction)
    tyre = *urdf.links[l].contact.friction;
  if (auto it = profile.contact.find(tyre_link); it != profile.contact.end() && it->second.friction)
    tyre = *it->second.friction;
  const double grip = a.floor_friction * tyre * 9.81;  // m/s^2
  const FirmwareParams& fw = profile.firmware;
  const double half_track = 0.5 * fw.wheel_separation;
  for (const auto& [name, rim] : {std::pair<std::string, double>{"trans_accel", fw.trans_accel},
                                  {"trans_decel", fw.trans_decel},
                                  {"rot_accel", fw.rot_accel * half_track},
                                  {"rot_decel", fw.rot_decel * half_track}})
    if (rim > grip)
      warn("firmware." + name + " asks the tyres for " + std::to_string(rim) +
           " m/s^2 at the rim; friction " + std::to_string(a.floor_friction) + " x " +
           std::to_string(tyre) + " (floor x tyre) gives at most " + std::to_string(grip) +
           " m/s^2: the wheels will spin or skid at every start and stop");
  // The rotors seen at the wheels: J G^2 each, as a mass J G^2 / r^2 the motors must also move.
  const double r_wheel = 0.5 * (g.radius_left + g.radius_right);
  const int n_wheels = static_cast<int>(g.left.size() + g.right.size());
  const double rotor_mass = n_wheels * profile.motor.rotor_inertia * profile.motor.gear_ratio *
                            profile.motor.gear_ratio / (r_wheel * r_wheel);
  if (rotor_mass > 10 * r.urdf_mass)
    warn("the gearbox makes the rotors weigh like " + std::to_string(rotor_mass) +
         " kg at the rims (motor.rotor_inertia x gear_ratio^2 / radius^2, all wheels), ten times "
         "the robot's " +
         std::to_string(r.urdf_mass) +
         " kg: check motor.rotor_inertia (kg m^2 at the motor "
         "shaft, not at the wheel)");
  // A closed-loop lap: slip at the corners that a straight drive and a turn do not show.
  const double lap_speed = std::min(0.3, 0.5 * fw.trans_vel_max);  // the paper's 0.3 m/s at most
  const session::LapReport lap =
      session::drive_lap(a.profile, a.floor_friction, a.lap_side, lap_speed);
  std::printf(
      "lap        a %.3g m square at %.3g m/s under %s (%.3g s): odometry strays %.4f m from "
      "ground truth at most, %.4f m at the end; tracking error %.4f m at most\n",
      lap.side, lap_speed, lap.controller.c_str(), lap.duration, lap.peak_drift, lap.final_drift,
      lap.peak_tracking);
  if (lap.peak_drift > 0.02 * 4 * lap.side)
    warn("on the lap the robot strayed " + std::to_string(lap.peak_drift) +
         " m from where its odometry put it (more than 2 % of the path): the tyres slip or a "
         "caster drags it; check the tyres' and the caster's friction (the profile's contact: "
         "block) and the profile's accelerations");
  if (a.identify) {
    IdentifyOptions options;
    options.period = profile.firmware.report_period;
    options.v_step = 0.5 * profile.firmware.trans_vel_max;
    options.w_step = 0.5 * profile.firmware.rot_vel_max;
    const auto backend = session::make_sim_backend(profile, a.floor_friction);
    const IdentifyResult id = identify(*backend, options);
    backend->stop();
    std::printf(
        "models     identify (steps v %.3g m/s, w %.3g rad/s, two-point): linear k %.3f "
        "tau %.3f s t0 %.3f s; angular k %.3f tau %.3f s t0 %.3f s\n",
        options.v_step, options.w_step, id.linear.model.k, id.linear.model.tau, id.linear.model.t0,
        id.angular.model.k, id.angular.model.tau, id.angular.model.t0);
    std::printf(
        "           profile: linear k %.3f tau %.3f s t0 %.3f s; angular k %.3f tau %.3f "
        "s t0 %.3f s\n",
        profile.linear.k, profile.linear.tau, profile.linear.t0, profile.angular.k,
        profile.angular.tau, profile.angular.t0);
    if (std::abs(id.linear.model.k - 1) > 0.05 || std::abs(id.angular.model.k - 1) > 0.05)
      warn("identified gains are not 1: the wheel loops do not hold the commanded speeds");
  }
  std::printf("%s\n", warnings ? (std::to_string(warnings) + " warning(s)").c_str() : "ok");
}

}  // namespace

void add_robot_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("robot", "Bring a robot in from its URDF: init, check");
  cmd->require_subcommand(1);
  auto ia = std::make_shared<InitArgs>();
  CLI::App* init_cmd =
      cmd->add_subcommand("init", "Write a commented profile skeleton for a URDF's robot");
  init_cmd->add_option("urdf", ia->urdf, "The robot's URDF (plain URDF; expand xacro first)")
      ->required()
      ->check(CLI::ExistingFile);
  init_cmd->add_option("--out", ia->out, "Profile to write (FILE.yaml)")->required();
  init_cmd->add_option("--top-speed", ia->top_speed, "The robot's top speed, m/s")
      ->capture_default_str();
  init_cmd->add_flag("--force", ia->force, "Replace an existing --out file");
  init_cmd->callback([ia] { init(*ia); });

  auto ca = std::make_shared<CheckArgs>();
  CLI::App* check_cmd = cmd->add_subcommand(
      "check", "Load the robot, settle it on the floor, drive it and identify it");
  check_cmd->add_option("profile", ca->profile, "Robot profile YAML")
      ->required()
      ->check(CLI::ExistingFile);
  check_cmd->add_option("--floor-friction", ca->floor_friction, "Floor Coulomb coefficient")
      ->capture_default_str();
  check_cmd->add_flag("--no-identify{false}", ca->identify, "Skip the identification steps");
  check_cmd->add_option("--lap-side", ca->lap_side, "Side of the closed-loop square lap, m")
      ->check(number_in(0.2, 20))
      ->capture_default_str();
  check_cmd->callback([ca] { check(*ca); });
}

}  // namespace tracklab::cli
