// Files made by an older binary (tests/golden/README.md says which and how) that every later binary
// must reproduce bit for bit and read: 20 mm of the ripple scene, a small scene with the energy
// account and a recording, a checkpoint of that scene stopped halfway, and its cached bed.
// A reorganisation of the code must leave all of them as they are.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "cli_run.h"

namespace fs = std::filesystem;

namespace {

using cli_test::sh;
using cli_test::slurp;

const fs::path kGolden = fs::path(SANDSLIDER_SOURCE_DIR) / "tests" / "golden";

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// Every key of the golden summary.json but the timings has the same value now (keys added since
// are allowed).
void expect_same_summary(const fs::path& golden, const fs::path& now) {
  const auto g = read_json(golden), n = read_json(now);
  const std::set<std::string> timing = {"wall_seconds", "grain_steps_per_second", "seconds_per_metre"};
  for (const auto& [k, v] : g.items()) {
    if (timing.count(k)) continue;
    ASSERT_TRUE(n.contains(k)) << k << " is gone from " << now;
    EXPECT_EQ(n[k], v) << "summary.json key " << k;
  }
}

void expect_same_file(const fs::path& golden, const fs::path& now) {
  ASSERT_TRUE(fs::exists(now)) << now;
  EXPECT_TRUE(slurp(golden) == slurp(now)) << now << " differs from " << golden;
}

// The ripple scene's bed is shared with the emergent tests' cache (settled once, under its lock).
fs::path ripple_cache() {
  const fs::path p = fs::temp_directory_path() / ("sandslider-emergent-cache-" + std::to_string(getuid()));
  fs::create_directories(p);
  return p;
}

TEST(Golden, TwentyMillimetresOfTheRippleSceneAreTheSameBits) {
  const fs::path d = cli_test::fresh_dir("golden", "ripples");
  const auto r = sh("run " + std::string(SANDSLIDER_SOURCE_DIR) + "/assets/scenes/ripples_small.toml --out " +
                    (d / "out").string() + " --cache " + ripple_cache().string() + " -q --set run.distance_mm=20");
  ASSERT_EQ(r.code, 0) << r.out;
  const fs::path g = kGolden / "ripples_small_20mm";
  expect_same_file(g / "signals.csv", d / "out" / "signals.csv");
  expect_same_file(g / "topography.csv", d / "out" / "topography.csv");
  expect_same_summary(g / "summary.json", d / "out" / "summary.json");
}

TEST(Golden, TheSmallSceneItsOldBedAndItsOldCheckpoint) {
  const fs::path d = cli_test::fresh_dir("golden", "small");
  // the old binary's cached bed, loaded as it is (same hash, no settling)
  fs::create_directories(d / "cache");
  for (const auto& e : fs::directory_iterator(kGolden / "bed")) fs::copy_file(e.path(), d / "cache" / e.path().filename());
  const std::string scene = (kGolden / "small.toml").string();
  const auto r = sh("run " + scene + " --out " + (d / "out").string() + " --cache " + (d / "cache").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("bed from the cache"), std::string::npos) << r.out;
  const fs::path g = kGolden / "small";
  expect_same_file(g / "signals.csv", d / "out" / "signals.csv");
  expect_same_file(g / "topography.csv", d / "out" / "topography.csv");
  expect_same_summary(g / "summary.json", d / "out" / "summary.json");  // the energy account included
  // the old recording reads, and its frames are the frames recorded now
  for (const char* frame : {"0", "2"}) {
    const auto a = sh("export " + (g / "recording.ssrec").string() + " --frame " + frame + " --format dump --out " +
                      (d / "old.dump").string());
    ASSERT_EQ(a.code, 0) << a.out;
    const auto b = sh("export " + (d / "out" / "recording.ssrec").string() + " --frame " + frame +
                      " --format dump --out " + (d / "new.dump").string());
    ASSERT_EQ(b.code, 0) << b.out;
    EXPECT_TRUE(slurp(d / "old.dump") == slurp(d / "new.dump")) << "frame " << frame;
  }
  // the old checkpoint, stopped halfway, resumes to the old uninterrupted run
  fs::copy(kGolden / "small_checkpoint", d / "resumed");
  const auto c = sh("run --resume " + (d / "resumed").string() + " --cache " + (d / "cache").string() + " -q");
  ASSERT_EQ(c.code, 0) << c.out;
  expect_same_file(g / "signals.csv", d / "resumed" / "signals.csv");
  expect_same_file(g / "topography.csv", d / "resumed" / "topography.csv");
}

}  // namespace
