#include "sim/calibrate/replay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "sim/core/angle.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/hardware/arcos/served_robot.hpp"
#include "sim/physics/sim_backend.hpp"
#include "sim/physics/urdf_model.hpp"
#include "sim/serve/served_world.hpp"

namespace tracklab::calibrate {

const char* plant_name(Plant plant) {
  return plant == Plant::firmware ? "firmware" : "bullet";
}

namespace {

std::int64_t whole_steps(double period, double step, const char* plant) {
  const double n = period / step;
  if (std::llround(n) < 1 || std::abs(n - std::llround(n)) > 1e-6)
    throw std::runtime_error(std::string("replay: the log's period (") + std::to_string(period) +
                             " s) is not a whole number of the " + plant + " plant's steps (" +
                             std::to_string(step) + " s)");
  return std::llround(n);
}

SimOptions sim_options(const RobotProfile& profile, const Body& body) {
  SimOptions o;
  o.world.floor.friction = Scenario::World{}.floor_friction;
  o.robot.wheel_radius_scale_left = body.wheel_radius_scale_left;
  o.robot.wheel_radius_scale_right = body.wheel_radius_scale_right;
  o.robot.track_scale = body.track_scale;
  o.robot.body.payload_mass = body.payload_mass;
  o.robot.body.payload_position.x() = body.payload_x;
  o.robot.tyre_friction = body.tyre_friction;
  if (body.caster_friction >= 0) {
    // Every joint but the drive wheels' that the URDF gives friction: the casters.
    UrdfLoadOptions load;
    load.package_path = profile.package_path;
    const UrdfModel m = load_urdf(profile.urdf, load);
    for (const UrdfJoint& j : m.joints) {
      const auto drive = [&](const std::vector<std::string>& side) {
        return std::find(side.begin(), side.end(), j.name) != side.end();
      };
      if (j.type != UrdfJoint::Type::Fixed && j.friction > 0 && !drive(profile.left_wheel_joints) &&
          !drive(profile.right_wheel_joints) && j.name != profile.left_wheel_joint &&
          j.name != profile.right_wheel_joint)
        o.robot.joint_friction[j.name] = body.caster_friction;
    }
  }
  return o;
}

}  // namespace

DriveGeometry drive_geometry(const RobotProfile& profile, const Body& body) {
  const SimOptions o = sim_options(profile, body);
  const SimBackend b(profile, o);
  DriveGeometry g{b.robot().wheel_radius_left(), b.robot().wheel_radius_right(),
                  b.robot().wheel_separation(), 0};
  Body with_casters = body;
  if (with_casters.caster_friction < 0) {
    with_casters.caster_friction = 0;  // marks every caster joint; the URDF's values below
    UrdfLoadOptions load;
    load.package_path = profile.package_path;
    const UrdfModel m = load_urdf(profile.urdf, load);
    for (const auto& [name, f] : sim_options(profile, with_casters).robot.joint_friction)
      g.caster_friction = std::max(g.caster_friction, m.joints[m.joint_index(name)].friction);
  } else {
    g.caster_friction = body.caster_friction;
  }
  return g;
}

std::vector<RobotReport> replay(const RobotProfile& profile, const CommandLog& log, Plant plant,
                                const Body& body, std::vector<Pose2>* truth) {
  if (truth) truth->clear();
  std::vector<RobotReport> out;
  out.reserve(log.rows.size());
  if (plant == Plant::firmware) {
    auto world = session::make_served_world(profile, 1, "firmware");
    arcos::ServedRobot& robot = world->robot(0);
    const std::int64_t n = whole_steps(log.period, world->step_period(), "firmware");
    const arcos::RobotCaps caps = robot.caps();
    for (const LogRow& row : log.rows) {
      out.push_back(robot.report());
      // The backend's clamp to the settable maxima, as SimBackend and ArcosBackend apply it.
      robot.command({std::clamp(row.cmd.v, -caps.trans_vel_max, caps.trans_vel_max),
                     std::clamp(row.cmd.w, -caps.rot_vel_max, caps.rot_vel_max)});
      for (std::int64_t i = 0; i < n; ++i) world->advance();
    }
    return out;
  }
  // make_sim_backend's robot (the scenario's default floor, at the origin) with the body.
  const auto b = std::make_unique<SimBackend>(profile, sim_options(profile, body));
  whole_steps(log.period, b->step_period(), "bullet");
  if (truth) truth->reserve(log.rows.size());
  if (!truth || log.truth.empty()) {
    for (const LogRow& row : log.rows) {
      out.push_back(b->read());
      if (truth) truth->push_back(b->pose());
      b->write(row.cmd);
      b->advance(log.period);
    }
    b->stop();
    return out;
  }
  // The true pose at each measured pose's time, to the physics step: each period advanced in
  // pieces that end on the measurements within it.
  const double dt = b->step_period();
  const std::int64_t per = std::llround(log.period / dt);
  std::size_t next = 0;
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    out.push_back(b->read());
    b->write(log.rows[k].cmd);
    const auto row_step = static_cast<std::int64_t>(k) * per;
    std::int64_t at = row_step;
    const bool last = k + 1 == log.rows.size();
    for (; next < log.truth.size(); ++next) {
      const std::int64_t step = std::llround(log.truth[next].t / dt);
      if (!last && step >= row_step + per) break;
      if (step > at) b->advance(static_cast<double>(step - at) * dt), at = step;
      truth->push_back(b->pose());
    }
    if (!last && at < row_step + per) b->advance(static_cast<double>(row_step + per - at) * dt);
  }
  b->stop();
  return out;
}

void check_log_matches(const CommandLog& log, const RobotProfile& profile) {
  const std::string yaml = log.file.filename() == "excite.csv"
                               ? (log.file.parent_path() / "excite.yaml").string()
                               : log.file.string();
  const FirmwareParams& f = profile.firmware;
  char buf[400];
  if (std::abs(log.period - f.report_period) > 1e-6) {
    std::snprintf(buf, sizeof buf,
                  ": period: %g s, but the profile's robot reports every %g s "
                  "(firmware.report_period of %s): a log of another robot",
                  log.period, f.report_period, profile.file.string().c_str());
    throw std::runtime_error(yaml + buf);
  }
  const auto ticks = log.robot.config.find("ticks_mm");
  if (ticks != log.robot.config.end()) {
    const double expected = std::floor(f.encoder_ticks_per_rev /
                                       (2 * 3.14159265358979323846 * f.wheel_radius_left) / 1000);
    if (std::abs(ticks->second - expected) > 1) {  // the wire rounds either way
      std::snprintf(buf, sizeof buf,
                    ": robot.config.ticks_mm: %g encoder ticks per mm, but the profile's wheels "
                    "and encoders give %g (%s): a log of another robot type (%s %s)",
                    ticks->second, expected, profile.file.string().c_str(), log.robot.type.c_str(),
                    log.robot.subtype.c_str());
      throw std::runtime_error(yaml + buf);
    }
  } else if (log.robot.backend.starts_with("sim:") || log.robot.backend.starts_with("model:")) {
    const std::string robot = profile.urdf.stem().string();
    if (log.robot.name != robot)
      throw std::runtime_error(yaml + ": robot.name: '" + log.robot.name +
                               "', but the profile is of '" + robot + "' (" +
                               profile.file.string() + "): a log of another robot type");
  }
}

Gap sim_to_real_gap(const CommandLog& log, const std::vector<RobotReport>& sim) {
  if (sim.size() != log.rows.size())
    throw std::invalid_argument("sim_to_real_gap: the simulation has another number of rows");
  Gap g;
  for (std::size_t k = 0; k < sim.size(); ++k) {
    const RobotReport& r = log.rows[k].report;
    const RobotReport& s = sim[k];
    g.position += std::pow(s.odom.x - r.odom.x, 2) + std::pow(s.odom.y - r.odom.y, 2);
    g.heading += std::pow(wrap_to_pi(s.odom.theta - r.odom.theta), 2);
    g.v += std::pow(s.twist.v - r.twist.v, 2);
    g.w += std::pow(s.twist.w - r.twist.w, 2);
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, sim.size()));
  return {std::sqrt(g.position / n), std::sqrt(g.heading / n), std::sqrt(g.v / n),
          std::sqrt(g.w / n)};
}

}  // namespace tracklab::calibrate
