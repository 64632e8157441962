#include "sim/physics/mesh.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace tracklab {

namespace fs = std::filesystem;

std::vector<fs::path> package_search_path(const std::vector<fs::path>& extra) {
  std::vector<fs::path> out = extra;
  if (const char* env = std::getenv("ROS_PACKAGE_PATH")) {
    std::stringstream list(env);
    std::string dir;
    while (std::getline(list, dir, ':'))
      if (!dir.empty()) out.emplace_back(dir);
  }
  return out;
}

namespace {

// A folder named `name` at most `depth` levels below `dir` holding a package.xml (ROS's own
// search is recursive; three levels cover a workspace's src/<repo>/<package>).
fs::path find_package(const fs::path& dir, const std::string& name, int depth) {
  std::error_code ec;
  if (depth < 0 || !fs::is_directory(dir, ec)) return {};
  if (dir.filename() == name && fs::exists(dir / "package.xml", ec)) return dir;
  if (fs::is_directory(dir / name, ec)) return dir / name;
  if (depth == 0) return {};
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_directory(ec) || it->path().filename().string().starts_with(".")) continue;
    fs::path p = find_package(it->path(), name, depth - 1);
    if (!p.empty()) return p;
  }
  return {};
}

}  // namespace

fs::path resolve_mesh_uri(const std::string& uri, const fs::path& urdf_dir,
                          const std::vector<fs::path>& search) {
  const std::string pkg = "package://", file = "file://";
  if (uri.starts_with(pkg)) {
    const std::string rest = uri.substr(pkg.size());
    const size_t slash = rest.find('/');
    const std::string name = rest.substr(0, slash);
    const std::string inside = slash == std::string::npos ? "" : rest.substr(slash + 1);
    if (name.empty()) throw std::runtime_error("'" + uri + "': no package name");
    // A path inside the package stays inside it: package://x/../../etc/passwd is not x's.
    const fs::path within = fs::path(inside).lexically_normal();
    if (within.is_absolute() || (!within.empty() && *within.begin() == ".."))
      throw std::runtime_error("'" + uri + "': the path leaves the package folder of '" + name +
                               "'");
    std::string looked;
    for (const fs::path& dir : search) {
      if (dir.filename() == name ||
          (dir.filename().empty() && dir.parent_path().filename() == name))
        if (std::error_code ec; fs::exists(dir / inside, ec)) return fs::absolute(dir / inside);
      const fs::path p = find_package(dir, name, 3);
      if (!p.empty()) return fs::absolute(p / inside);
      looked += (looked.empty() ? "" : ":") + dir.string();
    }
    throw std::runtime_error(
        "'" + uri + "': package '" + name + "' not found in " +
        (looked.empty() ? std::string("an empty package path") : "the package path " + looked) +
        " (give its parent folder with --package-path DIR[:DIR] or "
        "ROS_PACKAGE_PATH)");
  }
  if (uri.starts_with(file)) return fs::path(uri.substr(file.size()));
  if (uri.find("://") != std::string::npos)
    throw std::runtime_error("'" + uri +
                             "': unsupported URI scheme (expected package:// or file://)");
  const fs::path p(uri);
  return p.is_absolute() ? p : fs::absolute(urdf_dir / p);
}

std::vector<Eigen::Vector3d> load_mesh_vertices(const fs::path& file) {
  std::error_code ec;
  const fs::file_status st = fs::status(file, ec);
  if (!fs::exists(st)) throw std::runtime_error(file.string() + ": no such file");
  // A FIFO would block the read and /dev/zero never end it.
  if (!fs::is_regular_file(st))
    throw std::runtime_error(file.string() + ": not a regular file (a FIFO, a device or a " +
                             "folder), so not a mesh");
  if (!std::ifstream(file)) throw std::runtime_error(file.string() + ": cannot read the file");
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(file.string(), aiProcess_Triangulate | aiProcess_PreTransformVertices |
                                           aiProcess_JoinIdenticalVertices);
  if (!scene || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || scene->mNumMeshes == 0)
    throw std::runtime_error(file.string() + ": cannot load the mesh: " +
                             (scene ? std::string("no meshes") : importer.GetErrorString()));
  std::vector<Eigen::Vector3d> out;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      out.emplace_back(p.x, p.y, p.z);
    }
  }
  if (out.size() < 4)
    throw std::runtime_error(file.string() + ": the mesh has fewer than 4 vertices");
  for (const auto& p : out)
    if (!p.allFinite()) throw std::runtime_error(file.string() + ": a vertex is not finite");
  return out;
}

}  // namespace tracklab
