// The teaching layout of `sandslider render --layout teaching`: the rendered scene above and,
// below it, the paper's Fig. 2 signals against the slider's travel x — y − y0, θ, h − h0 (the
// rear corner, paper Eq. 1) and the heap S_h — drawn by PLplot up to the frame's x, so that the
// traces grow with the animation. docs/teaching.md.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "physics/snapshot/snapshot.h"
#include "render/image.h"

namespace ss::app {

struct TraceRow {
  double x_mm = 0, y_mm = 0, theta_deg = 0, h_mm = 0, heap = 0;  // x, y - y0, theta, h - h0, S_h
};

struct Traces {
  std::vector<TraceRow> rows;  // in the order of x
  std::string source;          // where they come from, for messages and PNG text
  double y0_m = std::numeric_limits<double>::quiet_NaN();  // the resting altitude, when known
};

// The run's signals.csv (columns x_mm, y_minus_y0_mm, theta_deg, h_rear_minus_h0_mm,
// heap_grains). Throws std::runtime_error naming the file and the missing column.
Traces traces_from_signals_csv(const std::string& path);

// One row from a recorded frame, the way the run samples its signals: y − y0 of the plate
// middle, θ, h − h0 = (y − y0) − (l/2) sin θ and S_h = the active grains faster than
// heap_speed_fraction × v. (The run counts heap grains in its whole active window; a recorded
// frame holds the grains within 0.6 view widths of the slider, where the heap is.)
TraceRow trace_row_from_frame(const FrameSnapshot& f, double x_m, double y0_m, double slider_length_m);

// The four panels, stacked, x from x_min_mm to x_max_mm, each trace drawn up to x_now_mm with a
// dot at the present value and the value written at the panel's top right. The present value is
// the rendered frame's own (`now`, from trace_row_from_frame: the same S_h as the heap legend
// above it) when given, else the last row drawn; y and h need a known y0 (NaN in now: the row's).
// The y ranges come from all the rows (so the axes stay still while the traces grow). Throws
// std::invalid_argument for a size below 200 x 120.
Image teaching_plot(const Traces& t, double x_now_mm, double x_min_mm, double x_max_mm, int width, int height,
                    const TraceRow* now = nullptr);

// How a teaching frame of the given height is split: the scene's height (even, about 55 %);
// the plot gets the rest.
int teaching_scene_height(int frame_height);

// The scene image above the plot image (same width): one image of their summed height.
Image stack_images(const Image& top, const Image& bottom);

}  // namespace ss::app
