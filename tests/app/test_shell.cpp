// `sandslider shell --script`: the commands on a tiny scene and on a tiny recording made here.
// pick finds the grain and its contacts with the snapshot's forces; a bad command is one error
// line and the session goes on (or stops with --strict); save png decodes; step N advances the
// step counter by N; a checkpoint saved and loaded gives back the state bitwise.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/shell.h"
#include "cli_run.h"
#include "physics/experiment/experiment.h"
#include "physics/io/recording.h"
#include "physics/scene/scene.h"
#include "physics/snapshot/snapshot_build.h"
#include "render/image.h"

namespace fs = std::filesystem;

namespace {

using cli_test::Result;
using cli_test::sh;

fs::path tmpdir(const std::string& name) { return cli_test::fresh_dir("shell", name); }

// A bed of ~400 grains and a 4 mm slider on a 3 mm track: settles in a second or two, cached
// for all the tests of this file.
const char* kTinyScene =
    "[scene]\nname = \"tiny_shell\"\n[bed]\nlength_mm = 25\nthickness_mm = 2\n[contact]\nkn_N_per_m = 100\n"
    "[slider]\nlength_mm = 4\nmass_g = 0.005\n[run]\ndistance_mm = 3\nrest_time_s = 0.002\n"
    "[window]\nahead_mm = 3\nbehind_mm = 4\n[output]\nwidth_px = 320\nheight_px = 180\nview_width_mm = 12\n";

std::string tiny_scene(const fs::path& d) {
  const std::string p = (d / "tiny.toml").string();
  std::ofstream(p) << kTinyScene;
  return p;
}
std::string cache() { return (fs::temp_directory_path() / "sandslider-shell-cache").string(); }

Result shell(const fs::path& d, const std::string& script, const std::string& extra = "") {
  const std::string f = (d / "script.shell").string();
  std::ofstream(f) << script;
  return sh("shell --script " + f + " --out " + (d / "out").string() + " --cache " + cache() + " -q " + extra);
}

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

// The output lines of the command echoed as "ss> CMD" (the n-th such echo).
std::vector<std::string> output_of(const std::string& out, const std::string& cmd, int nth = 0) {
  const auto v = lines(out);
  std::vector<std::string> r;
  int seen = -1;
  bool in = false;
  for (const auto& l : v) {
    if (l.rfind("ss> ", 0) == 0) {
      if (in) break;
      if (l == "ss> " + cmd && ++seen == nth) in = true;
      continue;
    }
    if (in) r.push_back(l);
  }
  return r;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& l : v) s += l + "\n";
  return s;
}

// "step A -> B (+N)" -> (A, B)
std::pair<unsigned long long, unsigned long long> step_range(const std::vector<std::string>& out) {
  for (const auto& l : out) {
    unsigned long long a = 0, b = 0, n = 0;
    if (std::sscanf(l.c_str(), "step %llu -> %llu (+%llu)", &a, &b, &n) == 3) return {a, b};
  }
  ADD_FAILURE() << "no step line in:\n" << joined(out);
  return {0, 0};
}

std::string hash_of(const std::vector<std::string>& info) {
  for (const auto& l : info)
    if (l.rfind("hash:", 0) == 0) {
      std::istringstream in(l.substr(5));
      std::string h;
      in >> h;
      return h;
    }
  ADD_FAILURE() << "no hash line in:\n" << joined(info);
  return "";
}

std::string e6(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%13.6e", v);
  return b;
}

TEST(Shell, StepAdvancesTheCounterByNAndABadCommandIsOneErrorLine) {
  const fs::path d = tmpdir("step");
  const std::string scene = tiny_scene(d);
  const std::string script = "load " + scene + "\nstep 50\nstpe 10\nstep 25\n# a comment\nstep 1 2\ninfo\n";
  const Result r = shell(d, script);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto a = step_range(output_of(r.out, "step 50"));
  EXPECT_EQ(a.second - a.first, 50u) << r.out;
  const auto bad = output_of(r.out, "stpe 10");
  ASSERT_EQ(bad.size(), 1u) << r.out;
  EXPECT_EQ(bad[0].rfind("error: ", 0), 0u) << bad[0];
  EXPECT_NE(bad[0].find("did you mean step"), std::string::npos) << bad[0];
  // the session went on: the next step starts where the first ended
  const auto b = step_range(output_of(r.out, "step 25"));
  EXPECT_EQ(b.first, a.second);
  EXPECT_EQ(b.second - b.first, 25u);
  // a malformed command: one error line too, and the comment is echoed as it is
  const auto malformed = output_of(r.out, "step 1 2");
  ASSERT_EQ(malformed.size(), 1u) << r.out;
  EXPECT_NE(malformed[0].find("usage: step N"), std::string::npos) << malformed[0];
  EXPECT_NE(r.out.find("\n# a comment\n"), std::string::npos);
  EXPECT_NE(joined(output_of(r.out, "info")).find("state:     step " + std::to_string(b.second)), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("2 commands failed (lines 3, 6)"), std::string::npos) << r.out;

  // --strict: stops at the bad command with exit 1 (usage); the next step never runs
  const Result s = shell(d, script, "--strict");
  EXPECT_EQ(s.code, 1) << s.out;
  EXPECT_EQ(s.out.find("ss> step 25"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("stopped at the first error (--strict)"), std::string::npos) << s.out;
}

TEST(Shell, CheckpointSavedAndLoadedGivesTheStateBackBitwise) {
  const fs::path d = tmpdir("checkpoint");
  const std::string scene = tiny_scene(d);
  const Result r = shell(d, "load " + scene +
                                "\nstep 40\ncheckpoint save c.state\ninfo\nstep 30\ninfo\n"
                                "checkpoint load c.state\ninfo\ncheckpoint save c2.state\nstep 30\ninfo\n",
                         "--strict");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string h0 = hash_of(output_of(r.out, "info", 0)), h1 = hash_of(output_of(r.out, "info", 1));
  const std::string h0b = hash_of(output_of(r.out, "info", 2)), h1b = hash_of(output_of(r.out, "info", 3));
  EXPECT_NE(h0, h1);
  EXPECT_EQ(h0, h0b) << r.out;  // the loaded state is the saved one
  EXPECT_EQ(h1, h1b) << r.out;  // and it continues as the uninterrupted session did
  ASSERT_TRUE(fs::exists(d / "out" / "c2.state"));
  // the step counter came back too
  const auto a = step_range(output_of(r.out, "step 30", 0)), b = step_range(output_of(r.out, "step 30", 1));
  EXPECT_EQ(a, b);
}

TEST(Shell, SavePngWritesADecodablePngOfTheView) {
  const fs::path d = tmpdir("png");
  const std::string scene = tiny_scene(d);
  const Result r = shell(d, "load " + scene + "\nlayers on heap\ncamera follow 10\nsave png view.png\n", "--strict");
  ASSERT_EQ(r.code, 0) << r.out;
  const ss::Image img = ss::read_png((d / "out" / "view.png").string());
  EXPECT_EQ(img.width, 320);
  EXPECT_EQ(img.height, 180);
  EXPECT_EQ(img.text_value("scene"), "tiny_shell");
  EXPECT_NE(img.text_value("layers").find("heap"), std::string::npos);
  // something was drawn: dark grain pixels on the white background
  size_t dark = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const ss::Rgba c = img.at(x, y);
      if (c.r + c.g + c.b < 3 * 160) ++dark;
    }
  EXPECT_GT(dark, size_t(img.width * img.height / 20)) << r.out;
}

TEST(Shell, PickInASceneFindsTheGrainAndItsContactsWithTheSnapshotForces) {
  const fs::path d = tmpdir("pick-scene");
  const std::string scene = tiny_scene(d);
  const Result r1 = shell(d, "load " + scene + "\nstep 60\ncheckpoint save p.state\n", "--strict");
  ASSERT_EQ(r1.code, 0) << r1.out;
  // the same state here, and its snapshot: the mobile grain with the most contacts
  const ss::Scene s = ss::load_scene(scene);
  auto ex = ss::Experiment::resume(s, (d / "out" / "p.state").string());
  const ss::FrameSnapshot f = ss::make_snapshot(ex->world(), &ex->slider());
  std::vector<int> n(f.grain_count(), 0);
  for (const auto& c : f.contacts) {
    ++n[size_t(c.i)];
    if (c.j >= 0) ++n[size_t(c.j)];
  }
  size_t g = 0;
  for (size_t i = 0; i < f.grain_count(); ++i)
    if (!f.fixed[i] && n[i] > n[g]) g = i;
  ASSERT_GE(n[g], 3);
  char cmd[128];
  std::snprintf(cmd, sizeof cmd, "pick %.17g %.17g", f.x_m[g] * 1e3, f.y_m[g] * 1e3);
  const Result r2 = shell(d, std::string("checkpoint load p.state\n") + cmd + "\n", "--strict");
  ASSERT_EQ(r2.code, 0) << r2.out;
  const auto out = output_of(r2.out, cmd);
  ASSERT_GE(out.size(), 3u) << r2.out;
  EXPECT_EQ(out[0].rfind("grain " + std::to_string(g) + " (mobile", 0), 0u) << out[0];
  // every contact of g, with the other body, F_n and F_t as in the snapshot
  const std::string text = joined(out);
  EXPECT_NE(text.find("  " + std::to_string(n[g]) + " contacts (force on it"), std::string::npos) << text;
  for (const auto& c : f.contacts) {
    if (c.i != int(g) && c.j != int(g)) continue;
    const int other = c.i == int(g) ? c.j : c.i;
    const std::string on = other >= 0 ? "grain " + std::to_string(other) : "slider disk " + std::to_string(-1 - other);
    char row[160];
    std::snprintf(row, sizeof row, "    %-16s %s %s", on.c_str(), e6(c.fn_N).c_str(), e6(c.ft_N).c_str());
    EXPECT_NE(text.find(row), std::string::npos) << "missing: " << row << "\n" << text;
  }
}

// Checkpoints hold the slider's contact list: right after a load, forces and pick report the
// grain-slider contacts the saving session had, with the same forces.
TEST(Shell, ForcesAndPickAfterACheckpointLoadReportTheSliderContacts) {
  const fs::path d = tmpdir("slider-contacts");
  const std::string scene = tiny_scene(d);
  const Result r1 = shell(d, "load " + scene + "\nstep 60\nforces\ncheckpoint save s.state\n", "--strict");
  ASSERT_EQ(r1.code, 0) << r1.out;
  const auto before = output_of(r1.out, "forces");
  ASSERT_FALSE(before.empty()) << r1.out;
  size_t n_all = 0, n_gg = 0, n_gs = 0;
  ASSERT_EQ(std::sscanf(before[0].c_str(), "current state: %zu contacts (%zu grain-grain incl. floor, %zu grain-slider)", &n_all,
                        &n_gg, &n_gs),
            3)
      << before[0];
  ASSERT_GE(n_gs, 1u) << before[0];  // the tiny slider rests on the bed

  // a grain touching the slider, and its contact rows, from the saved state's snapshot
  const ss::Scene s = ss::load_scene(scene);
  auto ex = ss::Experiment::resume(s, (d / "out" / "s.state").string());
  ASSERT_TRUE(ex->slider().contacts_known());
  const ss::FrameSnapshot f = ss::make_snapshot(ex->world(), &ex->slider());
  int g = -1;
  for (const auto& c : f.contacts)
    if (c.j < 0) { g = c.i; break; }
  ASSERT_GE(g, 0);
  char cmd[128];
  std::snprintf(cmd, sizeof cmd, "pick %.17g %.17g", f.x_m[size_t(g)] * 1e3, f.y_m[size_t(g)] * 1e3);

  const Result r2 = shell(d, std::string("checkpoint load s.state\nforces\n") + cmd + "\n", "--strict");
  ASSERT_EQ(r2.code, 0) << r2.out;
  EXPECT_EQ(r2.out.find("unknown"), std::string::npos) << r2.out;
  EXPECT_EQ(r2.out.find("known again"), std::string::npos) << r2.out;
  const auto after = output_of(r2.out, "forces");
  ASSERT_FALSE(after.empty()) << r2.out;
  EXPECT_EQ(after[0], before[0]);  // same counts, grain-slider ones included
  EXPECT_EQ(joined(after), joined(before));
  const std::string text = joined(output_of(r2.out, cmd));
  size_t slider_rows = 0;
  for (const auto& c : f.contacts) {
    if (c.i != g || c.j >= 0) continue;
    char row[160];
    std::snprintf(row, sizeof row, "    %-16s %s %s", ("slider disk " + std::to_string(-1 - c.j)).c_str(), e6(c.fn_N).c_str(),
                  e6(c.ft_N).c_str());
    EXPECT_NE(text.find(row), std::string::npos) << "missing: " << row << "\n" << text;
    ++slider_rows;
  }
  EXPECT_GE(slider_rows, 1u);
}

// A recording of two frames made here: three grains in a row touching, a floor grain under the
// middle one, a slider disk touching the last.
ss::FrameSnapshot synthetic_frame(double t) {
  ss::FrameSnapshot f;
  f.scene_name = "synthetic";
  f.time_s = t;
  f.step = static_cast<uint64_t>(t * 1e6);
  f.mean_diameter_m = 1e-3;
  const double r = 0.5e-3;
  const double xs[] = {1e-3, 1.99e-3, 2.98e-3, 1.99e-3};
  const double ys[] = {1e-3, 1e-3, 1e-3, 0.01e-3};
  for (int i = 0; i < 4; ++i) {
    f.x_m.push_back(xs[i] + t * 1e-3);
    f.y_m.push_back(ys[i]);
    f.r_m.push_back(r);
    f.vx_m_s.push_back(1e-3 * (i + 1));
    f.vy_m_s.push_back(-2e-3);
    f.omega_rad_s.push_back(0.5 * i);
    f.fixed.push_back(i == 3);
    f.active.push_back(1);
  }
  f.contacts.push_back({1, 0, 1.0e-4 + t, 2.0e-5, 1.0, 0.0});
  f.contacts.push_back({2, 1, 3.0e-4 + t, -1.5e-5, 1.0, 0.0});
  f.contacts.push_back({1, 3, 2.0e-4 + t, 0.0, 0.0, 1.0});
  f.contacts.push_back({2, -1, 4.0e-4 + t, 1.0e-5, -1.0, 0.0});
  f.has_tool = true;
  f.tool_x_m = 4e-3;
  f.tool_y_m = 1e-3;
  f.tool_disks.push_back({3.97e-3 + t * 1e-3, 1e-3, 0.5e-3, 4.0e-4, 0.0});
  return f;
}

TEST(Shell, PickAndForcesOnARecordingMadeHere) {
  const fs::path d = tmpdir("pick-rec");
  const std::string path = (d / "rec.ssrec").string();
  {
    ss::RecordingWriter w(path, "synthetic", "[grains]\ndiameter_mm = 1\n[slider]\nfriction = 0.3\n");
    w.append(synthetic_frame(0.0), 0.0);
    w.append(synthetic_frame(0.001), 1e-3);
    w.close();
  }
  const Result r = shell(d, "load " + path + "\nframe 1\npick 1.99 1.0\npick 4.0 1.0\npick 10 10\nnext\nforces\n");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto pick = output_of(r.out, "pick 1.99 1.0");
  ASSERT_EQ(pick.size(), 7u) << r.out;
  EXPECT_EQ(pick[0].rfind("grain 1 (mobile, active): d = 1.0000 mm, centre (1.99100, 1.00000) mm", 0), 0u) << pick[0];
  EXPECT_NE(pick[1].find("3 contacts"), std::string::npos);
  // grain 1 is i of two contacts (n as stored) and j of one (n flipped, F_n and F_t kept)
  const std::string text = joined(pick);
  EXPECT_NE(text.find("    grain 0          " + e6(1.0e-4 + 0.001) + " " + e6(2.0e-5) + "   (+1.0000, +0.0000)"),
            std::string::npos) << text;
  EXPECT_NE(text.find("    grain 2          " + e6(3.0e-4 + 0.001) + " " + e6(-1.5e-5) + "   (-1.0000, -0.0000)"),
            std::string::npos) << text;
  EXPECT_NE(text.find("    grain 3          " + e6(2.0e-4 + 0.001) + " " + e6(0.0) + "   (+0.0000, +1.0000)"),
            std::string::npos) << text;
  const auto disk = output_of(r.out, "pick 4.0 1.0");
  ASSERT_GE(disk.size(), 3u) << r.out;
  EXPECT_EQ(disk[0].rfind("slider disk 0 of 1", 0), 0u) << disk[0];
  EXPECT_NE(joined(disk).find("    grain 2          " + e6(4.0e-4 + 0.001)), std::string::npos) << joined(disk);
  EXPECT_EQ(output_of(r.out, "pick 10 10")[0].rfind("nothing at (10.0000, 10.0000) mm; the nearest is", 0), 0u);
  // next at the last frame: one error line
  const auto next = output_of(r.out, "next");
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].rfind("error: next: frame 1 is the last one", 0), 0u) << next[0];
  // statistics: |F_n| = 1.1e-3, 1.3e-3, 1.2e-3, 1.4e-3 N (median and percentiles by nearest rank);
  // grain 0 has one contact, 1 three, 2 two: Z = 2; no |F_t| is near mu F_n
  const std::string forces = joined(output_of(r.out, "forces"));
  EXPECT_NE(forces.find("4 contacts (3 grain-grain incl. floor, 1 grain-slider) among 4 grains (3 mobile and active)"),
            std::string::npos) << forces;
  EXPECT_NE(forces.find("|F_n| [N]: mean 1.2500e-03, median 1.2000e-03, p90 1.4000e-03, p99 1.4000e-03, max "
                        "1.4000e-03 (grain 2 - slider disk 0, at (3.476, 1.000) mm)"),
            std::string::npos) << forces;
  EXPECT_NE(forces.find("coordination number Z = 2.000"), std::string::npos) << forces;
  EXPECT_NE(forces.find("sliding (|F_t| >= 0.999 mu F_n, mu = 0.8 grains, 0.3 slider): 0 (0.0 %)"), std::string::npos)
      << forces;
}

TEST(Shell, SetIsValidatedAndRefusedForTheBedOnceBuilt) {
  const fs::path d = tmpdir("set");
  const std::string scene = tiny_scene(d);
  const Result r = shell(d, "load " + scene +
                                "\nset slider.mass_gg=0.01\nset slider.mass_g=-1\nset slider.mass_g=0.006\nstep 1\n"
                                "set slider.mass_g=0.007\nset output.width_px=200\ninfo\n");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto unknown = output_of(r.out, "set slider.mass_gg=0.01");
  ASSERT_EQ(unknown.size(), 1u);
  EXPECT_NE(unknown[0].find("mass_g"), std::string::npos) << unknown[0];  // the suggestion
  ASSERT_EQ(output_of(r.out, "set slider.mass_g=-1").size(), 1u);
  EXPECT_EQ(output_of(r.out, "set slider.mass_g=-1")[0].rfind("error: ", 0), 0u);
  EXPECT_EQ(output_of(r.out, "set slider.mass_g=0.006")[0], "set slider.mass_g=0.006");
  const auto late = output_of(r.out, "set slider.mass_g=0.007");
  ASSERT_EQ(late.size(), 1u);
  EXPECT_NE(late[0].find("cannot change after the bed is built"), std::string::npos) << late[0];
  const std::string info = joined(output_of(r.out, "info"));
  EXPECT_NE(info.find("m = 0.006 g"), std::string::npos) << info;
  EXPECT_NE(info.find("overrides: slider.mass_g=0.006 output.width_px=200"), std::string::npos) << info;
  EXPECT_NE(info.find("200x180 px"), std::string::npos) << info;
}

// The shell is a library (app/shell.h): a session runs in-process, and completion offers the
// command names and the words that may follow them.
TEST(Shell, InProcessSessionHelpTyposAndCompletion) {
  std::ostringstream out;
  ss::app::Shell sh(out, ss::app::ShellOptions{});
  EXPECT_EQ(sh.execute("help step"), ss::app::ShellStatus::ok);
  EXPECT_EQ(out.str(), "step N\n  scene: advance the drive by N time steps\n");
  out.str("");
  EXPECT_EQ(sh.execute("stpe 3"), ss::app::ShellStatus::error);
  EXPECT_EQ(sh.last_exit_code(), 1);
  EXPECT_NE(out.str().find("error: unknown command 'stpe' (did you mean step?)"), std::string::npos) << out.str();
  out.str("");
  EXPECT_EQ(sh.execute("step 3"), ss::app::ShellStatus::error);
  EXPECT_EQ(sh.last_exit_code(), 2);
  EXPECT_EQ(sh.execute("# a comment"), ss::app::ShellStatus::ok);
  EXPECT_EQ(sh.execute("quit"), ss::app::ShellStatus::quit);

  const std::vector<std::string> names = ss::app::Shell::command_names();
  for (const char* c : {"load", "step", "run", "pick", "record", "checkpoint", "help", "quit", "exit"})
    EXPECT_NE(std::find(names.begin(), names.end(), c), names.end()) << c;
  EXPECT_EQ(ss::app::Shell::words_after("layers", 1), (std::vector<std::string>{"on", "off"}));
  const std::vector<std::string> layers = ss::app::Shell::words_after("layers", 2);
  EXPECT_NE(std::find(layers.begin(), layers.end(), "grains"), layers.end());
  EXPECT_EQ(ss::app::Shell::words_after("checkpoint", 1), (std::vector<std::string>{"save", "load"}));
  EXPECT_TRUE(ss::app::Shell::words_after("pick", 1).empty());
}

}  // namespace
