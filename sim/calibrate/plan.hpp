// An excitation plan: open-loop (v, w) commands, one per control period, built from segments that
// each excite one part of the robot (latency, acceleration profile, wheel loop, odometry) and
// each return the robot near where it started. Read from YAML (worlds/excite/default.yaml); its
// footprint is the commands integrated as a unicycle, so a plan too large for the room is
// refused before any robot is connected.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sim/core/types.hpp"

namespace tracklab::calibrate {

// One segment as the plan file gives it, expanded into commands.
struct PlanSegment {
  std::string name;  // `name:` or "<type> <index>": what the report and the CSV call it
  std::string type;  // step | ramp | arc | stop_and_go | chirp | square | rest
  std::size_t first = 0, count = 0;  // its commands: [first, first + count) of ExcitePlan
};

struct ExcitePlan {
  std::filesystem::path file;  // where it was read from (parse_plan: the name it was given)
  std::string name;
  double period = 0.1;                  // s per command: the robot's report period
  std::vector<Twist2> commands;         // one per period
  std::vector<std::size_t> segment_of;  // commands[i] belongs to segments[segment_of[i]]
  std::vector<PlanSegment> segments;
  std::string yaml;  // the file's text, recorded beside the log

  double duration() const { return static_cast<double>(commands.size()) * period; }
};

// Reads a plan file. Throws std::runtime_error "FILE:LINE:COL: KEY: what was expected" on any bad
// input (unknown or missing key, bad number, unknown segment type, a command beyond max_v/max_w).
ExcitePlan load_plan(const std::filesystem::path& file);
// The same from text; `name` stands for the file in messages.
ExcitePlan parse_plan(const std::string& text, const std::string& name);

// Where the commands take the robot, integrated as an ideal unicycle from (0, 0, 0).
struct Footprint {
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;  // m, axle centre
  double margin = 0;  // m added on every side: the body around the axle centre
  double width() const { return x_max - x_min + 2 * margin; }   // m, along the start heading
  double height() const { return y_max - y_min + 2 * margin; }  // m, across it
  double end_distance = 0;  // m from the start to where the plan ends
};

// The plan's footprint with `margin` (m) of body around the axle centre's path.
Footprint footprint(const ExcitePlan& plan, double margin);

// Parses "WxH" (metres, "3x3", "2.5x4"); throws std::invalid_argument naming `option` otherwise.
std::pair<double, double> parse_space(const std::string& text, const std::string& option);

// Throws std::runtime_error naming the plan's file unless its footprint fits width x height (m),
// started with the robot facing along the width.
void check_space(const ExcitePlan& plan, double width, double height, double margin);

// The Pioneer's body beyond its axle centre: its rear bumper is 0.301 m behind it (the farthest
// point of the P3-DX, shared/docs/pioneer3dx.md), so a footprint grown by this holds the robot.
inline constexpr double kBodyMargin = 0.301;

}  // namespace tracklab::calibrate
