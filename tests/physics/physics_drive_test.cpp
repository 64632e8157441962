// The simulated Pioneer driven through the Backend interface: speed tracking, turning in place,
// odometry drift, wheel slip against floor friction, determinism, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include "sim/core/angle.hpp"
#include "sim/physics/sim_backend.hpp"
#include "sim/physics/world.hpp"
#include "tests/physics/physics_util.hpp"
#include "tests/support/expect_error.hpp"

namespace tracklab {
namespace {

RobotProfile pioneer() {
  return load_profile(test::pioneer_profile());
}

// Commands every 0.1 s (the Pioneer's report period) like a host would; returns nothing, the
// caller samples what it needs through `each` after every period.
template <typename F>
void drive(SimBackend& sim, Twist2 cmd, double seconds, F&& each) {
  const int periods = static_cast<int>(std::lround(seconds / 0.1));
  for (int k = 0; k < periods; ++k) {
    sim.write(cmd);
    sim.advance(0.1);
    each();
  }
}
void drive(SimBackend& sim, Twist2 cmd, double seconds) {
  drive(sim, cmd, seconds, [] {});
}

TEST(SimPhysicsDrive, StandsStillWithoutCommand) {
  SimBackend sim(pioneer());
  const Pose2 p0 = sim.pose();
  sim.advance(2.0);
  // Dropped onto its wheels at exactly wheel-radius height: contacts settle by well under a mm.
  EXPECT_NEAR(sim.pose().x, p0.x, 1e-3);
  EXPECT_NEAR(sim.pose().y, p0.y, 1e-3);
  EXPECT_NEAR(sim.twist().v, 0, 1e-3);
  EXPECT_NEAR(sim.robot().body().base_pose().translation().z(), 0.0975, 1e-3);
}

TEST(SimPhysicsDrive, SettlesAtCommandedSpeed) {
  SimBackend sim(pioneer());
  drive(sim, {0.3, 0}, 4.0);  // 1 s ramp at 0.3 m/s^2 plus latency and loop transient
  double sum = 0, worst = 0;
  int n = 0;
  drive(sim, {0.3, 0}, 2.0, [&] {
    const double v = sim.twist().v;
    sum += v;
    worst = std::max(worst, std::abs(v - 0.3));
    ++n;
  });
  const double mean = sum / n;
  RecordProperty("settled_speed", std::to_string(mean));
  // The issue's tolerance: 0.3 m/s +- 2 % of ground-truth speed, for every sample.
  EXPECT_NEAR(mean, 0.3, 0.006);
  EXPECT_LT(worst, 0.006);
  // The report (encoders) agrees with the truth on a grippy floor: same 2 %.
  EXPECT_NEAR(sim.read().twist.v, 0.3, 0.006);
  EXPECT_NEAR(sim.twist().w, 0, 0.01);
}

TEST(SimPhysicsDrive, TurnsInPlaceAtCommandedRate) {
  SimBackend sim(pioneer());
  const double w = 0.5;
  drive(sim, {0, w}, 2.0);  // 0.29 s ramp at 100 deg/s^2, rot latency, loop transient
  const Pose2 a = sim.pose();
  const Eigen::Vector3d start = sim.robot().body().base_pose().translation();
  double max_offset = 0;
  double unwrapped = 0, prev = a.theta;
  drive(sim, {0, w}, 4.0, [&] {
    const Pose2 p = sim.pose();
    unwrapped += wrap_to_pi(p.theta - prev);
    prev = p.theta;
    max_offset = std::max(max_offset, std::hypot(p.x - start.x(), p.y - start.y()));
  });
  const double rate = unwrapped / 4.0;
  RecordProperty("turn_rate", std::to_string(rate));
  RecordProperty("axle_offset_m", std::to_string(max_offset));
  // 3 %: the wheels track their rim set-points to the PID's precision; the rest is the effective
  // track of the tyres' contacts against the firmware's 0.33 m belief.
  EXPECT_NEAR(rate, w, 0.03 * w);
  // The axle centre is the rotation centre of a diff drive: it stays put to a few mm (the caster
  // drags it slightly).
  EXPECT_LT(max_offset, 0.003);
}

TEST(SimPhysicsDrive, OdometryDriftSmallOnGrippyFloor) {
  SimBackend sim(pioneer());
  // 10 m straight at 0.3 m/s: 1 s ramp up, ~33 s cruise.
  double travelled = 0;
  Pose2 last = sim.pose();
  while (travelled < 10.0) {
    drive(sim, {0.3, 0}, 0.1);
    const Pose2 p = sim.pose();
    travelled += std::hypot(p.x - last.x, p.y - last.y);
    last = p;
  }
  drive(sim, {0, 0}, 3.0);  // stop, let the last report come in
  const RobotReport r = sim.read();
  const Pose2 truth = sim.pose();
  const double err = std::hypot(r.odom.x - truth.x, r.odom.y - truth.y);
  RecordProperty("drift_m", std::to_string(err));
  RecordProperty("heading_err_rad", std::to_string(wrap_to_pi(r.odom.theta - truth.theta)));
  // Bound 2 cm over 10 m (0.2 %): on a grippy floor the only error sources are the tyres'
  // effective rolling radius against the firmware's 0.0975 m (contact sinks a fraction of a mm,
  // 0.1 mm is 0.1 %), 1 mm report quantisation and tick flooring (13 um per tick).
  EXPECT_LT(err, 0.02);
  EXPECT_LT(std::abs(wrap_to_pi(r.odom.theta - truth.theta)), 0.01);
}

// Peak slip ratio |rim speed - ground speed| / rim speed over a hard launch to 1 m/s.
double peak_slip(double floor_friction) {
  SimOptions opt;
  opt.world.floor.friction = floor_friction;
  SimBackend sim(pioneer(), opt);
  // 2 m/s^2 asks 9 kg x 2 = 18 N of the tyres. The drive wheels carry m g (0.211 - 0.06) / 0.211
  // = 63 N at rest (COM 0.06 m behind the axle, caster contact 0.211 m behind), less the load
  // transfer to the caster m a h / 0.211 = 13 N (COM 0.1575 m above the floor): 50 N.
  // Grippy (0.9): 45 N of traction > 18 N, no slip. Slippery (0.1): 5 N < 18 N, must slip.
  // (At 4 m/s^2 the transfer is 27 N and even the grippy floor slips, as a real Pioneer would.)
  sim.robot().firmware().set_accelerations(2.0, 2.0, 10.0, 10.0);
  double peak = 0;
  for (int k = 0; k < 150; ++k) {  // 1.5 s in 10 ms slices
    sim.write({1.0, 0});
    sim.advance(0.01);
    const double rim = 0.5 * (sim.robot().wheel_speed_left() * sim.robot().wheel_radius_left() +
                              sim.robot().wheel_speed_right() * sim.robot().wheel_radius_right());
    if (rim > 0.05) peak = std::max(peak, std::abs(rim - sim.twist().v) / rim);
  }
  return peak;
}

TEST(SimPhysicsDrive, HardLaunchSlipsOnSlipperyFloorOnly) {
  const double slippery = peak_slip(0.1);
  const double grippy = peak_slip(0.9);
  RecordProperty("slip_slippery", std::to_string(slippery));
  RecordProperty("slip_grippy", std::to_string(grippy));
  // Slippery: the wheels spin up far faster than the body can follow (> 30 % slip ratio).
  EXPECT_GT(slippery, 0.3);
  // Grippy: rolling without slip; 2 % leaves room for contact compliance and transients.
  EXPECT_LT(grippy, 0.02);
}

TEST(SimPhysicsDrive, CasterTrailsTheMotion) {
  SimBackend sim(pioneer());
  const UrdfMultiBody& body = sim.robot().body();
  const int swivel = body.model().joint_index("caster_swivel_joint");
  drive(sim, {0.3, 0}, 3.0);
  // Driving forward the caster wheel trails behind its swivel: it stays at its rest angle.
  EXPECT_NEAR(wrap_to_pi(body.joint_position(swivel)), 0, 0.05);
  drive(sim, {0, 0}, 2.0);
  drive(sim, {-0.3, 0}, 5.0);
  // Reversed, a trailing caster must swing round half a turn to trail again; the swivel's
  // Coulomb friction only slows that. 0.1 rad: it keeps hunting slightly at this speed.
  EXPECT_NEAR(std::abs(wrap_to_pi(body.joint_position(swivel))), std::numbers::pi, 0.1);
  EXPECT_LT(sim.twist().v, -0.25);
}

TEST(SimPhysicsDrive, TwoRobotsShareOneWorld) {
  World world;
  SimRobotOptions left, right;
  left.start = {0, 0, 0};
  right.start = {0, 2, 0};
  SimRobot a(world, pioneer(), left);
  SimRobot b(world, pioneer(), right);
  for (int k = 0; k < 30; ++k) {  // commands every 0.1 s: the watchdog halts after 2 s without
    a.firmware().command(world.time(), {0.3, 0});
    b.firmware().command(world.time(), {0, 0.5});
    for (int n = 0; n < 100; ++n) world.step();
  }
  // 3 s: a's 0.3 m/s after latency and a 1 s ramp covers about 0.3 x (3 - 0.05 - 0.5) = 0.73 m;
  // b turns in place at 0.5 rad/s after its 0.29 s ramp and latency. Each only follows its own.
  EXPECT_NEAR(a.true_pose().x, 0.73, 0.05);
  EXPECT_NEAR(a.true_pose().y, 0, 0.01);
  EXPECT_NEAR(a.true_twist().v, 0.3, 0.006);
  EXPECT_NEAR(b.true_twist().w, 0.5, 0.015);
  EXPECT_NEAR(b.true_pose().x, 0, 0.005);
  EXPECT_NEAR(b.true_pose().y, 2, 0.005);
}

TEST(SimPhysicsDrive, TwoRunsAreBitIdentical) {
  auto run = [] {
    SimBackend sim(pioneer());
    std::vector<double> log;
    for (int k = 0; k < 60; ++k) {
      sim.write({0.3 * std::sin(0.1 * k), 0.6 * std::cos(0.07 * k)});
      sim.advance(0.1);
      const Pose2 p = sim.pose();
      const Twist2 t = sim.twist();
      const RobotReport r = sim.read();
      log.insert(log.end(), {p.x, p.y, p.theta, t.v, t.w, r.t, r.odom.x, r.odom.y, r.odom.theta});
    }
    return log;
  };
  const auto a = run();
  const auto b = run();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
  EXPECT_GT(std::abs(a[a.size() - 9]), 0.01);  // it did move
}

// physics.contact_threshold: a rolling tyre leaves its old contact points in Bullet's manifold,
// rising away from the floor, each with its own solver rows. On a flat floor each round tyre
// touches at one point, so with the threshold the solver sees exactly one point per wheel (two
// drive wheels and the caster's) once the threshold (10 um) is below the first left-behind
// point's rise (the caster wheel rolls 1.5 mm per step at 0.3 m/s and 200 Hz, past its
// manifold's 1.1 mm matching distance: s^2 / 2r = 30 um) and above the live contact's gap
// (within 1 um); without it the old points pile up. A point moving
// away from the floor never takes an impulse, so dropping its rows must not move the robot: the
// two runs agree within 1 mm after 20 s of driving (the drift test allows 20 mm over 10 m).
TEST(SimPhysicsDrive, LiftedContactPointsGetNoSolverRows) {
  auto run = [](double threshold, int& most_points) {
    RobotProfile p = pioneer();
    p.physics.rate = 200;
    p.physics.contact_threshold = threshold;
    SimBackend sim(p);
    most_points = 0;
    for (int k = 0; k < 200; ++k) {
      sim.write({k % 40 < 20 ? 0.3 : 0.15, k % 60 < 30 ? 0.3 : -0.3});
      sim.advance(0.1);
      btDispatcher* d = sim.world().bullet().getDispatcher();
      int points = 0;
      for (int i = 0; i < d->getNumManifolds(); ++i) {
        const btPersistentManifold* m = d->getManifoldByIndexInternal(i);
        for (int c = 0; c < m->getNumContacts(); ++c)
          points += m->getContactPoint(c).getDistance() <= m->getContactProcessingThreshold();
      }
      most_points = std::max(most_points, points);
    }
    return sim.pose();
  };
  int with = 0, without = 0;
  const Pose2 a = run(1e-5, with);
  const Pose2 b = run(0, without);
  EXPECT_EQ(with, 3);
  EXPECT_GT(without, 3);
  EXPECT_GT(std::hypot(a.x, a.y), 2.0);  // it drove
  EXPECT_NEAR(a.x, b.x, 1e-3);
  EXPECT_NEAR(a.y, b.y, 1e-3);
  EXPECT_NEAR(a.theta, b.theta, 1e-3);
}

using test::expect_error;

TEST(SimPhysicsDrive, BadWheelJointName) {
  RobotProfile p = pioneer();
  p.left_wheel_joint = "left_wheel_hinge";
  expect_error([&] { SimBackend sim(p); },
               {"left_wheel_joint 'left_wheel_hinge'", "no such joint"});
}

TEST(SimPhysicsDrive, NonContinuousWheelJoint) {
  RobotProfile p = pioneer();
  std::string urdf = test::read_file(p.urdf);
  const std::string from = R"(name="right_wheel_joint" type="continuous")";
  urdf.replace(urdf.find(from), from.size(), R"(name="right_wheel_joint" type="fixed")");
  p.urdf = test::write_file(test::scratch_dir() / "fixed_wheel.urdf", urdf);
  expect_error([&] { SimBackend sim(p); }, {"right_wheel_joint", "continuous", "fixed"});
  // A real joint that is no wheel: the caster swivel turns about z.
  RobotProfile q = pioneer();
  q.right_wheel_joint = "caster_swivel_joint";
  expect_error([&] { SimBackend sim(q); }, {"caster_swivel_joint", "not lateral"});
}

TEST(SimPhysicsDrive, BadPeriodAndCommand) {
  SimBackend sim(pioneer());
  expect_error([&] { sim.advance(-0.1); }, {"period"});
  expect_error([&] { sim.advance(0); }, {"period"});
  expect_error([&] { sim.advance(std::nan("")); }, {"period"});
  expect_error([&] { sim.advance(1e-5); }, {"physics step"});
  expect_error([&] { sim.write({std::nan(""), 0}); }, {"not finite"});
  EXPECT_EQ(sim.time(), 0.0);  // nothing happened
}

TEST(SimPhysicsDrive, StopHaltsAndDisables) {
  SimBackend sim(pioneer());
  drive(sim, {0.3, 0}, 2.0);
  sim.stop();
  sim.stop();  // idempotent
  sim.advance(2.0);
  EXPECT_NEAR(sim.twist().v, 0, 1e-3);
  EXPECT_FALSE(sim.read().motors_enabled);
}

}  // namespace
}  // namespace tracklab
