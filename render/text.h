// Text rasterised by FreeType into a glyph atlas (one 8-bit coverage texture), laid out on one
// line. The renderer draws glyphs as textured quads. Default font: DejaVuSans (fonts-dejavu-core).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

namespace ss {

inline constexpr const char* kDefaultFontPath = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

struct GlyphQuad {
  float x0, y0, x1, y1;  // destination, pixels, y down
  float u0, v0, u1, v1;  // atlas texels
};

class GlyphAtlas {
 public:
  // Rasterises printable ASCII plus a few symbols (degree, micro, times, arrows, ...) at
  // pixel_size. Throws std::runtime_error naming the font path if FreeType cannot load it.
  GlyphAtlas(const std::string& font_path, int pixel_size);

  int pixel_size() const { return pixel_size_; }
  int ascender() const { return ascender_; }    // pixels above the baseline
  int descender() const { return descender_; }  // pixels below the baseline (positive)
  int line_height() const { return ascender_ + descender_; }
  int atlas_width() const { return atlas_w_; }
  int atlas_height() const { return atlas_h_; }
  const std::vector<uint8_t>& pixels() const { return pixels_; }  // atlas_w x atlas_h coverage

  // Width in pixels of a UTF-8 string on one line.
  float text_width(const std::string& utf8) const;
  // Quads for a UTF-8 string whose baseline starts at (x, y_baseline). Unknown characters
  // become '?'.
  void layout(const std::string& utf8, float x, float y_baseline, std::vector<GlyphQuad>& out) const;

 private:
  struct Glyph {
    int ax = 0, ay = 0, w = 0, h = 0;  // atlas position and size
    int left = 0, top = 0;             // bearing: left edge and top above the baseline
    float advance = 0;
  };
  const Glyph* find(char32_t c) const;
  int pixel_size_, ascender_ = 0, descender_ = 0, atlas_w_ = 0, atlas_h_ = 0;
  std::vector<uint8_t> pixels_;
  std::unordered_map<char32_t, Glyph> glyphs_;
};

// Decodes UTF-8 into code points (invalid bytes become U+FFFD).
std::u32string utf8_decode(const std::string& s);

}  // namespace ss
