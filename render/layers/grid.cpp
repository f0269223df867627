// grid: thin grey lines every 1, 2 or 5 x 10^k mm (the largest such step with 8 or more lines
// across the view), at whole multiples of that step in the lab frame, under the grains: positions
// and heights can be read off a frame. Legend: the step.
#include "render/layer.h"
#include "render/layers/legend_text.h"

namespace ss {
namespace {
using namespace legend_text;

const Rgba kGridLine{0, 0, 0, 48};

struct Grid : Layer {
  double step_m = 0;
  void draw(Frame& f) override {
    const FrameLayout& L = f.layout;
    step_m = nice_floor(L.view_width_m / 8.0);
    if (!(step_m > 0)) return;
    DrawList& I = f.out(Depth::under);
    const double x0 = L.view_x0_m, x1 = x0 + L.view_width_m, y0 = L.view_y0_m, y1 = y0 + L.view_height_m;
    for (double x = std::ceil(x0 / step_m) * step_m; x <= x1; x += step_m) I.rect(f.px(x) - 0.5f, 0, f.px(x) + 0.5f, f.H, kGridLine);
    for (double y = std::ceil(y0 / step_m) * step_m; y <= y1; y += step_m) I.rect(0, f.py(y) - 0.5f, f.W, f.py(y) + 0.5f, kGridLine);
  }
  void legend(const Frame&, std::vector<LegendRow>& rows) override {
    if (step_m > 0) rows.push_back(LegendRow(LegendRow::text_only, "grid: " + num(step_m * 1e3) + " mm"));
  }
};

}  // namespace

extern const LayerInfo kGridLayer{
    .name = "grid",
    .summary = "a millimetre grid under the grains",
    .legend_rank = 60,
    .make = [] { return std::unique_ptr<Layer>(new Grid); },
};

}  // namespace ss
