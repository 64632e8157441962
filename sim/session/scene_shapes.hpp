// The simulation's bodies as the renderer's shapes: shared by run recordings and `serve --video`.
#pragma once

#include <filesystem>
#include <vector>

#include "render/scene.hpp"
#include "sim/core/obstacle.hpp"
#include "sim/physics/urdf_multibody.hpp"

namespace tracklab::session {

// One URDF visual where it is now; a mesh path resolved against the URDF's folder.
render::Shape to_shape(const UrdfMultiBody::PlacedVisual& pv,
                       const std::filesystem::path& urdf_dir);
// The world's obstacles, standing on the floor.
std::vector<render::Shape> obstacle_shapes(const std::vector<Obstacle>& obstacles);

}  // namespace tracklab::session
