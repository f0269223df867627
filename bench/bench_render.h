// `sandslider bench render`: the frame time of the renderer on a synthetic view ("Speed").
// A synthetic pile of `grains` grains with lattice-neighbour contacts (render/synthetic.h) filling
// a width x height view, layers grains + forces + slider + overlay, written as PNG each frame
// (atomically, with fsync, into a temporary directory that is removed afterwards). Prints ms per
// frame for render (CPU build + GL draw), readback and PNG separately (serial: one after the
// other), the render + readback CPU and page faults of some layers alone (grains, forces, both,
// overlay, all), the PNG encoding variants on the last frame, then the same frames pipelined (the
// PNG of frame k written by an AsyncPngWriter thread while frame k+1 renders), and a last line
//   ms_per_frame=M cpu_ms_per_frame=C serial_ms_per_frame=S load_average=A target_ms=100
// where M and C are the pipelined wall and process CPU ms per frame.
// Returns 0 when it ran (whatever the time), 1 on an error (message on `out`).
//
// Linking: this file calls sandslider_render, so sandslider_bench must link it
// (target_link_libraries(sandslider_bench PUBLIC sandslider_render) in CMakeLists.txt).
#pragma once

#include <ostream>

#include "render/context.h"

namespace ss {

int bench_render(int grains, int width, int height, int frames, std::ostream& out);
int bench_render(int grains, int width, int height, int frames, std::ostream& out, Backend backend);

}  // namespace ss
