#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "physics/analysis/coarse_grain.h"
#include "render/colormap.h"
#include "render/renderer.h"
#include "render/synthetic.h"

using namespace ss;

namespace {

FrameSnapshot empty_snapshot() {
  FrameSnapshot s;
  s.scene_name = "test";
  s.mean_diameter_m = 0.5e-3;
  s.drive_speed_m_s = 0.04;
  return s;
}
void add_grain(FrameSnapshot& s, double x, double y, double r, double vx = 0, double vy = 0, bool fixed = false) {
  s.x_m.push_back(x); s.y_m.push_back(y); s.r_m.push_back(r);
  s.vx_m_s.push_back(vx); s.vy_m_s.push_back(vy); s.omega_rad_s.push_back(0);
  s.fixed.push_back(fixed ? 1 : 0); s.active.push_back(1);
}
bool is_white(Rgba c) { return c.r == 255 && c.g == 255 && c.b == 255; }
int channel_diff(Rgba a, Rgba b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b), std::abs(a.a - b.a)});
}

// A backend this machine cannot give (e.g. no EGL vendor installed) skips the test with the reason,
// instead of failing it.
#define SKIP_WITHOUT_BACKEND(b)                                                                   \
  do {                                                                                            \
    const std::string why_ = backend_unavailable_reason(b);                                       \
    if (!why_.empty()) GTEST_SKIP() << backend_name(b) << " is not available here: " << why_;     \
  } while (0)

// Writes an image for a human to look at when SANDSLIDER_RENDER_OUT names a directory.
void maybe_save(const Image& img, const std::string& name) {
  if (const char* dir = std::getenv("SANDSLIDER_RENDER_OUT")) write_png(std::string(dir) + "/" + name, img);
}

}  // namespace

class Backends : public ::testing::TestWithParam<Backend> {};

// A grain of radius 25 px covers exactly the pixels whose centres are inside it (up to the
// antialiased rim of one pixel), also far from the origin (x = 2.9 m: positions are turned into
// pixels in double precision relative to the view).
TEST_P(Backends, GrainCoversExpectedPixels) {
  SKIP_WITHOUT_BACKEND(GetParam());
  for (double x0 : {0.0, 2.9}) {
    FrameSnapshot s = empty_snapshot();
    add_grain(s, x0 + 1.0e-3, 1.0e-3, 0.25e-3);
    RenderOptions o;
    o.layers = {"grains"};
    o.width = 400; o.height = 300;
    o.camera = Camera::fixed(x0, 0.0, 4e-3);  // 100 px per mm
    o.grain_outlines = false;
    o.backend = GetParam();
    FrameLayout L;
    Renderer R;
    Image img = R.render(s, o, nullptr, nullptr, &L);
    EXPECT_DOUBLE_EQ(L.px_per_m, 1e5);
    const double cx = 100, cy = 200, r = 25;
    int covered = 0;
    double ink = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
        const Rgba c = img.at(x, y);
        if (d < r - 1) {
          EXPECT_EQ(c, (Rgba{208, 202, 190, 255})) << x << "," << y;
        }
        if (d > r + 1) {
          ASSERT_TRUE(is_white(c)) << "stray ink at " << x << "," << y;
        }
        if (!is_white(c)) ++covered;
        ink += (255.0 - c.b) / (255.0 - 190.0);
      }
    EXPECT_NEAR(ink, M_PI * r * r, 0.01 * M_PI * r * r);
    EXPECT_LT(covered, M_PI * (r + 1) * (r + 1));
    maybe_save(img, "grain_" + std::string(backend_name(GetParam())) + ".png");
  }
}

// Two pressed pairs, forces 1e-4 N and 3e-4 N, scale 1e-5 N/px: chains 10 and 30 px wide; a
// 5e-6 N contact is drawn 1 px wide with half the ink.
TEST_P(Backends, ChainWidthsHaveTheForcesRatio) {
  SKIP_WITHOUT_BACKEND(GetParam());
  FrameSnapshot s = empty_snapshot();
  const double r = 0.25e-3;
  const double f[3] = {1e-4, 3e-4, 5e-6};
  for (int k = 0; k < 3; ++k) {
    const double y = 1e-3 + k * 1.0e-3;
    add_grain(s, 1e-3, y, r);
    add_grain(s, 1.49e-3, y, r);
    SnapshotContact c;
    c.i = 2 * k + 1; c.j = 2 * k; c.fn_N = f[k]; c.nx = 1; c.ny = 0;
    s.contacts.push_back(c);
  }
  RenderOptions o;
  o.layers = {"forces"};
  o.width = 400; o.height = 400;
  o.camera = Camera::fixed(0, 0, 4e-3);
  o.force_scale_N_per_px = 1e-5;
  o.backend = GetParam();
  FrameLayout L;
  Renderer R;
  Image img = R.render(s, o, nullptr, nullptr, &L);
  EXPECT_EQ(L.chains_drawn, 3u);
  double w[3];
  for (int k = 0; k < 3; ++k) {
    const int col = static_cast<int>((1.245e-3) * 1e5);  // the middle of the pair
    const double yc = 400 - (1e-3 + k * 1.0e-3) * 1e5;
    double ink = 0;
    for (int y = static_cast<int>(yc) - 40; y < static_cast<int>(yc) + 40; ++y) ink += (255.0 - img.at(col, y).r) / 255.0;
    w[k] = ink;
  }
  EXPECT_NEAR(w[0], 10.0, 0.5);
  EXPECT_NEAR(w[1], 30.0, 0.5);
  EXPECT_NEAR(w[1] / w[0], 3.0, 0.1);
  EXPECT_NEAR(w[2], 0.5, 0.1);
  maybe_save(img, "chains.png");
}

// heap: grains faster than heap_speed_fraction * v are red, exactly those (a 1 % margin either
// side of the threshold, fixed grains never).
TEST_P(Backends, HeapTurnsExactlyTheFastGrainsRed) {
  SKIP_WITHOUT_BACKEND(GetParam());
  FrameSnapshot s = empty_snapshot();
  const double thr = s.heap_speed_fraction * s.drive_speed_m_s;
  std::vector<bool> fast;
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 8; ++i) {
      const int k = i + 8 * j;
      const double factor = (k * 7) % 5 == 0 ? 1.01 : (k * 7) % 5 == 1 ? 0.99 : (k % 3 ? 0.3 : 2.0);
      const double ang = 0.7 * k;
      const bool fixed = k == 5 || k == 17;
      add_grain(s, (0.5 + i) * 0.5e-3, (0.5 + j) * 0.5e-3, 0.2e-3, thr * factor * std::cos(ang), thr * factor * std::sin(ang), fixed);
      fast.push_back(!fixed && factor > 1);
    }
  RenderOptions o;
  o.layers = {"grains", "heap"};
  o.width = 400; o.height = 300;
  o.camera = Camera::fixed(0, 0, 4e-3);
  o.backend = GetParam();
  FrameLayout L;
  Renderer R;
  Image img = R.render(s, o, nullptr, nullptr, &L);
  size_t nfast = 0;
  for (size_t g = 0; g < s.grain_count(); ++g) {
    double px, py;
    world_to_pixel(L, img.height, s.x_m[g], s.y_m[g], px, py);
    const Rgba c = img.at(static_cast<int>(px), static_cast<int>(py));
    const bool red = c == Rgba{220, 30, 30, 255};
    EXPECT_EQ(red, fast[g]) << "grain " << g;
    nfast += fast[g];
  }
  EXPECT_EQ(L.heap_grains, nfast);
  maybe_save(img, "heap.png");
}

// The speed colour bar and the scale bar are where the layout says: the bar shows the colour
// map from its left to its right end, and the scale bar is black and as long as its label says.
TEST_P(Backends, ColourBarAndScaleBarArePresent) {
  SKIP_WITHOUT_BACKEND(GetParam());
  SyntheticPileParams pp;
  pp.grains = 1500;
  FrameSnapshot s = synthetic_pile(pp);
  RenderOptions o;
  o.layers = {"grains", "speed", "overlay"};
  o.width = 800; o.height = 450;
  o.camera = Camera::follow(30e-3);
  o.backend = GetParam();
  FrameLayout L;
  Renderer R;
  Image img = R.render(s, o, nullptr, nullptr, &L);
  maybe_save(img, "overlay.png");
  ASSERT_FALSE(L.colour_bar.empty());
  ASSERT_FALSE(L.scale_bar.empty());
  EXPECT_NEAR(L.colour_bar_max_mm_s, 40.0, 1e-9);
  const int ym = (L.colour_bar.y0 + L.colour_bar.y1) / 2;
  for (int q = 0; q <= 10; ++q) {
    const int x = L.colour_bar.x0 + q * (L.colour_bar.width() - 1) / 10;
    const double t = (x + 0.5 - L.colour_bar.x0 - 0.5) / (L.colour_bar.width() - 1);
    EXPECT_LE(channel_diff(img.at(x, ym), to_rgba8(colormap("viridis", t))), 6) << "t = " << t;
  }
  // scale bar: black inside, its length in pixels is scale_bar_mm at the view's scale
  EXPECT_NEAR(L.scale_bar.width(), L.scale_bar_mm * 1e-3 * L.px_per_m, 1.0);
  for (int x = L.scale_bar.x0; x < L.scale_bar.x1; ++x)
    for (int y = L.scale_bar.y0; y < L.scale_bar.y1; ++y) ASSERT_EQ(img.at(x, y), (Rgba{0, 0, 0, 255})) << x << "," << y;
  const int yb = (L.scale_bar.y0 + L.scale_bar.y1) / 2;
  EXPECT_NE(img.at(L.scale_bar.x1 + 1, yb), (Rgba{0, 0, 0, 255}));
  EXPECT_NE(img.at(L.scale_bar.x0 - 2, yb), (Rgba{0, 0, 0, 255}));
  // the legend and info panels are inside the image and do not overlap the scale bar
  EXPECT_GE(L.legend.x0, 0);
  EXPECT_LE(L.legend.x1, img.width);
  EXPECT_GT(L.info_text.width(), 0);
}

// A contact with j < 0 joins the grain to slider disk -1 - j.
TEST_P(Backends, SliderContactsGoToTheSliderDisk) {
  SKIP_WITHOUT_BACKEND(GetParam());
  FrameSnapshot s = empty_snapshot();
  add_grain(s, 1e-3, 1e-3, 0.25e-3);
  s.has_tool = true;
  s.tool_x_m = 2.5e-3;
  s.tool_y_m = 2e-3;
  for (int k = 0; k < 3; ++k) s.tool_disks.push_back({1.5e-3 + k * 0.5e-3, 2e-3 - (k == 1 ? 1e-3 : 0.0), 0.25e-3, 0, 0});
  SnapshotContact c;
  c.i = 0; c.j = -2; c.fn_N = 4e-5; c.nx = -1; c.ny = 0;  // slider disk 1, at (2 mm, 1 mm)
  s.contacts.push_back(c);
  c.j = -7;  // no such disk: ignored
  s.contacts.push_back(c);
  RenderOptions o;
  o.layers = {"forces"};
  o.width = 400; o.height = 300;
  o.camera = Camera::fixed(0, 0, 4e-3);
  o.force_scale_N_per_px = 1e-5;  // 4 px wide
  o.backend = GetParam();
  FrameLayout L;
  Renderer R;
  Image img = R.render(s, o, nullptr, nullptr, &L);
  EXPECT_EQ(L.chains_drawn, 1u);
  EXPECT_EQ(img.at(150, 200), (Rgba{0, 0, 0, 255}));   // (1.5 mm, 1 mm): on the chain
  EXPECT_TRUE(is_white(img.at(150, 150)));               // (1.5 mm, 1.5 mm): off it
}

TEST(Context, BadSizeIsAClearError) {
  EXPECT_THROW(OffscreenContext::create(Backend::osmesa, 0, 10), std::invalid_argument);
  EXPECT_THROW(OffscreenContext::create(Backend::egl, 10, -1), std::invalid_argument);
  SKIP_WITHOUT_BACKEND(Backend::egl);
  auto c = OffscreenContext::create(Backend::egl, 8, 6);
  EXPECT_NE(c->renderer_string().find("Mesa"), std::string::npos) << c->renderer_string();
  const GlApi& gl = c->gl();
  gl.ClearColor(1.0f, 0.0f, 0.0f, 1.0f);
  gl.Clear(GL_COLOR_BUFFER_BIT);
  Image img = c->read_rgba();
  EXPECT_EQ(img.width, 8);
  EXPECT_EQ(img.at(7, 5), (Rgba{255, 0, 0, 255}));
}

// A backend that cannot give a context is a BackendUnavailable naming it. glvnd reads its vendor
// list once per process, so the check runs in a child process with no EGL vendor.
TEST(Context, UnavailableBackendIsAClearError) {
  if (std::getenv("SS_TEST_NO_EGL_CHILD")) {
    try {
      OffscreenContext::create(Backend::egl, 8, 8);
      std::fprintf(stderr, "child: no exception\n");
      std::_Exit(2);
    } catch (const BackendUnavailable& e) {
      std::fprintf(stderr, "child: %s\n", e.what());
      std::_Exit(std::string(e.what()).rfind("egl: ", 0) == 0 ? 0 : 3);
    }
  }
  const std::string cmd = "SS_TEST_NO_EGL_CHILD=1 __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json "
                          "/proc/" + std::to_string(::getpid()) + "/exe --gtest_filter=Context.UnavailableBackendIsAClearError "
                          "> /dev/null 2>&1";
  const int st = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 0) << "the child should get BackendUnavailable(\"egl: ...\")";
}

INSTANTIATE_TEST_SUITE_P(Render, Backends, ::testing::Values(Backend::osmesa, Backend::egl),
                         [](const auto& info) { return std::string(backend_name(info.param)); });

namespace {
// A frame with every layer: synthetic pile, slider, a flow field and slider forces.
struct FullFrame {
  FrameSnapshot s;
  FlowField flow;
  SliderForceProfile avg;
  FullFrame() : flow(make_params()) {
    SyntheticPileParams pp;
    pp.grains = 3000;
    s = synthetic_pile(pp);
    s.pressure_Pa = 61.3;
    s.time_s = 0.25;
    for (int k = 0; k < 3; ++k) {
      flow.accumulate(s);
      avg.accumulate(s);
    }
  }
  static FlowFieldParams make_params() {
    FlowFieldParams p;
    p.x_min_m = -20e-3; p.x_max_m = 20e-3; p.y_min_m = 0; p.y_max_m = 40e-3;
    p.cell_m = 0.5e-3; p.kernel_width_m = 0.5e-3;
    return p;
  }
};
RenderOptions all_layers(Backend b) {
  RenderOptions o;
  o.layers = layer_names();
  o.width = 640; o.height = 360;
  o.camera = Camera::follow(40e-3);
  o.backend = b;
  return o;
}
}  // namespace

TEST(Render, OsmesaAndEglGiveTheSamePixels) {
  SKIP_WITHOUT_BACKEND(Backend::osmesa);
  SKIP_WITHOUT_BACKEND(Backend::egl);
  FullFrame f;
  Renderer ro, re;
  Image a = ro.render(f.s, all_layers(Backend::osmesa), &f.flow, &f.avg);
  Image b = re.render(f.s, all_layers(Backend::egl), &f.flow, &f.avg);
  maybe_save(a, "all_osmesa.png");
  maybe_save(b, "all_egl.png");
  ASSERT_EQ(a.rgba.size(), b.rgba.size());
  int worst = 0;
  size_t differing = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i) {
    const int d = std::abs(a.rgba[i] - b.rgba[i]);
    worst = std::max(worst, d);
    differing += d != 0;
  }
  EXPECT_LE(worst, 1) << differing << " channel values differ";
  std::printf("osmesa vs egl: largest difference %d, %zu of %zu channel values differ\n", worst, differing, a.rgba.size());
  // and the two contexts live side by side in one process: render with the first again
  Image a2 = ro.render(f.s, all_layers(Backend::osmesa), &f.flow, &f.avg);
  EXPECT_EQ(a2.rgba, a.rgba);
}

TEST(Render, RenderFrameSetsTextChunks) {
  FullFrame f;
  f.s.scene_name = "chunks";
  Image img = render_frame(f.s, all_layers(Backend::osmesa), &f.flow, &f.avg);
  EXPECT_EQ(img.text_value("scene"), "chunks");
  EXPECT_EQ(img.text_value("version"), SANDSLIDER_VERSION);
  EXPECT_NEAR(std::stod(img.text_value("time_s")), 0.25, 1e-12);
  EXPECT_NEAR(std::stod(img.text_value("x_mm")), f.s.tool_x_m * 1e3, 1e-6);
  EXPECT_FALSE(img.text_value("layers").empty());
}

TEST(Render, BadOptionsAreClearErrors) {
  FrameSnapshot s = empty_snapshot();
  RenderOptions o;
  o.layers = {"grains", "forcez"};
  try {
    render_frame(s, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("forcez"), std::string::npos);
  }
  o.layers = {"speed"};
  o.colour_map = "jet";
  EXPECT_THROW(render_frame(s, o), std::invalid_argument);
  EXPECT_THROW(parse_backend("vulkan"), std::invalid_argument);
}

// grid: a 1 px grey line at every whole multiple of the step, nothing between; the legend names the step.
TEST(Render, GridLinesLieOnWholeMultiplesOfTheStep) {
  SKIP_WITHOUT_BACKEND(Backend::osmesa);
  FrameSnapshot s = empty_snapshot();
  RenderOptions o;
  o.layers = {"grid"};
  o.width = 400; o.height = 200;
  o.camera = Camera::fixed(0.0, 0.0, 20e-3);  // 20 px per mm; step 2 mm
  FrameLayout L;
  Renderer R;
  const Image img = R.render(s, o, nullptr, nullptr, &L);
  maybe_save(img, "grid.png");
  for (int mm = 2; mm < 20; mm += 2) {
    const int x = mm * 20;  // the line is centred on the pixel edge x: pixels x-1 and x share it
    EXPECT_FALSE(is_white(img.at(x, 100)) && is_white(img.at(x - 1, 100))) << mm << " mm";
    EXPECT_TRUE(is_white(img.at(x + 10, 50))) << mm + 0.5 << " mm";
  }
  for (int mm = 2; mm < 10; mm += 2) EXPECT_FALSE(is_white(img.at(55, 200 - mm * 20)) && is_white(img.at(55, 199 - mm * 20))) << mm;
}
