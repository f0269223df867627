#include "render/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <vector>

#include "render/colormap.h"
#include "render/text.h"

namespace ss {

const std::set<std::string>& layer_names() {
  static const std::set<std::string> names = {"grains", "slider", "forces", "heap", "speed",
                                              "streamlines", "slider_forces", "overlay"};
  return names;
}

void RenderOptions::validate() const {
  for (const auto& l : layers)
    if (!layer_names().count(l)) {
      std::string known;
      for (const auto& n : layer_names()) known += (known.empty() ? "" : ", ") + n;
      throw std::invalid_argument("render: unknown layer '" + l + "' (layers: " + known + ")");
    }
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    throw std::invalid_argument("render: bad image size " + std::to_string(width) + "x" + std::to_string(height));
  if (!(camera.width_m > 0)) throw std::invalid_argument("render: camera width_m must be > 0, got " + std::to_string(camera.width_m));
  if (force_threshold_N < 0 || force_scale_N_per_px < 0 || slider_force_scale_m_per_N < 0 || speed_max_m_s < 0)
    throw std::invalid_argument("render: force threshold, scales and speed_max must be >= 0");
  (void)colormap(colour_map, 0.0);          // throws for an unknown map
  (void)colormap(cyclic_colour_map, 0.0);
  if (!colormap_is_cyclic(cyclic_colour_map))
    throw std::invalid_argument("render: cyclic_colour_map '" + cyclic_colour_map + "' is not cyclic");
}

namespace {

using clock_type = std::chrono::steady_clock;
double ms_since(clock_type::time_point t0) {
  return std::chrono::duration<double, std::milli>(clock_type::now() - t0).count();
}

// ------------------------------------------------------------------ instance formats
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

struct Command {
  int type;       // program, see Renderer::Impl
  size_t first, count;
  unsigned texture;  // quads only
};

// ------------------------------------------------------------------ shaders
const char* kDiskVS = R"(#version 330 core
layout(location = 0) in vec4 a_geom;   // centre xy, radius, outline width (px)
layout(location = 1) in vec4 a_fill;
layout(location = 2) in vec4 a_line;
uniform vec2 u_view;
out vec2 v_off;
flat out vec2 v_r;
flat out vec4 v_fill;
flat out vec4 v_line;
void main() {
  // One triangle per disk: the equilateral triangle around the circle of radius R = r + 1/2, the
  // edge of the antialiased rim (no pixel centre further out gets any coverage).
  float a = radians(90.0 + 120.0 * float(gl_VertexID % 3));
  float R = a_geom.z + 0.5;
  vec2 off = 2.0 * R * vec2(cos(a), sin(a));
  vec2 p = a_geom.xy + off;
  v_off = off;
  v_r = a_geom.zw;
  v_fill = a_fill;
  v_line = a_line;
  gl_Position = vec4(p.x / u_view.x * 2.0 - 1.0, 1.0 - p.y / u_view.y * 2.0, 0.0, 1.0);
}
)";
const char* kDiskFS = R"(#version 330 core
in vec2 v_off;
flat in vec2 v_r;
flat in vec4 v_fill;
flat in vec4 v_line;
out vec4 o;
void main() {
  float d = length(v_off);
  float cov = clamp(v_r.x - d + 0.5, 0.0, 1.0);
  if (cov <= 0.0) discard;
  vec4 c = v_fill;
  if (v_r.y > 0.0) c = mix(v_line, v_fill, clamp(v_r.x - v_r.y - d + 0.5, 0.0, 1.0));
  o = vec4(c.rgb, c.a * cov);
}
)";
const char* kSegVS = R"(#version 330 core
layout(location = 0) in vec4 a_p;     // p0, p1 (px)
layout(location = 1) in vec4 a_q;     // half width, kind, head length, head half width
layout(location = 2) in vec4 a_col;
uniform vec2 u_view;
out vec2 v_uv;
flat out float v_len;
flat out vec4 v_q;
flat out vec4 v_col;
flat out float v_ink;
void main() {
  vec2 p0 = a_p.xy, p1 = a_p.zw, d = p1 - p0;
  float L = length(d);
  vec2 t = L > 1e-6 ? d / L : vec2(1.0, 0.0);
  vec2 n = vec2(-t.y, t.x);
  float hw = a_q.x, ink = 1.0;
  // Lines thinner than a pixel: 1 px wide with proportionally less ink.
  if (hw < 0.5) { ink = max(hw, 0.0) * 2.0; hw = 0.5; }
  // Round and butt segments: coverage is zero from half a pixel beyond the edge, so the quad
  // stops there (fewer fragments than a 1 px margin: ~20 % of the frame time of 60 000 thin
  // chains). Arrow heads keep a 1 px margin, their slanted edges' rim reaches further.
  float ext = a_q.y > 1.5 ? max(hw, a_q.w) + 1.0 : hw + 0.5;
  // The rectangle [-ext, L + ext] x [-ext, ext]: corner gl_VertexID & 3 of an indexed quad.
  float u = (gl_VertexID & 1) == 0 ? -ext : L + ext;
  float v = (gl_VertexID & 2) == 0 ? -ext : ext;
  vec2 p = p0 + t * u + n * v;
  v_uv = vec2(u, v);
  v_len = L;
  v_q = vec4(hw, a_q.yzw);
  v_col = a_col;
  v_ink = ink;
  gl_Position = vec4(p.x / u_view.x * 2.0 - 1.0, 1.0 - p.y / u_view.y * 2.0, 0.0, 1.0);
}
)";
// The segment fragment shaders share their inputs (kSegVS's outputs) and the coverage of the
// signed distance sd; they differ only in how sd is found (seg_fs() joins the three parts).
const char* kSegFSHead = R"(#version 330 core
in vec2 v_uv;
flat in float v_len;
flat in vec4 v_q;
flat in vec4 v_col;
flat in float v_ink;
out vec4 o;
void main() {
)";
const char* kSegFSCoverage = R"(  float a = clamp(0.5 - sd, 0.0, 1.0) * v_ink;
  if (a <= 0.0) discard;
  o = vec4(v_col.rgb, v_col.a * a);
}
)";
const char* kSegDistance = R"(  float u = v_uv.x, v = v_uv.y, L = v_len, hw = v_q.x, sd;
  int kind = int(v_q.y + 0.5);
  if (kind == 0) {
    float uc = clamp(u, 0.0, L);
    sd = length(vec2(u - uc, v)) - hw;
  } else if (kind == 1) {
    sd = max(abs(v) - hw, max(-u, u - L));
  } else {
    float hl = v_q.z, hh = v_q.w, ls = L - hl;
    float shaft = max(abs(v) - hw, max(-u, u - ls));
    float k = hl / sqrt(hl * hl + hh * hh);
    float head = max((abs(v) - hh * (L - u) / hl) * k, ls - u);
    sd = min(shaft, head);
  }
)";
// kSegDistance for round segments only (kind 0), the same operations in the same order.
const char* kRoundSegDistance = R"(  float u = v_uv.x, v = v_uv.y, L = v_len, hw = v_q.x;
  float uc = clamp(u, 0.0, L);
  float sd = length(vec2(u - uc, v)) - hw;
)";
std::string seg_fs(const char* distance) { return std::string(kSegFSHead) + distance + kSegFSCoverage; }
const char* kQuadVS = R"(#version 330 core
layout(location = 0) in vec4 a_dst;
layout(location = 1) in vec4 a_src;
layout(location = 2) in vec4 a_col;
layout(location = 3) in float a_mode;
uniform vec2 u_view;
uniform vec2 u_tex;
out vec2 v_tc;
flat out vec4 v_col;
flat out float v_mode;
void main() {
  // Corner gl_VertexID & 3 of an indexed quad (0 top-left, 1 top-right, 2 bottom-left, 3 bottom-right).
  bool right = (gl_VertexID & 1) != 0, bottom = (gl_VertexID & 2) != 0;
  vec2 p = vec2(right ? a_dst.z : a_dst.x, bottom ? a_dst.w : a_dst.y);
  v_tc = vec2(right ? a_src.z : a_src.x, bottom ? a_src.w : a_src.y) / u_tex;
  v_col = a_col;
  v_mode = a_mode;
  gl_Position = vec4(p.x / u_view.x * 2.0 - 1.0, 1.0 - p.y / u_view.y * 2.0, 0.0, 1.0);
}
)";
const char* kQuadFS = R"(#version 330 core
in vec2 v_tc;
flat in vec4 v_col;
flat in float v_mode;
uniform sampler2D u_sampler;
out vec4 o;
void main() {
  vec4 t = texture(u_sampler, v_tc);
  vec4 c = v_mode < 0.5 ? vec4(v_col.rgb, v_col.a * t.r) : t * v_col;
  if (c.a <= 0.0) discard;
  o = c;
}
)";

// ------------------------------------------------------------------ small helpers
std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
// Short number for a legend: 3 significant digits, no trailing zeros.
std::string num(double v) { return fmt("%.3g", v); }

// The largest of 1, 2, 5 x 10^k not above v.
double nice_floor(double v) {
  if (!(v > 0)) return 0;
  const double e = std::pow(10.0, std::floor(std::log10(v)));
  const double m = v / e;
  return (m >= 5 ? 5 : m >= 2 ? 2 : 1) * e;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = static_cast<size_t>(q * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

const Rgba kGrain{208, 202, 190, 255};
const Rgba kGrainRim{150, 144, 132, 255};
const Rgba kFloor{105, 105, 110, 255};
const Rgba kFloorRim{70, 70, 75, 255};
const Rgba kHeap{220, 30, 30, 255};
const Rgba kSlider{80, 88, 104, 255};
const Rgba kSliderRim{40, 44, 54, 255};
const Rgba kChain{0, 0, 0, 255};
const Rgba kArrowCol{25, 80, 225, 255};
const Rgba kText{0, 0, 0, 255};
const Rgba kPanel{255, 255, 255, 215};

}  // namespace

// ------------------------------------------------------------------ Impl
struct Renderer::Impl {
  // Programs: 0 disk quads, 1 segment quads, 2 textured quads; one instance array each.
  // (Not point sprites: their bounding squares cover more pixels, which costs on llvmpipe.)
  // kRoundSeg: round-capped segments (force chains, streamlines) with a shader of their own,
  // the same arithmetic as kSegQuad's round branch (same pixels, checked) without the butt and
  // arrow branches, which llvmpipe evaluates for every fragment in masked lanes.
  enum { kDiskQuad = 0, kSegQuad = 1, kTexQuad = 2, kRoundSeg = 3, kPrograms = 4 };
  std::unique_ptr<OffscreenContext> ctx;
  unsigned prog[kPrograms] = {}, vao[kPrograms] = {}, vbo[3] = {};
  int u_view[kPrograms] = {-1, -1, -1, -1};
  int u_tex = -1, u_sampler = -1;
  std::unique_ptr<GlyphAtlas> atlas;
  std::string atlas_font;
  int atlas_px = 0;
  unsigned atlas_tex = 0;
  std::map<std::string, unsigned> bar_tex;  // 256x1 colour-map textures
  unsigned field_tex = 0;

  std::vector<DiskInst> disks;
  std::vector<SegInst> segs;
  std::vector<QuadInst> quads;
  // Batched vertex data: every item's attributes repeated for each of its vertices, one draw
  // call per run of one program. On llvmpipe the cost follows the triangles, not the pixels, so a
  // disk is ONE triangle circumscribing its circle, cut out by the fragment shader with analytic
  // AA. A chain stays a rectangle of two triangles, indexed (4 vertices, 6 indices): one enclosing
  // triangle would cover twice the area, which costs more than the extra triangle.
  static constexpr int kVerts[3] = {3, 4, 4};  // vertices per item: disk, segment, textured quad
  unsigned ibo = 0;
  size_t ibo_quads = 0;  // quads the index buffer covers
  std::vector<DiskInst> disk_v;
  std::vector<SegInst> seg_v;
  std::vector<QuadInst> quad_v;
  size_t vbo_cap[3] = {0, 0, 0};  // bytes allocated in each vertex buffer
  std::vector<Command> cmds;
  std::vector<std::pair<unsigned, std::pair<int, int>>> tex_sizes;  // texture -> size

  void ensure_context(Backend b, int w, int h);
  unsigned compile(const char* vs, const char* fs, const char* name);
  void setup_pipelines();
  unsigned make_texture(int w, int h, const void* data, bool single_channel, bool linear);
  unsigned colour_bar_texture(const std::string& map);
  void ensure_atlas(const std::string& font, int px);
  std::pair<int, int> tex_size(unsigned t) const {
    for (const auto& [id, sz] : tex_sizes)
      if (id == t) return sz;
    return {1, 1};
  }
  static int array_of(int type) { return type == kRoundSeg ? 1 : type; }
  size_t array_size(int type) const {
    const int a = array_of(type);
    return a == 0 ? disks.size() : a == 1 ? segs.size() : quads.size();
  }

  // Command recording: consecutive items of one program (and texture) merge into one draw.
  void record(int type, unsigned texture = 0) {
    const size_t index = array_size(type) - 1;  // the item just appended
    if (!cmds.empty() && cmds.back().type == type && cmds.back().texture == texture &&
        cmds.back().first + cmds.back().count == index) {
      ++cmds.back().count;
      return;
    }
    cmds.push_back({type, index, 1, texture});
  }
  void disk(float cx, float cy, float r, float outline, Rgba fill, Rgba line) {
    disks.push_back({cx, cy, r, outline, fill, line});
    record(kDiskQuad);
  }
  void seg(float x0, float y0, float x1, float y1, float hw, SegKind k, Rgba c, float hl = 0, float hh = 0) {
    segs.push_back({x0, y0, x1, y1, hw, static_cast<float>(k), hl, hh, c});
    record(k == kRound ? kRoundSeg : kSegQuad);
  }
  void rect(float x0, float y0, float x1, float y1, Rgba c) {
    const float ym = 0.5f * (y0 + y1);
    seg(x0, ym, x1, ym, 0.5f * (y1 - y0), kButt, c);
  }
  void quad(unsigned tex, float x0, float y0, float x1, float y1, float u0, float v0, float u1, float v1, Rgba c, float mode) {
    quads.push_back({x0, y0, x1, y1, u0, v0, u1, v1, c, mode});
    record(kTexQuad, tex);
  }
  void text(const std::string& s, float x, float y_baseline, Rgba c) {
    std::vector<GlyphQuad> g;
    atlas->layout(s, x, y_baseline, g);
    for (const auto& q : g) quad(atlas_tex, q.x0, q.y0, q.x1, q.y1, q.u0, q.v0, q.u1, q.v1, c, 0.0f);
  }
  void set_attributes(int type, size_t base);  // attribute pointers at byte offset base
  void flush();
};

Renderer::Renderer() : impl_(std::make_unique<Impl>()) {}
Renderer::~Renderer() = default;
OffscreenContext* Renderer::context() { return impl_->ctx.get(); }

void Renderer::Impl::ensure_context(Backend b, int w, int h) {
  if (ctx && ctx->backend() == b && ctx->width() == w && ctx->height() == h) {
    ctx->make_current();
    return;
  }
  // GL objects belong to the old context; they go with it.
  ctx.reset();
  atlas.reset();
  atlas_px = 0;
  atlas_tex = field_tex = 0;
  bar_tex.clear();
  tex_sizes.clear();
  ctx = OffscreenContext::create(b, w, h);
  setup_pipelines();
}

unsigned Renderer::Impl::compile(const char* vs, const char* fs, const char* name) {
  const GlApi& gl = ctx->gl();
  auto shader = [&](GLenum type, const char* src) {
    GLuint s = gl.CreateShader(type);
    gl.ShaderSource(s, 1, &src, nullptr);
    gl.CompileShader(s);
    GLint ok = 0;
    gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      char log[2048] = {};
      gl.GetShaderInfoLog(s, sizeof log, nullptr, log);
      throw std::runtime_error(std::string("render: ") + name + " shader does not compile: " + log);
    }
    return s;
  };
  GLuint v = shader(GL_VERTEX_SHADER, vs), f = shader(GL_FRAGMENT_SHADER, fs);
  GLuint p = gl.CreateProgram();
  gl.AttachShader(p, v);
  gl.AttachShader(p, f);
  gl.LinkProgram(p);
  GLint ok = 0;
  gl.GetProgramiv(p, GL_LINK_STATUS, &ok);
  gl.DeleteShader(v);
  gl.DeleteShader(f);
  if (!ok) {
    char log[2048] = {};
    gl.GetProgramInfoLog(p, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("render: ") + name + " program does not link: " + log);
  }
  return p;
}

void Renderer::Impl::set_attributes(int type, size_t base) {
  const GlApi& gl = ctx->gl();
  auto ptr = [&](GLuint loc, int n, GLenum t, bool norm, size_t stride, size_t off) {
    gl.VertexAttribPointer(loc, n, t, norm ? GL_TRUE : GL_FALSE, static_cast<GLsizei>(stride),
                           reinterpret_cast<const void*>(base + off));
  };
  switch (array_of(type)) {
    case 0:
      ptr(0, 4, GL_FLOAT, false, sizeof(DiskInst), offsetof(DiskInst, cx));
      ptr(1, 4, GL_UNSIGNED_BYTE, true, sizeof(DiskInst), offsetof(DiskInst, fill));
      ptr(2, 4, GL_UNSIGNED_BYTE, true, sizeof(DiskInst), offsetof(DiskInst, line));
      break;
    case 1:
      ptr(0, 4, GL_FLOAT, false, sizeof(SegInst), offsetof(SegInst, x0));
      ptr(1, 4, GL_FLOAT, false, sizeof(SegInst), offsetof(SegInst, hw));
      ptr(2, 4, GL_UNSIGNED_BYTE, true, sizeof(SegInst), offsetof(SegInst, col));
      break;
    default:
      ptr(0, 4, GL_FLOAT, false, sizeof(QuadInst), offsetof(QuadInst, x0));
      ptr(1, 4, GL_FLOAT, false, sizeof(QuadInst), offsetof(QuadInst, u0));
      ptr(2, 4, GL_UNSIGNED_BYTE, true, sizeof(QuadInst), offsetof(QuadInst, col));
      ptr(3, 1, GL_FLOAT, false, sizeof(QuadInst), offsetof(QuadInst, mode));
  }
}

void Renderer::Impl::setup_pipelines() {
  const GlApi& gl = ctx->gl();
  prog[kDiskQuad] = compile(kDiskVS, kDiskFS, "disk");
  prog[kSegQuad] = compile(kSegVS, seg_fs(kSegDistance).c_str(), "segment");
  prog[kRoundSeg] = compile(kSegVS, seg_fs(kRoundSegDistance).c_str(), "round segment");
  prog[kTexQuad] = compile(kQuadVS, kQuadFS, "quad");
  for (int k = 0; k < kPrograms; ++k) u_view[k] = gl.GetUniformLocation(prog[k], "u_view");
  u_tex = gl.GetUniformLocation(prog[kTexQuad], "u_tex");
  u_sampler = gl.GetUniformLocation(prog[kTexQuad], "u_sampler");
  gl.GenVertexArrays(kPrograms, vao);
  gl.GenBuffers(3, vbo);
  vbo_cap[0] = vbo_cap[1] = vbo_cap[2] = 0;
  gl.GenBuffers(1, &ibo);
  ibo_quads = 0;
  for (int t = 0; t < kPrograms; ++t) {
    gl.BindVertexArray(vao[t]);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo[array_of(t)]);
    const int nattr = array_of(t) == 2 ? 4 : 3;
    for (int a = 0; a < nattr; ++a) {
      gl.EnableVertexAttribArray(a);
    }
    set_attributes(t, 0);
  }
  gl.BindVertexArray(0);
}

unsigned Renderer::Impl::make_texture(int w, int h, const void* data, bool single, bool linear) {
  const GlApi& gl = ctx->gl();
  GLuint t = 0;
  gl.GenTextures(1, &t);
  gl.BindTexture(GL_TEXTURE_2D, t);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl.TexImage2D(GL_TEXTURE_2D, 0, single ? GL_R8 : GL_RGBA8, w, h, 0, single ? GL_RED : GL_RGBA, GL_UNSIGNED_BYTE, data);
  const GLint filt = linear ? GL_LINEAR : GL_NEAREST;
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filt);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filt);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  tex_sizes.push_back({t, {w, h}});
  return t;
}

unsigned Renderer::Impl::colour_bar_texture(const std::string& map) {
  auto it = bar_tex.find(map);
  if (it != bar_tex.end()) return it->second;
  std::vector<Rgba> px(256);
  for (int i = 0; i < 256; ++i) px[i] = to_rgba8(colormap(map, i / 255.0));
  return bar_tex[map] = make_texture(256, 1, px.data(), false, true);
}

void Renderer::Impl::ensure_atlas(const std::string& font, int px) {
  if (atlas && atlas_px == px && atlas_font == font) return;
  atlas = std::make_unique<GlyphAtlas>(font, px);
  atlas_px = px;
  atlas_font = font;
  if (atlas_tex) ctx->gl().DeleteTextures(1, &atlas_tex);
  atlas_tex = make_texture(atlas->atlas_width(), atlas->atlas_height(), atlas->pixels().data(), true, false);
}

void Renderer::Impl::flush() {
  const GlApi& gl = ctx->gl();
  const float W = static_cast<float>(ctx->width()), H = static_cast<float>(ctx->height());
  auto expand = [](const auto& items, auto& verts, int nv) {
    verts.resize(items.size() * nv);
    for (size_t i = 0; i < items.size(); ++i)
      for (int k = 0; k < nv; ++k) verts[nv * i + k] = items[i];
  };
  expand(disks, disk_v, kVerts[0]);
  expand(segs, seg_v, kVerts[1]);
  expand(quads, quad_v, kVerts[2]);
  // Buffers grow and are then updated in place: re-specifying them every frame would make the
  // driver allocate (and the kernel fault in) fresh memory each time.
  auto upload = [&](int a, size_t bytes, const void* data) {
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo[a]);
    if (bytes > vbo_cap[a]) {
      vbo_cap[a] = std::max<size_t>(bytes + bytes / 2, 4096);
      gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vbo_cap[a]), nullptr, GL_DYNAMIC_DRAW);
    }
    if (bytes) gl.BufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(bytes), data);
  };
  upload(0, disk_v.size() * sizeof(DiskInst), disk_v.data());
  upload(1, seg_v.size() * sizeof(SegInst), seg_v.data());
  upload(2, quad_v.size() * sizeof(QuadInst), quad_v.data());
  const size_t need = std::max(segs.size(), quads.size());
  if (need > ibo_quads) {
    ibo_quads = std::max<size_t>(need + need / 2, 1024);
    std::vector<uint32_t> idx(ibo_quads * 6);
    for (size_t q = 0; q < ibo_quads; ++q) {
      const uint32_t b = static_cast<uint32_t>(4 * q);
      const uint32_t pattern[6] = {b, b + 1, b + 2, b + 2, b + 1, b + 3};
      std::copy(pattern, pattern + 6, &idx[6 * q]);
    }
    for (int t : {kSegQuad, kRoundSeg, kTexQuad}) {  // the element buffer binding is VAO state
      gl.BindVertexArray(vao[t]);
      gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
    }
    gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(uint32_t)), idx.data(), GL_STATIC_DRAW);
  }
  for (int k = 0; k < kPrograms; ++k) {
    gl.UseProgram(prog[k]);
    gl.Uniform2f(u_view[k], W, H);
  }
  gl.UseProgram(prog[kTexQuad]);
  gl.Uniform1i(u_sampler, 0);
  gl.ActiveTexture(GL_TEXTURE0);
  int current = -1;
  for (const Command& c : cmds) {
    if (c.count == 0) continue;
    if (c.type != current) {
      gl.UseProgram(prog[c.type]);
      gl.BindVertexArray(vao[c.type]);
      current = c.type;
    }
    if (c.type == kTexQuad) {
      gl.BindTexture(GL_TEXTURE_2D, c.texture);
      auto [tw, th] = tex_size(c.texture);
      gl.Uniform2f(u_tex, static_cast<float>(tw), static_cast<float>(th));
    }
    if (c.type == kDiskQuad)
      gl.DrawArrays(GL_TRIANGLES, static_cast<GLint>(c.first * 3), static_cast<GLsizei>(c.count * 3));
    else
      gl.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(6 * c.count), GL_UNSIGNED_INT,
                      reinterpret_cast<const void*>(c.first * 6 * sizeof(uint32_t)));
  }
  gl.BindVertexArray(0);
}

// ------------------------------------------------------------------ the frame
Image Renderer::render(const FrameSnapshot& s, const RenderOptions& opt, const FlowField* flow,
                       const SliderForceProfile* avg, FrameLayout* layout_out, RenderTimings* timings) {
  Image img;
  render_into(img, s, opt, flow, avg, layout_out, timings);
  return img;
}

void Renderer::render_into(Image& img, const FrameSnapshot& s, const RenderOptions& opt, const FlowField* flow,
                           const SliderForceProfile* avg, FrameLayout* layout_out, RenderTimings* timings) {
  opt.validate();
  const auto t_build = clock_type::now();
  const int W = opt.width, H = opt.height;
  auto has = [&](const char* l) { return opt.layers.count(l) > 0; };
  Impl& I = *impl_;
  I.ensure_context(opt.backend, W, H);
  I.disks.clear();
  I.segs.clear();
  I.quads.clear();
  I.cmds.clear();

  const size_t n = s.grain_count();
  if (s.y_m.size() != n || s.r_m.size() != n || s.vx_m_s.size() != n || s.vy_m_s.size() != n)
    throw std::invalid_argument("render: snapshot arrays x, y, r, vx, vy differ in length");
  const double d_mean = s.mean_diameter_m > 0 ? s.mean_diameter_m : 0.5e-3;

  // ---- camera
  FrameLayout L;
  L.view_width_m = opt.camera.width_m;
  L.view_height_m = opt.camera.width_m * H / W;
  L.px_per_m = W / opt.camera.width_m;
  if (opt.camera.mode == Camera::Mode::fixed) {
    L.view_x0_m = opt.camera.x0_m;
    L.view_y0_m = opt.camera.y0_m;
  } else {
    double cx = 0;
    if (s.has_tool) {
      cx = s.tool_x_m;
    } else if (n) {
      for (size_t g = 0; g < n; ++g) cx += s.x_m[g];
      cx /= n;
    }
    cx += opt.camera.follow_dx_m;
    L.view_x0_m = cx - 0.5 * L.view_width_m;
    if (!std::isnan(opt.camera.follow_y0_m)) {
      L.view_y0_m = opt.camera.follow_y0_m;
    } else {
      double ymin = n ? 1e300 : 0.0;
      for (size_t g = 0; g < n; ++g) ymin = std::min(ymin, s.y_m[g] - s.r_m[g]);
      L.view_y0_m = ymin - 0.5 * d_mean;
    }
  }
  const double k = L.px_per_m;
  auto px = [&](double x) { return static_cast<float>((x - L.view_x0_m) * k); };
  auto py = [&](double y) { return static_cast<float>(H - (y - L.view_y0_m) * k); };
  const double vx0 = L.view_x0_m, vx1 = vx0 + L.view_width_m, vy0 = L.view_y0_m, vy1 = vy0 + L.view_height_m;
  auto in_view = [&](double x, double y, double margin) {
    return x > vx0 - margin && x < vx1 + margin && y > vy0 - margin && y < vy1 + margin;
  };
  const float d_px = static_cast<float>(d_mean * k);

  // ---- flow-direction background (Fig. 8 style)
  const bool draw_lines = has("streamlines") && flow && flow->frames() > 0;
  double frame_dx = 0, frame_dy = 0;  // slider frame -> lab
  if (flow && s.has_tool) {
    frame_dx = s.tool_x_m;
    if (flow->params().follow_y) frame_dy = s.tool_y_m;
  }
  if (draw_lines && opt.flow_background) {
    const GridField g = flow->velocity_grid();
    std::vector<Rgba> tex(static_cast<size_t>(g.nx) * g.ny);
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const size_t q = g.index(i, j);
        if (!g.valid[q]) { tex[q] = {255, 255, 255, 0}; continue; }
        const double a = std::atan2(g.vy[q], g.vx[q]) / (2 * M_PI);
        tex[q] = to_rgba8(colormap(opt.cyclic_colour_map, a), 0.85f);
      }
    if (I.field_tex) I.ctx->gl().DeleteTextures(1, &I.field_tex);
    I.field_tex = I.make_texture(g.nx, g.ny, tex.data(), false, true);
    const double h = 0.5 * g.dx_m;
    I.quad(I.field_tex, px(g.x0_m - h + frame_dx), py(g.y_max_m() + h + frame_dy), px(g.x_max_m() + h + frame_dx),
           py(g.y0_m - h + frame_dy), 0.0f, static_cast<float>(g.ny), static_cast<float>(g.nx), 0.0f, {255, 255, 255, 255}, 1.0f);
  }

  // ---- grains
  const bool heap = has("heap"), speed = has("speed");
  const double heap_thr = s.heap_speed_fraction * s.drive_speed_m_s;
  double vmax = opt.speed_max_m_s > 0 ? opt.speed_max_m_s : s.drive_speed_m_s;
  if (!(vmax > 0)) {
    for (size_t g = 0; g < n; ++g) vmax = std::max(vmax, std::hypot(s.vx_m_s[g], s.vy_m_s[g]));
    if (!(vmax > 0)) vmax = 1e-3;
  }
  if (has("grains")) {
    for (size_t g = 0; g < n; ++g) {
      const double r = s.r_m[g];
      if (!in_view(s.x_m[g], s.y_m[g], r)) continue;
      const bool fixed = g < s.fixed.size() && s.fixed[g];
      Rgba fill = fixed ? kFloor : kGrain, rim = fixed ? kFloorRim : kGrainRim;
      const double v = std::hypot(s.vx_m_s[g], s.vy_m_s[g]);
      if (!fixed && speed) {
        fill = to_rgba8(colormap(opt.colour_map, v / vmax));
        rim = {static_cast<uint8_t>(fill.r * 3 / 4), static_cast<uint8_t>(fill.g * 3 / 4), static_cast<uint8_t>(fill.b * 3 / 4), 255};
      }
      if (!fixed && heap && v > heap_thr && heap_thr > 0) {
        fill = kHeap;
        rim = {160, 20, 20, 255};
        ++L.heap_grains;
      }
      const float rp = static_cast<float>(r * k);
      const float outline = opt.grain_outlines && rp > 3.0f ? 1.0f : 0.0f;
      I.disk(px(s.x_m[g]), py(s.y_m[g]), rp, outline, fill, rim);
    }
  } else if (heap) {
    for (size_t g = 0; g < n; ++g)
      if (!(g < s.fixed.size() && s.fixed[g]) && std::hypot(s.vx_m_s[g], s.vy_m_s[g]) > heap_thr && heap_thr > 0) ++L.heap_grains;
  }

  // ---- force chains
  if (has("forces")) {
    auto end_of = [&](int32_t j, double& x, double& y) {
      if (j >= 0) {
        if (static_cast<size_t>(j) >= n) return false;
        x = s.x_m[j]; y = s.y_m[j];
        return true;
      }
      const size_t kd = static_cast<size_t>(-1 - static_cast<int64_t>(j));
      if (kd >= s.tool_disks.size()) return false;
      x = s.tool_disks[kd].x_m; y = s.tool_disks[kd].y_m;
      return true;
    };
    double scale = opt.force_scale_N_per_px;
    if (!(scale > 0)) {
      std::vector<double> f;
      for (const auto& c : s.contacts)
        if (c.fn_N >= opt.force_threshold_N && c.fn_N > 0) f.push_back(c.fn_N);
      const double f95 = percentile(f, 0.95);
      scale = f95 > 0 ? f95 / std::max(0.35 * d_px, 0.5) : 1.0;
    }
    L.force_scale_N_per_px = scale;
    const double margin = 2 * d_mean;
    for (const auto& c : s.contacts) {
      if (!(c.fn_N > 0) || c.fn_N < opt.force_threshold_N || c.i < 0 || static_cast<size_t>(c.i) >= n) continue;
      double xj, yj;
      if (!end_of(c.j, xj, yj)) continue;
      const double xi = s.x_m[c.i], yi = s.y_m[c.i];
      if (!in_view(xi, yi, margin) && !in_view(xj, yj, margin)) continue;
      I.seg(px(xi), py(yi), px(xj), py(yj), static_cast<float>(0.5 * c.fn_N / scale), kRound, kChain);
      ++L.chains_drawn;
    }
  }

  // ---- slider
  if (has("slider") && s.has_tool) {
    for (const auto& d : s.tool_disks) {
      if (!in_view(d.x_m, d.y_m, d.r_m)) continue;
      const float rp = static_cast<float>(d.r_m * k);
      I.disk(px(d.x_m), py(d.y_m), rp, rp > 3.0f ? 1.0f : 0.0f, kSlider, kSliderRim);
    }
  }

  // ---- streamlines
  if (draw_lines) {
    StreamlineParams sp = opt.streamlines;
    if (!(sp.d_sep_m > 0)) sp.d_sep_m = 2.0 * d_mean;
    const auto lines = evenly_spaced_streamlines(flow->velocity_grid(), sp);
    const float hw = static_cast<float>(0.5 * opt.streamline_width_px);
    for (const auto& ln : lines) {
      for (size_t q = 0; q + 1 < ln.size(); ++q) {
        Rgba c = opt.flow_background ? Rgba{0, 0, 0, 255}
                                     : to_rgba8(colormap(opt.cyclic_colour_map, ln.angle_rad[q] / (2 * M_PI)));
        I.seg(px(ln.x_m[q] + frame_dx), py(ln.y_m[q] + frame_dy), px(ln.x_m[q + 1] + frame_dx),
              py(ln.y_m[q + 1] + frame_dy), hw, kRound, c);
      }
    }
    L.streamlines_drawn = lines.size();
  }

  // ---- time-averaged slider forces
  double arrow_ref_N = 0;
  if (has("slider_forces") && avg && avg->frames() > 0 && s.has_tool && avg->size() == s.tool_disks.size()) {
    double fmax = 0;
    for (size_t q = 0; q < avg->size(); ++q) fmax = std::max(fmax, std::hypot(avg->fx_body_N(q), avg->fy_body_N(q)));
    double scale = opt.slider_force_scale_m_per_N;
    if (!(scale > 0)) scale = fmax > 0 ? 4.0 * d_mean / fmax : 0.0;
    L.slider_force_scale_m_per_N = scale;
    const float hw = std::max(1.0f, 0.08f * d_px);
    for (size_t q = 0; q < avg->size(); ++q) {
      double fx, fy;
      avg->force_lab(q, s.tool_theta_rad, fx, fy);
      const auto& d = s.tool_disks[q];
      const double x1 = d.x_m + fx * scale, y1 = d.y_m + fy * scale;
      const float len = std::hypot(px(x1) - px(d.x_m), py(y1) - py(d.y_m));
      if (len < 0.5f) continue;
      const float hl = std::min(len * 0.5f, 4.0f * hw + 3.0f);
      I.seg(px(d.x_m), py(d.y_m), px(x1), py(y1), hw, kArrow, kArrowCol, hl, std::min(hl * 0.6f, 2.5f * hw + 2.0f));
    }
    arrow_ref_N = fmax;
  }

  // ---- overlay
  if (has("overlay")) {
    const std::string font = opt.font_path.empty() ? kDefaultFontPath : opt.font_path;
    const int F = opt.font_px > 0 ? opt.font_px : std::max(11, H / 45);
    I.ensure_atlas(font, F);
    const GlyphAtlas& A = *I.atlas;
    const int m = std::max(4, F * 3 / 5), pad = std::max(3, F / 3), row = A.line_height() + pad;

    // info text, top left
    std::string info = "t = " + fmt("%.4f", s.time_s) + " s";
    if (s.has_tool) info += "    x = " + fmt("%.2f", s.tool_x_m * 1e3) + " mm";
    if (s.pressure_Pa > 0) info += "    P = " + fmt("%.1f", s.pressure_Pa) + " Pa";
    {
      const int w = static_cast<int>(std::ceil(A.text_width(info)));
      L.info_text = {m, m, m + w + 2 * pad, m + A.line_height() + 2 * pad};
      I.rect(L.info_text.x0, L.info_text.y0, L.info_text.x1, L.info_text.y1, kPanel);
      I.text(info, m + pad, m + pad + A.ascender(), kText);
    }

    // scale bar, bottom left
    {
      const double target_mm = 0.18 * L.view_width_m * 1e3;
      L.scale_bar_mm = nice_floor(target_mm);
      const int len = static_cast<int>(std::lround(L.scale_bar_mm * 1e-3 * k));
      const int th = std::max(3, F / 4);
      const std::string label = num(L.scale_bar_mm) + " mm";
      const int tw = static_cast<int>(std::ceil(A.text_width(label)));
      const int box_w = std::max(len, tw) + 2 * pad, box_h = A.line_height() + th + 3 * pad;
      const int bx0 = m, by1 = H - m, by0 = by1 - box_h;
      I.rect(bx0, by0, bx0 + box_w, by1, kPanel);
      L.scale_bar = {bx0 + pad, by1 - pad - th, bx0 + pad + len, by1 - pad};
      I.rect(L.scale_bar.x0, L.scale_bar.y0, L.scale_bar.x1, L.scale_bar.y1, kText);
      I.text(label, bx0 + pad + 0.5f * (len - tw), by0 + pad + A.ascender(), kText);
    }

    // legend, top right: rows of (swatch, text) and colour bars
    struct Row {
      int kind;  // 0 disk swatch, 1 chain swatch, 2 arrow swatch, 3 colour bar, 4 text only
      std::string text;
      Rgba col;
      float size;  // chain width px / arrow length px
      std::string map;
      std::vector<std::pair<double, std::string>> ticks;  // colour bars: (t, label)
    };
    std::vector<Row> rows;
    const int sw = 3 * F;  // swatch column width
    if (heap)
      rows.push_back({0, "heap: |v| > " + num(100 * s.heap_speed_fraction) + " % of v = " + num(heap_thr * 1e3) + " mm/s (" +
                             std::to_string(L.heap_grains) + ")",
                      kHeap, 0, "", {}});
    if (has("forces") && L.force_scale_N_per_px > 0) {
      // reference force: a nice number whose chain is about a third of the swatch height
      const double fref = nice_floor(L.force_scale_N_per_px * std::max(2.0, 0.45 * F));
      rows.push_back({1, "contact force " + num(fref) + " N (width " + num(L.force_scale_N_per_px) + " N/px)", kChain,
                      static_cast<float>(fref / L.force_scale_N_per_px), "", {}});
      if (opt.force_threshold_N > 0) rows.push_back({4, "chains drawn for F ≥ " + num(opt.force_threshold_N) + " N", kText, 0, "", {}});
    }
    if (arrow_ref_N > 0) {
      const double ppn = L.slider_force_scale_m_per_N * k;  // px per N
      const double fref = nice_floor(0.9 * sw / ppn);
      rows.push_back({2, "⟨force on slider⟩ " + num(fref) + " N (" + std::to_string(avg->frames()) + " frames)", kArrowCol,
                      static_cast<float>(fref * ppn), "", {}});
    }
    if (speed) {
      rows.push_back({4, "speed |v| (mm/s)", kText, 0, "", {}});
      Row bar{3, "", kText, 0, opt.colour_map, {}};
      const double vmm = vmax * 1e3, step = nice_floor(vmm / 4.0);
      for (double t = 0; t <= vmm * (1 + 1e-9) && step > 0; t += step) bar.ticks.push_back({t / vmm, num(t)});
      rows.push_back(bar);
      L.colour_bar_max_mm_s = vmm;
    }
    if (draw_lines) {
      rows.push_back({4, "flow direction, slider frame (" + std::to_string(L.streamlines_drawn) + " lines)", kText, 0, "", {}});
      rows.push_back({3, "", kText, 0, opt.cyclic_colour_map, {{0.0, "→"}, {0.25, "↑"}, {0.5, "←"}, {0.75, "↓"}, {1.0, "→"}}});
    }
    if (!rows.empty()) {
      int text_w = 0;
      for (const auto& r : rows)
        if (r.kind != 3) text_w = std::max(text_w, static_cast<int>(std::ceil(A.text_width(r.text))) + (r.kind == 4 ? 0 : sw + pad));
      const int bar_w = std::max(text_w, 10 * F), inner_w = std::max(text_w, bar_w);
      const int bar_h = std::max(6, F * 4 / 5);
      int total_h = pad;
      for (const auto& r : rows) total_h += r.kind == 3 ? bar_h + A.line_height() + 2 * pad : row;
      const int x1 = W - m, x0 = x1 - inner_w - 2 * pad, y0 = m;
      L.legend = {x0, y0, x1, y0 + total_h};
      I.rect(L.legend.x0, L.legend.y0, L.legend.x1, L.legend.y1, kPanel);
      int y = y0 + pad;
      for (const auto& r : rows) {
        const float cy = y + 0.5f * A.line_height();
        const int tx = x0 + pad + (r.kind == 4 || r.kind == 3 ? 0 : sw + pad);
        if (r.kind == 0) {
          I.disk(x0 + pad + 0.5f * sw, cy, 0.4f * A.line_height(), 1.0f, r.col, {160, 20, 20, 255});
        } else if (r.kind == 1) {
          I.seg(x0 + pad, cy, x0 + pad + sw, cy, 0.5f * r.size, kButt, r.col);
        } else if (r.kind == 2) {
          const float hw = std::max(1.0f, 0.08f * d_px), hl = std::min(r.size * 0.5f, 4.0f * hw + 3.0f);
          I.seg(x0 + pad, cy, x0 + pad + r.size, cy, hw, kArrow, r.col, hl, std::min(hl * 0.6f, 2.5f * hw + 2.0f));
        }
        if (r.kind == 3) {
          PixelRect br{x0 + pad, y, x0 + pad + bar_w, y + bar_h};
          const unsigned tex = I.colour_bar_texture(r.map);
          I.quad(tex, br.x0, br.y0, br.x1, br.y1, 0.5f, 0.5f, 255.5f, 0.5f, {255, 255, 255, 255}, 1.0f);
          for (const auto& [t, label] : r.ticks) {
            const float tx0 = br.x0 + static_cast<float>(t) * (bar_w - 1);
            I.rect(tx0, br.y1, tx0 + 1, br.y1 + pad, kText);
            const float lw = A.text_width(label);
            const float lx = std::clamp(tx0 - 0.5f * lw, static_cast<float>(x0 + 1), static_cast<float>(x1 - 1) - lw);
            I.text(label, lx, br.y1 + pad + A.ascender(), kText);
          }
          if (r.map == opt.colour_map && speed && L.colour_bar.empty()) L.colour_bar = br;
          else L.direction_bar = br;
          y += bar_h + A.line_height() + 2 * pad;
        } else {
          I.text(r.text, tx, y + A.ascender(), kText);
          y += row;
        }
      }
    }
  }
  const double build_ms = ms_since(t_build);

  // ---- draw
  const auto t_draw = clock_type::now();
  const GlApi& gl = I.ctx->gl();
  const Rgba bg = opt.background;
  gl.Disable(GL_DEPTH_TEST);
  gl.Enable(GL_BLEND);
  gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  gl.ClearColor(bg.r / 255.0f, bg.g / 255.0f, bg.b / 255.0f, bg.a / 255.0f);
  gl.Clear(GL_COLOR_BUFFER_BIT);
  I.flush();
  gl.Finish();
  const GLenum err = gl.GetError();
  if (err != GL_NO_ERROR) throw std::runtime_error("render: GL error " + std::to_string(err));
  const double draw_ms = ms_since(t_draw);

  const auto t_read = clock_type::now();
  I.ctx->read_rgba(img);
  const double read_ms = ms_since(t_read);

  img.set_text("scene", s.scene_name);
  img.set_text("time_s", fmt("%.9g", s.time_s));
  img.set_text("x_mm", fmt("%.6f", (s.has_tool ? s.tool_x_m : vx0 + 0.5 * L.view_width_m) * 1e3));
  img.set_text("version", SANDSLIDER_VERSION);
  std::string layers;
  for (const auto& l : opt.layers) layers += (layers.empty() ? "" : ",") + l;
  img.set_text("layers", layers);
  img.set_text("backend", backend_name(opt.backend));
  if (layout_out) *layout_out = L;
  if (timings) *timings = {build_ms, draw_ms, read_ms};
}

Image render_frame(const FrameSnapshot& s, const RenderOptions& opt, const FlowField* streamlines,
                   const SliderForceProfile* avg) {
  thread_local Renderer renderer;
  return renderer.render(s, opt, streamlines, avg);
}

}  // namespace ss
