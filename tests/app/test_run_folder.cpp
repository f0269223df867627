// An output folder belongs to one run (docs/errors.md, "Output folders"): a rerun leaves no file
// of the earlier run beside its results, an interrupted run's checkpoint is not overwritten
// unasked, each resume records into a file of its own, a scene's name never writes outside
// out/, and render stopped by Ctrl-C leaves no temporary video.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "cli_run.h"
#include "physics/io/recording.h"

namespace fs = std::filesystem;

namespace {

using cli_test::fresh_dir;
using cli_test::slurp;

// `env` (e.g. "X=1 ") before the binary, `args` after it, run in `dir`.
cli_test::Result run_env(const fs::path& dir, const std::string& env, const std::string& args) {
  const std::string cmd = "cd '" + dir.string() + "' && " + env + std::string(SANDSLIDER_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

const char* kTiny =
    "[bed]\nlength_mm = 50\nthickness_mm = 3\n[contact]\nkn_N_per_m = 100\n"
    "[slider]\nlength_mm = 8\nmass_g = 0.0102\n[run]\ndistance_mm = 6\nrest_time_s = 0.02\n"
    "[window]\nahead_mm = 5\nbehind_mm = 6\n"
    "[output]\nframes_every_mm = 1\nrecording_every_mm = 1\nwidth_px = 160\nheight_px = 90\nview_width_mm = 20\n";

size_t pngs(const fs::path& dir) {
  size_t n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) n += e.path().extension() == ".png";
  return n;
}

fs::path setup(const std::string& name) {
  const fs::path d = fresh_dir("runfolder", name);
  std::ofstream(d / "tiny.toml") << kTiny;
  return d;
}

TEST(RunFolder, ARerunLeavesNoFileOfTheEarlierRun) {
  const fs::path d = setup("rerun");
  auto r = run_env(d, "", "run tiny.toml --out out --cache cache -q");
  ASSERT_EQ(r.code, 0) << r.out;
  ASSERT_EQ(pngs(d / "out" / "frames"), 7u) << r.out;  // x = 0 .. 6 mm
  std::ofstream(d / "out" / "notes.txt") << "mine";
  // an earlier run's leftovers of every kind a run writes
  std::ofstream(d / "out" / "last_good.state") << "old";
  std::ofstream(d / "out" / "recording.resumed.ssrec") << "old";
  std::ofstream(d / "out" / "video.mp4") << "old";
  r = run_env(d, "", "run tiny.toml --out out --cache cache -q --set run.distance_mm=3");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("removed the"), std::string::npos) << r.out;
  EXPECT_EQ(pngs(d / "out" / "frames"), 4u) << "frames of the earlier, longer run are left";
  for (const char* f : {"last_good.state", "recording.resumed.ssrec", "video.mp4"})
    EXPECT_FALSE(fs::exists(d / "out" / f)) << f;
  EXPECT_EQ(slurp(d / "out" / "notes.txt"), "mine") << "a file no run writes is not touched";
  ss::RecordingReader rec((d / "out" / "recording.ssrec").string());
  EXPECT_EQ(rec.frames(), 4u);
  EXPECT_TRUE(rec.finished());
}

TEST(RunFolder, AnInterruptedRunsCheckpointIsNotOverwrittenUnasked) {
  const fs::path d = setup("checkpoint");
  auto r = run_env(d, "SANDSLIDER_STOP_AT_STEP=200 ", "run tiny.toml --out out --cache cache -q");
  ASSERT_EQ(r.code, 130) << r.out;
  const std::string cp = slurp(d / "out" / "checkpoint.state");
  ASSERT_FALSE(cp.empty());
  r = run_env(d, "", "run tiny.toml --out out --cache cache -q --set slider.mass_g=0.011");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("--resume out"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--overwrite"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(d / "out" / "checkpoint.state"), cp) << "the checkpoint was touched";
  // --overwrite: the new run completes, and no checkpoint of the old one is left to be resumed
  r = run_env(d, "", "run tiny.toml --out out --cache cache -q --overwrite --set slider.mass_g=0.011");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_FALSE(fs::exists(d / "out" / "checkpoint.state"));
  EXPECT_TRUE(fs::exists(d / "out" / "summary.json"));
  r = run_env(d, "", "run --resume out -q");
  EXPECT_EQ(r.code, 2) << r.out;  // nothing to resume
}

TEST(RunFolder, EachResumeRecordsIntoAFileOfItsOwn) {
  const fs::path d = setup("resumes");
  auto r = run_env(d, "SANDSLIDER_STOP_AT_STEP=200 ", "run tiny.toml --out out --cache cache -q");
  ASSERT_EQ(r.code, 130) << r.out;
  fs::copy_file(d / "out" / "checkpoint.state", d / "saved.state");
  r = run_env(d, "", "run --resume out -q");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_FALSE(fs::exists(d / "out" / "checkpoint.state")) << "a completed run's checkpoint is removed";
  const std::string first = slurp(d / "out" / "recording.resumed.ssrec");
  ASSERT_FALSE(first.empty());
  // the same checkpoint resumed again: a second file, the first one untouched
  fs::copy_file(d / "saved.state", d / "out" / "checkpoint.state");
  r = run_env(d, "", "run --resume out -q");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(slurp(d / "out" / "recording.resumed.ssrec"), first);
  ss::RecordingReader second((d / "out" / "recording.resumed.2.ssrec").string());
  EXPECT_GE(second.frames(), 1u);
  EXPECT_TRUE(second.finished());
  EXPECT_TRUE(fs::exists(d / "out" / "recording.ssrec"));
}

TEST(RunFolder, ASceneNameNeverWritesOutsideOut) {
  const fs::path d = fresh_dir("runfolder", "name");
  const std::string bed = "[bed]\nlength_mm = 5\nthickness_mm = 1\n[contact]\nkn_N_per_m = 100\n";
  const std::pair<const char*, const char*> names[] = {
      {"../escaped", "out/.._escaped"}, {"a/b", "out/a_b"}, {"..", "out/_.."}, {"/abs", "out/_abs"}};
  for (const auto& [name, dir] : names) {
    std::ofstream(d / "s.toml") << "[scene]\nname = \"" << name << "\"\n" << bed;
    const auto r = run_env(d, "", "bed s.toml --cache cache -q");
    ASSERT_EQ(r.code, 0) << name << "\n" << r.out;
    EXPECT_TRUE(fs::exists(d / dir / "bed.json")) << name << " -> " << dir;
  }
  EXPECT_FALSE(fs::exists(d / "escaped"));
  EXPECT_FALSE(fs::exists(d / "a"));
  EXPECT_FALSE(fs::exists(d / "bed.json"));
  EXPECT_FALSE(fs::exists("/abs"));
}

TEST(RunFolder, RenderStoppedByCtrlCLeavesNoTemporaryVideo) {
  const fs::path d = setup("render");
  auto r = run_env(d, "", "run tiny.toml --out out --cache cache -q");
  ASSERT_EQ(r.code, 0) << r.out;
  r = run_env(d, "SANDSLIDER_RENDER_STOP_AT_FRAME=3 ", "render out/recording.ssrec --out v.mp4 -q");
  EXPECT_EQ(r.code, 130) << r.out;
  EXPECT_NE(r.out.find("interrupted"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no v.mp4 written"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d / "v.mp4"));
  EXPECT_FALSE(fs::exists(d / "v.mp4.tmp.mp4"));
  // into a folder: the frames before the stop are complete PNGs
  r = run_env(d, "SANDSLIDER_RENDER_STOP_AT_FRAME=3 ", "render out/recording.ssrec --out f -q");
  EXPECT_EQ(r.code, 130) << r.out;
  EXPECT_EQ(pngs(d / "f"), 2u) << r.out;
  for (const auto& e : fs::directory_iterator(d / "f")) EXPECT_EQ(e.path().extension(), ".png") << e.path();
}

}  // namespace
