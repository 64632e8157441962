// Offscreen OpenGL rendering of a Scene through OSMesa (software, no display, no GPU).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "render/camera.hpp"
#include "render/scene.hpp"

namespace tracklab::render {

// An 8-bit RGBA image, rows top to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4
  const std::uint8_t* pixel(int x, int y) const { return &rgba[(std::size_t(y) * width + x) * 4]; }
};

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

// Throws std::runtime_error unless file can be created or overwritten (checked by opening it;
// a file that did not exist is removed again). For output paths, before a run starts.
void check_writable(const std::filesystem::path& file);

// Writes image as an 8-bit RGBA PNG (libpng). Throws std::runtime_error naming the file.
void write_png(const Image& image, const std::filesystem::path& file);
// Reads a PNG into RGBA (for tests and tools). Throws std::runtime_error naming the file.
Image read_png(const std::filesystem::path& file);
// Writes image as a baseline JPEG (libjpeg, quality 0-100, alpha dropped). Throws naming the file.
void write_jpeg(const Image& image, const std::filesystem::path& file, int quality = 90);
// Reads a JPEG into RGBA, alpha 255 (for tests and tools). Throws naming the file.
Image read_jpeg(const std::filesystem::path& file);
// The image format a snapshot file name asks for, by extension (case-insensitive): "png" for
// .png, "jpeg" for .jpg/.jpeg. Throws std::runtime_error naming the file and the extensions
// understood for any other.
std::string image_format_for(const std::filesystem::path& file);
// write_png or write_jpeg, as image_format_for(file) says.
void write_image(const Image& image, const std::filesystem::path& file);

}  // namespace tracklab::render
