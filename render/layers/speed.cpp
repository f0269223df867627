// speed: the loose grains coloured by their lab-frame speed |v| (opt.colour_map, 0 ..
// opt.speed_max_m_s, or the drive speed, or the largest grain speed); legend: a colour bar.
#include <algorithm>

#include "render/colormap.h"
#include "render/layer.h"
#include "render/layers/legend_text.h"

namespace ss {
namespace {
using namespace legend_text;

struct Speed : Layer {
  double vmax = 0;
  void begin(Frame& f) override {
    const FrameSnapshot& s = f.s;
    const size_t n = s.grain_count();
    vmax = f.opt.speed_max_m_s > 0 ? f.opt.speed_max_m_s : s.drive_speed_m_s;
    if (!(vmax > 0)) {
      for (size_t g = 0; g < n; ++g) vmax = std::max(vmax, std::hypot(s.vx_m_s[g], s.vy_m_s[g]));
      if (!(vmax > 0)) vmax = 1e-3;
    }
  }
  void tint(Frame& f, size_t, double v, Rgba& fill, Rgba& rim) override {
    fill = to_rgba8(colormap(f.opt.colour_map, v / vmax));
    rim = {static_cast<uint8_t>(fill.r * 3 / 4), static_cast<uint8_t>(fill.g * 3 / 4), static_cast<uint8_t>(fill.b * 3 / 4), 255};
  }
  void legend(const Frame& f, std::vector<LegendRow>& rows) override {
    rows.push_back(LegendRow(LegendRow::text_only, "speed |v| (mm/s)"));
    LegendRow bar{LegendRow::colour_bar};
    bar.map = f.opt.colour_map;
    const double vmm = vmax * 1e3, step = nice_floor(vmm / 4.0);
    for (double t = 0; t <= vmm * (1 + 1e-9) && step > 0; t += step) bar.ticks.push_back({t / vmm, num(t)});
    bar.where = &f.layout.colour_bar;
    rows.push_back(bar);
    f.layout.colour_bar_max_mm_s = vmm;
  }
};

}  // namespace

extern const LayerInfo kSpeedLayer{
    .name = "speed",
    .summary = "colours the grains by speed",
    .needs = "grains",
    .tints = true,
    .tint_rank = 1,
    .legend_rank = 40,
    .make = [] { return std::unique_ptr<Layer>(new Speed); },
};

}  // namespace ss
