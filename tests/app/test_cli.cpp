// The sandslider command end to end: help, bed (with its cache), run outputs, bad input.
#include <gtest/gtest.h>

#include "cli_run.h"
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "physics/io/recording.h"

namespace fs = std::filesystem;

namespace {

using cli_test::Result;
using cli_test::sh;

fs::path tmpdir(const std::string& name) { return cli_test::fresh_dir("cli", name); }

std::string scenes() { return std::string(SANDSLIDER_SOURCE_DIR) + "/assets/scenes/"; }

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

TEST(Cli, HelpForEveryCommand) {
  for (const char* c : {"", "bed", "run", "keys"}) {
    const Result r = sh(std::string(c) + " --help");
    EXPECT_EQ(r.code, 0) << c;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << r.out;
  }
}

TEST(Cli, KeysListsEveryKeyWithItsUnit) {
  const Result r = sh("keys");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("grains.diameter_mm"), std::string::npos);
  EXPECT_NE(r.out.find("contact.kn_N_per_m"), std::string::npos);
}

TEST(Cli, BedWritesBedJsonAndIsCachedTheSecondTime) {
  const fs::path d = tmpdir("bed");
  const std::string args = "bed " + scenes() + "bed_small.toml --out " + (d / "out").string() + " --cache " +
                           (d / "cache").string() + " --set bed.length_mm=20 -q";
  const Result r1 = sh(args);
  ASSERT_EQ(r1.code, 0) << r1.out;
  const auto j = read_json(d / "out" / "bed.json");
  for (const char* k : {"grains", "length_mm", "thickness_mm", "packing_fraction", "settle_time_s", "steps", "dt_s",
                        "wall_seconds", "grain_steps_per_second"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_NEAR(j["length_mm"].get<double>(), 20.0, 1e-9);
  EXPECT_GT(j["grains"].get<int>(), 100);
  EXPECT_FALSE(j["from_cache"].get<bool>());
  EXPECT_TRUE(fs::exists(d / "out" / "bed.state"));
  const Result r2 = sh(args);
  ASSERT_EQ(r2.code, 0) << r2.out;
  EXPECT_NE(r2.out.find("cached bed"), std::string::npos) << r2.out;
  EXPECT_TRUE(read_json(d / "out" / "bed.json")["from_cache"].get<bool>());
  // another seed is another bed
  const Result r3 = sh(args + " --set bed.seed=2");
  ASSERT_EQ(r3.code, 0) << r3.out;
  EXPECT_EQ(r3.out.find("cached bed"), std::string::npos) << r3.out;
}

TEST(Cli, BadInputGetsOneClearMessageAndExit2) {
  const fs::path d = tmpdir("bad");
  const fs::path f = d / "bad.toml";
  struct Case {
    std::string toml, set, expect;
  };
  const Case cases[] = {
      {"[grains]\ndiameter_mm = \n", "", "bad.toml:2"},
      {"[grains]\ndiamter_mm = 0.5\n", "", "did you mean diameter_mm"},
      {"[grains]\ndiameter_mm = \"big\"\n", "", "diameter_mm"},
      {"[grains]\ndiameter_mm = -0.5\n", "", "-0.5"},
      {"[slider]\nmass_g = 0\n", "", "mass_g"},
      {"[contact]\nkn_N_per_m = -3\n", "", "kn_N_per_m"},
      {"[run]\ndt_over_tc = 0.3\n", "", "dt_over_tc"},
      {"[slider]\nfront_angle_deg = 190\n", "", "front_angle_deg"},
      {"", "--set slider.push_dx_mm=nan", "push_dx_mm"},
  };
  for (const auto& c : cases) {
    std::ofstream(f) << c.toml;
    const Result r = sh("run " + f.string() + " " + c.set + " --out " + (d / "o").string() + " -q");
    EXPECT_EQ(r.code, 2) << c.toml << c.set << "\n" << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("bad.toml"), std::string::npos) << r.out;
    // one line
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  }
  const Result missing = sh("run " + (d / "nope.toml").string());
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.out.find("nope.toml"), std::string::npos) << missing.out;
  // an output folder that is a file
  std::ofstream(d / "afile") << "x";
  const Result out_file = sh("bed " + scenes() + "bed_small.toml --out " + (d / "afile").string() + " -q");
  EXPECT_NE(out_file.code, 0);
  EXPECT_NE(out_file.out.find("afile"), std::string::npos) << out_file.out;
}

TEST(Cli, RunWritesSignalsTopographyAndSummary) {
  const fs::path d = tmpdir("run");
  const std::string scene = (d / "tiny.toml").string();
  std::ofstream(scene) << "[bed]\nlength_mm = 50\nthickness_mm = 3\n[contact]\nkn_N_per_m = 100\n"
                          "[slider]\nlength_mm = 8\nmass_g = 0.0102\n[run]\ndistance_mm = 6\nrest_time_s = 0.02\n"
                          "[window]\nahead_mm = 5\nbehind_mm = 6\n";
  const Result r = sh("run " + scene + " --out " + (d / "out").string() + " --cache " + (d / "cache").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("lambda"), std::string::npos) << r.out;
  std::ifstream sig(d / "out" / "signals.csv");
  std::string header;
  std::getline(sig, header);
  for (const char* c : {"x_mm", "t_s", "y_minus_y0_mm", "theta_deg", "h_rear_minus_h0_mm", "heap_grains", "pull_force_N"})
    EXPECT_NE(header.find(c), std::string::npos) << c;
  int rows = 0;
  for (std::string line; std::getline(sig, line);) ++rows;
  EXPECT_GE(rows, 20);  // 6 mm at one row per 0.25 mm
  std::ifstream topo(d / "out" / "topography.csv");
  std::getline(topo, header);
  EXPECT_EQ(header.rfind("x_mm,h_minus_h0_mm", 0), 0u) << header;
  const auto j = read_json(d / "out" / "summary.json");
  for (const char* k : {"wavelength_mm", "amplitude_mm", "lambda_over_l", "a_over_l", "pressure_Pa", "mean_theta_deg",
                        "mean_h_minus_h0_mm", "steps", "wall_seconds", "grain_steps_per_second", "active_grains_mean",
                        "stable", "periodicity"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_NEAR(j["pressure_Pa"].get<double>(), 0.0102e-3 * 9.81 / (8e-3 * 0.5e-3), 1e-6);
  EXPECT_TRUE(cli_test::temps_left(d / "out", "summary.json").empty());
}

}  // namespace

namespace {
TEST(Cli, RunWritesFramesAndAVideoWhenTheSceneAsks) {
  const fs::path d = tmpdir("frames");
  const std::string scene = (d / "tiny.toml").string();
  std::ofstream(scene) << "[bed]\nlength_mm = 50\nthickness_mm = 3\n[contact]\nkn_N_per_m = 100\n"
                          "[slider]\nlength_mm = 8\nmass_g = 0.0102\n[run]\ndistance_mm = 3\nrest_time_s = 0.02\n"
                          "[window]\nahead_mm = 5\nbehind_mm = 6\n"
                          "[output]\nframes_every_mm = 1\nvideo = true\nwidth_px = 320\nheight_px = 180\n"
                          "view_width_mm = 20\nlayers = [\"grains\", \"slider\", \"forces\", \"heap\", \"overlay\"]\n"
                          "recording_every_mm = 0.5\n";
  const Result r = sh("run " + scene + " --out " + (d / "out").string() + " --cache " + (d / "cache").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  int frames = 0;
  for (const auto& e : fs::directory_iterator(d / "out" / "frames")) frames += e.path().extension() == ".png";
  EXPECT_EQ(frames, 4);  // x = 0, 1, 2, 3 mm
  ASSERT_TRUE(fs::exists(d / "out" / "video.mp4"));
  const std::string probe = "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                            "stream=codec_name,width,height,nb_read_frames -of csv=p=0 " +
                            (d / "out" / "video.mp4").string();
  FILE* p = popen(probe.c_str(), "r");
  char buf[256] = {0};
  const size_t n = fread(buf, 1, sizeof buf - 1, p);
  pclose(p);
  EXPECT_EQ(std::string(buf, n), "h264,320,180,4\n");
  // the recording: a frame every 0.5 mm, x = 0 .. 3 mm, finished, with the grains near the slider
  ss::RecordingReader rec((d / "out" / "recording.ssrec").string());
  EXPECT_EQ(rec.frames(), 7u);
  EXPECT_TRUE(rec.finished());
  const ss::FrameSnapshot f = rec.read(3);
  EXPECT_TRUE(f.has_tool);
  EXPECT_GT(f.grain_count(), 100u);
  EXPECT_FALSE(f.contacts.empty());
}
}  // namespace
