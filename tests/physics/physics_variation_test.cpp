// Robot-to-robot variation reaching Bullet: mass and inertia scales, a payload at an offset, the
// true wheel radius against the firmware's belief, and the battery voltage; checked against hand
// calculations from the URDF's documented inertials (robots/pioneer3dx/pioneer3dx.urdf header).
#include <gtest/gtest.h>

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/physics/sim_backend.hpp"
#include "sim/physics/urdf_multibody.hpp"
#include "tests/physics/physics_util.hpp"

namespace tracklab {
namespace {

// The URDF's numbers: base_link 8 kg at (-0.06, 0, 0.06) with a box tensor, two 0.4 kg drive
// wheels and a 0.1 + 0.1 kg caster: 9 kg in all.
constexpr double kBaseMass = 8.0, kTotalMass = 9.0;
constexpr double kBaseComX = -0.06, kBaseComZ = 0.06;
constexpr double kIxx = 0.066667, kIyy = 0.159617, kIzz = 0.183083;

RobotProfile pioneer() {
  return load_profile(test::pioneer_profile());
}

SimBackend make(const RobotProfile& profile, const BodyVariation& body, double wheel_scale = 1,
                double floor_friction = 0.8) {
  SimOptions o;
  o.world.floor.friction = floor_friction;
  o.robot.body = body;
  o.robot.wheel_radius_scale = wheel_scale;
  return SimBackend(profile, o);
}

// The base body's centre of mass in the base link's frame (Bullet's base frame is the COM).
Eigen::Vector3d base_com(SimBackend& sim) {
  const btVector3 c = sim.robot().body().multibody().getBaseWorldTransform().getOrigin();
  return sim.robot().body().base_pose().inverse() * Eigen::Vector3d(c.x(), c.y(), c.z());
}

Eigen::Vector3d base_inertia(SimBackend& sim) {
  const btVector3 i = sim.robot().body().multibody().getBaseInertia();
  return {i.x(), i.y(), i.z()};
}

// Commands `cmd` every 0.1 s (the report period) for `seconds`, calling each() after each period.
template <typename F>
void drive(SimBackend& sim, Twist2 cmd, double seconds, F&& each) {
  for (long k = std::lround(seconds / 0.1); k > 0; --k) {
    sim.write(cmd);
    sim.advance(0.1);
    each();
  }
}

TEST(PhysicsVariation, NoVariationIsTheUrdf) {
  SimBackend sim = make(pioneer(), {});
  EXPECT_NEAR(sim.robot().body().mass(), kTotalMass, 1e-12);
  EXPECT_NEAR(base_com(sim).x(), kBaseComX, 1e-12);
  const Eigen::Vector3d i = base_inertia(sim);
  EXPECT_NEAR(i.x(), kIxx, 1e-12);
  EXPECT_NEAR(i.z(), kIzz, 1e-12);
}

TEST(PhysicsVariation, MassScaleScalesEveryLinksMassAndTensor) {
  BodyVariation v;
  v.mass_scale = 2;
  SimBackend sim = make(pioneer(), v);
  // Bullet's own masses (the rotor armature adds inertia, not mass): 2 x 9 kg.
  EXPECT_NEAR(sim.robot().body().mass(), 2 * kTotalMass, 1e-12);
  EXPECT_NEAR(sim.robot().body().multibody().getBaseMass(), 2 * kBaseMass, 1e-12);
  // Same shape, twice as dense: the tensor doubles, the centre of mass stays.
  const Eigen::Vector3d i = base_inertia(sim);
  EXPECT_NEAR(i.x(), 2 * kIxx, 1e-12);
  EXPECT_NEAR(i.y(), 2 * kIyy, 1e-12);
  EXPECT_NEAR(i.z(), 2 * kIzz, 1e-12);
  EXPECT_NEAR(base_com(sim).x(), kBaseComX, 1e-12);
}

TEST(PhysicsVariation, InertiaScaleLeavesTheMass) {
  BodyVariation v;
  v.inertia_scale = 1.5;
  SimBackend sim = make(pioneer(), v);
  EXPECT_NEAR(sim.robot().body().mass(), kTotalMass, 1e-12);
  const Eigen::Vector3d i = base_inertia(sim);
  EXPECT_NEAR(i.x(), 1.5 * kIxx, 1e-12);
  EXPECT_NEAR(i.z(), 1.5 * kIzz, 1e-12);
}

TEST(PhysicsVariation, PayloadAddsItsMassAtItsOffset) {
  // 3 kg at x = +0.1 m, level with the body's centre of mass (z = 0.06) so the merged tensor
  // stays diagonal and Bullet's principal moments are its diagonal, in order.
  const double m = 3, px = 0.1;
  BodyVariation v;
  v.payload_mass = m;
  v.payload_position = {px, 0, kBaseComZ};
  SimBackend sim = make(pioneer(), v);
  EXPECT_NEAR(sim.robot().body().mass(), kTotalMass + m, 1e-12);
  EXPECT_NEAR(sim.robot().body().multibody().getBaseMass(), kBaseMass + m, 1e-12);
  // Centre of mass: the mass-weighted mean.
  const double c = (kBaseMass * kBaseComX + m * px) / (kBaseMass + m);
  const Eigen::Vector3d com = base_com(sim);
  EXPECT_NEAR(com.x(), c, 1e-12);
  EXPECT_NEAR(com.y(), 0, 1e-12);
  EXPECT_NEAR(com.z(), kBaseComZ, 1e-12);
  // Parallel axes: offsets along x only, so Ixx is unchanged and Iyy, Izz gain sum m d_x^2.
  const double shift = kBaseMass * std::pow(kBaseComX - c, 2) + m * std::pow(px - c, 2);
  const Eigen::Vector3d i = base_inertia(sim);
  EXPECT_NEAR(i.x(), kIxx, 1e-12);
  EXPECT_NEAR(i.y(), kIyy + shift, 1e-12);
  EXPECT_NEAR(i.z(), kIzz + shift, 1e-12);
  // Scales apply to the robot's own links, not to the payload.
  v.mass_scale = 2;
  SimBackend scaled = make(pioneer(), v);
  EXPECT_NEAR(scaled.robot().body().mass(), 2 * kTotalMass + m, 1e-12);
}

TEST(PhysicsVariation, BadVariationIsRefusedNamingTheField) {
  UrdfModel model = load_urdf(test::pioneer_urdf());
  auto message = [&](BodyVariation v) {
    try {
      apply(model, v);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  BodyVariation v;
  v.mass_scale = 0;
  EXPECT_NE(message(v).find("mass_scale"), std::string::npos);
  v = {};
  v.inertia_scale = std::nan("");
  EXPECT_NE(message(v).find("inertia_scale"), std::string::npos);
  v = {};
  v.payload_mass = -1;
  EXPECT_NE(message(v).find("payload.mass"), std::string::npos);
  v = {};
  v.payload_mass = 1;
  v.payload_position.x() = INFINITY;
  EXPECT_NE(message(v).find("payload position"), std::string::npos);
  EXPECT_NEAR(model.total_mass(), kTotalMass, 1e-12);  // refused before touching the model
  EXPECT_THROW(make(pioneer(), {}, 0.0), std::runtime_error);
}

// Straight run: distance by odometry (the firmware's report) against the truth.
struct Distances {
  double odometry = 0, truth = 0;
};
Distances straight(const RobotProfile& profile, double wheel_scale) {
  SimBackend sim = make(profile, {}, wheel_scale);
  // Settle first: with other tyres than the URDF's the body pitches onto its caster (0.009 rad
  // for 2 % smaller), which rolls the axle a little before any command.
  sim.advance(1.0);
  const Pose2 t0 = sim.pose(), o0 = sim.read().odom;
  drive(sim, {0.3, 0}, 7.0, [] {});  // ramp, then ~2 m at 0.3 m/s
  drive(sim, {0, 0}, 2.0, [] {});    // stopped, so both are read at rest
  const Pose2 t1 = sim.pose(), o1 = sim.read().odom;
  return {std::hypot(o1.x - o0.x, o1.y - o0.y), std::hypot(t1.x - t0.x, t1.y - t0.y)};
}

TEST(PhysicsVariation, BelievedWheelRadiusTwoPercentLargeReadsTwoPercentLong) {
  // Odometry integrates wheel angle x believed radius, the floor moves the robot by wheel angle
  // x true radius: the ratio is r_believed / r_true whatever the speed profile. Both routes to
  // the same mismatch: the firmware believing 2 % more, or the true tyres 2 % smaller.
  const Distances nominal = straight(pioneer(), 1);
  RobotProfile believes = pioneer();
  believes.firmware.wheel_radius_left *= 1.02;
  believes.firmware.wheel_radius_right *= 1.02;
  const Distances big_belief = straight(believes, 1);
  const Distances small_tyres = straight(pioneer(), 1 / 1.02);
  RecordProperty("nominal_ratio", std::to_string(nominal.odometry / nominal.truth));
  RecordProperty("belief_ratio", std::to_string(big_belief.odometry / big_belief.truth));
  RecordProperty("tyre_ratio", std::to_string(small_tyres.odometry / small_tyres.truth));
  EXPECT_GT(nominal.truth, 1.8);
  // Tolerance 0.2 %: an encoder tick is 8 um (2 pi 97.5 mm / 76600) and the start/stop slip on a
  // mu = 0.8 floor at 0.3 m/s^2 is tenths of a mm over 2 m; the nominal run shows the remainder.
  EXPECT_NEAR(nominal.odometry / nominal.truth, 1.0, 0.002);
  EXPECT_NEAR(big_belief.odometry / big_belief.truth, 1.02, 0.002);
  EXPECT_NEAR(small_tyres.odometry / small_tyres.truth, 1.02, 0.002);
  // The firmware closes its loop on what it believes: odometry reads the commanded distance,
  // the true robot covers 1/1.02 of it.
  EXPECT_NEAR(big_belief.truth / nominal.truth, 1 / 1.02, 0.002);
  EXPECT_NEAR(big_belief.odometry / nominal.odometry, 1.0, 0.002);
}

// Forward speed over the first second of a full-throttle step, profile limits out of the way.
std::vector<double> launch(const BodyVariation& body) {
  RobotProfile p = pioneer();
  p.firmware.trans_accel = p.firmware.trans_decel = 50;  // the motors, not the profile, limit
  p.firmware.trans_latency = 0;
  // Traction must not be the limit: the drive wheels carry 72 % of the weight (COM 0.06 m behind
  // the axle, caster 0.211 m behind), minus ~30 N shifted to the caster at 4.5 m/s^2 (COM 0.16 m
  // up), ~33 N; the motors push 52.5 N, so mu = 0.8 would slip and mu = 2 holds.
  SimBackend sim = make(p, body, 1, 2.0);
  std::vector<double> v;
  drive(sim, {1.0, 0}, 1.0, [&] { v.push_back(sim.twist().v); });
  return v;
}

TEST(PhysicsVariation, HeavierRobotAtTheSameVoltageAcceleratesNoFaster) {
  BodyVariation heavy;
  heavy.payload_mass = 9;  // doubles the 9 kg robot, at the body's centre of mass
  heavy.payload_position = {kBaseComX, 0, kBaseComZ};
  const std::vector<double> light = launch({}), loaded = launch(heavy);
  ASSERT_EQ(light.size(), loaded.size());
  for (size_t k = 0; k < light.size(); ++k)
    EXPECT_LE(loaded[k], light[k] + 1e-3) << "at " << 0.1 * (k + 1) << " s";
  // While the 4 A current limit holds the torque (k_t I N eta / r = 26.3 N a wheel: back-EMF
  // leaves > 4 A below ~1 m/s), speed grows at F / m_eff with m_eff = m + 2 J / r^2,
  // J = wheel 0.00190 + rotor 7.1e-6 x 38.3^2 = 0.01232 kg m^2: 52.5 N / 11.59 kg = 4.53 m/s^2
  // light, 52.5 N / 20.59 kg = 2.55 m/s^2 loaded. Measured from 0.1 s to 0.2 s, after the
  // command's first servo cycles and before the light robot reaches 1 m/s.
  const double a_light = (light[1] - light[0]) / 0.1, a_loaded = (loaded[1] - loaded[0]) / 0.1;
  RecordProperty("accel_light", std::to_string(a_light));
  RecordProperty("accel_loaded", std::to_string(a_loaded));
  // 5 %: the caster's swivel and rolling friction and the tyres' contact compliance.
  EXPECT_NEAR(a_light, 52.5 / 11.59, 0.05 * 4.53);
  EXPECT_NEAR(a_loaded, 52.5 / 20.59, 0.05 * 2.55);
}

TEST(PhysicsVariation, BatteryVoltageSetsTheTopSpeed) {
  // At full duty the wheel turns until back-EMF meets the pack: omega = V / (k_t N), rim speed
  // V r / (k_t N) = 6 x 0.0975 / (0.0229 x 38.3) = 0.667 m/s at 6 V (1.33 m/s at 12 V).
  RobotProfile p = pioneer();
  p.motor.battery_voltage = p.firmware.battery_voltage = 6;
  SimBackend sim = make(p, {});
  drive(sim, {1.0, 0}, 8.0, [] {});
  double v = 0;
  drive(sim, {1.0, 0}, 1.0, [&] { v = std::max(v, sim.twist().v); });
  const double top = 6 * 0.0975 / (0.0229 * 38.3);
  RecordProperty("top_speed_6V", std::to_string(v));
  // Below it by the drag's voltage drop: viscous 0.002 N m s/rad and caster friction need a few
  // tens of mA through 0.71 ohm, under 1 % of 6 V.
  EXPECT_LT(v, top);
  EXPECT_GT(v, 0.99 * top);
  EXPECT_NEAR(sim.read().battery, 6, 0.1);  // what the firmware reports
}

}  // namespace
}  // namespace tracklab
