// Text for the renderer's overlays: FreeType glyphs rasterised on demand into one OpenGL alpha
// texture. Internal to render/: it needs the renderer's current GL context.
#pragma once

#include <GL/gl.h>
#include <ft2build.h>
#include FT_FREETYPE_H

#include "render/scene.hpp"

#include <string>
#include <unordered_map>

namespace tracklab::render {

// Decodes UTF-8 into code points; invalid bytes become U+FFFD.
std::u32string utf8_decode(const std::string& s);

class Font {
 public:
  // Throws std::runtime_error when FreeType or the font file cannot be loaded.
  Font(const std::string& file, int pixel_size);
  ~Font();
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;
  int line_height() const { return line_height_; }
  int ascender() const { return ascender_; }
  int width(const std::string& text);
  // Draws text with its top-left corner at (x, y) in pixel coordinates (y down).
  void draw(const std::string& text, float x, float y, const Rgba& color);

 private:
  static constexpr int kAtlas = 1024;
  struct Glyph {
    int x = 0, y = 0, w = 0, h = 0, left = 0, top = 0, advance = 0;
  };
  const Glyph& glyph(char32_t cp);

  FT_Library library_ = nullptr;
  FT_Face face_ = nullptr;
  GLuint texture_ = 0;
  int ascender_ = 0, line_height_ = 0;
  int pen_x_ = 0, pen_y_ = 0, row_h_ = 0;
  std::unordered_map<char32_t, Glyph> glyphs_;
};

}  // namespace tracklab::render
