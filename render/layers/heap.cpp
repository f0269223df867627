// heap: loose grains faster than heap_speed_fraction of the drive speed drawn red (after speed,
// so a heap grain is red with speed on); legend: the threshold and the count.
#include "render/layer.h"
#include "render/layers/legend_text.h"

namespace ss {
namespace {
using namespace legend_text;

const Rgba kHeap{220, 30, 30, 255};
const Rgba kHeapRim{160, 20, 20, 255};

struct Heap : Layer {
  double thr = 0;
  void begin(Frame& f) override { thr = f.s.heap_speed_fraction * f.s.drive_speed_m_s; }
  void tint(Frame& f, size_t, double v, Rgba& fill, Rgba& rim) override {
    if (v > thr && thr > 0) {
      fill = kHeap;
      rim = kHeapRim;
      ++f.layout.heap_grains;
    }
  }
  void draw(Frame& f) override {
    if (f.on("grains")) return;  // counted by tint() (grains in view)
    const FrameSnapshot& s = f.s;
    for (size_t g = 0; g < s.grain_count(); ++g)
      if (!(g < s.fixed.size() && s.fixed[g]) && std::hypot(s.vx_m_s[g], s.vy_m_s[g]) > thr && thr > 0) ++f.layout.heap_grains;
  }
  void legend(const Frame& f, std::vector<LegendRow>& rows) override {
    LegendRow r{LegendRow::disk,
                "heap: |v| > " + num(100 * f.s.heap_speed_fraction) + " % of v = " + num(thr * 1e3) + " mm/s (" +
                    std::to_string(f.layout.heap_grains) + ")"};
    r.col = kHeap;
    r.rim = kHeapRim;
    rows.push_back(r);
  }
};

}  // namespace

extern const LayerInfo kHeapLayer{
    .name = "heap",
    .summary = "colours the heap grains red",
    .needs = "grains",
    .tints = true,
    .tint_rank = 2,
    .legend_rank = 10,
    .make = [] { return std::unique_ptr<Layer>(new Heap); },
};

}  // namespace ss
