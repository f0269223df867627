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
#include "physics/io/number_text.h"
#include "render/layer.h"
#include "render/text.h"

namespace ss {

Camera fitted_camera(const FrameSnapshot& s, const Camera& asked, int width_px, int height_px) {
  const double d = s.mean_diameter_m > 0 ? s.mean_diameter_m : 0.5e-3;
  const size_t n = s.grain_count();
  double ymin = 1e300, ytop = -1e300, xlo = 1e300, xhi = -1e300;
  for (const auto& k : s.tool_disks) {
    ytop = std::max(ytop, k.y_m + k.r_m);
    xlo = std::min(xlo, k.x_m - k.r_m);
    xhi = std::max(xhi, k.x_m + k.r_m);
  }
  const double length = xhi > xlo ? xhi - xlo : 40 * d;
  const double cx = s.has_tool ? s.tool_x_m : 0.0;
  for (size_t g = 0; g < n; ++g) {
    ymin = std::min(ymin, s.y_m[g] - s.r_m[g]);
    if (!s.has_tool || std::fabs(s.x_m[g] - cx) < length) ytop = std::max(ytop, s.y_m[g] + s.r_m[g]);
  }
  if (ymin > ytop) ymin = 0, ytop = 20 * d;  // an empty snapshot: any sensible box
  const double lo = ymin - 0.5 * d, hi = ytop + 3 * d;
  const double aspect = static_cast<double>(width_px) / std::max(1, height_px);
  Camera c = Camera::follow(std::max((hi - lo) * aspect, 1.2 * length), asked.follow_dx_m);
  c.follow_dy_m = asked.follow_dy_m;
  const double view_h = c.width_m / aspect;
  c.follow_y0_m = lo - 0.5 * std::max(0.0, view_h - (hi - lo));
  return c;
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

}  // namespace

// ------------------------------------------------------------------ Impl
struct Renderer::Impl {
  // Programs: 0 disk quads, 1 segment quads, 2 textured quads; one instance array each
  // (DrawType, render/draw_list.h).
  // (Not point sprites: their bounding squares cover more pixels, which costs on llvmpipe.)
  // kRoundSeg: round-capped segments (force chains, streamlines) with a shader of their own,
  // the same arithmetic as kSegQuad's round branch (same pixels, checked) without the butt and
  // arrow branches, which llvmpipe evaluates for every fragment in masked lanes.
  enum { kPrograms = kDrawTypes };
  std::unique_ptr<OffscreenContext> ctx;
  unsigned prog[kPrograms] = {}, vao[kPrograms] = {}, vbo[3] = {};
  int u_view[kPrograms] = {-1, -1, -1, -1};
  int u_tex = -1, u_sampler = -1;
  std::unique_ptr<GlyphAtlas> atlas;
  std::string atlas_font;
  int atlas_px = 0;
  unsigned atlas_tex = 0;
  std::map<std::string, unsigned> bar_tex;  // 256x1 colour-map textures
  std::vector<unsigned> pictures;  // the last frame's picture textures (deleted at the next)

  std::vector<std::unique_ptr<Layer>> layers;  // one per layer_table() entry, made at first use
  std::vector<DrawList> bands;                  // one per Depth, back to front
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
  void set_attributes(int type, size_t base);  // attribute pointers at byte offset base
  unsigned resolve(TextureSource& t);          // the GL texture of a quad's texture source
  void delete_texture(unsigned t);
  void flush();  // draws the bands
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
  atlas_tex = 0;
  pictures.clear();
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

unsigned Renderer::Impl::resolve(TextureSource& t) {
  switch (t.kind) {
    case TextureSource::font: return atlas_tex;
    case TextureSource::colour_map: return colour_bar_texture(t.map);
    default: {
      const unsigned id = make_texture(t.width, t.height, t.pixels.data(), false, true);
      pictures.push_back(id);
      return id;
    }
  }
}

void Renderer::Impl::delete_texture(unsigned t) {
  ctx->gl().DeleteTextures(1, &t);
  for (size_t i = 0; i < tex_sizes.size(); ++i)
    if (tex_sizes[i].first == t) {
      tex_sizes.erase(tex_sizes.begin() + static_cast<long>(i));
      break;
    }
}

void Renderer::Impl::flush() {
  const GlApi& gl = ctx->gl();
  const float W = static_cast<float>(ctx->width()), H = static_cast<float>(ctx->height());
  // The bands back to front, as one list: each item's attributes repeated for each of its
  // vertices, the commands rebased (and merged where a band's first run continues the last one).
  for (unsigned t : pictures) delete_texture(t);
  pictures.clear();
  size_t n[3] = {0, 0, 0};
  for (const DrawList& b : bands) {
    n[0] += b.disks.size();
    n[1] += b.segs.size();
    n[2] += b.quads.size();
  }
  disk_v.resize(n[0] * kVerts[0]);
  seg_v.resize(n[1] * kVerts[1]);
  quad_v.resize(n[2] * kVerts[2]);
  cmds.clear();
  size_t base[3] = {0, 0, 0};
  auto expand = [](const auto& items, auto& verts, size_t first, int nv) {
    for (size_t i = 0; i < items.size(); ++i)
      for (int k = 0; k < nv; ++k) verts[nv * (first + i) + k] = items[i];
  };
  for (DrawList& b : bands) {
    expand(b.disks, disk_v, base[0], kVerts[0]);
    expand(b.segs, seg_v, base[1], kVerts[1]);
    expand(b.quads, quad_v, base[2], kVerts[2]);
    std::vector<unsigned> tex(b.textures.size());
    for (size_t q = 0; q < tex.size(); ++q) tex[q] = resolve(b.textures[q]);
    for (Command c : b.cmds) {
      c.first += base[array_of(c.type)];
      if (c.type == kTexQuad) c.texture = tex[c.texture];
      else c.texture = 0;
      if (!cmds.empty() && cmds.back().type == c.type && cmds.back().texture == c.texture &&
          cmds.back().first + cmds.back().count == c.first)
        cmds.back().count += c.count;
      else
        cmds.push_back(c);
    }
    base[0] += b.disks.size();
    base[1] += b.segs.size();
    base[2] += b.quads.size();
  }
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
  const size_t need = std::max(n[1], n[2]);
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
  Impl& I = *impl_;
  I.ensure_context(opt.backend, W, H);
  I.bands.resize(static_cast<size_t>(Depth::count));
  for (DrawList& b : I.bands) b.clear();

  const size_t n = s.grain_count();
  if (s.y_m.size() != n || s.r_m.size() != n || s.vx_m_s.size() != n || s.vy_m_s.size() != n)
    throw std::invalid_argument("render: snapshot arrays x, y, r, vx, vy differ in length");
  const double d_mean = s.mean_diameter_m > 0 ? s.mean_diameter_m : 0.5e-3;

  // ---- camera
  const Camera cam = opt.camera.mode == Camera::Mode::fit ? fitted_camera(s, opt.camera, W, H) : opt.camera;
  FrameLayout L;
  L.view_width_m = cam.width_m;
  L.view_height_m = cam.width_m * H / W;
  L.px_per_m = W / cam.width_m;
  if (cam.mode == Camera::Mode::fixed) {
    L.view_x0_m = cam.x0_m;
    L.view_y0_m = cam.y0_m;
  } else {
    double cx = 0;
    if (s.has_tool) {
      cx = s.tool_x_m;
    } else if (n) {
      for (size_t g = 0; g < n; ++g) cx += s.x_m[g];
      cx /= n;
    }
    cx += cam.follow_dx_m;
    L.view_x0_m = cx - 0.5 * L.view_width_m;
    if (!std::isnan(cam.follow_y0_m)) {
      L.view_y0_m = cam.follow_y0_m;
    } else {
      double ymin = n ? 1e300 : 0.0;
      for (size_t g = 0; g < n; ++g) ymin = std::min(ymin, s.y_m[g] - s.r_m[g]);
      L.view_y0_m = ymin - 0.5 * d_mean;
    }
    L.view_y0_m += cam.follow_dy_m;
  }
  const double vx0 = L.view_x0_m;

  // ---- the layers on, in the table's order: each emits geometry into its depth band
  Frame f(s, opt, flow, avg, L);
  f.W = W;
  f.H = H;
  f.d_mean = d_mean;
  f.k = L.px_per_m;
  f.d_px = static_cast<float>(d_mean * f.k);
  f.x0_ = L.view_x0_m;
  f.y0_ = L.view_y0_m;
  f.x1_ = L.view_x0_m + L.view_width_m;
  f.y1_ = L.view_y0_m + L.view_height_m;
  f.bands_ = &I.bands;
  f.font_ = [&I](const std::string& font, int px) -> const GlyphAtlas& {
    I.ensure_atlas(font, px);
    return *I.atlas;
  };
  const auto& table = layer_table();
  if (I.layers.empty())
    for (const LayerInfo* info : table) I.layers.push_back(info->make());
  std::vector<size_t> on;
  for (size_t q = 0; q < table.size(); ++q)
    if (opt.layers.count(std::string(table[q]->name))) on.push_back(q);
  auto by_rank = [&](int LayerInfo::*rank) {
    std::vector<size_t> v = on;
    std::stable_sort(v.begin(), v.end(), [&](size_t a, size_t b) { return table[a]->*rank < table[b]->*rank; });
    return v;
  };
  for (size_t q : by_rank(&LayerInfo::tint_rank))
    if (table[q]->tints) f.tints_.push_back(I.layers[q].get());
  for (size_t q : by_rank(&LayerInfo::legend_rank)) f.legend_layers_.push_back(I.layers[q].get());
  for (size_t q : on) I.layers[q]->begin(f);
  for (size_t q : on) I.layers[q]->draw(f);
  for (size_t q : on) I.layers[q]->annotate(f);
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

  img.text.clear();  // a reused image: nothing of the last frame's text stays
  img.set_text("scene", s.scene_name);
  img.set_text("time_s", fmt("%.9g", s.time_s));
  // the travel when known (signals.csv's x), else the slider's (or the view's) position
  img.set_text("x_mm", fmt("%.6f", (std::isfinite(s.travel_m) ? s.travel_m
                                    : s.has_tool            ? s.tool_x_m
                                                            : vx0 + 0.5 * L.view_width_m) * 1e3));
  img.set_text("version", SANDSLIDER_VERSION);
  std::string layers;
  for (const auto& l : opt.layers) layers += (layers.empty() ? "" : ",") + l;
  img.set_text("layers", layers);
  img.set_text("backend", backend_name(opt.backend));
  // what the picture's scales were, so that frames of one video can be checked alike
  img.set_text("view_mm", fmt("%.6g", L.view_x0_m * 1e3) + "," + fmt("%.6g", (L.view_x0_m + L.view_width_m) * 1e3) +
                              "," + fmt("%.6g", L.view_y0_m * 1e3) + "," +
                              fmt("%.6g", (L.view_y0_m + L.view_height_m) * 1e3));
  if (L.force_scale_N_per_px > 0) img.set_text("force_scale_N_per_px", fmt("%.9g", L.force_scale_N_per_px));
  if (layout_out) *layout_out = L;
  if (timings) *timings = {build_ms, draw_ms, read_ms};
}

Image render_frame(const FrameSnapshot& s, const RenderOptions& opt, const FlowField* streamlines,
                   const SliderForceProfile* avg) {
  thread_local Renderer renderer;
  return renderer.render(s, opt, streamlines, avg);
}

}  // namespace ss
