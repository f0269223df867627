// slider: the slider's disks.
#include "render/layer.h"

namespace ss {
namespace {

const Rgba kSlider{80, 88, 104, 255};
const Rgba kSliderRim{40, 44, 54, 255};

struct Slider : Layer {
  void draw(Frame& f) override {
    const FrameSnapshot& s = f.s;
    const double k = f.k;
    DrawList& I = f.out(Depth::tool);
    auto px = [&](double x) { return f.px(x); };
    auto py = [&](double y) { return f.py(y); };
    auto in_view = [&](double x, double y, double m) { return f.in_view(x, y, m); };
    if (s.has_tool) {
      for (const auto& d : s.tool_disks) {
        if (!in_view(d.x_m, d.y_m, d.r_m)) continue;
        const float rp = static_cast<float>(d.r_m * k);
        I.disk(px(d.x_m), py(d.y_m), rp, rp > 3.0f ? 1.0f : 0.0f, kSlider, kSliderRim);
      }
    }
  }
};

}  // namespace

extern const LayerInfo kSliderLayer{
    .name = "slider",
    .summary = "the slider",
    .make = [] { return std::unique_ptr<Layer>(new Slider); },
};

}  // namespace ss
