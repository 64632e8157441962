// `tracklab excite`, `calibrate` and `replay` as a user runs them: record a robot whose profile
// differs from the nominal one, calibrate the nominal profile to it, replay logs; bad input
// refused with nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sim/robot/profile.hpp"
#include "tests/support/cli.hpp"
#include "tests/support/profile_copy.hpp"

namespace tracklab {
namespace {

namespace fs = std::filesystem;
using namespace test::cli;

// About 13 s: a linear step out and back and a stop-and-go burst.
const char* kPlan = R"(name: cli
period: 0.1
segments:
  - {type: rest, duration: 0.5}
  - {type: step, v: 0.3, hold: 2, rest: 1}
  - {type: stop_and_go, v: 0.4, go: 1.0, stop: 1.0, repeat: 1}
)";

class CliCalibrate : public CliTest {
 protected:
  fs::path plan_ = dir_ / "plan.yaml";
  void SetUp() override { std::ofstream(plan_) << kPlan; }
};

TEST_F(CliCalibrate, APlanOutsideTheSpaceIsRefusedBeforeAnythingIsWritten) {
  const auto r = test::tracklab("excite --backend sim --space 1x1 --out " + (dir_ / "a").string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("default.yaml: the plan needs"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the space is 1.00 m x 1.00 m"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "a"));
  const auto s =
      test::tracklab("excite --backend sim --serial /dev/null --out " + (dir_ / "b").string());
  EXPECT_NE(s.rc, 0);
  EXPECT_NE(s.output.find("--serial, --connect and --lockstep are for --backend arcos"),
            std::string::npos)
      << s.output;
}

TEST_F(CliCalibrate, RecordCalibrateAndReplayAPerturbedRobot) {
  test::ProfileCopy copy("tracklab_cli_calib");
  const fs::path real = copy.replace("trans_latency: 0.05 ", "trans_latency: 0.1 ");
  const fs::path log = dir_ / "log";
  auto r = test::tracklab("excite --backend sim --profile " + real.string() + " --plan " +
                          plan_.string() + " --out " + log.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const std::string csv = slurp(log / "excite.csv");
  // The header and one row per command: 0.5 + 2 (2 + 1) + 2 (1 + 1) s at 0.1 s.
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "t_host,t,v_cmd,w_cmd,t_send,x,y,theta,v_left,v_right,v,w,stall_left,stall_right,"
            "motors_enabled,battery,x_true,y_true,theta_true,v_true,w_true");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 105);
  EXPECT_NE(slurp(log / "excite.yaml").find("name: cli"), std::string::npos);

  const fs::path out = dir_ / "cal";
  r = test::tracklab("calibrate --logs " + log.string() +
                     " --params firmware.trans_latency,firmware.trans_accel,firmware.rot_latency"
                     " --stages firmware --out " +
                     out.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("sim-to-real gap"), std::string::npos) << r.output;
  // The straight-line plan cannot tell the rotational latency: reported, not fitted.
  EXPECT_NE(r.output.find("firmware.rot_latency: not excited by the logs"), std::string::npos)
      << r.output;
  const RobotProfile cal = load_profile(out / "profile.yaml");
  EXPECT_NEAR(cal.firmware.trans_latency, 0.1, 0.010);
  EXPECT_NEAR(cal.firmware.trans_accel / 0.3, 1, 0.05);
  EXPECT_EQ(cal.firmware.rot_latency, 0.23);
  const std::string yaml = slurp(out / "profile.yaml");
  EXPECT_NE(yaml.find("# calibrated: nominal 0.05, fitted"), std::string::npos) << yaml;
  const std::string json = slurp(out / "calibration.json");
  EXPECT_NE(json.find("\"key\": \"firmware.rot_latency\""), std::string::npos);
  EXPECT_NE(json.find("\"identifiable\": false"), std::string::npos);
  EXPECT_NE(json.find("\"gap_before\""), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "index.html"));
  EXPECT_TRUE(fs::exists(out / "log0-v.png"));
  EXPECT_FALSE(fs::exists(out / ".profile.yaml.check"));

  // The calibrated profile replays the log closer than the nominal one.
  r = test::tracklab("replay " + log.string() + " --out " + (dir_ / "nominal").string());
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("sim-to-real gap of"), std::string::npos) << r.output;
  r = test::tracklab("replay " + log.string() + " --profile " + (out / "profile.yaml").string() +
                     " --out " + (dir_ / "calibrated").string());
  ASSERT_EQ(r.rc, 0) << r.output;
  auto position = [](const fs::path& gap) {
    const std::string j = slurp(gap);
    const auto at = j.find("\"position\": ") + 12;
    return std::stod(j.substr(at, j.find(',', at) - at));
  };
  EXPECT_LT(3 * position(dir_ / "calibrated/gap.json"), position(dir_ / "nominal/gap.json"));
  EXPECT_TRUE(fs::exists(dir_ / "calibrated/index.html"));
}

TEST_F(CliCalibrate, ALogAtRestIsRefusedAndNothingIsWritten) {
  std::ofstream(plan_) << "name: rest\nperiod: 0.1\nsegments:\n  - {type: rest, duration: 2}\n";
  const fs::path log = dir_ / "rest";
  ASSERT_EQ(
      test::tracklab("excite --backend sim --plan " + plan_.string() + " --out " + log.string()).rc,
      0);
  const auto r =
      test::tracklab("calibrate --logs " + log.string() + " --out " + (dir_ / "cal").string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("the robot is at rest in this log"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find((log / "excite.csv").string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "cal"));
  const auto p =
      test::tracklab("calibrate --logs " + log.string() +
                     " --params firmware.wheel_radius_left --out " + (dir_ / "cal").string());
  EXPECT_NE(p.rc, 0);
  EXPECT_NE(p.output.find("ground truth"), std::string::npos) << p.output;
}

// The recording's own x_true, y_true, theta_true (under sim) as a motion-capture file.
std::string truth_csv(const fs::path& excite_csv) {
  std::istringstream in(slurp(excite_csv));
  std::string line, out = "t,x,y,theta\n";
  std::getline(in, line);
  double t0 = -1;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    const double t = std::stod(f[1]);
    if (t0 < 0) t0 = t;
    out += std::to_string(t - t0) + "," + f[16] + "," + f[17] + "," + f[18] + "\n";
  }
  return out;
}

TEST_F(CliCalibrate, GroundTruthFreesTheDriveGeometryAndBadLogsOrTruthAreRefusedByLine) {
  const fs::path log = dir_ / "log";
  ASSERT_EQ(
      test::tracklab("excite --backend sim --plan " + plan_.string() + " --out " + log.string()).rc,
      0);
  const fs::path truth = dir_ / "mocap.csv";
  std::ofstream(truth) << truth_csv(log / "excite.csv");
  const fs::path out = dir_ / "cal";
  // The nominal robot: its geometry is the URDF's, and the fit keeps it within a tenth of a mm.
  auto r = test::tracklab("calibrate --logs " + log.string() + " --truth " + truth.string() +
                          " --params firmware.trans_latency,body.wheel_radius_left,"
                          "body.wheel_radius_right --bullet-evaluations 6 --jobs 2 --out " +
                          out.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("truth: " + truth.string() + ": 105 measured poses"), std::string::npos)
      << r.output;
  EXPECT_NE(slurp(out / "calibration.json").find("\"truth_after\""), std::string::npos);
  const std::string yaml = slurp(out / "profile.yaml");
  const std::string key = "#   body.wheel_radius_left: ";
  const auto at = yaml.find(key);
  ASSERT_NE(at, std::string::npos) << yaml;
  EXPECT_NEAR(std::stod(yaml.substr(at + key.size())), 0.0975, 1e-4) << yaml;
  EXPECT_NO_THROW(load_profile(out / "profile.yaml"));

  // Without --truth the geometry needs it, and says so.
  r = test::tracklab("calibrate --logs " + log.string() +
                     " --params firmware.trans_latency,body.wheel_separation --stages firmware "
                     "--out " +
                     (dir_ / "cal2").string());
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("body.wheel_separation: needs ground truth (--truth)"), std::string::npos)
      << r.output;

  // Bad input, each refused naming the file and line, nothing written: a truncated log, a
  // duplicated report, a truth file with a bad row, a --truth per log miscounted.
  const std::string csv = slurp(log / "excite.csv");
  auto refused = [&](const std::string& args, const std::string& what) {
    const fs::path bad_out = dir_ / "bad";
    const auto b = test::tracklab("calibrate " + args + " --out " + bad_out.string());
    EXPECT_NE(b.rc, 0) << args;
    EXPECT_NE(b.output.find(what), std::string::npos) << b.output;
    EXPECT_FALSE(fs::exists(bad_out)) << args;
  };
  const fs::path cut = dir_ / "cut";
  fs::create_directories(cut);
  fs::copy_file(log / "excite.yaml", cut / "excite.yaml");
  std::ofstream(cut / "excite.csv") << csv.substr(0, csv.size() - 30);
  refused("--logs " + cut.string(), (cut / "excite.csv").string() + ":106: the last row");
  const fs::path twice = dir_ / "twice";
  fs::create_directories(twice);
  fs::copy_file(log / "excite.yaml", twice / "excite.yaml");
  const std::size_t row3 = csv.find('\n', csv.find('\n', csv.find('\n') + 1) + 1) + 1;
  const std::string third = csv.substr(row3, csv.find('\n', row3) + 1 - row3);
  std::ofstream(twice / "excite.csv") << csv.substr(0, row3) + third + csv.substr(row3);
  refused("--logs " + twice.string(), (twice / "excite.csv").string() + ":5:");
  std::ofstream(dir_ / "bad.csv") << "t,x,y,theta\n0,0,0,0\n0.1,0,north,0\n";
  refused("--logs " + log.string() + " --truth " + (dir_ / "bad.csv").string(),
          (dir_ / "bad.csv").string() + ":3: y: expected a number");
  refused("--logs " + log.string() + " --truth " + truth.string() + "," + truth.string(),
          "--truth: 2 file(s) for 1 --logs folder(s)");
}

TEST_F(CliCalibrate, ARunsLogIsReplayedByItsCommands) {
  const fs::path run = dir_ / "run";
  ASSERT_EQ(
      test::tracklab("run --controller lacr --trajectory square --duration 5 --no-plots --out " +
                     run.string())
          .rc,
      0);
  const auto r = test::tracklab("replay " + (run / "log.csv").string() + " --out " +
                                (dir_ / "replay").string());
  ASSERT_EQ(r.rc, 0) << r.output;
  // The run was the same simulated robot under the same commands: no gap.
  EXPECT_NE(r.output.find("position 0.0 mm, heading 0.00 deg, v 0.0 mm/s, w 0.00 deg/s"),
            std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace tracklab
