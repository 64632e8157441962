// Meshes a URDF names: package:// and file:// URIs resolved to files, and a collision mesh's
// vertices (through assimp) for a convex hull.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tracklab {

// The folders package://NAME/... is looked up in: `extra` first, then ROS_PACKAGE_PATH's.
std::vector<std::filesystem::path> package_search_path(
    const std::vector<std::filesystem::path>& extra);

// A URDF mesh filename as a file: package://NAME/REST is DIR/NAME/REST (or DIR/REST when DIR is
// the package NAME itself, or a package NAME found up to three folders below DIR) for the first
// DIR of `search` that has it; file:///ABS is ABS; a plain name is relative to `urdf_dir`.
// Throws std::runtime_error saying what was looked for where.
std::filesystem::path resolve_mesh_uri(const std::string& uri,
                                       const std::filesystem::path& urdf_dir,
                                       const std::vector<std::filesystem::path>& search);

// Every vertex of every mesh in the file (STL, COLLADA, OBJ...), in the file's units with its
// node transforms applied. Throws std::runtime_error "FILE: what" if unreadable or empty.
std::vector<Eigen::Vector3d> load_mesh_vertices(const std::filesystem::path& file);

}  // namespace tracklab
