// A recorded command stream and what the robot reported under it: `tracklab excite`'s
// excite.csv + excite.yaml, or a run's log.csv (its v_cmd, w_cmd columns). The reader checks
// what a fit relies on (whole rows, one report per period, a clock that only moves forward) and
// names the file and line of the first row that breaks it.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "sim/calibrate/plan.hpp"
#include "sim/core/types.hpp"

namespace tracklab::calibrate {

// One control period: the report read at its start and the command sent after it.
struct LogRow {
  double t_host = 0;  // s, host clock when the report was read (from the recording's start)
  double t = 0;       // s, the robot's clock of the report
  Twist2 cmd;         // the command sent after reading it
  double t_send = 0;  // s, host clock when it was sent
  RobotReport report;
  bool has_truth = false;  // simulation only: the true pose and twist
  Pose2 true_pose;
  Twist2 true_twist;
  int line = 0;  // 1-based line of the file it was read from (0: recorded, not read)
};

// Who was recorded: the backend and, over ARCOS, what the robot says it is.
struct RobotIdentity {
  std::string backend;                   // Backend::name(): "sim:pioneer3dx", "arcos:tcp:..."
  std::string name, type, subtype;       // SYNC2 (ARCOS), or the profile's robot under sim/model
  std::map<std::string, double> config;  // CONFIG's numbers in SI (ARCOS only), by field
};

// A measured pose of the robot (motion capture, a tape measure): ground truth for what odometry
// cannot see. In the frame of the robot's pose at the log's first report (x ahead, y to its left).
struct TruthPose {
  double t = 0;  // s since the log's first report
  Pose2 pose;
  int line = 0;  // of the truth file
};

struct CommandLog {
  std::filesystem::path file;  // the CSV read (or to be written)
  double period = 0.1;         // s per row
  RobotIdentity robot;
  std::string plan_yaml;  // excite.yaml's plan (empty for a run's log)
  std::vector<LogRow> rows;
  bool has_wheels = true;            // v_left / v_right recorded (a run's log.csv has none)
  std::filesystem::path truth_file;  // read_truth's file; empty: no ground truth
  std::vector<TruthPose> truth;      // in time order
};

// The excite.csv header, in order.
const char* excite_csv_header();
// excite.csv's text: one line per row, every number as format_number writes it (exact).
std::string excite_csv(const CommandLog& log);
// excite.yaml's text: the period, the robot's identity, the plan.
std::string excite_yaml(const CommandLog& log);

// Reads DIR/excite.csv and DIR/excite.yaml, or a run's FILE (log.csv: t, x, y, theta, v, w,
// v_cmd, w_cmd; period from the spacing of its first rows, or DIR/log.csv of a run folder).
// Throws std::runtime_error "FILE:LINE: what" on a missing column, a short or unparsable row
// (a truncated file), a report repeated (the same robot time twice), missing reports (a gap of
// more than half a period over the period) or a clock that jumps back or ahead.
CommandLog read_log(const std::filesystem::path& dir_or_file);

// Reads measured poses of the robot recorded in `log` into log.truth, from a CSV of either kind:
//   t,x,y,theta    motion capture: s since the log's first report, m, m, rad, any rate;
//   lap,x,y,theta  UMBmark by hand: where the robot stands after the plan's lap-th square
//                  segment (1-based, in plan order), its rest included.
// Poses in the frame of the robot at the log's first report. Throws std::runtime_error
// "FILE:LINE: what" on another header, a bad number, a time outside the log or not after the
// row before, a lap the plan does not have (or a log without its plan).
void read_truth(const std::filesystem::path& file, CommandLog& log);

// Throws std::runtime_error naming the file unless the robot moved: some command and some
// reported speed beyond a noise floor (a fit from a robot at rest determines nothing).
void check_moving(const CommandLog& log);

}  // namespace tracklab::calibrate
