// The robot profile loader: the shipped Pioneer profile's values and every kind of bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include "sim/robot/profile.hpp"
#include "tests/support/files.hpp"

namespace fs = std::filesystem;
using tracklab::load_profile;
using tracklab::RobotProfile;

namespace {

const fs::path kDefault = fs::path(TRACKLAB_SOURCE_DIR) / "robots/pioneer3dx/profile.yaml";

using tracklab::test::slurp;

// A copy of the default profile with one line replaced (or removed), written to a scratch file.
class BadProfile : public ::testing::Test {
 protected:
  fs::path write(const std::string& text) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    fs::path dir = fs::path(TRACKLAB_BINARY_DIR) / "test-scratch" / "sim_profile";
    fs::create_directories(dir);
    fs::path file = dir / (std::string(info->name()) + ".yaml");
    std::ofstream(file) << text;
    return file;
  }
  // Replaces the first line that starts (after indentation) with `prefix`.
  fs::path with_line(const std::string& prefix, const std::string& replacement) {
    std::string text = slurp(kDefault);
    std::istringstream in(text);
    std::ostringstream out;
    std::string line;
    bool done = false;
    while (std::getline(in, line)) {
      auto first = line.find_first_not_of(' ');
      if (!done && first != std::string::npos && line.compare(first, prefix.size(), prefix) == 0) {
        if (!replacement.empty()) out << line.substr(0, first) << replacement << '\n';
        done = true;
        continue;
      }
      out << line << '\n';
    }
    EXPECT_TRUE(done) << "no line starts with " << prefix;
    return write(out.str());
  }
  // The error message of loading `file`; fails the test if it loads.
  std::string error_of(const fs::path& file) {
    try {
      load_profile(file);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    ADD_FAILURE() << file << " loaded without error";
    return {};
  }
};

}  // namespace

TEST(Profile, DefaultLoadsWithDocumentedValues) {
  RobotProfile p = load_profile(kDefault);
  EXPECT_EQ(p.urdf, kDefault.parent_path() / "pioneer3dx.urdf");
  EXPECT_EQ(p.left_wheel_joint, "left_wheel_joint");
  EXPECT_EQ(p.right_wheel_joint, "right_wheel_joint");
  // Values from shared/docs/pioneer3dx.md; exact because the YAML spells them exactly.
  EXPECT_DOUBLE_EQ(p.firmware.wheel_radius_left, 0.0975);
  EXPECT_DOUBLE_EQ(p.firmware.wheel_radius_right, 0.0975);
  EXPECT_DOUBLE_EQ(p.firmware.wheel_separation, 0.33);
  EXPECT_DOUBLE_EQ(p.firmware.trans_accel, 0.3);
  EXPECT_DOUBLE_EQ(p.firmware.trans_decel, 0.3);
  EXPECT_DOUBLE_EQ(p.firmware.rot_accel, 100 * std::numbers::pi / 180);  // 100 deg/s^2
  EXPECT_DOUBLE_EQ(p.firmware.rot_decel, 100 * std::numbers::pi / 180);
  EXPECT_DOUBLE_EQ(p.firmware.report_period, 0.1);
  EXPECT_DOUBLE_EQ(p.firmware.watchdog_timeout, 2.0);
  EXPECT_DOUBLE_EQ(p.motor.battery_voltage, 12.0);
  EXPECT_DOUBLE_EQ(p.firmware.battery_voltage, p.motor.battery_voltage);
  // The encoder count follows from the drive train: 500 lines, x4 quadrature, the gearbox.
  EXPECT_DOUBLE_EQ(p.firmware.encoder_ticks_per_rev, 500 * 4 * p.motor.gear_ratio);
  // The report must be a whole number of servo periods (the firmware counts them).
  double n = p.firmware.report_period * p.firmware.servo_rate;
  EXPECT_NEAR(n, std::round(n), 1e-9);
  // The speed maxima sit below the absolute tops.
  EXPECT_LE(p.firmware.trans_vel_max, p.firmware.trans_vel_top);
  EXPECT_LE(p.firmware.rot_vel_max, p.firmware.rot_vel_top);
  // The paper's models, G_v = e^-0.22s/(0.5s+1), G_w = e^-0.32s/(0.15s+1).
  EXPECT_DOUBLE_EQ(p.linear.k, 1.0);
  EXPECT_DOUBLE_EQ(p.linear.tau, 0.5);
  EXPECT_DOUBLE_EQ(p.linear.t0, 0.22);
  EXPECT_DOUBLE_EQ(p.angular.k, 1.0);
  EXPECT_DOUBLE_EQ(p.angular.tau, 0.15);
  EXPECT_DOUBLE_EQ(p.angular.t0, 0.32);
}

TEST(Profile, MotorCanReachTheTopSpeed) {
  // No-load wheel speed at full battery, U / (k_e N), must exceed the firmware's top rim speed,
  // or the PID could never hold trans_vel_top.
  RobotProfile p = load_profile(kDefault);
  double omega = p.motor.battery_voltage / (p.motor.torque_constant * p.motor.gear_ratio);
  EXPECT_GT(omega * p.firmware.wheel_radius_left, p.firmware.trans_vel_top);
}

TEST_F(BadProfile, MissingFileNamesIt) {
  std::string e = error_of("/nonexistent/profile.yaml");
  EXPECT_NE(e.find("/nonexistent/profile.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("cannot open"), std::string::npos) << e;
}

TEST_F(BadProfile, MalformedYamlNamesFileAndLine) {
  fs::path f = write("urdf: x.urdf\nfirmware: [1, 2\nmotor: {}\n");
  std::string e = error_of(f);
  EXPECT_NE(e.find(f.string()), std::string::npos) << e;
  EXPECT_NE(e.find("malformed YAML"), std::string::npos) << e;
}

TEST_F(BadProfile, UnknownKeyNamesPathAndLine) {
  // Replace servo_rate's line by itself plus a misspelt key after it.
  std::string text = slurp(kDefault);
  auto pos = text.find("  servo_rate:");
  ASSERT_NE(pos, std::string::npos);
  int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
  text.insert(pos, "  servo_rat: 200\n");
  fs::path f = write(text);
  std::string e = error_of(f);
  EXPECT_NE(e.find("firmware.servo_rat: unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find(f.string() + ":" + std::to_string(line) + ":"), std::string::npos) << e;
}

TEST_F(BadProfile, UnknownTopLevelKey) {
  std::string e = error_of(write(slurp(kDefault) + "colour: red\n"));
  EXPECT_NE(e.find("colour: unknown key"), std::string::npos) << e;
}

TEST_F(BadProfile, WrongTypeNamesPath) {
  std::string e = error_of(with_line("trans_accel:", "trans_accel: fast"));
  EXPECT_NE(e.find("firmware.trans_accel: expected a number"), std::string::npos) << e;
  e = error_of(with_line("linear:", "linear: 3"));
  EXPECT_NE(e.find("models.linear: expected a mapping"), std::string::npos) << e;
  e = error_of(with_line("urdf:", "urdf: [a, b]"));
  EXPECT_NE(e.find("urdf: expected a non-empty string"), std::string::npos) << e;
}

TEST_F(BadProfile, NegativePeriodRejected) {
  std::string e = error_of(with_line("report_period:", "report_period: -0.1"));
  EXPECT_NE(e.find("firmware.report_period: expected a positive number"), std::string::npos) << e;
  e = error_of(with_line("watchdog_timeout:", "watchdog_timeout: 0"));
  EXPECT_NE(e.find("firmware.watchdog_timeout: expected a positive"), std::string::npos) << e;
}

TEST_F(BadProfile, NanAndInfRejected) {
  std::string e = error_of(with_line("kp:", "kp: .nan"));
  EXPECT_NE(e.find("firmware.kp: expected a finite number"), std::string::npos) << e;
  e = error_of(with_line("resistance:", "resistance: .inf"));
  EXPECT_NE(e.find("motor.resistance: expected a finite number"), std::string::npos) << e;
  e = error_of(with_line("linear:", "linear: {k: 1.0, tau: .nan, t0: 0.22}"));
  EXPECT_NE(e.find("models.linear.tau: expected a finite number"), std::string::npos) << e;
}

TEST_F(BadProfile, MissingKeyNamed) {
  std::string e = error_of(with_line("watchdog_timeout:", ""));
  EXPECT_NE(e.find("firmware.watchdog_timeout: missing required key"), std::string::npos) << e;
}

TEST_F(BadProfile, OutOfRangeRejected) {
  std::string e = error_of(with_line("gear_efficiency:", "gear_efficiency: 1.5"));
  EXPECT_NE(e.find("motor.gear_efficiency: expected a number in (0, 1]"), std::string::npos) << e;
  e = error_of(with_line("angular:", "angular: {k: 1.0, tau: 0, t0: 0.32}"));
  EXPECT_NE(e.find("models.angular.tau: expected a positive number"), std::string::npos) << e;
  // 0.1234 s is not a whole number of 5 ms servo periods.
  e = error_of(with_line("report_period:", "report_period: 0.1234"));
  EXPECT_NE(e.find("firmware.report_period: expected a whole number"), std::string::npos) << e;
  e = error_of(with_line("trans_vel_max:", "trans_vel_max: 5.0"));
  EXPECT_NE(e.find("firmware.trans_vel_max: expected at most"), std::string::npos) << e;
}
