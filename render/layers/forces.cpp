// forces: a chain between the centres of two grains (or a grain and a slider disk) in contact,
// its width proportional to the normal force; legend: a reference chain.
#include "render/layer.h"
#include "render/layers/legend_text.h"

namespace ss {
namespace {
using namespace legend_text;

const Rgba kChain{0, 0, 0, 255};

struct Forces : Layer {
  void draw(Frame& f) override {
    const FrameSnapshot& s = f.s;
    const RenderOptions& opt = f.opt;
    FrameLayout& L = f.layout;
    DrawList& I = f.out(Depth::chains);
    const size_t n = s.grain_count();
    const double d_mean = f.d_mean;
    const float d_px = f.d_px;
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
      std::vector<double> fs;
      for (const auto& c : s.contacts)
        if (c.fn_N >= opt.force_threshold_N && c.fn_N > 0) fs.push_back(c.fn_N);
      const double f95 = percentile(fs, 0.95);
      scale = f95 > 0 ? f95 / std::max(0.35 * d_px, 0.5) : 1.0;
    }
    L.force_scale_N_per_px = scale;
    const double margin = 2 * d_mean;
    for (const auto& c : s.contacts) {
      if (!(c.fn_N > 0) || c.fn_N < opt.force_threshold_N || c.i < 0 || static_cast<size_t>(c.i) >= n) continue;
      double xj, yj;
      if (!end_of(c.j, xj, yj)) continue;
      const double xi = s.x_m[c.i], yi = s.y_m[c.i];
      if (!f.in_view(xi, yi, margin) && !f.in_view(xj, yj, margin)) continue;
      I.seg(f.px(xi), f.py(yi), f.px(xj), f.py(yj), static_cast<float>(0.5 * c.fn_N / scale), kRound, kChain);
      ++L.chains_drawn;
    }
  }
  void legend(const Frame& f, std::vector<LegendRow>& rows) override {
    const FrameLayout& L = f.layout;
    if (!(L.force_scale_N_per_px > 0)) return;
    // reference force: a nice number whose chain is about a third of the swatch height
    const double fref = nice_floor(L.force_scale_N_per_px * std::max(2.0, 0.45 * f.font_px()));
    LegendRow r{LegendRow::chain, "contact force " + num(fref) + " N (width " + num(L.force_scale_N_per_px) + " N/px)"};
    r.col = kChain;
    r.size = static_cast<float>(fref / L.force_scale_N_per_px);
    rows.push_back(r);
    if (f.opt.force_threshold_N > 0) rows.push_back(LegendRow(LegendRow::text_only, "chains drawn for F ≥ " + num(f.opt.force_threshold_N) + " N"));
  }
};

}  // namespace

extern const LayerInfo kForcesLayer{
    .name = "forces",
    .summary = "force chains between grains in contact",
    .legend_rank = 20,
    .make = [] { return std::unique_ptr<Layer>(new Forces); },
};

}  // namespace ss
