// Render layers: one file each under render/layers/, listed once in render/layers/registry.cpp
// (in the order of physics/scene/layer_names.h, which the scene's output.layers key reads).
// Everything else reads that list: RenderOptions::validate, `render --layers`, the shell's
// `layers` command and completion, the viewer's check boxes (/api/info), help texts, and
// FrameAverages (which layers need averages over frames). docs/architecture.md has the recipe.
//
// A layer emits abstract geometry (render/draw_list.h) into a depth band; the Renderer draws the
// bands back to front and does all the GL. Per frame, for the layers that are on:
//   begin(f)      values the other hooks need (a colour scale, a threshold)
//   tint(...)     recolour one grain (called by the grains layer, in increasing tint_rank)
//   draw(f)       geometry into f.out(depth)
//   legend(f, r)  rows of the overlay's legend (in increasing legend_rank)
//   annotate(f)   after every draw and with the legend known: panels on top (the overlay)
#pragma once

#include <cmath>
#include <cstddef>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "render/draw_list.h"
#include "render/renderer.h"

namespace ss {

// Depth bands, back to front. Items of one band are drawn in the order they were added.
enum class Depth { under, grains, chains, tool, lines, arrows, panels, count };

// Frame averages a layer reads (FrameAverages keeps them; render/frame_averages.h).
enum AverageFlags : unsigned { kNoAverage = 0, kFlowAverage = 1, kToolForceAverage = 2 };

// A row of the overlay's legend: a swatch and a text, a text alone, or a colour bar.
struct LegendRow {
  enum Kind { disk = 0, chain = 1, arrow = 2, colour_bar = 3, text_only = 4 } kind = text_only;
  LegendRow() = default;
  explicit LegendRow(Kind k, std::string t = {}) : kind(k), text(std::move(t)) {}
  std::string text;
  Rgba col{0, 0, 0, 255}, rim{0, 0, 0, 255};  // swatch colours
  float size = 0;                             // chain width px / arrow length px
  std::string map;                            // colour bar: its colour map
  std::vector<std::pair<double, std::string>> ticks;  // colour bar: (t in [0, 1], label)
  PixelRect* where = nullptr;                 // colour bar: where the overlay put it
};

class Frame;

class Layer {
 public:
  virtual ~Layer() = default;
  virtual void begin(Frame&) {}
  // Recolour grain g (not fixed, lab speed v m/s): fill and rim come in as the layers before left them.
  virtual void tint(Frame&, size_t /*g*/, double /*v*/, Rgba& /*fill*/, Rgba& /*rim*/) {}
  virtual void draw(Frame&) {}
  virtual void legend(const Frame&, std::vector<LegendRow>&) {}
  virtual void annotate(Frame&) {}
};

struct LayerInfo {
  std::string_view name;
  std::string_view summary;      // one line, for help texts
  std::string_view needs = {};   // "" or a layer without which this one draws nothing (warned about)
  unsigned averages = kNoAverage;
  bool tints = false;            // has tint(); tints run in increasing tint_rank
  int tint_rank = 0;
  int legend_rank = 0;           // legend rows: increasing legend_rank
  std::unique_ptr<Layer> (*make)() = nullptr;
};

// The list, in the order of physics/scene/layer_names.h (render/layers/registry.cpp).
const std::vector<const LayerInfo*>& layer_table();
const LayerInfo* find_layer(std::string_view name);  // null when there is none
// The names, in the table's order.
const std::vector<std::string>& layer_list();
// The names joined by sep ("grains, slider, ..."): for help and error texts.
std::string layer_list_text(std::string_view sep = ", ");
// Which averages the layers need (AverageFlags).
unsigned layer_averages(const std::set<std::string>& layers);
// Warnings for layers asked for without the layer they need ("heap: ... without grains").
std::vector<std::string> layer_warnings(const std::set<std::string>& layers);

// What a layer sees of the frame being built. Made by the Renderer.
class Frame {
 public:
  const FrameSnapshot& s;
  const RenderOptions& opt;
  const FlowField* flow;          // streamlines: the averaged flow (may be null)
  const SliderForceProfile* avg;  // slider_forces: the averaged forces (may be null)
  FrameLayout& layout;            // the view, and what layers report (counts, scales, rects)
  int W = 0, H = 0;               // image size, px
  double d_mean = 0;              // mean grain diameter, m (0.5 mm when the snapshot has none)
  double k = 0;                   // px per m
  float d_px = 0;                 // d_mean in px

  Frame(const FrameSnapshot& s_, const RenderOptions& o, const FlowField* fl, const SliderForceProfile* a,
        FrameLayout& l)
      : s(s_), opt(o), flow(fl), avg(a), layout(l) {}

  bool on(std::string_view layer) const;
  float px(double x) const { return static_cast<float>((x - x0_) * k); }
  float py(double y) const { return static_cast<float>(H - (y - y0_) * k); }
  bool in_view(double x, double y, double margin) const {
    return x > x0_ - margin && x < x1_ + margin && y > y0_ - margin && y < y1_ + margin;
  }
  DrawList& out(Depth d) { return (*bands_)[static_cast<size_t>(d)]; }
  // The layers on that tint grains recolour grain g (fill and rim start as the grains layer's).
  void tint(size_t g, double v, Rgba& fill, Rgba& rim) {
    for (Layer* t : tints_) t->tint(*this, g, v, fill, rim);
  }
  // The overlay's font size (px) and atlas.
  int font_px() const;
  const GlyphAtlas& font() { return font_(font_path(), font_px()); }
  std::string font_path() const;
  // The legend rows of the layers on, by legend_rank (made at the first call: in annotate()).
  const std::vector<LegendRow>& legend_rows() {
    if (!legend_made_) {
      for (Layer* l : legend_layers_) l->legend(*this, legend_);
      legend_made_ = true;
    }
    return legend_;
  }

 // set by the Renderer
  double x0_ = 0, y0_ = 0, x1_ = 0, y1_ = 0;  // the view, m
  std::vector<DrawList>* bands_ = nullptr;
  std::vector<Layer*> tints_;
  std::vector<Layer*> legend_layers_;  // in increasing legend_rank
  std::vector<LegendRow> legend_;
  bool legend_made_ = false;
  std::function<const GlyphAtlas&(const std::string&, int)> font_;
};

}  // namespace ss
