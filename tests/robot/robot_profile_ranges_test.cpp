// A profile value far outside what any wheeled robot has (encoder_ticks_per_rev: 1e30) is a typo
// or a unit slip: refused naming the file, the line, the key, the value and the plausible range,
// from a file and from an override alike. A key given twice in the file is refused too.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "sim/robot/profile.hpp"
#include "tests/support/profile_copy.hpp"

namespace fs = std::filesystem;
using namespace tracklab;
using tracklab::test::kShippedProfile;

namespace {

class ProfileRanges : public ::testing::Test {
 protected:
  // The shipped profile with the first occurrence of `from` replaced by `to`.
  fs::path with(const std::string& from, const std::string& to) { return copy_.replace(from, to); }
  std::string error_of(const fs::path& file) { return test::profile_error(file); }
  // The line number (1-based) of the first line holding `text` in `file`.
  int line_of(const fs::path& file, const std::string& text) {
    std::ifstream in(file);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n)
      if (line.find(text) != std::string::npos) return n;
    return -1;
  }
  test::ProfileCopy copy_{"tracklab_profile_ranges"};
};

}  // namespace

TEST_F(ProfileRanges, ShippedProfileIsInsideEveryRange) {
  EXPECT_EQ(error_of(kShippedProfile), "");
}

TEST_F(ProfileRanges, AbsurdEncoderResolutionNamesFileKeyValueAndRange) {
  const fs::path file = with("encoder_ticks_per_rev: 76600", "encoder_ticks_per_rev: 1e30");
  const std::string e = error_of(file);
  const int line = line_of(file, "encoder_ticks_per_rev:");
  EXPECT_NE(e.find(file.string() + ":" + std::to_string(line) + ":"), std::string::npos) << e;
  EXPECT_NE(e.find("firmware.encoder_ticks_per_rev"), std::string::npos) << e;
  EXPECT_NE(e.find("[1, 1e+08] ticks/rev"), std::string::npos) << e;
  EXPECT_NE(e.find("got 1e+30"), std::string::npos) << e;
}

TEST_F(ProfileRanges, BoundsAreInclusiveAndJustOutsideIsRefused) {
  // The 5 mm wheel is the smallest plausible one: accepted; 4 mm is not.
  EXPECT_EQ(error_of(with("wheel_radius_left: 0.0975", "wheel_radius_left: 0.005")), "");
  EXPECT_NE(error_of(with("wheel_radius_left: 0.0975", "wheel_radius_left: 0.004"))
                .find("firmware.wheel_radius_left: expected a value in the plausible range"),
            std::string::npos);
  // A 1 kV battery is a unit slip (mV?), not a robot.
  EXPECT_NE(error_of(with("battery_voltage: 12.0", "battery_voltage: 1000"))
                .find("motor.battery_voltage"),
            std::string::npos);
}

TEST_F(ProfileRanges, OverridesAreCheckedLikeTheFile) {
  RobotProfile p = load_profile(kShippedProfile);
  try {
    set_profile_number(p, "firmware.encoder_ticks_per_rev", 1e30);
    ADD_FAILURE() << "accepted 1e30 ticks/rev";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("firmware.encoder_ticks_per_rev: expected a value in the plausible range "
                     "[1, 1e+08] ticks/rev, got 1e+30"),
              std::string::npos)
        << m;
  }
  EXPECT_EQ(p.firmware.encoder_ticks_per_rev, 76600) << "unchanged by the refused override";
}

TEST_F(ProfileRanges, DuplicateKeyNamesBothLines) {
  const fs::path file = with("  kd: 0.0", "  kd: 0.0\n  kp: 8.0");
  const std::string e = error_of(file);
  const int first = line_of(file, "  kp: 4.0"), second = line_of(file, "  kp: 8.0");
  EXPECT_NE(e.find(file.string() + ":" + std::to_string(second) +
                   ": firmware.kp: duplicate key "
                   "(first at line " +
                   std::to_string(first) + ")"),
            std::string::npos)
      << e;
}
