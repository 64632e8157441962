// Logs: excite.csv and excite.yaml written and read back exactly; bad logs (truncated, another
// robot, a clock that jumps, reports duplicated or missing, a robot at rest) refused naming the
// file and the line.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "sim/calibrate/excite.hpp"
#include "sim/calibrate/log.hpp"
#include "sim/calibrate/replay.hpp"
#include "sim/core/format.hpp"
#include "sim/robot/model_backend.hpp"
#include "tests/support/expect_error.hpp"
#include "tests/support/files.hpp"
#include "tests/support/profile_copy.hpp"
#include "tests/support/temp_dir.hpp"

namespace tracklab::calibrate {
namespace {

namespace fs = std::filesystem;

// A log of `rows` periods: a command ramp and reports with every field set and distinct, as an
// ARCOS recording of the Pioneer would be (CONFIG's 125 ticks per mm, 100 ms SIP cycle).
CommandLog sample(std::size_t rows = 30) {
  CommandLog log;
  log.period = 0.1;
  log.robot = {"arcos:tcp:127.0.0.1:8101",
               "tracklab",
               "Pioneer",
               "p3dx-sh",
               {{"sip_cycle", 0.1}, {"ticks_mm", 125}}};
  log.plan_yaml = "name: sample\nperiod: 0.1\n";
  for (std::size_t k = 0; k < rows; ++k) {
    LogRow r;
    r.t = 0.1 * static_cast<double>(k);
    r.t_host = 0.013 + r.t / 3;
    r.t_send = r.t_host + 1e-5;
    r.cmd = {0.01 * static_cast<double>(k), -0.02 * static_cast<double>(k)};
    r.report.t = r.t;
    r.report.odom = {0.001 * static_cast<double>(k), -0.002 * static_cast<double>(k), 0.1 / 3};
    r.report.v_left = 0.011 * static_cast<double>(k);
    r.report.v_right = 0.009 * static_cast<double>(k);
    r.report.twist = {0.01 * static_cast<double>(k), -0.006 * static_cast<double>(k)};
    r.report.battery = 12.3;
    r.report.stall_left = k == 7;
    r.report.motors_enabled = true;
    log.rows.push_back(r);
  }
  return log;
}

void write(const fs::path& dir, const CommandLog& log, const std::string& csv = "") {
  fs::create_directories(dir);
  std::ofstream(dir / "excite.yaml") << excite_yaml(log);
  std::ofstream(dir / "excite.csv", std::ios::binary) << (csv.empty() ? excite_csv(log) : csv);
}

// The CSV's text with line `n` (1-based, the header is 1) replaced by `text` ("" removes it).
std::string with_line(const std::string& csv, int n, const std::string& text, bool remove = false) {
  std::string out;
  std::size_t pos = 0;
  for (int line = 1; pos < csv.size(); ++line) {
    const std::size_t nl = csv.find('\n', pos);
    const std::string l = csv.substr(pos, nl - pos);
    if (line != n)
      out += l + "\n";
    else if (!remove)
      out += text + "\n";
    pos = nl + 1;
  }
  return out;
}

std::string line_of(const std::string& csv, int n) {
  std::size_t pos = 0;
  for (int line = 1; line < n; ++line) pos = csv.find('\n', pos) + 1;
  return csv.substr(pos, csv.find('\n', pos) - pos);
}

class CalibrateLog : public ::testing::Test {
 protected:
  test::TempDir tmp_{"tracklab_calib_log"};
  fs::path dir_ = tmp_.path() / "log";
};

TEST_F(CalibrateLog, WrittenAndReadBackExactly) {
  const CommandLog log = sample();
  write(dir_, log);
  const CommandLog back = read_log(dir_);
  ASSERT_EQ(back.rows.size(), log.rows.size());
  EXPECT_EQ(back.period, 0.1);
  EXPECT_EQ(back.robot.type, "Pioneer");
  EXPECT_EQ(back.robot.subtype, "p3dx-sh");
  EXPECT_EQ(back.robot.config.at("ticks_mm"), 125);
  EXPECT_EQ(back.plan_yaml, log.plan_yaml);
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    const LogRow &a = log.rows[k], &b = back.rows[k];
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(a.t_host, b.t_host);
    EXPECT_EQ(a.t_send, b.t_send);
    EXPECT_EQ(a.cmd.v, b.cmd.v);
    EXPECT_EQ(a.cmd.w, b.cmd.w);
    EXPECT_EQ(a.report.odom.theta, b.report.odom.theta);
    EXPECT_EQ(a.report.v_left, b.report.v_left);
    EXPECT_EQ(a.report.twist.w, b.report.twist.w);
    EXPECT_EQ(a.report.stall_left, b.report.stall_left);
    EXPECT_EQ(b.line, static_cast<int>(k) + 2);
    EXPECT_FALSE(b.has_truth);
  }
}

TEST_F(CalibrateLog, ATruncatedLogIsRefusedNamingItsLastLine) {
  const std::string csv = excite_csv(sample());
  // Cut mid-row: the last line has no end and too few fields.
  write(dir_, sample(), csv.substr(0, csv.size() - 20));
  test::expect_error([&] { read_log(dir_); },
                     {(dir_ / "excite.csv").string() + ":31:", "truncated"});
  // A row with fields missing (a damaged line in the middle).
  write(dir_, sample(), with_line(csv, 5, "0.1,0.4,0.03"));
  test::expect_error([&] { read_log(dir_); },
                     {(dir_ / "excite.csv").string() + ":5:", "3 fields, expected 21"});
}

TEST_F(CalibrateLog, DuplicatedAndMissingReportsAndClockJumpsAreRefusedByLine) {
  const std::string csv = excite_csv(sample());
  const std::string file = (dir_ / "excite.csv").string();
  // Line 6 (row 4) given twice.
  write(dir_, sample(), with_line(csv, 6, line_of(csv, 6) + "\n" + line_of(csv, 6)));
  test::expect_error([&] { read_log(dir_); }, {file + ":7:", "repeated", "duplicated report"});
  // Rows 4 and 5 gone: 0.3 s between the reports of lines 5 and 6.
  write(dir_, sample(), with_line(with_line(csv, 6, "", true), 6, "", true));
  test::expect_error([&] { read_log(dir_); }, {file + ":6:", "2 report(s) missing", "t = 0.3 s"});
  // The robot clock jumps back a second, and ahead by a minute.
  CommandLog back = sample();
  for (std::size_t k = 10; k < back.rows.size(); ++k) back.rows[k].t -= 1.0;
  write(dir_, back);
  test::expect_error([&] { read_log(dir_); }, {file + ":12:", "jumps back from 0.9 s"});
  CommandLog ahead = sample();
  for (std::size_t k = 10; k < ahead.rows.size(); ++k) ahead.rows[k].t += 60;
  write(dir_, ahead);
  test::expect_error([&] { read_log(dir_); }, {file + ":12:", "clock jumps from 0.9 s to 61 s"});
}

TEST_F(CalibrateLog, ALogOfAnotherRobotIsRefusedAgainstTheProfile) {
  const RobotProfile pioneer = load_profile(test::kShippedProfile);
  CommandLog log = sample();
  write(dir_, log);
  EXPECT_NO_THROW(check_log_matches(read_log(dir_), pioneer));
  // Another robot's encoders and wheels: CONFIG's ticks per mm are not the Pioneer's 125.
  log.robot.config["ticks_mm"] = 60;
  write(dir_, log);
  test::expect_error([&] { check_log_matches(read_log(dir_), pioneer); },
                     {(dir_ / "excite.yaml").string(), "ticks_mm: 60 encoder ticks per mm",
                      "give 125", "another robot type"});
  // A robot reporting every 50 ms.
  CommandLog fast = sample();
  for (std::size_t k = 0; k < fast.rows.size(); ++k) fast.rows[k].t = 0.05 * static_cast<double>(k);
  fast.period = 0.05;
  write(dir_, fast);
  test::expect_error([&] { check_log_matches(read_log(dir_), pioneer); },
                     {"period: 0.05 s", "reports every 0.1 s"});
  // A simulated recording of another robot (the burger) by name.
  CommandLog burger = sample();
  burger.robot = {"sim:burger", "burger", "sim", "burger", {}};
  write(dir_, burger);
  test::expect_error([&] { check_log_matches(read_log(dir_), pioneer); },
                     {"robot.name: 'burger'", "'pioneer3dx'"});
}

TEST_F(CalibrateLog, ALogOfTheRobotAtRestIsRefused) {
  CommandLog rest = sample();
  for (LogRow& r : rest.rows)
    r.cmd = {}, r.report.twist = {}, r.report.v_left = r.report.v_right = 0;
  write(dir_, rest);
  test::expect_error([&] { check_moving(read_log(dir_)); },
                     {(dir_ / "excite.csv").string(), "at rest", "determines no parameter"});
  // Commanded but never moving (motors off, a stalled robot): still nothing to fit.
  for (LogRow& r : rest.rows) r.cmd = {0.3, 0};
  write(dir_, rest);
  test::expect_error([&] { check_moving(read_log(dir_)); }, {"at rest", "no reported speed"});
  EXPECT_NO_THROW(check_moving(sample()));
}

TEST_F(CalibrateLog, MeasuredPosesAreReadByTimeOrByLapAndBadOnesRefusedByLine) {
  CommandLog log = sample();  // 30 rows: 0 to 2.9 s
  fs::create_directories(dir_);
  const fs::path file = dir_ / "truth.csv";
  std::ofstream(file) << "t,x,y,theta\n0,0,0,0\n0.05,0.001,0,0.01\n2.9,0.5,-0.1,1\n";
  read_truth(file, log);
  ASSERT_EQ(log.truth.size(), 3u);
  EXPECT_EQ(log.truth[1].t, 0.05);
  EXPECT_EQ(log.truth[2].pose.theta, 1);
  EXPECT_EQ(log.truth_file, file);
  auto refused = [&](const std::string& text, std::initializer_list<std::string> parts) {
    std::ofstream(file) << text;
    CommandLog l = sample();
    l.plan_yaml = "name: s\nperiod: 0.1\nsegments:\n  - {type: rest, duration: 3}\n";
    test::expect_error([&] { read_truth(file, l); }, parts);
    EXPECT_TRUE(l.truth.empty());
  };
  refused("time,x,y,theta\n0,0,0,0\n", {file.string() + ":1:", "t,x,y,theta", "lap,x,y,theta"});
  refused("t,x,y,theta\n0,0,0,0\n3.5,0,0,0\n",
          {file.string() + ":3:", "3.5 s is outside the log (0 to 2.9 s"});
  refused("t,x,y,theta\n1,0,0,0\n1,0,0,0\n", {file.string() + ":3:", "not after the row before"});
  refused("t,x,y,theta\n1,0,zero,0\n", {file.string() + ":2:", "y: expected a number"});
  refused("t,x,y,theta\n1,0,0\n", {file.string() + ":2:", "3 fields, expected 4"});
  // Laps count the plan's squares: a plan of rest has none.
  refused("lap,x,y,theta\n1,0,0,0\n",
          {file.string() + ":2:", "lap: expected a whole number in [1, 0]"});
}

TEST_F(CalibrateLog, ARunsLogIsReadByItsCommandColumns) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "log.csv")
      << "t,x_ref,y_ref,x,y,theta,v,w,v_ref,w_ref,v_cmd,w_cmd,x_true,y_true,theta_true,v_true,"
         "w_true,contact\n"
         "0,0,0,0,0,0,0,0,0,0,0.2,0.1,,,,,,0\n"
         "0.1,0,0,0.001,0,0,0.01,0,0,0,0.2,0.1,,,,,,0\n"
         "0.2,0,0,0.003,0,0.001,0.03,0.01,0,0,0.25,0.1,,,,,,0\n";
  const CommandLog log = read_log(dir_);
  ASSERT_EQ(log.rows.size(), 3u);
  EXPECT_FALSE(log.has_wheels);
  EXPECT_DOUBLE_EQ(log.period, 0.1);
  EXPECT_EQ(log.rows[2].cmd.v, 0.25);
  EXPECT_EQ(log.rows[2].report.twist.w, 0.01);
  std::ofstream(dir_ / "log.csv") << "t,x,y\n0,0,0\n";
  test::expect_error([&] { read_log(dir_); }, {"log.csv:1:", "no column 'theta'"});
}

// The model plant as the recorded robot: what record() leaves it in.
struct ModelRobot {
  RobotProfile profile = load_profile(test::kShippedProfile);
  ModelBackend backend{profile, [] {
                         ModelOptions o;
                         o.accel_limits = o.report = true;
                         return o;
                       }()};
};

const char* kSteps =
    "name: s\nperiod: 0.1\nsegments:\n  - {type: step, v: 0.2, hold: 1, rest: 0.5}\n";

TEST(CalibrateRecord, OneRowPerCommandAndTheRobotStoppedAfterThePlan) {
  ModelRobot m;
  const ExcitePlan plan = parse_plan(kSteps, "s");
  const CommandLog log = record(m.backend, plan, identify_backend(m.backend, "pioneer3dx"));
  ASSERT_EQ(log.rows.size(), plan.commands.size());
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    EXPECT_EQ(log.rows[k].cmd.v, plan.commands[k].v);
    EXPECT_NEAR(log.rows[k].t, 0.1 * static_cast<double>(k), 1e-9);
    EXPECT_LE(log.rows[k].t_host, log.rows[k].t_send);
    EXPECT_TRUE(log.rows[k].has_truth);
  }
  EXPECT_EQ(log.robot.name, "pioneer3dx");
  // Stopped: the backend takes no command after the plan.
  EXPECT_THROW(m.backend.write({0.1, 0}), std::runtime_error);
}

TEST(CalibrateRecord, EveryCommandPassesTheGate) {
  ModelRobot m;
  RecordOptions o;
  o.gate = [](const Twist2& c, const RobotReport&) { return Twist2{std::min(c.v, 0.1), c.w}; };
  const CommandLog log = record(m.backend, parse_plan(kSteps, "s"), {}, o);
  double top = 0;
  for (const LogRow& r : log.rows) top = std::max(top, r.cmd.v);
  EXPECT_EQ(top, 0.1);
}

TEST(CalibrateRecord, AStopRequestStopsTheRobotAndRecordsNothing) {
  ModelRobot m;
  std::stop_source stop;
  RecordOptions o;
  o.stop = stop.get_token();
  o.progress = [&](std::size_t row, std::size_t) {
    if (row == 5) stop.request_stop();
  };
  test::expect_error([&] { record(m.backend, parse_plan(kSteps, "s"), {}, o); },
                     {"excite: stopped after 5 of 30 periods"});
  EXPECT_THROW(m.backend.write({0.1, 0}), std::runtime_error);
  // A backend that fails mid-plan is stopped as well before the error goes on.
  ModelRobot failing;
  RecordOptions bad;
  bad.gate = [](const Twist2& c, const RobotReport& r) {
    if (r.t > 0.75) throw std::runtime_error("link lost");
    return c;
  };
  test::expect_error([&] { record(failing.backend, parse_plan(kSteps, "s"), {}, bad); },
                     {"link lost"});
  EXPECT_THROW(failing.backend.write({0.1, 0}), std::runtime_error);
}

}  // namespace
}  // namespace tracklab::calibrate
