// The robot profile's physics: section: read into PhysicsParams, and every bad value
// refused naming the file, the line, the key and what was expected.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>

#include "sim/robot/profile.hpp"
#include "tests/support/profile_copy.hpp"

namespace fs = std::filesystem;
using namespace tracklab;
using tracklab::test::kShippedProfile;
using tracklab::test::profile_error;

namespace {

class ProfilePhysics : public ::testing::Test {
 protected:
  // The shipped profile with its physics line starting `key:` replaced by `key: value`.
  fs::path with(const std::string& key, const std::string& value) {
    std::stringstream in(test::ProfileCopy::shipped()), out;
    bool in_physics = false, replaced = false;
    for (std::string line; std::getline(in, line);) {
      if (line.starts_with("physics:")) in_physics = true;
      if (in_physics && line.starts_with("  " + key + ":")) {
        line = "  " + key + ": " + value;
        replaced = true;
      }
      out << line << '\n';
    }
    EXPECT_TRUE(replaced) << key;
    return copy_.write(out.str());
  }
  void expect_error(const std::string& key, const std::string& value,
                    std::initializer_list<std::string> fragments) {
    const fs::path file = with(key, value);
    const std::string e = profile_error(file);
    EXPECT_NE(e.find(file.string()), std::string::npos) << e;
    EXPECT_NE(e.find("physics." + key), std::string::npos) << e;
    for (const std::string& f : fragments) EXPECT_NE(e.find(f), std::string::npos) << e;
  }
  test::ProfileCopy copy_{"tracklab_profile_physics"};
};

TEST_F(ProfilePhysics, ReadsTheChoices) {
  const RobotProfile p = load_profile(with("wheel_contact", "sphere"));
  EXPECT_EQ(p.physics.wheel_contact, "sphere");
  const RobotProfile q = load_profile(with("rate", "1000"));
  EXPECT_EQ(q.physics.rate, 1000);
  const RobotProfile r = load_profile(with("caster_friction", "motor"));
  EXPECT_EQ(r.physics.caster_friction, "motor");
}

// A profile without a physics: section (robots/burger, what `robot init` writes for another
// robot) gets the most accurate settings: 1 kHz, cone friction, caster joint motors, 10 sweeps.
TEST_F(ProfilePhysics, AProfileWithoutTheSectionGetsTheAccurateDefaults) {
  std::stringstream in(test::ProfileCopy::shipped()), out;
  bool in_physics = false, dropped = false;
  for (std::string line; std::getline(in, line);) {
    if (line.starts_with("physics:"))
      in_physics = dropped = true;
    else if (in_physics && !line.starts_with(" ") && !line.empty())
      in_physics = false;
    if (!in_physics) out << line << '\n';
  }
  ASSERT_TRUE(dropped);
  const RobotProfile p = load_profile(copy_.write(out.str(), "no-physics.yaml"));
  EXPECT_EQ(p.physics.rate, 1000);
  EXPECT_EQ(p.physics.solver_iterations, 10);
  EXPECT_EQ(p.physics.friction, "cone");
  EXPECT_EQ(p.physics.caster_friction, "motor");
  EXPECT_EQ(p.physics.wheel_contact, "cylinder");
  // The shipped Pioneer profile has one, with the cheaper settings chosen by measurement.
  EXPECT_EQ(load_profile(kShippedProfile).physics.rate, 400);
}

// contact_threshold came after the section: a section written without it loads, with
// Bullet's every-point rows (0); written, it is read.
TEST_F(ProfilePhysics, ASectionWithoutContactThresholdKeepsEveryContactPoint) {
  std::stringstream in(test::ProfileCopy::shipped()), out;
  bool dropped = false;
  for (std::string line; std::getline(in, line);) {
    if (line.starts_with("  contact_threshold:"))
      dropped = true;  // its comment lines after it stay: comments alone are valid YAML
    else
      out << line << '\n';
  }
  ASSERT_TRUE(dropped);
  const RobotProfile p = load_profile(copy_.write(out.str(), "no-threshold.yaml"));
  EXPECT_EQ(p.physics.contact_threshold, 0);
  EXPECT_EQ(p.physics.rate, 400);  // the rest of the section still read
  const auto written = copy_.replace("  contact_threshold: 0.0", "  contact_threshold: 2.0e-5");
  EXPECT_EQ(load_profile(written).physics.contact_threshold, 2e-5);
}

TEST_F(ProfilePhysics, RefusesAnUnknownChoice) {
  expect_error("wheel_contact", "torus", {"cylinder, sphere", "'torus'"});
  expect_error("friction", "cones", {"cone, box, single"});
  expect_error("caster_friction", "joint", {"motor, torque"});
}

TEST_F(ProfilePhysics, RefusesARateTheFirmwareCannotRunOn) {
  // 100 Hz: slower than the 200 Hz servo, whose ticks would fall two to a step.
  expect_error("rate", "100", {"at least firmware.servo_rate", "200 Hz"});
  // 333 Hz: the 0.1 s report would be 33.3 steps.
  expect_error("rate", "333", {"report_period", "0.1 s"});
  expect_error("rate", "50", {"plausible range"});
}

TEST_F(ProfilePhysics, RefusesBadSolverSettings) {
  expect_error("solver_iterations", "2.5", {"whole number"});
  expect_error("solver_iterations", "0", {"positive"});
  expect_error("solver_residual", "-1", {"non-negative"});
  expect_error("contact_threshold", "-0.001", {"non-negative"});
  expect_error("contact_threshold", "0.5", {"plausible range", "m"});
}

TEST_F(ProfilePhysics, OverridesAreChecked) {
  RobotProfile p = load_profile(kShippedProfile);
  set_profile_number(p, "physics.rate", 1000);
  EXPECT_EQ(p.physics.rate, 1000);
  EXPECT_THROW(set_profile_number(p, "physics.rate", 1e9), std::invalid_argument);
  p.physics.rate = 333;
  EXPECT_THROW(validate(p.physics, p.firmware, "here"), std::runtime_error);
}

}  // namespace
