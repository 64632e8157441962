// The URDF loader accepts trees only: a link with two parents (the loop joint on the
// Pioneer) or a loop of links off the root's tree is refused with the link and joints named,
// instead of loading the link twice (which ran with e_x ISE 3.64 m^2 instead of 0.0035).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "sim/physics/urdf_multibody.hpp"

namespace {

std::string pioneer_text() {
  std::ifstream in(std::string(TRACKLAB_SOURCE_DIR) + "/robots/pioneer3dx/pioneer3dx.urdf");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The Pioneer's URDF with `extra` inserted before </robot>.
std::string pioneer_with(const std::string& extra) {
  std::string text = pioneer_text();
  text.insert(text.rfind("</robot>"), extra);
  return text;
}

std::string error_of(const std::string& xml) {
  try {
    tracklab::parse_urdf(xml, "robot.urdf");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

const char* kInertial =
    "<inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" "
    "izz=\"1\"/></inertial>";

}  // namespace

TEST(UrdfTree, PioneerLoadsEachLinkOnce) {
  const tracklab::UrdfModel m = tracklab::parse_urdf(pioneer_text(), "robot.urdf");
  // Five links in the file, five in the model: one joint into each but the root.
  EXPECT_EQ(m.links.size(), 5u);
  EXPECT_EQ(m.joints.size(), 4u);
  EXPECT_EQ(m.file, "robot.urdf");
}

TEST(UrdfTree, LinkWithTwoParentsIsRefusedNamingLinkAndJoints) {
  const std::string e = error_of(
      pioneer_with("<joint name=\"loop_joint\" type=\"fixed\"><parent link=\"caster_wheel\"/>"
                   "<child link=\"left_wheel\"/></joint>\n"));
  EXPECT_NE(e.find("robot.urdf: link 'left_wheel' has two parents"), std::string::npos) << e;
  EXPECT_NE(e.find("'left_wheel_joint'"), std::string::npos) << e;
  EXPECT_NE(e.find("'loop_joint'"), std::string::npos) << e;
  EXPECT_NE(e.find("closed chains are not supported"), std::string::npos) << e;
}

TEST(UrdfTree, LoopOffTheRootsTreeIsRefused) {
  // a -> b -> a: neither is parentless, so urdfdom finds base_link as the only root and would
  // leave a and b out without a word.
  const std::string loop = std::string("<link name=\"a\">") + kInertial +
                           "</link><link name=\"b\">" + kInertial +
                           "</link><joint name=\"ab\" type=\"fixed\"><parent link=\"a\"/><child "
                           "link=\"b\"/></joint><joint name=\"ba\" type=\"fixed\"><parent "
                           "link=\"b\"/><child link=\"a\"/></joint>\n";
  const std::string e = error_of(pioneer_with(loop));
  EXPECT_NE(e.find("is not in the tree of the root link 'base_link'"), std::string::npos) << e;
  EXPECT_NE(e.find("closed chain"), std::string::npos) << e;
}

TEST(UrdfTree, JointFromALinkToItselfIsRefused) {
  const std::string e =
      error_of(pioneer_with("<joint name=\"self\" type=\"fixed\"><parent link=\"caster_wheel\"/>"
                            "<child link=\"caster_wheel\"/></joint>\n"));
  EXPECT_NE(e.find("caster_wheel"), std::string::npos) << e;
  EXPECT_FALSE(e.empty());
}
