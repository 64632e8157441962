// URDF parsing and the URDF -> btMultiBody loader: counts and masses, kinematics against hand
// forward kinematics, dynamics of offset and rotated inertials, and every bad-input error.
#include <gtest/gtest.h>

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "sim/physics/urdf_multibody.hpp"
#include "sim/physics/world.hpp"
#include "tests/physics/physics_util.hpp"
#include "tests/support/expect_error.hpp"

namespace tracklab {
namespace {

using test::pioneer_urdf;
using test::scratch_dir;
using test::write_file;

using test::expect_error;

TEST(SimPhysicsUrdf, PioneerCountsAndMass) {
  const UrdfModel m = load_urdf(pioneer_urdf());
  EXPECT_EQ(m.name, "pioneer3dx");
  // base_link, two drive wheels, caster swivel, caster wheel; one joint per non-root link.
  EXPECT_EQ(m.links.size(), 5u);
  EXPECT_EQ(m.joints.size(), 4u);
  EXPECT_EQ(m.links[0].name, "base_link");
  // Hand sum of the URDF's masses: body 8.0 + wheels 2 x 0.4 + caster 0.1 + 0.1.
  EXPECT_NEAR(m.total_mass(), 9.0, 1e-12);
  for (const char* w : {"left_wheel_joint", "right_wheel_joint"}) {
    const int j = m.joint_index(w);
    ASSERT_GE(j, 0) << w;
    EXPECT_EQ(m.joints[j].type, UrdfJoint::Type::Continuous);
    EXPECT_NEAR(m.joints[j].axis.y(), 1.0, 1e-12);
  }
  // The body is red like the real robot, the tyres black.
  EXPECT_GT(m.links[0].visuals.at(0).rgba[0], 0.5);
  const auto& tyre = m.links[m.link_index("left_wheel")].visuals.at(0);
  EXPECT_EQ(tyre.geometry.type, Geometry::Type::Cylinder);
  EXPECT_LT(tyre.rgba.head<3>().maxCoeff(), 0.1);

  World world;
  UrdfMultiBody body(world, m);
  // Bullet holds the same mass; no link is merged in this URDF (no fixed joints).
  EXPECT_NEAR(body.mass(), 9.0, 1e-12);
  EXPECT_EQ(body.multibody().getNumLinks(), 4);
}

TEST(SimPhysicsUrdf, CheckUrdfToolAccepts) {
  // urdfdom's own checker (liburdfdom-tools, a declared dependency) must pass our URDF.
  const std::string cmd = "check_urdf '" + pioneer_urdf().string() + "' > /dev/null 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

// A fixed-base arm: revolute about z, a fixed child (merged into its parent), a prismatic link.
const char* kArm = R"(<?xml version="1.0"?>
<robot name="arm">
  <link name="base">
    <inertial><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0.1 0 0.2" rpy="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.2 0.01 0" rpy="0.4 0.2 0.1"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0.002" ixz="0" iyy="0.02" iyz="0.001" izz="0.03"/>
    </inertial>
    <collision><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.05 0.05"/></geometry></collision>
  </link>
  <joint name="jf" type="fixed">
    <parent link="l1"/><child link="l1b"/><origin xyz="0.4 0 0" rpy="0 0.5 0"/>
  </joint>
  <link name="l1b">
    <inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <collision><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1b"/><child link="l2"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.2" effort="1" velocity="1"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <visual><geometry><cylinder radius="0.02" length="0.1"/></geometry></visual>
    <collision><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision>
  </link>
</robot>)";

Eigen::Isometry3d xyz_rpy(double x, double y, double z, double r, double p, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  t.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

TEST(SimPhysicsUrdf, LinkPosesMatchHandKinematics) {
  const auto file = write_file(scratch_dir() / "arm.urdf", kArm);
  const UrdfModel m = load_urdf(file);
  ASSERT_EQ(m.links.size(), 4u);
  EXPECT_NEAR(m.total_mass(), 3.8, 1e-12);
  WorldParams wp;
  wp.gravity = Eigen::Vector3d::Zero();
  World world(wp);
  MultiBodyOptions opt;
  opt.fixed_base = true;
  opt.base_pose = xyz_rpy(1, 2, 0.5, 0, 0, 0.7);
  UrdfMultiBody arm(world, m, opt);
  EXPECT_EQ(arm.multibody().getNumLinks(), 2);  // the fixed link is merged into l1
  EXPECT_NEAR(arm.mass(), 3.8, 1e-12);

  const double q1 = 0.9, q2 = 0.07;
  arm.set_joint_state(m.joint_index("j1"), q1, 0);
  arm.set_joint_state(m.joint_index("j2"), q2, 0);
  // URDF semantics by hand: parent * origin * motion about/along the axis.
  const Eigen::Isometry3d base = opt.base_pose;
  const Eigen::Isometry3d l1 = base * xyz_rpy(0.1, 0, 0.2, 0, 0, 0.3) * xyz_rpy(0, 0, 0, 0, 0, q1);
  const Eigen::Isometry3d l1b = l1 * xyz_rpy(0.4, 0, 0, 0, 0.5, 0);
  const Eigen::Isometry3d l2 = l1b * xyz_rpy(0, 0, 0.05, 0, 0, 0) * xyz_rpy(q2, 0, 0, 0, 0, 0);
  const Eigen::Isometry3d expected[] = {base, l1, l1b, l2};
  for (int i = 0; i < 4; ++i) {
    const int li = m.link_index(i == 0 ? "base" : i == 1 ? "l1" : i == 2 ? "l1b" : "l2");
    // Pure frame arithmetic in doubles: agreement to round-off.
    EXPECT_TRUE(arm.link_pose(li).isApprox(expected[i], 1e-9))
        << m.links[li].name << "\n"
        << arm.link_pose(li).matrix() << "\nvs\n"
        << expected[i].matrix();
  }
  EXPECT_NEAR(arm.joint_position(m.joint_index("j1")), q1, 1e-12);
  EXPECT_THROW(arm.joint_position(m.joint_index("jf")), std::runtime_error);
}

// A pendulum about y: point mass m at distance L below the pivot plus the link's own inertia.
std::string pendulum(const std::string& inertial_rpy, const std::string& inertia) {
  std::ostringstream s;
  s << R"(<robot name="pendulum"><link name="world_anchor">
  <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="hinge" type="continuous"><parent link="world_anchor"/><child link="bob"/>
  <axis xyz="0 1 0"/></joint>
  <link name="bob"><inertial><origin xyz="0 0 -0.1" rpy=")"
    << inertial_rpy << R"("/><mass value="1"/>)" << inertia << R"(</inertial></link></robot>)";
  return s.str();
}

double measure_period(const std::filesystem::path& file) {
  World world;  // 1 kHz
  MultiBodyOptions opt;
  opt.fixed_base = true;
  UrdfMultiBody p(world, load_urdf(file), opt);
  const int hinge = p.model().joint_index("hinge");
  p.set_joint_state(hinge, 0.05, 0);
  // Period from downward zero crossings of the angle (one per period).
  std::vector<double> crossings;
  double prev = p.joint_position(hinge);
  for (int k = 0; k < 10000 && crossings.size() < 3; ++k) {
    world.step();
    const double q = p.joint_position(hinge);
    if (prev > 0 && q <= 0) crossings.push_back(world.time() - world.dt() * q / (q - prev));
    prev = q;
  }
  return crossings.size() == 3 ? (crossings[2] - crossings[0]) / 2 : NAN;  // two periods
}

TEST(SimPhysicsUrdf, RotatedAndOffDiagonalInertiaSwingWithTheRightPeriod) {
  // Principal moments (0.002, 0.002, 0.05) turned 45 deg about x: the moment about y becomes
  // (0.002 + 0.05) / 2 = 0.026. T = 2 pi sqrt((I_yy + m L^2) / (m g L)), m = 1, L = 0.1.
  const double iyy = 0.026, mL2 = 0.01, mgL = 9.81 * 0.1;
  const double expected = 2 * std::numbers::pi * std::sqrt((iyy + mL2) / mgL);
  const auto dir = scratch_dir();
  // Same tensor twice: as a rotated inertial frame, and written out with off-diagonal terms.
  const auto rotated = write_file(
      dir / "rotated.urdf",
      pendulum("0.7853981633974483 0 0",
               R"(<inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.05"/>)"));
  // R_x(45) diag(0.002, 0.002, 0.05) R_x(45)^T = [[0.002,0,0],[0,0.026,-0.024],[0,-0.024,0.026]].
  const auto offdiag = write_file(
      dir / "offdiag.urdf",
      pendulum("0 0 0",
               R"(<inertia ixx="0.002" ixy="0" ixz="0" iyy="0.026" iyz="-0.024" izz="0.026"/>)"));
  // Tolerance 0.5 %: the 0.05 rad amplitude lengthens the period by theta^2/16 = 0.016 %, the
  // 1 kHz semi-implicit Euler step by far less; using the unrotated 0.002 instead would be -30 %.
  for (const auto& f : {rotated, offdiag}) {
    const double t = measure_period(f);
    EXPECT_NEAR(t, expected, 0.005 * expected) << f;
  }
}

TEST(SimPhysicsUrdf, MissingFile) {
  const auto f = scratch_dir() / "nope.urdf";
  expect_error([&] { load_urdf(f); }, {f.string(), "cannot open"});
}

TEST(SimPhysicsUrdf, MalformedXml) {
  const auto f = write_file(scratch_dir() / "bad.urdf", "<robot name=\"x\"><link name=\"a\">");
  // urdfdom's own message rides along (TinyXML's "Error reading ..."); the file is named.
  expect_error([&] { load_urdf(f); }, {f.string(), "not a valid URDF: Error"});
}

// The Pioneer URDF with one substring replaced: bad values in a real file, one at a time.
std::filesystem::path pioneer_with(const std::string& from, const std::string& to) {
  std::string text = test::read_file(pioneer_urdf());
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  text.replace(pos, from.size(), to);
  return write_file(scratch_dir() / "edited.urdf", text);
}

TEST(SimPhysicsUrdf, ZeroMass) {
  const auto f = pioneer_with(R"(<mass value="0.4"/>)", R"(<mass value="0"/>)");
  expect_error([&] { load_urdf(f); }, {f.string(), "left_wheel", "mass must be > 0"});
}

TEST(SimPhysicsUrdf, NegativeMass) {
  const auto f = pioneer_with(R"(<mass value="8.0"/>)", R"(<mass value="-8.0"/>)");
  expect_error([&] { load_urdf(f); }, {"base_link", "mass must be > 0"});
}

TEST(SimPhysicsUrdf, NonPositiveDefiniteInertia) {
  // An off-diagonal term larger than the diagonal ones: eigenvalues 0.00102426 -/+ 0.01, one < 0.
  const auto f =
      pioneer_with(R"(ixx="0.00102426" ixy="0" ixz="0")", R"(ixx="0.00102426" ixy="0" ixz="0.01")");
  expect_error([&] { load_urdf(f); }, {f.string(), "left_wheel", "positive definite"});
}

TEST(SimPhysicsUrdf, NaNValue) {
  const auto f = pioneer_with(R"(<origin xyz="0 0.165 0")", R"(<origin xyz="0 nan 0")");
  expect_error([&] { load_urdf(f); }, {f.string(), "xyz=\"0 nan 0\"", "expected finite numbers"});
}

TEST(SimPhysicsUrdf, NaNMass) {
  // urdfdom alone would read this as 0 kg; the loader must name the NaN instead.
  const auto f = pioneer_with(R"(<mass value="0.4"/>)", R"(<mass value="nan"/>)");
  expect_error([&] { load_urdf(f); }, {f.string(), "value=\"nan\"", "expected finite numbers"});
  const auto g = pioneer_with(R"(iyy="0.00190125")", R"(iyy="inf")");
  expect_error([&] { load_urdf(g); }, {"iyy=\"inf\"", "expected finite numbers"});
}

TEST(SimPhysicsUrdf, MeshCollisionAndFloatingJointRejected) {
  const auto f1 = pioneer_with(R"(<!-- No collision: the fork)",
                               R"(<collision><geometry><mesh filename="fork.stl"/></geometry>
    </collision><!-- No collision: the fork)");
  // A collision mesh is a convex hull; a missing one is named with its link.
  expect_error([&] { load_urdf(f1); }, {"caster_swivel", "fork.stl", "no such file"});
  const auto f2 = pioneer_with(R"(name="caster_swivel_joint" type="continuous")",
                               R"(name="caster_swivel_joint" type="floating")");
  expect_error([&] { load_urdf(f2); }, {"caster_swivel_joint", "unsupported joint type"});
}

}  // namespace
}  // namespace tracklab
