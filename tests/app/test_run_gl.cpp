// `sandslider run --gl osmesa|egl`: the backend reaches the frames, both give the same frame, and
// an unknown value is refused before anything runs.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli_run.h"
#include "render/context.h"
#include "render/image.h"

namespace fs = std::filesystem;

namespace {

using cli_test::Result;
using cli_test::sh;

struct GlRun : ::testing::Test {
  fs::path d;
  std::string scene;
  void SetUp() override {
    // A folder per test: ctest runs the two tests at once, and a shared one was removed under the
    // other test's run.
    d = cli_test::fresh_dir("gl", ::testing::UnitTest::GetInstance()->current_test_info()->name());
    scene = (d / "tiny.toml").string();
    std::ofstream(scene) << "[bed]\nlength_mm = 50\nthickness_mm = 3\n[contact]\nkn_N_per_m = 100\n"
                            "[slider]\nlength_mm = 8\nmass_g = 0.0102\n[run]\ndistance_mm = 1\nrest_time_s = 0.02\n"
                            "[window]\nahead_mm = 5\nbehind_mm = 6\n"
                            "[output]\nframes_every_mm = 1\nwidth_px = 320\nheight_px = 180\nview_width_mm = 20\n"
                            "layers = [\"grains\", \"slider\", \"forces\", \"heap\", \"overlay\"]\n";
  }
  Result run(const std::string& gl, const std::string& out) {
    return sh("run " + scene + " --out " + (d / out).string() + " --cache " + (d / "cache").string() + " -q --gl " + gl);
  }
};

TEST_F(GlRun, EglGivesTheSameFrameAsOsmesa) {
  const std::string why = ss::backend_unavailable_reason(ss::Backend::egl);
  if (!why.empty()) GTEST_SKIP() << "egl is not available here: " << why;
  const Result a = run("osmesa", "osmesa");
  ASSERT_EQ(a.code, 0) << a.out;
  const Result b = run("egl", "egl");
  ASSERT_EQ(b.code, 0) << b.out;
  for (const char* name : {"frame_00000.png", "frame_00001.png"}) {
    const ss::Image ia = ss::read_png((d / "osmesa" / "frames" / name).string());
    const ss::Image ib = ss::read_png((d / "egl" / "frames" / name).string());
    EXPECT_EQ(ia.text_value("backend"), "osmesa");
    EXPECT_EQ(ib.text_value("backend"), "egl");  // the option reached the renderer
    ASSERT_EQ(ia.width, ib.width);
    ASSERT_EQ(ia.height, ib.height);
    int worst = 0;
    for (size_t i = 0; i < ia.rgba.size(); ++i) worst = std::max(worst, std::abs(ia.rgba[i] - ib.rgba[i]));
    EXPECT_LE(worst, 1) << name;
    // and the frame is not blank: the grains are drawn
    size_t inked = 0;
    for (int y = 0; y < ia.height; ++y)
      for (int x = 0; x < ia.width; ++x) inked += !(ia.at(x, y) == ss::Rgba{255, 255, 255, 255});
    EXPECT_GT(inked, static_cast<size_t>(ia.width * ia.height / 10)) << name;
  }
}

TEST_F(GlRun, UnknownBackendIsRefusedWithExitCode2) {
  const Result r = run("vulkan", "bad");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("vulkan"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d / "bad" / "signals.csv"));
}

}  // namespace
