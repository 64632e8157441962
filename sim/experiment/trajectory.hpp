// Reference trajectories the controllers track: the paper's square and circle, a few smooth
// curves, a straight line, and recorded paths from CSV. SI units (m, s).
//
// Built-in shapes (all start at the origin heading +x, turn counter-clockwise first, and move at
// the constant arc-length speed `speed`):
//   square      side `size` (default 4 m), sharp corners as in the paper; repeats laps
//   circle      radius `size` (default 4 m), centre (0, size); repeats laps
//   lemniscate  Bernoulli lemniscate, axis along +y, `size` = tip-to-crossing length (default
//               4 m): lower tip at the origin, crossing at (0, size), upper tip at (0, 2 size)
//   figure-eight two tangent circles of radius `size` (default 2 m), lower one counter-clockwise,
//               upper one clockwise, touching at (0, 2 size); repeats laps
//   line        along +x for `size` metres (default 4 m), then holds at the end
//   csv:FILE    rows `t,x,y` (optional header), linear interpolation, held before the first and
//               after the last row; takes no parameters
// Every built-in takes `speed` (m/s, default 0.3). Parameters must be finite and positive.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

namespace tracklab {

// Reference path as a function of time.
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  // The reference position at time t >= 0, m.
  virtual Eigen::Vector2d position(double t) const = 0;
  // The reference velocity at t, m/s (right-sided at corners and CSV knots).
  virtual Eigen::Vector2d velocity(double t) const = 0;
  // One lap (closed curves), the line's length over speed, or the CSV's last t; s.
  virtual double duration() const = 0;
  // Heading of the reference at t = 0, rad (0 for the built-ins).
  virtual double initial_heading() const = 0;
};

using TrajectoryParams = std::map<std::string, double>;

// The parameters a trajectory accepts and their defaults (empty for csv:FILE).
// Throws std::runtime_error on an unknown name.
TrajectoryParams trajectory_defaults(const std::string& name);

// Builds a trajectory by name. `params` may hold any subset of trajectory_defaults(name); an
// unknown or invalid parameter throws. A relative csv:FILE is resolved against base_dir.
std::unique_ptr<Trajectory> make_trajectory(const std::string& name,
                                            const TrajectoryParams& params = {},
                                            const std::filesystem::path& base_dir = {});

// Reads a `t,x,y` CSV path; errors name the file and the line.
std::unique_ptr<Trajectory> load_csv_trajectory(const std::filesystem::path& file);

}  // namespace tracklab
