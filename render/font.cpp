#include "render/font.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace tracklab::render {

std::u32string utf8_decode(const std::string& s) {
  std::u32string out;
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char c = s[i];
    int len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    if (len == 0 || i + len > s.size()) {
      out += U'\uFFFD';
      ++i;
      continue;
    }
    char32_t cp = len == 1 ? c : c & (0x7F >> len);
    for (int k = 1; k < len; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3F);
    out += cp;
    i += len;
  }
  return out;
}

Font::Font(const std::string& file, int pixel_size) {
  if (FT_Init_FreeType(&library_)) throw std::runtime_error("FreeType: cannot initialise");
  if (FT_New_Face(library_, file.c_str(), 0, &face_)) {
    FT_Done_FreeType(library_);
    throw std::runtime_error("font '" + file + "': cannot load (fonts-dejavu-core installed?)");
  }
  FT_Set_Pixel_Sizes(face_, 0, FT_UInt(pixel_size));
  ascender_ = int(face_->size->metrics.ascender >> 6);
  line_height_ = int(face_->size->metrics.height >> 6);
}

Font::~Font() {
  if (texture_) glDeleteTextures(1, &texture_);
  FT_Done_Face(face_);
  FT_Done_FreeType(library_);
}

int Font::width(const std::string& text) {
  int w = 0;
  for (char32_t cp : utf8_decode(text)) w += glyph(cp).advance;
  return w;
}

void Font::draw(const std::string& text, float x, float y, const Rgba& color) {
  const auto cps = utf8_decode(text);
  for (char32_t cp : cps) glyph(cp);  // fill the atlas before drawing with it
  glEnable(GL_TEXTURE_2D);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glColor4f(color[0], color[1], color[2], color[3]);
  glBegin(GL_QUADS);
  const float baseline = y + float(ascender_);
  for (char32_t cp : cps) {
    const Glyph& g = glyph(cp);
    if (g.w > 0) {
      const float x0 = x + float(g.left), y0 = baseline - float(g.top);
      const float u0 = float(g.x) / kAtlas, v0 = float(g.y) / kAtlas;
      const float u1 = float(g.x + g.w) / kAtlas, v1 = float(g.y + g.h) / kAtlas;
      glTexCoord2f(u0, v0), glVertex2f(x0, y0);
      glTexCoord2f(u1, v0), glVertex2f(x0 + float(g.w), y0);
      glTexCoord2f(u1, v1), glVertex2f(x0 + float(g.w), y0 + float(g.h));
      glTexCoord2f(u0, v1), glVertex2f(x0, y0 + float(g.h));
    }
    x += float(g.advance);
  }
  glEnd();
  glDisable(GL_TEXTURE_2D);
}

const Font::Glyph& Font::glyph(char32_t cp) {
  if (auto it = glyphs_.find(cp); it != glyphs_.end()) return it->second;
  if (!texture_) {
    glGenTextures(1, &texture_);
    glBindTexture(GL_TEXTURE_2D, texture_);
    std::vector<std::uint8_t> zero(std::size_t(kAtlas) * kAtlas, 0);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_ALPHA, kAtlas, kAtlas, 0, GL_ALPHA, GL_UNSIGNED_BYTE,
                 zero.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
  }
  Glyph g;
  FT_UInt index = FT_Get_Char_Index(face_, cp);
  if (index == 0 && cp != U'?') return glyphs_[cp] = glyph(U'?');
  if (FT_Load_Glyph(face_, index, FT_LOAD_RENDER) == 0) {
    const FT_Bitmap& bm = face_->glyph->bitmap;
    g.w = int(bm.width), g.h = int(bm.rows);
    g.left = face_->glyph->bitmap_left, g.top = face_->glyph->bitmap_top;
    g.advance = int(face_->glyph->advance.x >> 6);
    if (pen_x_ + g.w + 1 > kAtlas) pen_x_ = 0, pen_y_ += row_h_ + 1, row_h_ = 0;
    if (pen_y_ + g.h + 1 > kAtlas || g.w == 0 || g.h == 0) {
      g.w = g.h = 0;  // blank glyph (space) or atlas full: advance only
    } else {
      g.x = pen_x_, g.y = pen_y_;
      glBindTexture(GL_TEXTURE_2D, texture_);
      glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
      glPixelStorei(GL_UNPACK_ROW_LENGTH, bm.pitch);
      glTexSubImage2D(GL_TEXTURE_2D, 0, g.x, g.y, g.w, g.h, GL_ALPHA, GL_UNSIGNED_BYTE, bm.buffer);
      glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
      pen_x_ += g.w + 1;
      row_h_ = std::max(row_h_, g.h);
    }
  }
  return glyphs_[cp] = g;
}

}  // namespace tracklab::render
