#include "render/text.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cmath>
#include <memory>

namespace ss {

std::u32string utf8_decode(const std::string& s) {
  std::u32string out;
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    int n;
    char32_t cp;
    if (c < 0x80) { n = 0; cp = c; }
    else if ((c >> 5) == 6) { n = 1; cp = c & 0x1F; }
    else if ((c >> 4) == 14) { n = 2; cp = c & 0x0F; }
    else if ((c >> 3) == 30) { n = 3; cp = c & 0x07; }
    else { out.push_back(0xFFFD); ++i; continue; }
    bool ok = i + n < s.size();
    for (int k = 1; ok && k <= n; ++k) {
      const unsigned char cc = static_cast<unsigned char>(s[i + k]);
      if ((cc >> 6) != 2) ok = false;
      else cp = (cp << 6) | (cc & 0x3F);
    }
    if (!ok) { out.push_back(0xFFFD); ++i; continue; }
    out.push_back(cp);
    i += n + 1;
  }
  return out;
}

GlyphAtlas::GlyphAtlas(const std::string& font_path, int pixel_size) : pixel_size_(pixel_size) {
  FT_Library lib = nullptr;
  if (FT_Init_FreeType(&lib)) throw std::runtime_error("FreeType: FT_Init_FreeType failed");
  std::unique_ptr<FT_LibraryRec_, FT_Error (*)(FT_Library)> lib_guard(lib, FT_Done_FreeType);
  FT_Face face = nullptr;
  if (FT_New_Face(lib, font_path.c_str(), 0, &face))
    throw std::runtime_error("FreeType: cannot load font '" + font_path + "' (install fonts-dejavu-core)");
  std::unique_ptr<FT_FaceRec_, FT_Error (*)(FT_Face)> face_guard(face, FT_Done_Face);
  FT_Set_Pixel_Sizes(face, 0, static_cast<FT_UInt>(pixel_size));
  ascender_ = static_cast<int>(std::ceil(face->size->metrics.ascender / 64.0));
  descender_ = static_cast<int>(std::ceil(-face->size->metrics.descender / 64.0));

  std::vector<char32_t> chars;
  for (char32_t c = 32; c < 127; ++c) chars.push_back(c);
  for (char32_t c : {U'°', U'µ', U'μ', U'×', U'·', U'≥', U'≤', U'θ', U'⟨', U'⟩', U'←', U'↑', U'→', U'↓', U'–', U'−', U'?', U'\uFFFD'})
    chars.push_back(c);

  // Shelf packing into a square-ish atlas.
  struct Bitmap { char32_t c; Glyph g; std::vector<uint8_t> px; };
  std::vector<Bitmap> bms;
  for (char32_t c : chars) {
    FT_UInt gi = FT_Get_Char_Index(face, c);
    if (gi == 0 && c != U' ') continue;
    if (FT_Load_Glyph(face, gi, FT_LOAD_DEFAULT) || FT_Render_Glyph(face->glyph, FT_RENDER_MODE_NORMAL)) continue;
    const FT_Bitmap& b = face->glyph->bitmap;
    Bitmap bm{c, {}, {}};
    bm.g.w = static_cast<int>(b.width);
    bm.g.h = static_cast<int>(b.rows);
    bm.g.left = face->glyph->bitmap_left;
    bm.g.top = face->glyph->bitmap_top;
    bm.g.advance = static_cast<float>(face->glyph->advance.x / 64.0);
    bm.px.resize(static_cast<size_t>(bm.g.w) * bm.g.h);
    for (int y = 0; y < bm.g.h; ++y)
      for (int x = 0; x < bm.g.w; ++x) bm.px[static_cast<size_t>(y) * bm.g.w + x] = b.buffer[y * b.pitch + x];
    bms.push_back(std::move(bm));
  }
  atlas_w_ = 16;
  while (atlas_w_ * atlas_w_ < static_cast<int>(bms.size()) * (pixel_size + 2) * (pixel_size + 2) * 2) atlas_w_ *= 2;
  int x = 1, y = 1, shelf = 0;
  for (auto& bm : bms) {
    if (x + bm.g.w + 1 > atlas_w_) { x = 1; y += shelf + 1; shelf = 0; }
    bm.g.ax = x;
    bm.g.ay = y;
    x += bm.g.w + 1;
    shelf = std::max(shelf, bm.g.h);
  }
  atlas_h_ = 1;
  while (atlas_h_ < y + shelf + 1) atlas_h_ *= 2;
  pixels_.assign(static_cast<size_t>(atlas_w_) * atlas_h_, 0);
  for (auto& bm : bms) {
    for (int yy = 0; yy < bm.g.h; ++yy)
      for (int xx = 0; xx < bm.g.w; ++xx)
        pixels_[static_cast<size_t>(bm.g.ay + yy) * atlas_w_ + bm.g.ax + xx] = bm.px[static_cast<size_t>(yy) * bm.g.w + xx];
    glyphs_[bm.c] = bm.g;
  }
}

const GlyphAtlas::Glyph* GlyphAtlas::find(char32_t c) const {
  if (c == U'μ') c = glyphs_.count(c) ? c : U'µ';
  auto it = glyphs_.find(c);
  if (it != glyphs_.end()) return &it->second;
  it = glyphs_.find(U'?');
  return it != glyphs_.end() ? &it->second : nullptr;
}

float GlyphAtlas::text_width(const std::string& utf8) const {
  float w = 0;
  for (char32_t c : utf8_decode(utf8))
    if (const Glyph* g = find(c)) w += g->advance;
  return w;
}

void GlyphAtlas::layout(const std::string& utf8, float x, float yb, std::vector<GlyphQuad>& out) const {
  for (char32_t c : utf8_decode(utf8)) {
    const Glyph* g = find(c);
    if (!g) continue;
    if (g->w > 0 && g->h > 0) {
      const float px = std::round(x) + g->left, py = std::round(yb) - g->top;
      out.push_back({px, py, px + g->w, py + g->h, static_cast<float>(g->ax), static_cast<float>(g->ay),
                     static_cast<float>(g->ax + g->w), static_cast<float>(g->ay + g->h)});
    }
    x += g->advance;
  }
}

}  // namespace ss
