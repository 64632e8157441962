// Images: the renderer's frames, snapshots and figures as RGBA pixels, and their files (PNG through
// libpng, JPEG through libjpeg). No GL here, so what only writes or checks image files needs
// nothing of the renderer.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace tracklab::render {

// An 8-bit RGBA image, rows top to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4
  const std::uint8_t* pixel(int x, int y) const { return &rgba[(std::size_t(y) * width + x) * 4]; }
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
