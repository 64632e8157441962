// The host's guard between a controller and a robot, for every backend alike: caps on what is
// sent (speed, acceleration, a soft start), a fence around the floor cleared for the robot, and
// a watch on the controller's compute time. The run loop applies them; anything else that drives
// a robot (an excitation for calibration) can reuse them as they are. SI units; no I/O.
#pragma once

#include <cmath>
#include <cstddef>
#include <string>

#include "sim/core/types.hpp"

namespace tracklab {

class Trajectory;

// Caps on the command sent, each "none" (infinite) unless set.
struct CommandLimits {
  static constexpr double none = HUGE_VAL;
  double v_max = none;    // m/s, |v| sent
  double w_max = none;    // rad/s, |w| sent
  double accel = none;    // m/s^2, |dv/dt| of the command from one period to the next
  double alpha = none;    // rad/s^2, |dw/dt| likewise
  double soft_start = 0;  // s: the speed caps ramp linearly from 0 to full over it
};

// Throws std::runtime_error unless every cap is positive (or none) and the soft start >= 0, and
// unless the speed caps are within the robot's top speeds (`robot`, the backend's limits()).
// Messages name the scenario key (limits.max_v, limits.max_w, ...) and the value expected.
void check_limits(const CommandLimits& limits, const RobotLimits& robot);

// The caps in force: the user's, the robot's own top speeds where they are lower (or unset).
CommandLimits effective_limits(const CommandLimits& limits, const RobotLimits& robot);

// The caps as the robot's limits for a controller's configure: the lower of each speed.
RobotLimits capped(const RobotLimits& robot, const CommandLimits& limits);

// Clamps a stream of commands, one per period, to CommandLimits: the speed caps (ramped over
// the soft start), then the rate limits against the previous command sent. A non-finite
// command passes unchanged (the backend refuses it, and the run fails on it).
class CommandLimiter {
 public:
  explicit CommandLimiter(const CommandLimits& limits);
  // The command to send at time t (s from the run's start), dt after the previous one.
  Twist2 apply(double t, double dt, const Twist2& wanted);
  // Whether the last apply() changed the command or sent it at a speed cap.
  bool clamped() const { return clamped_; }
  // The speed caps at time t (the soft start's ramp).
  Twist2 caps_at(double t) const;
  const CommandLimits& limits() const { return limits_; }
  // Forgets the previous command: the next one is rate-limited from rest.
  void reset() { last_ = {}; }

 private:
  CommandLimits limits_;
  Twist2 last_;
  bool clamped_ = false;
};

// Time spent clamped, from one flag per period.
class SaturationWatch {
 public:
  // The period [t, t + dt) was (or was not) clamped.
  void add(double t, double dt, bool clamped);
  double total() const { return total_; }                // s clamped in all
  double longest() const { return longest_; }            // s, the longest stretch clamped in a row
  double longest_from() const { return longest_from_; }  // s, where that stretch began

 private:
  double total_ = 0, run_ = 0, run_from_ = 0, longest_ = 0, longest_from_ = 0;
};

// An axis-aligned box the robot must stay in: x0 < x1, y0 < y1, m.
struct Fence {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool contains(double x, double y) const { return margin(x, y) >= 0; }
  // The distance from (x, y) to the nearest edge, m; negative outside (by the most violated
  // edge's distance).
  double margin(double x, double y) const;
};

// "X0,Y0,X1,Y1" (m) as a Fence; throws naming `what` (the flag or key) unless four numbers with
// x0 < x1 and y0 < y1.
Fence parse_fence(const std::string& text, const std::string& what);
std::string format_fence(const Fence& fence);

// The box `margin` m beyond the reference's extent over [0, duration], sampled every `step` s
// (a control period: what the controller is asked to follow).
Fence fence_around(const Trajectory& reference, double duration, double step, double margin);

// Counts a controller's computes over their budget. misses() is every one over it; stop() is
// true once `in_a_row` have been over it one after another.
class DeadlineWatch {
 public:
  DeadlineWatch(double budget, int in_a_row);
  // One compute's duration, s. Returns stop().
  bool record(double seconds);
  bool stop() const { return run_ >= in_a_row_; }
  std::size_t misses() const { return misses_; }
  std::size_t longest_run() const { return longest_run_; }
  double worst() const { return worst_; }  // s, the longest compute
  double budget() const { return budget_; }

 private:
  double budget_;
  std::size_t in_a_row_;
  std::size_t misses_ = 0, run_ = 0, longest_run_ = 0;
  double worst_ = 0;
};

}  // namespace tracklab
