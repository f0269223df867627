// The pictures of docs/rendering.md, made from a small DEM run (tests/render/toy_dem.h). Runs only
// when SANDSLIDER_DOC_IMG_DIR names the output directory (about 2 CPU minutes of DEM):
//   SANDSLIDER_DOC_IMG_DIR=docs/img build-render/tests/test_render --gtest_filter='DocImages.*'
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <string>

#include "physics/analysis/coarse_grain.h"
#include "render/renderer.h"
#include "toy_dem.h"

using namespace ss;

TEST(DocImages, Render) {
  const char* dir = std::getenv("SANDSLIDER_DOC_IMG_DIR");
  if (!dir) GTEST_SKIP() << "set SANDSLIDER_DOC_IMG_DIR to write the documentation pictures";
  const std::string out = dir;
  const auto t0 = std::chrono::steady_clock::now();

  toy::Params p;
  toy::World w(p);
  w.settle(0.6);
  std::printf("settled at t = %.3f s\n", w.time());
  const double surface = w.surface_y();
  // slider: plate of 20 mm, spatula at 45 deg, disks of 1.2 d, pushed 0.3 d into the surface
  const double l = 20e-3, rs = 0.6 * p.d, v = 0.04;
  w.set_slider(toy::slider_outline(l, 45.0, rs), rs, 16e-3, surface + rs - 0.3 * p.d, v);
  FlowFieldParams fp;
  fp.x_min_m = -18e-3; fp.x_max_m = 22e-3; fp.y_min_m = 0; fp.y_max_m = 14e-3;
  fp.cell_m = 0.25e-3; fp.kernel_width_m = 0.35e-3;
  FlowField flow(fp);
  SliderForceProfile avg;
  const double drag = 0.32, dt_frame = 2e-3;
  for (double t = 0; t < drag; t += dt_frame) {
    w.run(dt_frame);
    if (t > 0.4 * drag) {
      const FrameSnapshot s = w.snapshot(v);
      flow.accumulate(s);
      avg.accumulate(s);
    }
  }
  FrameSnapshot s = w.snapshot(v);
  s.scene_name = "toy DEM: slider of 20 mm in fixed mode, v = 40 mm/s";
  s.pressure_Pa = 0;
  std::printf("DEM: %zu grains, %zu contacts, %.0f s wall\n", s.grain_count(), s.contacts.size(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());

  RenderOptions o;
  o.width = 1280; o.height = 720;
  o.camera = Camera::follow(36e-3, 3e-3);
  o.camera.follow_y0_m = -1.5e-3;
  Renderer r;
  FrameLayout L;
  auto save = [&](const std::string& name, const RenderOptions& opt) {
    Image img = r.render(s, opt, &flow, &avg, &L);
    write_png(out + "/" + name, img);
    std::printf("%s: heap %zu, chains %zu, streamlines %zu\n", name.c_str(), L.heap_grains, L.chains_drawn, L.streamlines_drawn);
  };
  o.layers = {"grains", "slider", "heap", "overlay"};
  save("render_heap.png", o);
  o.layers = {"grains", "slider", "forces", "slider_forces", "overlay"};
  save("render_forces.png", o);
  o.layers = {"grains", "slider", "speed", "overlay"};
  save("render_speed.png", o);
  o.layers = {"slider", "streamlines", "overlay"};
  o.flow_background = true;
  o.streamlines.d_sep_m = 0.8e-3;
  save("render_streamlines_fig8.png", o);
  o.flow_background = false;
  o.layers = {"grains", "slider", "streamlines", "overlay"};
  o.grain_outlines = false;
  save("render_streamlines.png", o);
}
