// grains: every grain in view as a disk with a 1 px darker rim (when wider than 6 px); fixed
// floor grains darker. Layers with a tint (speed, heap) recolour the loose grains.
#include "render/layer.h"

namespace ss {
namespace {

const Rgba kGrain{208, 202, 190, 255};
const Rgba kGrainRim{150, 144, 132, 255};
const Rgba kFloor{105, 105, 110, 255};
const Rgba kFloorRim{70, 70, 75, 255};

struct Grains : Layer {
  void draw(Frame& f) override {
    const FrameSnapshot& s = f.s;
    const RenderOptions& opt = f.opt;
    const double k = f.k;
    DrawList& I = f.out(Depth::grains);
    const size_t n = s.grain_count();
    for (size_t g = 0; g < n; ++g) {
      const double r = s.r_m[g];
      if (!f.in_view(s.x_m[g], s.y_m[g], r)) continue;
      const bool fixed = g < s.fixed.size() && s.fixed[g];
      Rgba fill = fixed ? kFloor : kGrain, rim = fixed ? kFloorRim : kGrainRim;
      if (!fixed) f.tint(g, std::hypot(s.vx_m_s[g], s.vy_m_s[g]), fill, rim);
      const float rp = static_cast<float>(r * k);
      const float outline = opt.grain_outlines && rp > 3.0f ? 1.0f : 0.0f;
      I.disk(f.px(s.x_m[g]), f.py(s.y_m[g]), rp, outline, fill, rim);
    }
  }
};

}  // namespace

extern const LayerInfo kGrainsLayer{
    .name = "grains",
    .summary = "the grains (fixed floor grains darker)",
    .make = [] { return std::unique_ptr<Layer>(new Grains); },
};

}  // namespace ss
