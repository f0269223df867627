// Physics that must emerge: whole runs of the smallest ripple scene of the instability search
// (docs/instability.md), minutes each (ctest label "emergent"). The verdict is summary.json's,
// computed by physics/analysis (periodicity threshold 0.3): these tests only read it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "../app/cli_run.h"

namespace fs = std::filesystem;
using cli_test::sh;

namespace {

const std::string kScene = std::string(SANDSLIDER_SOURCE_DIR) + "/assets/scenes/ripples_small.toml";

// A private cache per test binary run, shared by the two tests (same bed, seed 1): the bed is
// settled once, under the cache's lock.
fs::path cache_dir() {
  static const fs::path p = fs::temp_directory_path() / ("sandslider-emergent-cache-" + std::to_string(getuid()));
  fs::create_directories(p);
  return p;
}

nlohmann::json run(const std::string& name, const std::string& sets) {
  const fs::path out = fs::temp_directory_path() / ("sandslider-emergent-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(out);
  const auto r = sh("run " + kScene + " --out " + out.string() + " --cache " + cache_dir().string() + " -q " + sets);
  EXPECT_EQ(r.code, 0) << r.out;
  std::ifstream in(out / "summary.json");
  EXPECT_TRUE(in.good()) << "no summary.json in " << out << "\n" << r.out;
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  fs::remove_all(out);
  return j;
}

}  // namespace

// The ripple scene: a periodic wake, lambda of the paper's order (~5 l), a above the noise floor.
TEST(Emergent, RippleSceneIsUnstableWithPeriodicWake) {
  const auto s = run("ripples", "");
  ASSERT_TRUE(s.is_object());
  EXPECT_GE(s["periodicity"].get<double>(), 0.3) << s.dump(1);
  EXPECT_FALSE(s["stable"].get<bool>()) << s["reason"];
  ASSERT_TRUE(s["lambda_over_l"].is_number()) << s.dump(1);
  EXPECT_GT(s["lambda_over_l"].get<double>(), 3.0);
  EXPECT_LT(s["lambda_over_l"].get<double>(), 9.0);
  EXPECT_GT(s["a_over_l"].get<double>(), 0.02);
  EXPECT_LT(s["a_over_l"].get<double>(), 0.1);
}

// The same slider pushed at the plate middle with the paper's plain contact (mu 0.8, touching
// disks, no lid) over 20 l: it glides nose-up, the wake is not periodic, the run is stable.
TEST(Emergent, PlateMiddlePushIsStable) {
  const auto s = run("stable",
                     "--set slider.push_dx_mm=0 --set slider.push_dy_mm=0 --set slider.friction=0.8 "
                     "--set slider.disk_spacing_ratio=1 --set slider.lid=false --set run.distance_mm=240");
  ASSERT_TRUE(s.is_object());
  EXPECT_LT(s["periodicity"].get<double>(), 0.3) << s.dump(1);
  EXPECT_TRUE(s["stable"].get<bool>()) << s["reason"];
  EXPECT_TRUE(s["lambda_over_l"].is_null());
}
