// Setting one numeric key of a loaded profile: every key the file holds can be set, with the
// file's own ranges, and an unknown path is refused listing the valid ones.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/robot/profile.hpp"

namespace tracklab {
namespace {

const std::filesystem::path kProfile =
    std::filesystem::path(TRACKLAB_SOURCE_DIR) / "robots/pioneer3dx/profile.yaml";

// The message set_profile_number throws; fails the test if it does not.
std::string error_of(const std::string& path, double value) {
  RobotProfile p = load_profile(kProfile);
  try {
    set_profile_number(p, path, value);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << path << "=" << value << " was accepted";
  return {};
}

// Every numeric leaf of the YAML document, as a dotted path.
void numeric_leaves(const YAML::Node& n, const std::string& path, std::vector<std::string>& out) {
  if (n.IsMap()) {
    for (const auto& kv : n)
      numeric_leaves(kv.second, (path.empty() ? "" : path + ".") + kv.first.Scalar(), out);
    return;
  }
  double v = 0;
  if (n.IsScalar() && YAML::convert<double>::decode(n, v)) out.push_back(path);
}

TEST(ProfileOverride, CoversEveryNumberOfTheShippedProfile) {
  // Read independently of the loader: whatever number the file holds must be settable.
  std::vector<std::string> in_file;
  numeric_leaves(YAML::LoadFile(kProfile.string()), "", in_file);
  std::vector<std::string> keys = profile_number_keys();
  std::sort(in_file.begin(), in_file.end());
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(keys, in_file);
}

TEST(ProfileOverride, SetsExactlyTheNamedField) {
  const RobotProfile before = load_profile(kProfile);
  RobotProfile p = before;
  set_profile_number(p, "firmware.wheel_radius_left", 0.1);
  EXPECT_EQ(p.firmware.wheel_radius_left, 0.1);
  EXPECT_EQ(p.firmware.wheel_radius_right, before.firmware.wheel_radius_right);
  set_profile_number(p, "models.angular.tau", 0.2);
  EXPECT_EQ(p.angular.tau, 0.2);
  EXPECT_EQ(p.linear.tau, before.linear.tau);
  set_profile_number(p, "firmware.trans_latency", 0.1);
  EXPECT_EQ(p.firmware.trans_latency, 0.1);
  EXPECT_EQ(p.firmware.rot_latency, before.firmware.rot_latency);
  // The pack voltage is one quantity: the motor's supply and what the firmware reports.
  set_profile_number(p, "motor.battery_voltage", 10.5);
  EXPECT_EQ(p.motor.battery_voltage, 10.5);
  EXPECT_EQ(p.firmware.battery_voltage, 10.5);
}

TEST(ProfileOverride, UnknownPathsListTheValidKeys) {
  const std::string in_section = error_of("firmware.wheel_radius", 0.1);
  EXPECT_NE(in_section.find("firmware.wheel_radius: unknown key"), std::string::npos) << in_section;
  EXPECT_NE(in_section.find("wheel_radius_left"), std::string::npos) << in_section;
  EXPECT_NE(in_section.find("stall_speed"), std::string::npos) << in_section;
  EXPECT_EQ(in_section.find("battery_voltage"), std::string::npos) << in_section;  // motor's
  const std::string no_section = error_of("gearbox.ratio", 2);
  for (const char* s : {"gearbox.ratio", "motor", "firmware", "models.linear", "models.angular"})
    EXPECT_NE(no_section.find(s), std::string::npos) << s << " not in " << no_section;
  error_of("battery_voltage", 12);  // a key without its section
  error_of("motor", 12);
}

TEST(ProfileOverride, ValuesGetTheFilesRanges) {
  for (const auto& [path, value, expected] :
       std::vector<std::tuple<std::string, double, std::string>>{
           {"motor.resistance", 0, "positive"},
           {"motor.gear_efficiency", 1.2, "(0, 1]"},
           {"motor.rotor_inertia", -1e-6, "non-negative"},
           {"firmware.kd", -1, "non-negative"},
           {"models.linear.t0", -0.1, "non-negative"},
           {"firmware.wheel_separation", std::nan(""), "finite"},
           {"firmware.servo_rate", INFINITY, "finite"}}) {
    const std::string msg = error_of(path, value);
    EXPECT_NE(msg.find(path + ": expected"), std::string::npos) << msg;
    EXPECT_NE(msg.find(expected), std::string::npos) << msg;
  }
  // Edges the file accepts are accepted here too.
  RobotProfile p = load_profile(kProfile);
  EXPECT_NO_THROW(set_profile_number(p, "motor.gear_efficiency", 1.0));
  EXPECT_NO_THROW(set_profile_number(p, "firmware.rot_latency", 0.0));
  // A refused value leaves the profile as it was.
  EXPECT_THROW(set_profile_number(p, "motor.resistance", -1), std::invalid_argument);
  EXPECT_EQ(p.motor.resistance, load_profile(kProfile).motor.resistance);
}

}  // namespace
}  // namespace tracklab
