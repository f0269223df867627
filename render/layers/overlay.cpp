// overlay: the time, slider x and pressure (top left), a scale bar (bottom left) and the legend
// of the other layers (top right: their legend() rows).
#include "render/layer.h"
#include "render/layers/legend_text.h"

namespace ss {
namespace {
using namespace legend_text;

const Rgba kText{0, 0, 0, 255};
const Rgba kPanel{255, 255, 255, 215};

struct Overlay : Layer {
  void annotate(Frame& f) override {
    const FrameSnapshot& s = f.s;
    FrameLayout& L = f.layout;
    DrawList& I = f.out(Depth::panels);
    const int W = f.W, H = f.H;
    const double k = f.k;
    const float d_px = f.d_px;
    const int F = f.font_px();
    const GlyphAtlas& A = f.font();
    const int m = std::max(4, F * 3 / 5), pad = std::max(3, F / 3), row = A.line_height() + pad;

    // info text, top left
    std::string info = "t = " + fmt("%.4f", s.time_s) + " s";
    // the slider's travel when known: the x of signals.csv and of the teaching traces' axis
    if (std::isfinite(s.travel_m)) info += "    travel x = " + fmt("%.2f", s.travel_m * 1e3) + " mm";
    else if (s.has_tool) info += "    slider at x = " + fmt("%.2f", s.tool_x_m * 1e3) + " mm";
    if (s.pressure_Pa > 0) info += "    P = " + fmt("%.1f", s.pressure_Pa) + " Pa";
    {
      const int w = static_cast<int>(std::ceil(A.text_width(info)));
      L.info_text = {m, m, m + w + 2 * pad, m + A.line_height() + 2 * pad};
      I.rect(L.info_text.x0, L.info_text.y0, L.info_text.x1, L.info_text.y1, kPanel);
      I.text(A, info, m + pad, m + pad + A.ascender(), kText);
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
      I.text(A, label, bx0 + pad + 0.5f * (len - tw), by0 + pad + A.ascender(), kText);
    }

    // legend, top right: rows of (swatch, text) and colour bars
    using Row = LegendRow;
    const std::vector<Row>& rows = f.legend_rows();
    const int sw = 3 * F;  // swatch column width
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
          I.disk(x0 + pad + 0.5f * sw, cy, 0.4f * A.line_height(), 1.0f, r.col, r.rim);
        } else if (r.kind == 1) {
          I.seg(x0 + pad, cy, x0 + pad + sw, cy, 0.5f * r.size, kButt, r.col);
        } else if (r.kind == 2) {
          const float hw = std::max(1.0f, 0.08f * d_px), hl = std::min(r.size * 0.5f, 4.0f * hw + 3.0f);
          I.seg(x0 + pad, cy, x0 + pad + r.size, cy, hw, kArrow, r.col, hl, std::min(hl * 0.6f, 2.5f * hw + 2.0f));
        }
        if (r.kind == 3) {
          PixelRect br{x0 + pad, y, x0 + pad + bar_w, y + bar_h};
          const unsigned tex = I.colour_map_texture(r.map);
          I.quad(tex, br.x0, br.y0, br.x1, br.y1, 0.5f, 0.5f, 255.5f, 0.5f, {255, 255, 255, 255}, 1.0f);
          for (const auto& [t, label] : r.ticks) {
            const float tx0 = br.x0 + static_cast<float>(t) * (bar_w - 1);
            I.rect(tx0, br.y1, tx0 + 1, br.y1 + pad, kText);
            const float lw = A.text_width(label);
            const float lx = std::clamp(tx0 - 0.5f * lw, static_cast<float>(x0 + 1), static_cast<float>(x1 - 1) - lw);
            I.text(A, label, lx, br.y1 + pad + A.ascender(), kText);
          }
          if (r.where) *r.where = br;
          y += bar_h + A.line_height() + 2 * pad;
        } else {
          I.text(A, r.text, tx, y + A.ascender(), kText);
          y += row;
        }
      }
    }
  }
};

}  // namespace

extern const LayerInfo kOverlayLayer{
    .name = "overlay",
    .summary = "time, x, pressure, a scale bar and the legend",
    .make = [] { return std::unique_ptr<Layer>(new Overlay); },
};

}  // namespace ss
