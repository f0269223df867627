// The geometry a render layer emits, in image pixels (x right, y down): disks, segments (round,
// butt, arrow), rectangles, textured quads and text. No GL here: the Renderer (renderer.cpp)
// batches these arrays into draw calls. Items are drawn in the order they are added.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "render/image.h"
#include "render/text.h"

namespace ss {

// ------------------------------------------------------------------ instance formats
// (the GL vertex layout: the renderer uploads these arrays as they are)
struct DiskInst {
  float cx, cy, r, outline;
  Rgba fill, line;
};
struct SegInst {
  float x0, y0, x1, y1;
  float hw, kind, head_len, head_hw;
  Rgba col;
};
struct QuadInst {
  float x0, y0, x1, y1;
  float u0, v0, u1, v1;
  Rgba col;
  float mode;  // 0: coverage mask (R) x colour; 1: RGBA texture x colour
};
enum SegKind { kRound = 0, kButt = 1, kArrow = 2 };

// Which of the renderer's programs draws an item. kRoundSeg: round-capped segments (force
// chains, streamlines), drawn by a shader of their own without the butt and arrow branches.
enum DrawType { kDiskQuad = 0, kSegQuad = 1, kTexQuad = 2, kRoundSeg = 3, kDrawTypes = 4 };

// A run of consecutive items of one type (and texture): one draw call.
struct Command {
  int type;          // DrawType
  size_t first, count;
  unsigned texture;  // quads only: an index into DrawList::textures
};

// What a textured quad samples; the renderer makes (or reuses) the GL texture.
struct TextureSource {
  enum Kind { font, colour_map, picture } kind = font;
  std::string map;           // colour_map: its name (a 256x1 texture of the map)
  int width = 0, height = 0; // picture: RGBA pixels, row 0 first, linearly filtered
  std::vector<Rgba> pixels;
};

class DrawList {
 public:
  std::vector<DiskInst> disks;
  std::vector<SegInst> segs;
  std::vector<QuadInst> quads;
  std::vector<Command> cmds;
  std::vector<TextureSource> textures;

  void clear() {
    disks.clear();
    segs.clear();
    quads.clear();
    cmds.clear();
    textures.clear();
  }
  bool empty() const { return cmds.empty(); }

  // A disk of radius r px with an outline of `outline` px in `line` (0 = none).
  void disk(float cx, float cy, float r, float outline, Rgba fill, Rgba line) {
    disks.push_back({cx, cy, r, outline, fill, line});
    record(kDiskQuad);
  }
  // A segment of half width hw px; arrows: a head of length hl and half width hh px at (x1, y1).
  void seg(float x0, float y0, float x1, float y1, float hw, SegKind k, Rgba c, float hl = 0, float hh = 0) {
    segs.push_back({x0, y0, x1, y1, hw, static_cast<float>(k), hl, hh, c});
    record(k == kRound ? kRoundSeg : kSegQuad);
  }
  void rect(float x0, float y0, float x1, float y1, Rgba c) {
    const float ym = 0.5f * (y0 + y1);
    seg(x0, ym, x1, ym, 0.5f * (y1 - y0), kButt, c);
  }
  // A quad of texture `tex` (from font_texture, colour_map_texture or picture), texels u, v.
  void quad(unsigned tex, float x0, float y0, float x1, float y1, float u0, float v0, float u1, float v1, Rgba c,
            float mode) {
    quads.push_back({x0, y0, x1, y1, u0, v0, u1, v1, c, mode});
    record(kTexQuad, tex);
  }
  // One line of text in atlas A (the renderer's font: Frame::font()) from its baseline.
  void text(const GlyphAtlas& A, const std::string& s, float x, float y_baseline, Rgba c) {
    glyphs_.clear();
    A.layout(s, x, y_baseline, glyphs_);
    const unsigned t = font_texture();
    for (const auto& q : glyphs_) quad(t, q.x0, q.y0, q.x1, q.y1, q.u0, q.v0, q.u1, q.v1, c, 0.0f);
  }

  unsigned font_texture() {
    for (unsigned i = 0; i < textures.size(); ++i)
      if (textures[i].kind == TextureSource::font) return i;
    textures.push_back({TextureSource::font, "", 0, 0, {}});
    return static_cast<unsigned>(textures.size() - 1);
  }
  unsigned colour_map_texture(const std::string& map) {
    for (unsigned i = 0; i < textures.size(); ++i)
      if (textures[i].kind == TextureSource::colour_map && textures[i].map == map) return i;
    textures.push_back({TextureSource::colour_map, map, 256, 1, {}});
    return static_cast<unsigned>(textures.size() - 1);
  }
  unsigned picture(int w, int h, std::vector<Rgba> px) {
    textures.push_back({TextureSource::picture, "", w, h, std::move(px)});
    return static_cast<unsigned>(textures.size() - 1);
  }

 private:
  std::vector<GlyphQuad> glyphs_;
  size_t size_of(int type) const {
    return type == kDiskQuad ? disks.size() : type == kTexQuad ? quads.size() : segs.size();
  }
  // Consecutive items of one program (and texture) merge into one draw.
  void record(int type, unsigned texture = 0) {
    const size_t index = size_of(type) - 1;  // the item just appended
    if (!cmds.empty() && cmds.back().type == type && cmds.back().texture == texture &&
        cmds.back().first + cmds.back().count == index) {
      ++cmds.back().count;
      return;
    }
    cmds.push_back({type, index, 1, texture});
  }
};

}  // namespace ss
