// slider_forces: the force on each slider disk averaged over frames (SliderForceProfile), as a
// blue arrow from its centre (Fig. 7); legend: a reference arrow.
#include "physics/analysis/coarse_grain.h"
#include "render/layer.h"
#include "render/layers/legend_text.h"

namespace ss {
namespace {
using namespace legend_text;

const Rgba kArrowCol{25, 80, 225, 255};

struct SliderForces : Layer {
  double arrow_ref_N = 0;
  void draw(Frame& f) override {
    const FrameSnapshot& s = f.s;
    const RenderOptions& opt = f.opt;
    const SliderForceProfile* avg = f.avg;
    FrameLayout& L = f.layout;
    DrawList& I = f.out(Depth::arrows);
    const double d_mean = f.d_mean;
    const float d_px = f.d_px;
    auto px = [&](double x) { return f.px(x); };
    auto py = [&](double y) { return f.py(y); };
    arrow_ref_N = 0;
    if (avg && avg->frames() > 0 && s.has_tool && avg->size() == s.tool_disks.size()) {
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
  }
  void legend(const Frame& f, std::vector<LegendRow>& rows) override {
    if (!(arrow_ref_N > 0)) return;
    const double ppn = f.layout.slider_force_scale_m_per_N * f.k;  // px per N
    const int sw = 3 * f.font_px();  // the legend's swatch column
    const double fref = nice_floor(0.9 * sw / ppn);
    LegendRow r{LegendRow::arrow, "⟨force on slider⟩ " + num(fref) + " N (" + std::to_string(f.avg->frames()) + " frames)"};
    r.col = kArrowCol;
    r.size = static_cast<float>(fref * ppn);
    rows.push_back(r);
  }
};

}  // namespace

extern const LayerInfo kSliderForcesLayer{
    .name = "slider_forces",
    .summary = "the force on each slider disk averaged over frames, as arrows",
    .averages = kToolForceAverage,
    .legend_rank = 30,
    .make = [] { return std::unique_ptr<Layer>(new SliderForces); },
};

}  // namespace ss
