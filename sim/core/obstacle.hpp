// Obstacles standing on the floor, as a scenario's `world` describes them: boxes and cylinders
// from YAML, and the walls and posts of an ARIA 2D-Map file. Plain data; sim/physics/obstacles.hpp
// puts them in the Bullet world.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace tracklab {

// One obstacle standing on the floor, SI units.
struct Obstacle {
  enum class Shape { Box, Cylinder };
  Shape shape = Shape::Box;
  double x = 0, y = 0, yaw = 0;  // m, rad: the footprint's centre and a box's heading
  double length = 0, width = 0;  // m: a box's size along its own x and y
  double radius = 0;             // m: a cylinder's
  double height = 0.5;           // m
  bool operator==(const Obstacle&) const = default;
};

// How an ARIA map's lines and points become obstacles.
struct MapOptions {
  double wall_height = 0.5;      // m, every LINES segment becomes a wall this high
  double wall_thickness = 0.02;  // m
  double post_size = 0.05;       // m, every DATA point becomes a square post this wide
  double post_height = 0.5;      // m
};

// ARIA's `2D-Map` text (mm): LINES "x1 y1 x2 y2" become walls, DATA "x y" become posts; header
// lines are skipped. Throws std::runtime_error "FILE:LINE: ..." on a line that is not numbers,
// or a file that does not start with 2D-Map.
std::vector<Obstacle> parse_aria_map(const std::string& text, const std::string& file,
                                     const MapOptions& options = {});
std::vector<Obstacle> load_aria_map(const std::filesystem::path& file,
                                    const MapOptions& options = {});

// Throws std::invalid_argument naming `what` unless sizes are finite and > 0.
void validate(const Obstacle& o, const std::string& what);

}  // namespace tracklab
