// The DC motor + gearbox model against its equations, and driving a lifted wheel in Bullet: the
// spin-up follows the first-order response the motor constants and the wheel inertia (with the
// reflected rotor inertia) predict.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "sim/physics/urdf_multibody.hpp"
#include "sim/physics/world.hpp"
#include "sim/robot/motor.hpp"
#include "tests/physics/physics_util.hpp"

namespace tracklab {
namespace {

MotorParams round_motor() {
  MotorParams p;
  p.battery_voltage = 12;
  p.resistance = 1;
  p.torque_constant = 0.02;
  p.gear_ratio = 50;
  p.gear_efficiency = 0.8;
  p.current_limit = 5;
  p.rotor_inertia = 1e-5;
  p.viscous_friction = 0.001;
  return p;
}

TEST(SimPhysicsMotor, TorqueFollowsTheMotorEquations) {
  const Motor m(round_motor());
  // duty 0.5, 4 rad/s: V = 6, back-EMF 0.02 x 50 x 4 = 4 V, i = 2 A,
  // torque = 0.02 x 2 x 50 x 0.8 - 0.001 x 4 = 1.596 N m.
  auto o = m.torque(0.5, 4);
  EXPECT_DOUBLE_EQ(o.voltage, 6);
  EXPECT_NEAR(o.current, 2, 1e-12);
  EXPECT_NEAR(o.torque, 1.596, 1e-12);
  // Stalled at full duty: 12 A wanted, 5 A allowed -> 0.02 x 5 x 50 x 0.8 = 4 N m; and reversed.
  EXPECT_NEAR(m.torque(1, 0).torque, 4.0, 1e-12);
  EXPECT_NEAR(m.torque(-1, 0).torque, -4.0, 1e-12);
  EXPECT_NEAR(m.torque(1, 0).current, 5.0, 1e-12);
  // Duty beyond full scale is full scale.
  EXPECT_DOUBLE_EQ(m.torque(2, 1).torque, m.torque(1, 1).torque);
  // Zero duty on a turning wheel brakes: i = -0.02 x 50 x 3 / 1 = -3 A -> -2.4 - 0.003 N m.
  EXPECT_NEAR(m.torque(0, 3).torque, -2.403, 1e-12);
  // At the no-load speed 12 / (0.02 x 50) = 12 rad/s only the viscous term is left.
  EXPECT_NEAR(m.torque(1, 12).torque, -0.012, 1e-12);
  // Reflected inertia 1e-5 x 50^2.
  EXPECT_NEAR(m.reflected_inertia(), 0.025, 1e-15);
}

TEST(SimPhysicsMotor, BadConstantsNamed) {
  for (const char* key : {"resistance", "torque_constant", "gear_ratio", "gear_efficiency",
                          "current_limit", "battery_voltage"}) {
    MotorParams p = round_motor();
    const std::string k = key;
    double& v = k == "resistance"        ? p.resistance
                : k == "torque_constant" ? p.torque_constant
                : k == "gear_ratio"      ? p.gear_ratio
                : k == "gear_efficiency" ? p.gear_efficiency
                : k == "current_limit"   ? p.current_limit
                                         : p.battery_voltage;
    for (double bad : {0.0, -1.0, std::nan("")}) {
      v = bad;
      try {
        Motor m(p);
        ADD_FAILURE() << key << " = " << bad << " accepted";
      } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      }
    }
  }
}

TEST(SimPhysicsMotor, LiftedWheelSpinsUpWithTheMotorTimeConstant) {
  // The Pioneer on a stand: fixed base 1 m up, the left wheel driven by the round motor at
  // duty 0.3 through addJointTorque, the rotor inertia added as armature on the joint.
  const MotorParams mp = round_motor();
  const Motor motor(mp);
  WorldParams wp;
  World world(wp);
  MultiBodyOptions opt;
  opt.fixed_base = true;
  opt.base_pose.translation() = Eigen::Vector3d(0, 0, 1);
  opt.joint_armature["left_wheel_joint"] = motor.reflected_inertia();
  UrdfMultiBody robot(world, load_urdf(test::pioneer_urdf()), opt);
  const int j = robot.model().joint_index("left_wheel_joint");
  // J = wheel's own 0.00190125 (URDF) + 0.025 reflected. Torque-speed line:
  // tau = k n eta (V - k n w) / R - b w = 0.8 V - (0.8 + 0.001) w  (k n = 1, eta = 0.8, R = 1).
  // So w_ss = 0.8 x 3.6 / 0.801 and the time constant J / 0.801.
  const double duty = 0.3, V = duty * 12;
  const double J = 0.00190125 + 0.025, slope = 0.8 + 0.001;
  const double w_ss = 0.8 * V / slope, tc = J / slope;
  world.add_pre_step([&](std::int64_t) {
    robot.add_joint_torque(j, motor.torque(duty, robot.joint_velocity(j)).torque);
  });
  double max_err = 0;
  for (int k = 1; k <= 400; ++k) {  // 0.4 s = 12 time constants: e^-12 is below 1e-5
    world.step();
    const double t = world.time();
    const double expected = w_ss * (1 - std::exp(-t / tc));
    max_err = std::max(max_err, std::abs(robot.joint_velocity(j) - expected));
  }
  // The 1 kHz explicit torque (computed from the speed at the step's start) lags the continuous
  // solution by about dt / tc = 3 % of the rate of change early on; 1 % of w_ss covers it.
  // Without the armature the time constant would be 14x shorter and fail this by far.
  EXPECT_LT(max_err, 0.01 * w_ss);
  EXPECT_NEAR(robot.joint_velocity(j), w_ss, 0.001 * w_ss);
}

}  // namespace
}  // namespace tracklab
