// Bring your own robot: URDFs as makers publish them. A massless base_footprint root,
// rpy'd wheel axes, fixed casters with their own contact material (from <gazebo> or the
// profile), package:// meshes, collision meshes as convex hulls, xacro refused, skid steer, and
// wheels that cannot touch the floor refused.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <string>

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include "physics_util.hpp"
#include "sim/physics/mesh.hpp"
#include "sim/physics/robot_setup.hpp"
#include "sim/physics/sim_backend.hpp"
#include "sim/physics/urdf_multibody.hpp"
#include "sim/physics/world.hpp"

namespace tracklab {
namespace {

using test::read_file;
using test::scratch_dir;
using test::write_file;

std::filesystem::path burger_dir() {
  return std::filesystem::path(TRACKLAB_SOURCE_DIR) / "robots/burger";
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

void expect_has(const std::string& text, std::initializer_list<const char*> parts) {
  EXPECT_FALSE(text.empty()) << "expected an error";
  for (const char* p : parts) EXPECT_NE(text.find(p), std::string::npos) << p << " in: " << text;
}

// An ASCII STL of an axis-aligned cube of edge `a` centred on the origin (12 triangles).
std::string cube_stl(double a) {
  const double h = a / 2;
  std::string s = "solid cube\n";
  auto v = [&](int x, int y, int z) {
    return std::to_string(x * h) + " " + std::to_string(y * h) + " " + std::to_string(z * h);
  };
  const int f[6][4][3] = {{{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1}},
                          {{-1, -1, 1}, {1, -1, 1}, {1, 1, 1}, {-1, 1, 1}},
                          {{-1, -1, -1}, {1, -1, -1}, {1, -1, 1}, {-1, -1, 1}},
                          {{-1, 1, -1}, {1, 1, -1}, {1, 1, 1}, {-1, 1, 1}},
                          {{-1, -1, -1}, {-1, 1, -1}, {-1, 1, 1}, {-1, -1, 1}},
                          {{1, -1, -1}, {1, 1, -1}, {1, 1, 1}, {1, -1, 1}}};
  for (const auto& q : f)
    for (int t = 0; t < 2; ++t) {
      const int* a0 = q[0];
      const int* a1 = q[1 + t];
      const int* a2 = q[2 + t];
      s += "facet normal 0 0 0\nouter loop\nvertex " + v(a0[0], a0[1], a0[2]) + "\nvertex " +
           v(a1[0], a1[1], a1[2]) + "\nvertex " + v(a2[0], a2[1], a2[2]) + "\nendloop\nendfacet\n";
    }
  return s + "endsolid cube\n";
}

const char* kInertial1 =
    "<inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" "
    "iyz=\"0\" izz=\"0.01\"/></inertial>";

TEST(ByoRobot, BurgerLoadsWithMasslessFootprintRootAndGazeboMaterial) {
  const UrdfModel m = load_urdf(burger_dir() / "burger.urdf");
  ASSERT_EQ(m.links[0].name, "base_footprint");
  EXPECT_FALSE(m.links[0].has_inertial);
  // The masses written in the URDF: body 0.90, wheels 0.045 each, caster 0.010.
  EXPECT_NEAR(m.total_mass(), 0.90 + 2 * 0.045 + 0.010, 1e-12);
  const int caster = m.link_index("caster_back_link");
  ASSERT_GE(caster, 0);
  ASSERT_TRUE(m.links[caster].contact.friction);
  EXPECT_DOUBLE_EQ(*m.links[caster].contact.friction, 0.1);  // mu1 = mu2 = 0.1
  EXPECT_DOUBLE_EQ(*m.links[caster].contact.stiffness, 1e6);
  EXPECT_DOUBLE_EQ(*m.links[caster].contact.damping, 100);
  World world;
  UrdfMultiBody body(world, m);
  EXPECT_NEAR(body.mass(), 1.0, 1e-9);  // the footprint adds nothing, the fixed links merge
}

TEST(ByoRobot, GazeboMuIsTheSmallerAndBadValuesAreNamed) {
  const std::string robot =
      std::string("<robot name=\"r\"><link name=\"a\">") + kInertial1 + "</link>";
  const UrdfModel m = parse_urdf(
      robot + "<gazebo reference=\"a\"><mu1>0.3</mu1><mu2>0.2</mu2></gazebo></robot>", "r.urdf");
  EXPECT_DOUBLE_EQ(*m.links[0].contact.friction, 0.2);
  EXPECT_FALSE(m.links[0].contact.stiffness);
  expect_has(error_of([&] {
               parse_urdf(robot + "<gazebo reference=\"b\"><mu1>1</mu1></gazebo></robot>",
                          "r.urdf");
             }),
             {"r.urdf", "reference=\"b\"", "no link"});
  expect_has(error_of([&] {
               parse_urdf(robot + "<gazebo reference=\"a\"><mu1>-1</mu1></gazebo></robot>",
                          "r.urdf");
             }),
             {"r.urdf", "<mu1>-1</mu1>", "expected a finite number >= 0"});
}

// Elements nested 50 000 deep overflowed TinyXML's recursive parser (a segfault in `run` and
// `robot init`): the depth is refused first, with the line where it passes the limit.
TEST(ByoRobot, DeeplyNestedElementsAreRefusedBeforeParsing) {
  std::string xml = "<robot name=\"r\">\n<link name=\"a\"/>\n";
  for (int i = 0; i < 50000; ++i) xml += "<g>";
  for (int i = 0; i < 50000; ++i) xml += "</g>";
  xml += "\n</robot>\n";
  expect_has(error_of([&] { parse_urdf(xml, "deep.urdf"); }),
             {"deep.urdf", "nested more than 100 deep", "line 3"});
  // Self-closed elements, comments and quoted '>' do not count as nesting.
  std::string flat = "<robot name=\"r\"><link name=\"a>b\"/>";
  for (int i = 0; i < 200; ++i) flat += "<!-- <x> --><![CDATA[<y>]]>";
  EXPECT_NO_THROW(parse_urdf(flat + "</robot>", "flat.urdf"));
}

TEST(ByoRobot, XacroIsRefusedWithHowToExpandIt) {
  const std::string xacro =
      "<?xml version=\"1.0\"?>\n<robot name=\"tb3\" xmlns:xacro=\"http://ros.org/wiki/xacro\">\n"
      "  <!-- a comment may say $(find pkg) -->\n"
      "  <xacro:arg name=\"namespace\" default=\"\"/>\n"
      "  <link name=\"base\"/>\n</robot>\n";
  expect_has(
      error_of([&] { parse_urdf(xacro, "tb3.urdf.xacro"); }),
      {"tb3.urdf.xacro", "line 4", "'<xacro:'", "xacro file", "xacro tb3.urdf.xacro > robot.urdf"});
  // A plain URDF that only declares the namespace and mentions $( in a comment loads.
  EXPECT_NO_THROW(parse_urdf(
      "<robot name=\"r\" xmlns:xacro=\"http://ros.org/wiki/xacro\">\n<!-- $(find x) -->\n"
      "<link name=\"base\"/></robot>",
      "r.urdf"));
  // The issue's published file: $(arg ...) in a value once reached the number check.
  expect_has(error_of([&] {
               parse_urdf(
                   "<robot name=\"r\">\n<link name=\"a\"><visual><origin xyz=\"$(arg x) 0 "
                   "0\"/></visual></link></robot>",
                   "r.urdf");
             }),
             {"line 2", "'$('", "xacro"});
}

TEST(ByoRobot, PackageAndFileUrisResolveAndCollisionMeshesBecomeHulls) {
  const auto dir = scratch_dir();
  std::filesystem::create_directories(dir / "ws/src/mypkg/meshes");
  write_file(dir / "ws/src/mypkg/package.xml", "<package><name>mypkg</name></package>");
  // A 100 mm cube written in millimetres, scaled to metres by the URDF as STL meshes usually are.
  write_file(dir / "ws/src/mypkg/meshes/cube.stl", cube_stl(100));
  const std::string urdf =
      std::string("<robot name=\"m\"><link name=\"body\">") + kInertial1 +
      "<visual><geometry><mesh filename=\"package://mypkg/meshes/cube.stl\" scale=\"0.001 "
      "0.001 0.001\"/></geometry></visual><collision><geometry><mesh "
      "filename=\"package://mypkg/meshes/cube.stl\" scale=\"0.001 0.001 "
      "0.001\"/></geometry></collision></link></robot>";
  write_file(dir / "m.urdf", urdf);
  // Not found without a package path: the error names the link, the URI and where to point.
  ::unsetenv("ROS_PACKAGE_PATH");
  expect_has(error_of([&] { load_urdf(dir / "m.urdf"); }),
             {"m.urdf", "link 'body' visual mesh 'package://mypkg/meshes/cube.stl'",
              "package 'mypkg' not found", "--package-path"});
  // Found through --package-path (the workspace root: packages are searched below it)...
  UrdfLoadOptions o;
  o.package_path = {dir / "ws"};
  const UrdfModel m = load_urdf(dir / "m.urdf", o);
  EXPECT_EQ(std::filesystem::path(m.links[0].visuals[0].geometry.mesh),
            std::filesystem::absolute(dir / "ws/src/mypkg/meshes/cube.stl"));
  const auto& points = m.links[0].collisions[0].points;
  ASSERT_EQ(points.size(), 8u);  // the cube's corners, shared vertices joined
  for (const auto& p : points) EXPECT_NEAR(p.cwiseAbs().maxCoeff(), 0.05, 1e-9);
  // ... and through ROS_PACKAGE_PATH.
  ::setenv("ROS_PACKAGE_PATH", (dir / "ws").c_str(), 1);
  EXPECT_NO_THROW(load_urdf(dir / "m.urdf"));
  ::unsetenv("ROS_PACKAGE_PATH");
  // file:// is an absolute path.
  std::string file_uri = urdf;
  for (size_t at; (at = file_uri.find("package://mypkg")) != std::string::npos;)
    file_uri.replace(at, 15, "file://" + (dir / "ws/src/mypkg").string());
  write_file(dir / "f.urdf", file_uri);
  EXPECT_NO_THROW(load_urdf(dir / "f.urdf"));

  // The hull stands on the floor: a free 100 mm cube comes to rest with its centre 50 mm up
  // (within Bullet's 1 mm margin and contact slop).
  World world;
  MultiBodyOptions mb;
  mb.base_pose.translation() = Eigen::Vector3d(0, 0, 0.08);
  UrdfMultiBody body(world, m, mb);
  for (int i = 0; i < 1500; ++i) world.step();
  EXPECT_NEAR(body.base_pose().translation().z(), 0.05, 2e-3);
  EXPECT_EQ(body.links_in_contact(), std::vector<int>{0});
}

TEST(ByoRobot, UnreadableMeshIsNamed) {
  const auto dir = scratch_dir();
  write_file(dir / "bad.stl", "this is not a mesh\n");
  write_file(dir / "r.urdf", std::string("<robot name=\"r\"><link name=\"shell\">") + kInertial1 +
                                 "<collision><geometry><mesh filename=\"bad.stl\"/></geometry>"
                                 "</collision></link></robot>");
  expect_has(error_of([&] { load_urdf(dir / "r.urdf"); }),
             {"r.urdf", "link 'shell' collision mesh 'bad.stl'", "cannot load the mesh"});
}

// A visual mesh is a mesh too (it was accepted unless the run rendered); a FIFO or a device is
// named as what it is (it was "no such file"); package:// stays inside its package.
TEST(ByoRobot, VisualMeshesFifosAndEscapingPackagePathsAreRefused) {
  const auto dir = scratch_dir();
  auto visual = [&](const std::string& uri) {
    const std::filesystem::path file = dir / "v.urdf";
    write_file(file, std::string("<robot name=\"r\"><link name=\"shell\">") + kInertial1 +
                         "<visual><geometry><mesh filename=\"" + uri +
                         "\"/></geometry></visual></link></robot>");
    UrdfLoadOptions o;
    o.package_path = {dir / "ws"};
    return error_of([&] { load_urdf(file, o); });
  };
  write_file(dir / "passwd", "root:x:0:0:root:/root:/bin/bash\n");
  expect_has(visual((dir / "passwd").string()),
             {"v.urdf", "link 'shell' visual mesh", "cannot load the mesh"});
  ASSERT_EQ(::mkfifo((dir / "pipe.stl").c_str(), 0600), 0);
  expect_has(visual((dir / "pipe.stl").string()), {"pipe.stl", "not a regular file"});
  expect_has(visual("/dev/zero"), {"/dev/zero", "not a regular file"});
  std::filesystem::create_directories(dir / "ws/src/mypkg");
  write_file(dir / "ws/src/mypkg/package.xml", "<package><name>mypkg</name></package>");
  write_file(dir / "ws/cube.stl", cube_stl(100));  // outside the package, beside it
  expect_has(visual("package://mypkg/../cube.stl"),
             {"package://mypkg/../cube.stl", "leaves the package folder of 'mypkg'"});
}

// A 1 kg block sliding from 1 m/s stops after v^2 / (2 mu g), mu = the link's coefficient x the
// floor's 0.9: the pad's own material (the profile's, over the URDF's) is what slides.
double slide_distance(const std::optional<double>& pad_friction) {
  const std::string urdf =
      std::string("<robot name=\"s\"><link name=\"base\">") + kInertial1 +
      "</link><joint name=\"pad_joint\" type=\"fixed\"><parent link=\"base\"/>"
      "<child link=\"pad\"/></joint><link name=\"pad\"><collision><geometry>"
      "<box size=\"0.2 0.2 0.05\"/></geometry></collision></link>"
      "<gazebo reference=\"pad\"><mu1>0.5</mu1><mu2>0.5</mu2></gazebo></robot>";
  World world;
  MultiBodyOptions mb;
  mb.base_pose.translation() = Eigen::Vector3d(0, 0, 0.025);
  if (pad_friction) mb.link_contact["pad"].friction = pad_friction;
  UrdfMultiBody body(world, parse_urdf(urdf, "s.urdf"), mb);
  for (int i = 0; i < 200; ++i) world.step();  // settle
  body.multibody().setBaseVel(btVector3(1, 0, 0));
  const double x0 = body.base_pose().translation().x();
  for (int i = 0; i < 3000; ++i) world.step();
  return body.base_pose().translation().x() - x0;
}

TEST(ByoRobot, PerLinkFrictionFromGazeboAndProfileSetsTheSlide) {
  const double g = 9.81;
  // The URDF's mu 0.5: 1 / (2 x 0.45 g) = 0.113 m.
  EXPECT_NEAR(slide_distance(std::nullopt), 1 / (2 * 0.5 * 0.9 * g), 0.05 * 0.113);
  // The profile's 0.2 wins: 0.283 m.
  EXPECT_NEAR(slide_distance(0.2), 1 / (2 * 0.2 * 0.9 * g), 0.05 * 0.283);
}

// A four-wheeled skid-steer robot: two continuous wheels per side, driven as groups.
std::string skid_urdf() {
  std::string s = R"(<robot name="skid"><link name="base_footprint"/>
<joint name="base_joint" type="fixed"><parent link="base_footprint"/><child link="base_link"/>
<origin xyz="0 0 0.05"/></joint>
<link name="base_link"><inertial><mass value="4"/><inertia ixx="0.03" ixy="0" ixz="0" iyy="0.05"
iyz="0" izz="0.07"/></inertial><collision><origin xyz="0 0 0.04"/><geometry><box size="0.3 0.2 0.06"/>
</geometry></collision></link>)";
  for (const char* side : {"l", "r"})
    for (const char* end : {"f", "b"}) {
      const std::string n = std::string(end) + side;
      const double x = end[0] == 'f' ? 0.1 : -0.1, y = side[0] == 'l' ? 0.14 : -0.14;
      s += "<joint name=\"" + n +
           "_joint\" type=\"continuous\"><parent link=\"base_link\"/>"
           "<child link=\"" +
           n + "\"/><origin xyz=\"" + std::to_string(x) + " " + std::to_string(y) +
           " 0\" rpy=\"-1.5707963267948966 0 0\"/><axis xyz=\"0 0 1\"/>"
           "</joint><link name=\"" +
           n +
           "\"><inertial><mass value=\"0.2\"/><inertia ixx=\"1.5e-4\""
           " ixy=\"0\" ixz=\"0\" iyy=\"1.5e-4\" iyz=\"0\" izz=\"2.5e-4\"/></inertial><collision>"
           "<geometry><cylinder radius=\"0.05\" length=\"0.04\"/></geometry></collision></link>";
    }
  return s + "</robot>";
}

TEST(ByoRobot, SkidSteerDrivesBothWheelsOfASide) {
  const auto dir = scratch_dir();
  write_file(dir / "skid.urdf", skid_urdf());
  RobotProfile p = load_profile(test::pioneer_profile());
  p.urdf = dir / "skid.urdf";
  p.left_wheel_joints = {"fl_joint", "bl_joint"};
  p.right_wheel_joints = {"fr_joint", "br_joint"};
  p.left_wheel_joint = "fl_joint";
  p.right_wheel_joint = "fr_joint";
  p.firmware.wheel_radius_left = p.firmware.wheel_radius_right = 0.05;
  p.firmware.wheel_separation = 0.28;
  const DriveGeometry g = find_drive_wheels(load_urdf(p.urdf));
  EXPECT_EQ(g.left.size(), 2u);
  EXPECT_EQ(g.right.size(), 2u);
  EXPECT_NEAR(g.separation, 0.28, 1e-12);
  SimBackend sim(p);
  ASSERT_EQ(sim.robot().wheel_joints(0).size(), 2u);
  // Straight at 0.2 m/s for 3 s: the 0.3 m/s^2 ramp takes 0.67 s (losing half of it, 0.067 m)
  // and the 0.05 s latency 0.01 m: 0.6 - 0.077 = 0.52 m ahead, none aside (the sides are
  // symmetric). 10 % for the wheel loop's lag and the skid of four wheels on a straight.
  for (int i = 0; i < 30; ++i) {
    sim.write({0.2, 0});
    sim.advance(0.1);
  }
  EXPECT_NEAR(sim.pose().x, 0.52, 0.05);
  EXPECT_NEAR(sim.pose().y, 0, 0.01);
  // Each wheel turned: the rear ones too (their motors are driven, not dragged).
  for (int side = 0; side < 2; ++side)
    for (int j : sim.robot().wheel_joints(side))
      EXPECT_GT(std::abs(sim.robot().body().joint_position(j)), 0.4 / 0.05 * 0.8);
}

// Drive wheels are the lateral pair symmetric about the centre line; the Pioneer's caster wheel
// is lateral at rest too, but it turns on its swivel, so it is a caster. The figures are the
// URDFs' own: the wheel joints at y = +-0.165 m (Pioneer) and +-0.080 m (Burger), tyre radii
// 0.0975 m and the Burger's 0.033 m.
TEST(ByoRobot, DriveWheelsAreTheSymmetricPairNeverTheCaster) {
  struct Case {
    std::filesystem::path urdf;
    const char *left, *right;
    double separation, radius;
  };
  for (const Case& c :
       {Case{std::filesystem::path(TRACKLAB_SOURCE_DIR) / "robots/pioneer3dx/pioneer3dx.urdf",
             "left_wheel_joint", "right_wheel_joint", 0.330, 0.0975},
        Case{burger_dir() / "burger.urdf", "wheel_left_joint", "wheel_right_joint", 0.160,
             0.033}}) {
    SCOPED_TRACE(c.urdf.string());
    const DriveGeometry g = find_drive_wheels(load_urdf(c.urdf));
    ASSERT_EQ(g.left.size(), 1u);
    ASSERT_EQ(g.right.size(), 1u);
    EXPECT_EQ(g.left[0].joint, c.left);
    EXPECT_EQ(g.right[0].joint, c.right);
    EXPECT_NEAR(g.separation, c.separation, 1e-9);
    EXPECT_NEAR(g.radius_left, c.radius, 1e-9);
    EXPECT_NEAR(g.radius_right, c.radius, 1e-9);
  }
}

// A caster wheel on a fixed axle behind the drive pair (no swivel): lateral and round, but with no
// mirror image across the centre line, so it does not drive.
TEST(ByoRobot, AFixedAxleCasterWithoutAMirrorImageDoesNotDrive) {
  const auto dir = scratch_dir();
  std::string text = read_file(burger_dir() / "burger.urdf");
  const std::string wheel = R"(<joint name="caster_back_joint" type="fixed">)";
  ASSERT_NE(text.find(wheel), std::string::npos);
  const std::string idler =
      R"(<joint name="idler_joint" type="continuous"><parent link="base_link"/>)"
      R"(<child link="idler"/><origin xyz="-0.08 -0.02 0.02" rpy="-1.5707963267948966 0 0"/>)"
      R"(<axis xyz="0 0 1"/></joint><link name="idler"><inertial><mass value="0.01"/>)"
      R"(<inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>)"
      R"(<collision><geometry><cylinder radius="0.02" length="0.01"/></geometry></collision>)"
      R"(</link>)";
  text.insert(text.find(wheel), idler);
  write_file(dir / "idler.urdf", text);
  const DriveGeometry g = find_drive_wheels(load_urdf(dir / "idler.urdf"));
  ASSERT_EQ(g.right.size(), 1u);
  EXPECT_EQ(g.right[0].joint, "wheel_right_joint");
  EXPECT_NEAR(g.separation, 0.160, 1e-9);
}

TEST(ByoRobot, WheelsThatCannotTouchTheFloorAreRefused) {
  const auto dir = scratch_dir();
  std::string text = read_file(burger_dir() / "burger.urdf");
  // The left wheel 10 mm higher than the right: it hangs in the air.
  const std::string from = R"(<origin xyz="0 0.080 0.023")";
  std::string raised = text;
  raised.replace(raised.find(from), from.size(), R"(<origin xyz="0 0.080 0.033")");
  write_file(dir / "raised.urdf", raised);
  RobotProfile p = load_profile(burger_dir() / "profile.yaml");
  p.urdf = dir / "raised.urdf";
  expect_has(error_of([&] { SimBackend sim(p); }),
             {"profile.yaml", "wheel_left_joint", "does not touch the floor", "10"});
  // A second ball caster ahead, both 10 mm below the wheels: the robot stands on the casters.
  std::string casters = text;
  const std::string c_from = R"(<origin xyz="-0.081 0 0.0" rpy="0 0 0"/>)";
  casters.replace(casters.find(c_from), c_from.size(), R"(<origin xyz="-0.081 0 -0.01"/>)");
  casters.insert(casters.rfind("</robot>"),
                 R"(<joint name="caster_front_joint" type="fixed"><parent link="base_link"/>
<child link="caster_front_link"/><origin xyz="0.06 0 -0.01"/></joint><link name="caster_front_link">
<collision><geometry><sphere radius="0.010"/></geometry></collision></link>)");
  write_file(dir / "casters.urdf", casters);
  p.urdf = dir / "casters.urdf";
  expect_has(error_of([&] { SimBackend sim(p); }),
             {"cannot touch the floor", "caster_front_link", "caster_back_link"});
}

TEST(ByoRobot, BurgerStandsOnWheelsAndCaster) {
  const RobotProfile p = load_profile(burger_dir() / "profile.yaml");
  const StanceReport r = check_stance(p, 0.9, 1.0, 2.0);
  EXPECT_NEAR(r.urdf_mass, 1.0, 1e-12);
  EXPECT_NEAR(r.bullet_mass, 1.0, 1e-9);
  EXPECT_FALSE(r.tipped);
  // The caster ball's bottom is on the floor when the body is level (URDF), so it stays level.
  EXPECT_LT(std::abs(r.pitch), 0.01);
  EXPECT_LT(std::abs(r.roll), 0.01);
  // On the floor: both wheels and the caster ball; the body box's bottom is 8.5 mm above it.
  std::vector<std::string> touching = r.touching;
  std::sort(touching.begin(), touching.end());
  EXPECT_EQ(touching,
            (std::vector<std::string>{"caster_back_link", "wheel_left_link", "wheel_right_link"}));
  // No-load rim speed: 12 V / (0.00727 x 258.5) x 0.033 m = 0.2107 m/s.
  EXPECT_NEAR(r.no_load_rim_speed, 12 / (0.00727 * 258.5) * 0.033, 1e-9);
  // Straight at 0.09 m/s for 2 s with a centred sliding caster: ground truth and odometry agree
  // within the encoder's resolution and the ramp (a few mm, under a degree).
  EXPECT_GT(r.true_forward, 0.1);
  EXPECT_NEAR(r.true_forward, r.odom_forward, 0.005);
  EXPECT_NEAR(r.true_heading, r.odom_heading, 0.01);
  // Turning on the spot at 1 rad/s for 1 s, then stopping: the deceleration ramp gives back
  // what the acceleration ramp lost (both 3 rad/s^2), so 1 rad, within the encoder's count and
  // the stop's settling (0.05 rad). The sliding caster (mu 0.1) barely drags: the turn odometry
  // reports is the true one within 3 %.
  EXPECT_NEAR(r.odom_turn, 1.0, 0.05);
  EXPECT_NEAR(r.true_turn, r.odom_turn, 0.03 * r.odom_turn);
}

TEST(ByoRobot, AGrippingBoxCasterDragsTheTurnOffOdometry) {
  // The published TurtleBot3 URDFs' caster is a box; without Gazebo's mu 0.1 (it lives in their
  // .gazebo.xacro) it grips like a tyre at 1.0, 81 mm behind the axle, and a turn on the spot
  // drags it sideways: the wheels slip and the robot turns less than its odometry says.
  RobotProfile p = load_profile(burger_dir() / "profile.yaml");
  p.contact["caster_back_link"].friction = 1.0;
  const StanceReport grip = check_stance(p, 0.9, 1.0, 2.0);
  p.contact["caster_back_link"].friction = 0.1;
  const StanceReport slide = check_stance(p, 0.9, 1.0, 2.0);
  EXPECT_GT(std::abs(grip.true_turn - grip.odom_turn),
            3 * std::abs(slide.true_turn - slide.odom_turn));
}

TEST(ByoRobot, ProfileTakesJointListsAndContactBlock) {
  const auto dir = scratch_dir();
  std::string text = read_file(burger_dir() / "profile.yaml");
  text.replace(text.find("urdf: burger.urdf"), 17,
               "urdf: " + (burger_dir() / "burger.urdf").string());
  std::string lists = text;
  lists.replace(lists.find("left_wheel_joint: wheel_left_joint"), 34,
                "left_wheel_joints: [wheel_left_joint]");
  write_file(dir / "lists.yaml", lists);
  const RobotProfile p = load_profile(dir / "lists.yaml");
  EXPECT_EQ(p.left_wheel_joints, std::vector<std::string>{"wheel_left_joint"});
  EXPECT_EQ(p.left_wheel_joint, "wheel_left_joint");
  EXPECT_DOUBLE_EQ(*p.contact.at("caster_back_link").friction, 0.1);
  std::string both = text;
  both.insert(both.find("right_wheel_joint:"), "left_wheel_joints: [a, b]\n");
  write_file(dir / "both.yaml", both);
  expect_has(error_of([&] { load_profile(dir / "both.yaml"); }),
             {"both.yaml", "left_wheel_joints", "not both"});
  std::string bad = text;
  bad.replace(bad.find("{friction: 0.1, restitution: 0.0}"), 33, "{friction: 0.1, grip: 2}");
  write_file(dir / "bad.yaml", bad);
  expect_has(error_of([&] { load_profile(dir / "bad.yaml"); }),
             {"bad.yaml", "contact.caster_back_link.grip", "unknown key"});
  // A profile naming a link the URDF lacks.
  std::string nolink = text;
  nolink.replace(nolink.find("caster_back_link:"), 17, "caster_link:");
  write_file(dir / "nolink.yaml", nolink);
  expect_has(error_of([&] { SimBackend sim(load_profile(dir / "nolink.yaml")); }),
             {"contact material for link 'caster_link'", "no such link"});
}

}  // namespace
}  // namespace tracklab
