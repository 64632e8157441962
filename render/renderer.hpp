// Offscreen OpenGL rendering of a Scene through OSMesa (software, no display, no GPU).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "render/camera.hpp"
#include "render/image.hpp"
#include "render/scene.hpp"

namespace tracklab::render {

struct RenderOptions {
  int width = 1280, height = 720;  // pixels
  // Multisample anti-aliasing (llvmpipe offers up to 4). It costs ~3-4x the frame time in
  // llvmpipe; with 1, lines (grid, paths) are still anti-aliased as smooth lines, solids are not.
  int samples = 4;
  CameraSpec camera;
  std::string font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
  Rgba background{0.80f, 0.86f, 0.92f, 1};
  Rgba floor{0.93f, 0.93f, 0.90f, 1};  // unlit, so its pixels are exactly this colour
  Rgba grid{0.62f, 0.62f, 0.60f, 1};   // 1 m lines
  double floor_extent = 50;            // m, the floor covers [-extent, extent]^2
  // Fixed-function lighting: one directional light plus ambient (specular off).
  Eigen::Vector3d light_direction{0.3, 0.5, 1.0};  // towards the light, world
  float ambient = 0.35f, diffuse = 0.65f;
};

// Heights above the floor at which flat things are drawn (m), so they never z-fight.
inline constexpr double kGridHeight = 0.001, kReferenceHeight = 0.003, kTrailHeight = 0.005;

class Renderer {
 public:
  // Creates the OSMesa context, the framebuffers and the font. Throws std::runtime_error on a
  // bad size, a missing font or a context failure. The renderer may move between threads but is
  // used by one at a time.
  explicit Renderer(const RenderOptions& options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Loads every mesh the scene names (cached by path). Throws std::runtime_error naming the file
  // that fails; call it before a run so bad meshes are reported up front.
  void prepare(const Scene& scene);
  // Draws scene from the configured camera (prepare()s missing meshes first).
  Image render(const Scene& scene);
  // The same into out, reusing its storage (no allocation per frame).
  void render(const Scene& scene, Image& out);

  void set_camera(const CameraSpec& camera);
  const RenderOptions& options() const;
  std::string gl_version() const;  // e.g. "4.5 (Compatibility Profile) Mesa 22.3.6"
  int samples() const;             // the multisampling actually in use

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tracklab::render
