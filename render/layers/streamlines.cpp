// streamlines: evenly spaced lines of the time-averaged flow in the slider frame (FlowField),
// coloured by direction with the cyclic map; with opt.flow_background the direction field is
// painted under black lines (the paper's Fig. 8 style). Legend: a direction bar.
#include "physics/analysis/coarse_grain.h"
#include "physics/analysis/streamlines.h"
#include "render/colormap.h"
#include "render/layer.h"

namespace ss {
namespace {

struct Streamlines : Layer {
  void draw(Frame& f) override {
    const FrameSnapshot& s = f.s;
    const RenderOptions& opt = f.opt;
    const FlowField* flow = f.flow;
    if (!(flow && flow->frames() > 0)) return;
    auto px = [&](double x) { return f.px(x); };
    auto py = [&](double y) { return f.py(y); };
    double frame_dx = 0, frame_dy = 0;  // slider frame -> lab
    if (s.has_tool) {
      frame_dx = s.tool_x_m;
      if (flow->params().follow_y) frame_dy = s.tool_y_m;
    }
    // ---- flow-direction background, under everything
    if (opt.flow_background) {
      const GridField g = flow->velocity_grid();
      std::vector<Rgba> tex(static_cast<size_t>(g.nx) * g.ny);
      for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i) {
          const size_t q = g.index(i, j);
          if (!g.valid[q]) { tex[q] = {255, 255, 255, 0}; continue; }
          const double a = std::atan2(g.vy[q], g.vx[q]) / (2 * M_PI);
          tex[q] = to_rgba8(colormap(opt.cyclic_colour_map, a), 0.85f);
        }
      DrawList& B = f.out(Depth::under);
      const unsigned t = B.picture(g.nx, g.ny, std::move(tex));
      const double h = 0.5 * g.dx_m;
      B.quad(t, px(g.x0_m - h + frame_dx), py(g.y_max_m() + h + frame_dy), px(g.x_max_m() + h + frame_dx),
             py(g.y0_m - h + frame_dy), 0.0f, static_cast<float>(g.ny), static_cast<float>(g.nx), 0.0f, {255, 255, 255, 255}, 1.0f);
    }
    // ---- the lines
    DrawList& I = f.out(Depth::lines);
    StreamlineParams sp = opt.streamlines;
    if (!(sp.d_sep_m > 0)) sp.d_sep_m = 2.0 * f.d_mean;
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
    f.layout.streamlines_drawn = lines.size();
  }
  void legend(const Frame& f, std::vector<LegendRow>& rows) override {
    if (!(f.flow && f.flow->frames() > 0)) return;
    rows.push_back(LegendRow(LegendRow::text_only, "flow direction, slider frame (" + std::to_string(f.layout.streamlines_drawn) + " lines)"));
    LegendRow bar{LegendRow::colour_bar};
    bar.map = f.opt.cyclic_colour_map;
    bar.ticks = {{0.0, "→"}, {0.25, "↑"}, {0.5, "←"}, {0.75, "↓"}, {1.0, "→"}};
    bar.where = &f.layout.direction_bar;
    rows.push_back(bar);
  }
};

}  // namespace

extern const LayerInfo kStreamlinesLayer{
    .name = "streamlines",
    .summary = "streamlines of the flow averaged over frames, in the slider frame",
    .averages = kFlowAverage,
    .legend_rank = 50,
    .make = [] { return std::unique_ptr<Layer>(new Streamlines); },
};

}  // namespace ss
