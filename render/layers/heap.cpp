// heap: the heap grains (FrameSnapshot::is_heap_grain, the run's S_h) drawn red (after speed, so
// a heap grain is red with speed on); legend: the threshold and the count S_h.
#include "render/layer.h"
#include "render/layers/legend_text.h"

namespace ss {
namespace {
using namespace legend_text;

const Rgba kHeap{220, 30, 30, 255};
const Rgba kHeapRim{160, 20, 20, 255};

struct Heap : Layer {
  // the count is the run's S_h over the whole snapshot (the grains in view may be fewer)
  void begin(Frame& f) override { f.layout.heap_grains = static_cast<size_t>(f.s.heap_grains()); }
  void tint(Frame& f, size_t g, double, Rgba& fill, Rgba& rim) override {
    if (f.s.is_heap_grain(g)) {
      fill = kHeap;
      rim = kHeapRim;
    }
  }
  void legend(const Frame& f, std::vector<LegendRow>& rows) override {
    const double thr = f.s.heap_speed_fraction * f.s.drive_speed_m_s;
    LegendRow r{LegendRow::disk,
                "heap: |v| > " + num(100 * f.s.heap_speed_fraction) + " % of v = " + num(thr * 1e3) + " mm/s (S_h = " +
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
