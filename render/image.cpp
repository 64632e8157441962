// Image files: PNG (libpng's simplified API), JPEG (libjpeg-turbo through the classic libjpeg
// API), the choice of format by file name, and the check that an output can be written.
// jpeglib.h uses FILE and size_t without including their headers.
#include <cstddef>
#include <cstdio>

#include <jpeglib.h>
#include <png.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <csetjmp>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <vector>

#include "render/image.hpp"

namespace tracklab::render {

namespace {

// libjpeg reports fatal errors through a callback that must not return: longjmp back to the
// caller, which turns the message into an exception once libjpeg's state is released.
struct ErrorManager {
  jpeg_error_mgr pub;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

extern "C" void on_jpeg_error(j_common_ptr info) {
  auto* e = reinterpret_cast<ErrorManager*>(info->err);
  (*info->err->format_message)(info, e->message);
  std::longjmp(e->jump, 1);
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

}  // namespace

void write_jpeg(const Image& image, const std::filesystem::path& file, int quality) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(file.c_str(), "wb"));
  if (!f) throw std::runtime_error("cannot write JPEG '" + file.string() + "'");
  // RGBA to RGB: JPEG has no alpha, and the renderer's frames are opaque.
  std::vector<unsigned char> rgb(std::size_t(image.width) * image.height * 3);
  for (std::size_t i = 0, n = std::size_t(image.width) * image.height; i < n; ++i)
    for (int c = 0; c < 3; ++c) rgb[3 * i + c] = image.rgba[4 * i + c];
  jpeg_compress_struct info;
  ErrorManager err;
  info.err = jpeg_std_error(&err.pub);
  err.pub.error_exit = on_jpeg_error;
  if (setjmp(err.jump)) {
    jpeg_destroy_compress(&info);
    throw std::runtime_error("cannot write JPEG '" + file.string() + "': " + err.message);
  }
  jpeg_create_compress(&info);
  jpeg_stdio_dest(&info, f.get());
  info.image_width = JDIMENSION(image.width);
  info.image_height = JDIMENSION(image.height);
  info.input_components = 3;
  info.in_color_space = JCS_RGB;
  jpeg_set_defaults(&info);
  jpeg_set_quality(&info, std::clamp(quality, 0, 100), TRUE);
  jpeg_start_compress(&info, TRUE);
  while (info.next_scanline < info.image_height) {
    JSAMPROW row = &rgb[std::size_t(info.next_scanline) * image.width * 3];
    jpeg_write_scanlines(&info, &row, 1);
  }
  jpeg_finish_compress(&info);
  jpeg_destroy_compress(&info);
  if (std::fflush(f.get()) != 0 || std::ferror(f.get()))
    throw std::runtime_error("cannot write JPEG '" + file.string() + "': write error");
}

Image read_jpeg(const std::filesystem::path& file) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(file.c_str(), "rb"));
  if (!f) throw std::runtime_error("cannot read JPEG '" + file.string() + "'");
  jpeg_decompress_struct info;
  ErrorManager err;
  info.err = jpeg_std_error(&err.pub);
  err.pub.error_exit = on_jpeg_error;
  Image img;
  // Declared before setjmp: a longjmp back past a constructed object would skip its destructor.
  std::vector<unsigned char> row;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&info);
    throw std::runtime_error("cannot decode JPEG '" + file.string() + "': " + err.message);
  }
  jpeg_create_decompress(&info);
  jpeg_stdio_src(&info, f.get());
  jpeg_read_header(&info, TRUE);
  info.out_color_space = JCS_RGB;
  jpeg_start_decompress(&info);
  img.width = int(info.output_width), img.height = int(info.output_height);
  img.rgba.assign(std::size_t(img.width) * img.height * 4, 255);
  row.resize(std::size_t(img.width) * 3);
  while (info.output_scanline < info.output_height) {
    const std::size_t y = info.output_scanline;
    JSAMPROW r = row.data();
    jpeg_read_scanlines(&info, &r, 1);
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c) img.rgba[(y * img.width + x) * 4 + c] = row[3 * x + c];
  }
  jpeg_finish_decompress(&info);
  jpeg_destroy_decompress(&info);
  return img;
}

std::string image_format_for(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".png") return "png";
  if (ext == ".jpg" || ext == ".jpeg") return "jpeg";
  throw std::runtime_error("'" + file.string() + "': expected a .png, .jpg or .jpeg file name");
}

void write_image(const Image& image, const std::filesystem::path& file) {
  if (image_format_for(file) == "jpeg")
    write_jpeg(image, file);
  else
    write_png(image, file);
}

void check_writable(const std::filesystem::path& file) {
  std::error_code ec;
  const bool existed = std::filesystem::exists(file, ec);
  if (existed && std::filesystem::is_directory(file, ec)) {
    throw std::runtime_error("cannot write '" + file.string() + "': it is a directory");
  }
  std::FILE* f = std::fopen(file.c_str(), "ab");
  if (!f) {
    throw std::runtime_error("cannot write '" + file.string() + "': " + std::strerror(errno));
  }
  std::fclose(f);
  if (!existed) std::filesystem::remove(file, ec);
}

void write_png(const Image& image, const std::filesystem::path& file) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = png_uint_32(image.width);
  png.height = png_uint_32(image.height);
  png.format = PNG_FORMAT_RGBA;
  if (!png_image_write_to_file(&png, file.c_str(), 0, image.rgba.data(), 0, nullptr)) {
    const std::string why = png.message;
    png_image_free(&png);
    throw std::runtime_error("cannot write PNG '" + file.string() + "': " + why);
  }
}

Image read_png(const std::filesystem::path& file) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, file.c_str())) {
    throw std::runtime_error("cannot read PNG '" + file.string() + "': " + png.message);
  }
  png.format = PNG_FORMAT_RGBA;
  Image img;
  img.width = int(png.width), img.height = int(png.height);
  img.rgba.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, img.rgba.data(), 0, nullptr)) {
    const std::string why = png.message;
    png_image_free(&png);
    throw std::runtime_error("cannot decode PNG '" + file.string() + "': " + why);
  }
  return img;
}

}  // namespace tracklab::render
