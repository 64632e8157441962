// A run's scenario (worlds/*.yaml, run.yaml): robot, world, trajectory, controller and its
// parameters, timing, which pose the controller sees, initial offset, backend. SI units.
//
// Every key, its default, unit and range: docs/scenarios.md ("Every key"). Each scalar key is one
// row of the table in scenario.cpp, which loading, to_yaml, equality, `--set`, sweep axes and
// Python's Scenario.set all read; world.obstacles.N.*, robot.<section>.<key> (the profile's
// numbers), controller.<param> and trajectory.<param> are handled beside it.
// Relative paths (robot.urdf, robot.profile, csv:FILE, a controller given by path) resolve
// against the scenario file's folder, then the repository root; a --set path first against the
// working directory.
// Errors are std::runtime_error "FILE:LINE: KEY.PATH: what was expected" (or "--set K=V: ...").
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "sim/core/obstacle.hpp"
#include "sim/core/types.hpp"
#include "sim/experiment/safety.hpp"
#include "sim/experiment/trajectory.hpp"
#include "sim/robot/model_backend.hpp"
#include "sim/robot/profile.hpp"

namespace tracklab {

// Which pose and speeds the controller is given.
enum class PoseSource { odometry, truth };

struct Scenario {
  struct Robot {
    std::filesystem::path urdf, profile;  // absolute
    // Profile keys set by the scenario, "firmware.wheel_radius_left" -> value (SI), sorted.
    std::map<std::string, double> profile_overrides;
    double mass_scale = 1;     // every link's mass and inertia tensor
    double inertia_scale = 1;  // every link's inertia tensor, on top of mass_scale
    struct Payload {
      double mass = 0;             // kg, a point mass fixed to the root link
      double x = 0, y = 0, z = 0;  // m, in the root link's frame (x forward, z up)
    } payload;
    double wheel_radius_scale = 1;  // true drive-wheel radius / the URDF's
  } robot;
  struct World {
    double floor_friction = 0.8;      // Coulomb coefficient wheel-floor, 1
    std::vector<Obstacle> obstacles;  // world.obstacles, in order
    std::filesystem::path map;        // world.map, absolute; empty: none
    MapOptions map_options;           // wall height, post size for the map
  } world;
  struct TrajectorySpec {
    std::string name = "square";  // a built-in name or csv:/absolute/path
    TrajectoryParams params;      // every parameter, defaults filled in
  } trajectory;
  struct ControllerSpec {
    std::string name = "lacr";                  // plugin name, or absolute path to a plugin
    std::map<std::string, std::string> params;  // controller.<name>: value as written
    std::size_t horizon = 4;  // controller.horizon: reference points per compute() (the paper's 4)
  } controller;
  double T = 0.1;       // s, control period
  double duration = 0;  // s
  PoseSource pose_source = PoseSource::odometry;
  Pose2 initial_offset;  // m, m, rad
  std::string backend = "sim";
  ModelOptions model;  // --backend model's switches (model.*); the other backends ignore them
  // limits.*: the caps on what is sent (the soft start is the run's option, not the scenario's).
  CommandLimits limits;

  // Where each key was set ("FILE:LINE", "--set K=V" or "default"), for later error messages.
  std::map<std::string, std::string> origins;
  std::string origin(const std::string& key) const;
};

// Equal in every resolved value (origins are not compared).
bool operator==(const Scenario& a, const Scenario& b);

struct ScenarioOptions {
  // Where robots/ and worlds/ are; empty: sim/core/data_path.hpp's data_root().
  std::filesystem::path repo_root;
};

// Loads file (none if empty: defaults only), applies `--set` overrides "a.b=c" in order, fills
// every default and validates. Throws std::runtime_error naming the file, line and key path.
Scenario load_scenario(const std::filesystem::path& file,
                       const std::vector<std::string>& overrides = {},
                       const ScenarioOptions& options = {});

// The fully resolved scenario as YAML; load_scenario() of it gives an equal Scenario
// (numbers in shortest round-trip form, so replays are bit-identical).
std::string to_yaml(const Scenario& scenario);

const char* to_string(PoseSource source);

// The scalar keys of the table, in the order to_yaml writes them.
std::vector<std::string> scenario_key_paths();

// Every obstacle of the scenario's world: world.obstacles, then world.map's walls and posts.
// Throws like load_aria_map.
std::vector<Obstacle> world_obstacles(const Scenario& scenario);

// The scenario's profile: robot.profile loaded, its URDF replaced by robot.urdf and the
// robot.<section>.<key> overrides applied and validated. Throws like load_profile.
RobotProfile load_robot_profile(const Scenario& scenario);

// The robot.* keys that change the robot (profile overrides, scales, payload) set away from
// their defaults, in key order: what a backend that cannot vary a real robot must refuse.
std::vector<std::string> robot_variation_keys(const Scenario& scenario);

}  // namespace tracklab
