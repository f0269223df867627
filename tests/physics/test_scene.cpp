// The scene loader: defaults, units, overrides, and one clear message per mistake.
#include "physics/scene/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using ss::Scene;
using ss::SceneError;
using ss::parse_scene;

constexpr const char* kOrigin = "assets/scenes/test_scene.toml";

// Parses and expects a SceneError; returns it for inspection.
SceneError error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_scene(text, kOrigin, overrides);
  } catch (const SceneError& e) {
    return e;
  }
  ADD_FAILURE() << "no SceneError for:\n" << text;
  return SceneError(kOrigin, "", "", "no error");
}

::testing::AssertionResult mentions(const std::string& haystack, const std::string& needle) {
  if (haystack.find(needle) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << haystack << "\" does not mention \"" << needle << "\"";
}

void expect_one_line(const SceneError& e) {
  EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
}

// ---------------------------------------------------------------------------------------------

TEST(SceneDefaults, MatchDesignInSI) {
  for (const Scene& s : {Scene{}, parse_scene("", kOrigin)}) {
    EXPECT_DOUBLE_EQ(s.grains.diameter_m, 0.5e-3);
    EXPECT_DOUBLE_EQ(s.grains.polydispersity, 0.2);
    EXPECT_DOUBLE_EQ(s.grains.density_kg_m3, 1270.0);
    EXPECT_DOUBLE_EQ(s.bed.thickness_m, 8.4e-3);
    EXPECT_DOUBLE_EQ(s.bed.floor_diameter_ratio, 1.5);
    EXPECT_EQ(s.bed.seed, 1);
    EXPECT_DOUBLE_EQ(s.contact.kn_N_per_m, 1000.0);
    EXPECT_NEAR(s.contact.kt_over_kn, 0.333, 1e-3);
    EXPECT_DOUBLE_EQ(s.contact.restitution, 0.5);
    EXPECT_DOUBLE_EQ(s.contact.friction, 0.8);
    EXPECT_DOUBLE_EQ(s.slider.front_angle_deg, 45.0);
    EXPECT_DOUBLE_EQ(s.slider.push_dx_m, 0.0);
    EXPECT_DOUBLE_EQ(s.slider.push_dy_m, 0.0);
    EXPECT_EQ(s.slider.mode, ss::SliderMode::Free);
    EXPECT_DOUBLE_EQ(s.slider.disk_diameter_ratio, 1.2);
    EXPECT_DOUBLE_EQ(s.drive.speed_m_s, 40e-3);
    EXPECT_DOUBLE_EQ(s.drive.spring_N_per_m, 10.0);
    EXPECT_DOUBLE_EQ(s.run.dt_over_tc, 0.05);
    EXPECT_DOUBLE_EQ(s.run.heap_speed_fraction, 0.625);
    EXPECT_FALSE(s.slider.enabled);  // no [slider]: a bed only
  }
  EXPECT_EQ(parse_scene("", kOrigin).name, "test_scene");  // the file stem
}

TEST(SceneDefaults, PressureIsMgOverLd) {
  Scene s;
  EXPECT_NEAR(s.pressure_Pa(), 0.15e-3 * 9.81 / (48e-3 * 0.5e-3), 1e-9);
  EXPECT_NEAR(s.pressure_Pa(), 61.3, 0.1);  // the paper's 61 Pa (docs/design.md)
}

TEST(SceneParse, EverySectionConvertsUnits) {
  const std::string text = R"(
[scene]
name = "full"
[grains]
diameter_mm = 1
polydispersity = 0.1
density_kg_m3 = 2500
[bed]
length_mm = 500
thickness_mm = 10
floor_diameter_ratio = 2.0
seed = 7
rest_speed_mm_s = 0.2
settle_min_time_s = 0.1
settle_max_time_s = 3
cache_dir = "/tmp/beds"
[contact]
law = "cundall_strack"
kn_N_per_m = 2000
kt_over_kn = 0.5
restitution = 0.7
gamma_n_per_s = 100
tangential_damping_ratio = 0.25
friction = 0.5
[slider]
length_mm = 60
mass_g = 0.25
front_angle_deg = 30
front_length_over_l = 0.3
rear_angle_deg = 60
rear_length_over_l = 0.2
disk_diameter_ratio = 1.0
disk_spacing_ratio = 0.8
friction = 0.3
com_dx_mm = 1.5
inertia_scale = 2
push_dx_mm = -24
push_dy_mm = -10
drop_height_mm = 0.5
fixed_depth_mm = 0.25
lid = true
mode = "rotation_locked"
[drive]
speed_mm_s = 20
spring_N_per_m = 5
[run]
distance_mm = 300
dt_over_tc = 0.1
heap_speed_fraction = 0.5
signal_every_mm = 0.5
max_overlap_fraction = 0.1
threads = 2
[window]
ahead_mm = 25
behind_mm = 40
enabled = false
[output]
frames_every_mm = 2
layers = ["grains", "heap", "streamlines"]
width_px = 640
height_px = 360
view_width_mm = 80
video = true
fps = 25
recording_every_mm = 10
)";
  const Scene s = parse_scene(text, kOrigin);
  EXPECT_EQ(s.name, "full");
  EXPECT_DOUBLE_EQ(s.grains.diameter_m, 1e-3);
  EXPECT_DOUBLE_EQ(s.grains.polydispersity, 0.1);
  EXPECT_DOUBLE_EQ(s.grains.density_kg_m3, 2500);
  EXPECT_DOUBLE_EQ(s.bed.length_m, 0.5);
  EXPECT_DOUBLE_EQ(s.bed.thickness_m, 10e-3);
  EXPECT_DOUBLE_EQ(s.bed.floor_diameter_ratio, 2.0);
  EXPECT_EQ(s.bed.seed, 7);
  EXPECT_DOUBLE_EQ(s.bed.rest_speed_m_s, 0.2e-3);
  EXPECT_DOUBLE_EQ(s.bed.settle_min_time_s, 0.1);
  EXPECT_DOUBLE_EQ(s.bed.settle_max_time_s, 3.0);
  EXPECT_EQ(s.bed.cache_dir, "/tmp/beds");
  EXPECT_EQ(s.contact.law, "cundall_strack");
  EXPECT_DOUBLE_EQ(s.contact.kn_N_per_m, 2000);
  EXPECT_DOUBLE_EQ(s.contact.kt_over_kn, 0.5);
  EXPECT_DOUBLE_EQ(s.contact.restitution, 0.7);
  EXPECT_DOUBLE_EQ(s.contact.gamma_n_per_s, 100);
  EXPECT_DOUBLE_EQ(s.contact.tangential_damping_ratio, 0.25);
  EXPECT_DOUBLE_EQ(s.contact.friction, 0.5);
  EXPECT_TRUE(s.slider.enabled);
  EXPECT_DOUBLE_EQ(s.slider.length_m, 60e-3);
  EXPECT_DOUBLE_EQ(s.slider.mass_kg, 0.25e-3);
  EXPECT_DOUBLE_EQ(s.slider.front_angle_deg, 30);
  EXPECT_DOUBLE_EQ(s.slider.front_length_over_l, 0.3);
  EXPECT_DOUBLE_EQ(s.slider.rear_angle_deg, 60);
  EXPECT_DOUBLE_EQ(s.slider.rear_length_over_l, 0.2);
  EXPECT_DOUBLE_EQ(s.slider.disk_diameter_ratio, 1.0);
  EXPECT_DOUBLE_EQ(s.slider.disk_spacing_ratio, 0.8);
  EXPECT_DOUBLE_EQ(s.slider.friction, 0.3);
  EXPECT_DOUBLE_EQ(s.slider.com_dx_m, 1.5e-3);
  EXPECT_DOUBLE_EQ(s.slider.inertia_scale, 2);
  EXPECT_DOUBLE_EQ(s.slider.push_dx_m, -24e-3);
  EXPECT_DOUBLE_EQ(s.slider.push_dy_m, -10e-3);
  EXPECT_DOUBLE_EQ(s.slider.drop_height_m, 0.5e-3);
  EXPECT_DOUBLE_EQ(s.slider.fixed_depth_m, 0.25e-3);
  EXPECT_TRUE(s.slider.lid);
  EXPECT_EQ(s.slider.mode, ss::SliderMode::RotationLocked);
  EXPECT_DOUBLE_EQ(s.drive.speed_m_s, 20e-3);
  EXPECT_DOUBLE_EQ(s.drive.spring_N_per_m, 5);
  EXPECT_DOUBLE_EQ(s.run.distance_m, 0.3);
  EXPECT_DOUBLE_EQ(s.run.dt_over_tc, 0.1);  // above 0.05 is allowed
  EXPECT_DOUBLE_EQ(s.run.heap_speed_fraction, 0.5);
  EXPECT_DOUBLE_EQ(s.run.signal_every_m, 0.5e-3);
  EXPECT_DOUBLE_EQ(s.run.max_overlap_fraction, 0.1);
  EXPECT_EQ(s.run.threads, 2);
  EXPECT_DOUBLE_EQ(s.window.ahead_m, 25e-3);
  EXPECT_DOUBLE_EQ(s.window.behind_m, 40e-3);
  EXPECT_FALSE(s.window.enabled);
  EXPECT_DOUBLE_EQ(s.output.frames_every_m, 2e-3);
  EXPECT_EQ(s.output.layers, (std::vector<std::string>{"grains", "heap", "streamlines"}));
  EXPECT_EQ(s.output.width_px, 640);
  EXPECT_EQ(s.output.height_px, 360);
  EXPECT_DOUBLE_EQ(s.output.view_width_m, 80e-3);
  EXPECT_TRUE(s.output.video);
  EXPECT_DOUBLE_EQ(s.output.fps, 25);
  EXPECT_DOUBLE_EQ(s.output.recording_every_m, 10e-3);
  EXPECT_NEAR(s.pressure_Pa(), 0.25e-3 * 9.81 / (60e-3 * 1e-3), 1e-9);
}

TEST(SceneParse, EmptySliderTableEnablesSliderWithDefaults) {
  const Scene s = parse_scene("[slider]\n", kOrigin);
  EXPECT_TRUE(s.slider.enabled);
  EXPECT_DOUBLE_EQ(s.slider.length_m, 48e-3);
  EXPECT_DOUBLE_EQ(s.slider.mass_kg, 0.15e-3);
}

TEST(SceneOverrides, WinOverTheFile) {
  const std::string text = "[grains]\ndiameter_mm = 0.5\n[slider]\nmode = \"free\"\n";
  const Scene s = parse_scene(text, kOrigin,
                              {"grains.diameter_mm=0.4", "slider.mode=fixed", "drive.speed_mm_s = 10",
                               "output.layers=[\"grains\",\"forces\"]", "output.video=true",
                               "bed.seed=3", "scene.name=2024"});
  EXPECT_DOUBLE_EQ(s.grains.diameter_m, 0.4e-3);
  EXPECT_EQ(s.slider.mode, ss::SliderMode::Fixed);
  EXPECT_DOUBLE_EQ(s.drive.speed_m_s, 10e-3);
  EXPECT_EQ(s.output.layers, (std::vector<std::string>{"grains", "forces"}));
  EXPECT_TRUE(s.output.video);
  EXPECT_EQ(s.bed.seed, 3);
  EXPECT_EQ(s.name, "2024");

  // Quoted strings, and arrays whose quotes the shell removed.
  const Scene q = parse_scene("", kOrigin, {"slider.mode=\"rotation_locked\"", "output.layers=[grains,heap]"});
  EXPECT_EQ(q.slider.mode, ss::SliderMode::RotationLocked);
  EXPECT_EQ(parse_scene("", kOrigin, {"slider.mode=y_locked"}).slider.mode, ss::SliderMode::YLocked);
  EXPECT_EQ(q.output.layers, (std::vector<std::string>{"grains", "heap"}));

  // The last override of a key wins; a bad file value that is overridden is not an error.
  const Scene last = parse_scene("[grains]\ndiameter_mm = -1\n", kOrigin,
                                 {"grains.diameter_mm=0.3", "grains.diameter_mm=0.6"});
  EXPECT_DOUBLE_EQ(last.grains.diameter_m, 0.6e-3);
}

TEST(SceneOverrides, AnySliderKeyEnablesTheSlider) {
  EXPECT_FALSE(parse_scene("", kOrigin, {"drive.speed_mm_s=30"}).slider.enabled);
  const Scene s = parse_scene("", kOrigin, {"slider.mass_g=0.05"});
  EXPECT_TRUE(s.slider.enabled);
  EXPECT_DOUBLE_EQ(s.slider.mass_kg, 0.05e-3);
}

TEST(SceneOverrides, ValidatedLikeFileKeys) {
  SceneError bad = error_of("", {"grains.diameter_mm=-0.5"});
  EXPECT_EQ(bad.key, "grains.diameter_mm");
  EXPECT_TRUE(mentions(bad.what(), kOrigin));
  EXPECT_TRUE(mentions(bad.what(), "[grains] diameter_mm = -0.5"));
  EXPECT_TRUE(mentions(bad.what(), "--set"));

  SceneError unknown = error_of("", {"grains.diamter_mm=0.5"});
  EXPECT_TRUE(mentions(unknown.what(), "unknown key [grains] diamter_mm (did you mean diameter_mm?)"));
  EXPECT_TRUE(mentions(error_of("", {"grians.diameter_mm=0.5"}).what(), "did you mean [grains]?"));
  EXPECT_TRUE(mentions(error_of("", {"grains.diameter_mm"}).what(), "section.key=value"));
  EXPECT_TRUE(mentions(error_of("", {"grains.diameter_mm=abc"}).what(), "expected a number, got string \"abc\""));
  EXPECT_TRUE(mentions(error_of("", {"slider.mode=sideways"}).what(), "must be one of"));
  EXPECT_TRUE(mentions(error_of("", {"run.threads=1.5"}).what(), "expected an integer, got float 1.5"));
}

TEST(SceneErrors, SyntaxErrorHasFileLineColumn) {
  SceneError e = error_of("[grains]\ndiameter_mm = = 0.5\n");
  EXPECT_EQ(e.line, 2);
  EXPECT_GT(e.column, 0);
  const std::string prefix = std::string(kOrigin) + ":2:" + std::to_string(e.column) + ": TOML syntax error";
  EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what();
  expect_one_line(e);
}

TEST(SceneErrors, UnknownKeySuggestsTheRightKey) {
  SceneError e = error_of("[grains]\ndiamter_mm = 0.5\n");
  EXPECT_EQ(std::string(e.what()),
            std::string(kOrigin) + ": unknown key [grains] diamter_mm = 0.5 (did you mean diameter_mm?)");
  EXPECT_EQ(e.key, "grains.diamter_mm");
  EXPECT_EQ(e.value, "0.5");
  EXPECT_TRUE(mentions(error_of("[slider]\nmass = 0.1\n").what(), "did you mean mass_g?"));
  EXPECT_TRUE(mentions(error_of("[drive]\nfriction = 0.1\n").what(), "did you mean [contact] friction?"));
  EXPECT_TRUE(mentions(error_of("[grians]\ndiameter_mm = 0.5\n").what(),
                       "unknown section [grians] (did you mean [grains]?)"));
  EXPECT_TRUE(mentions(error_of("name = \"x\"\n").what(), "did you mean [scene] name?"));
  EXPECT_TRUE(mentions(error_of("[slider]\nmode = \"fixd\"\n").what(), "did you mean \"fixed\"?"));
  EXPECT_TRUE(mentions(error_of("[output]\nlayers = [\"froces\"]\n").what(), "did you mean \"forces\"?"));
}

TEST(SceneErrors, WrongType) {
  SceneError e = error_of("[grains]\ndiameter_mm = \"abc\"\n");
  EXPECT_EQ(std::string(e.what()),
            std::string(kOrigin) + ": [grains] diameter_mm = \"abc\": expected a number, got string \"abc\"");
  EXPECT_TRUE(mentions(error_of("[window]\nenabled = 1\n").what(), "expected true or false, got integer 1"));
  EXPECT_TRUE(mentions(error_of("[slider]\nmode = 2\n").what(), "expected a string, got integer 2"));
  EXPECT_TRUE(mentions(error_of("[output]\nlayers = \"grains\"\n").what(), "expected an array of strings"));
  EXPECT_TRUE(mentions(error_of("grains = 3\n").what(), "[grains] must be a table"));
}

TEST(SceneErrors, NonPositiveDiameterMassKnRefused) {
  for (const char* v : {"-0.5", "0"}) {
    SceneError d = error_of(std::string("[grains]\ndiameter_mm = ") + v + "\n");
    EXPECT_EQ(std::string(d.what()),
              std::string(kOrigin) + ": [grains] diameter_mm = " + v + ": must be > 0 (mm)");
    SceneError m = error_of(std::string("[slider]\nmass_g = ") + v + "\n");
    EXPECT_TRUE(mentions(m.what(), std::string("[slider] mass_g = ") + v + ": must be > 0 (g)"));
    SceneError k = error_of(std::string("[contact]\nkn_N_per_m = ") + v + "\n");
    EXPECT_TRUE(mentions(k.what(), std::string("[contact] kn_N_per_m = ") + v + ": must be > 0 (N/m)"));
  }
}

TEST(SceneErrors, DtOverTcAboveAFifthRefused) {
  SceneError e = error_of("[run]\ndt_over_tc = 0.3\n");
  EXPECT_EQ(e.key, "run.dt_over_tc");
  EXPECT_EQ(e.value, "0.3");
  EXPECT_TRUE(mentions(e.what(), "[run] dt_over_tc = 0.3"));
  EXPECT_TRUE(mentions(e.what(), "dt_over_tc = 0.3 exceeds 0.2 (t_c/5)"));
  EXPECT_TRUE(mentions(e.what(), "stability limit"));
  EXPECT_NO_THROW(parse_scene("[run]\ndt_over_tc = 0.2\n", kOrigin));
  EXPECT_TRUE(mentions(error_of("[run]\ndt_over_tc = 0\n").what(), "must be in (0, 0.2]"));
}

// The predicted dashpot has a smaller stable range (physics/scene/scene.cpp, cross_check).
TEST(SceneErrors, DtOverTcAboveTheLimitOfThePredictedDashpotRefused) {
  const std::string pred = "[contact]\ndashpot_velocity = \"predicted\"\n[run]\n";
  SceneError e = error_of(pred + "dt_over_tc = 0.15\n");
  EXPECT_EQ(e.key, "run.dt_over_tc");
  EXPECT_EQ(e.value, "0.15");
  EXPECT_TRUE(mentions(e.what(), "exceeds 0.12, the stability limit of the time step with [contact] dashpot_velocity"))
      << e.what();
  EXPECT_NO_THROW(parse_scene(pred + "dt_over_tc = 0.12\n", kOrigin));
  EXPECT_NO_THROW(parse_scene("[run]\ndt_over_tc = 0.15\n", kOrigin));  // half_step: up to 0.2
  EXPECT_TRUE(mentions(error_of("[contact]\ndashpot_velocity = \"second\"\n").what(), "half_step"));
}

TEST(SceneErrors, AlphaOf180Refused) {
  SceneError e = error_of("[slider]\nfront_angle_deg = 180\n");
  EXPECT_TRUE(mentions(e.what(), "[slider] front_angle_deg = 180: must be in (0, 180) (deg)"));
  EXPECT_TRUE(mentions(error_of("[slider]\nfront_angle_deg = 0\n").what(), "front_angle_deg = 0"));
  EXPECT_TRUE(mentions(error_of("[slider]\nrear_angle_deg = 190\n").what(), "rear_angle_deg = 190"));
  EXPECT_NO_THROW(parse_scene("[slider]\nfront_angle_deg = 179\n", kOrigin));
}

TEST(SceneErrors, SliderShorterThanThreeGrainsRefused) {
  SceneError e = error_of("[slider]\nlength_mm = 1\n");  // 2 d, 1.67 slider disks
  EXPECT_EQ(e.key, "slider.length_mm");
  EXPECT_TRUE(mentions(e.what(), "[slider] length_mm = 1: must be at least 3 slider disk diameters"));
  // Bed-only scenes do not check the (unused) slider.
  EXPECT_NO_THROW(parse_scene("", kOrigin, {"window.ahead_mm=1"}));
}

TEST(SceneErrors, PushPointNanRefused) {
  SceneError e = error_of("[slider]\npush_dx_mm = nan\n");
  EXPECT_TRUE(mentions(e.what(), "[slider] push_dx_mm = nan: must be a finite number"));
  EXPECT_TRUE(mentions(error_of("[slider]\npush_dy_mm = inf\n").what(), "[slider] push_dy_mm = inf"));
  EXPECT_TRUE(mentions(error_of("", {"slider.push_dy_mm=-inf"}).what(), "push_dy_mm = -inf"));
}

TEST(SceneErrors, WindowSmallerThanSliderRefused) {
  SceneError e = error_of("[slider]\nlength_mm = 48\n[window]\nahead_mm = 10\nbehind_mm = 20\n");
  EXPECT_EQ(e.key, "window.ahead_mm");
  EXPECT_TRUE(mentions(e.what(), "[window] ahead_mm = 10: window smaller than the slider"));
  EXPECT_TRUE(mentions(error_of("[slider]\n[window]\nahead_mm = 0.5\nbehind_mm = 60\n").what(),
                       "must be at least 2 grain diameters"));
  // A reference run without a window does not need one.
  EXPECT_NO_THROW(parse_scene("[slider]\n[window]\nahead_mm = 10\nbehind_mm = 20\nenabled = false\n", kOrigin));
}

TEST(SceneErrors, OtherRangesAndCrossChecks) {
  EXPECT_TRUE(mentions(error_of("[grains]\npolydispersity = 1\n").what(), "must be in [0, 1)"));
  EXPECT_TRUE(mentions(error_of("[contact]\nrestitution = 0\n").what(), "[contact] restitution = 0"));
  EXPECT_TRUE(mentions(error_of("[slider]\ndisk_spacing_ratio = 0.4\n").what(), "must be >= 0.5"));
  EXPECT_TRUE(mentions(error_of("[run]\nthreads = 0\n").what(), "[run] threads = 0: must be >= 1"));
  EXPECT_TRUE(mentions(error_of("[run]\nheap_speed_fraction = 10\n").what(), "must be in (0, 10)"));
  EXPECT_TRUE(mentions(error_of("[bed]\nlength_mm = 4\n").what(),
                       "[bed] length_mm = 4: must be at least 10 grain diameters"));
  EXPECT_TRUE(mentions(error_of("[bed]\nlength_mm = 50\n[slider]\n").what(),
                       "[bed] length_mm = 50: must exceed the slider's horizontal extent"));
  EXPECT_TRUE(mentions(error_of("[output]\nvideo = true\nwidth_px = 641\n").what(),
                       "[output] width_px = 641: must be even for video"));
  EXPECT_NO_THROW(parse_scene("[output]\nwidth_px = 641\n", kOrigin));  // PNG frames only: fine
  EXPECT_TRUE(mentions(error_of("[output]\nfps = 0\n").what(), "[output] fps = 0"));
  // the force profile must start before the drive ends (it would average nothing)
  SceneError fp = error_of("[output]\nforce_profile = true\nforce_profile_from_mm = 200\n");
  EXPECT_EQ(fp.key, "output.force_profile_from_mm");
  EXPECT_TRUE(mentions(fp.what(), "[output] force_profile_from_mm = 200: must be less than [run] distance_mm = 100"));
  EXPECT_NO_THROW(parse_scene("[output]\nforce_profile_from_mm = 200\n", kOrigin));  // not asked for: unused
  // A cross-check against a default names it as such.
  EXPECT_TRUE(mentions(error_of("[grains]\ndiameter_mm = 20\n").what(),
                       "[bed] length_mm = 100: must be at least 10 grain diameters"));
}

TEST(SceneErrors, EveryMessageNamesFileKeyAndValue) {
  struct Case {
    std::string text;
    std::vector<std::string> overrides;
    std::string key_shown, value;
  };
  const std::vector<Case> cases = {
      {"[grains]\ndiameter_mm = -0.5\n", {}, "[grains] diameter_mm", "-0.5"},
      {"[grains]\ndiameter_mm = \"abc\"\n", {}, "[grains] diameter_mm", "\"abc\""},
      {"[slider]\nmass_g = 0\n", {}, "[slider] mass_g", "0"},
      {"[contact]\nkn_N_per_m = -1\n", {}, "[contact] kn_N_per_m", "-1"},
      {"[run]\ndt_over_tc = 0.3\n", {}, "[run] dt_over_tc", "0.3"},
      {"[slider]\nfront_angle_deg = 180\n", {}, "[slider] front_angle_deg", "180"},
      {"[slider]\nlength_mm = 1\n", {}, "[slider] length_mm", "1"},
      {"[slider]\npush_dx_mm = nan\n", {}, "[slider] push_dx_mm", "nan"},
      {"[slider]\n[window]\nahead_mm = 10\nbehind_mm = 20\n", {}, "[window] ahead_mm", "10"},
      {"[grains]\ndiamter_mm = 0.5\n", {}, "[grains] diamter_mm", "0.5"},
      {"[slider]\nmode = \"sideways\"\n", {}, "[slider] mode", "\"sideways\""},
      {"[output]\nlayers = [\"grains\", \"nope\"]\n", {}, "[output] layers", "\"nope\""},
      {"", {"grains.diameter_mm=-2"}, "[grains] diameter_mm", "-2"},
      {"", {"run.dt_over_tc=0.5"}, "[run] dt_over_tc", "0.5"},
  };
  for (const Case& c : cases) {
    SceneError e = error_of(c.text, c.overrides);
    const std::string w = e.what();
    EXPECT_EQ(e.file, kOrigin);
    EXPECT_EQ(w.rfind(std::string(kOrigin) + ": ", 0), 0u) << w;
    EXPECT_TRUE(mentions(w, c.key_shown));
    EXPECT_TRUE(mentions(w, c.value));
    EXPECT_FALSE(e.key.empty()) << w;
    expect_one_line(e);
  }
}

TEST(SceneLoad, TempFile) {
  const auto path = std::filesystem::temp_directory_path() / "sandslider_test_scene_load.toml";
  {
    std::ofstream out(path);
    out << "[grains]\ndiameter_mm = 0.6\n[slider]\nlength_mm = 24\nmass_g = 0.05\n";
  }
  const Scene s = ss::load_scene(path.string(), {"slider.push_dy_mm=-10"});
  std::filesystem::remove(path);
  EXPECT_EQ(s.path, path.string());
  EXPECT_EQ(s.name, "sandslider_test_scene_load");
  EXPECT_DOUBLE_EQ(s.grains.diameter_m, 0.6e-3);
  EXPECT_TRUE(s.slider.enabled);
  EXPECT_DOUBLE_EQ(s.slider.length_m, 24e-3);
  EXPECT_DOUBLE_EQ(s.slider.push_dy_m, -10e-3);
  EXPECT_NEAR(s.pressure_Pa(), 0.05e-3 * 9.81 / (24e-3 * 0.6e-3), 1e-9);
}

TEST(SceneLoad, MissingFile) {
  const std::string path = "/nonexistent/dir/missing_scene.toml";
  try {
    ss::load_scene(path);
    FAIL() << "no SceneError";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.file, path);
    EXPECT_EQ(std::string(e.what()), path + ": cannot open scene file: No such file or directory");
  }
}

// docs/scenes.md has one table row per registry key, with its unit and default: the doc cannot
// silently fall behind the loader.
TEST(SceneDocs, EveryRegistryKeyIsDocumented) {
  const auto docs = ss::scene_key_docs();
  ASSERT_GT(docs.size(), 50u);
  std::ifstream in(std::string(SANDSLIDER_SOURCE_DIR) + "/docs/scenes.md");
  ASSERT_TRUE(in) << "docs/scenes.md missing";
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string md = buf.str();
  for (const auto& d : docs) {
    const std::string row = "| `" + d.key + "` | " + (d.unit.empty() ? "-" : d.unit) + " | `" +
                            d.default_value + "` |";
    EXPECT_TRUE(mentions(md, row)) << "regenerate the row of " << d.key;
  }
  // The example scene in the doc is a valid scene.
  const auto begin = md.find("```toml\n");
  ASSERT_NE(begin, std::string::npos);
  const auto end = md.find("```", begin + 8);
  ASSERT_NE(end, std::string::npos);
  const Scene ex = parse_scene(md.substr(begin + 8, end - begin - 8), "docs/scenes.md");
  EXPECT_EQ(ex.name, "paper_l48_m015");
  EXPECT_TRUE(ex.slider.enabled);
}

// Every numeric key has a physical upper bound as well as a lower one: no value can ask for a
// bed, a step count or a picture that no machine holds, or overflow a conversion to an integer.
// A key added without both bounds fails here.
TEST(SceneKeys, EveryNumericKeyIsBoundedOnBothSides) {
  for (const auto& d : ss::scene_key_docs()) {
    const bool numeric = d.valid.find("any finite") != std::string::npos || d.valid.find('>') != std::string::npos ||
                         d.valid.find('<') != std::string::npos || d.valid.find('[') == 0 || d.valid.find('(') == 0 ||
                         d.valid.rfind("integer", 0) == 0;
    if (!numeric) continue;
    EXPECT_TRUE((d.valid.find('[') != std::string::npos || d.valid.find('(') != std::string::npos) &&
                d.valid.find(',') != std::string::npos)
        << d.key << ": valid " << d.valid << " is not an interval with two finite ends";
    EXPECT_EQ(d.valid.find("inf"), std::string::npos) << d.key << ": " << d.valid;
  }
  // the bounds are enforced, with the key, the value and the interval in the message
  const std::pair<const char*, const char*> beyond[] = {
      {"bed.length_mm=1e9", "[bed] length_mm = 1000000000: must be in (0, 1000000] (mm)"},
      {"bed.thickness_mm=1e300", "[bed] thickness_mm = 1e+300: must be in (0, 10000] (mm)"},
      {"run.threads=1000000", "[run] threads = 1000000: must be in [1, 1024]"},
      {"output.width_px=200000", "[output] width_px = 200000: must be in [1, 16384] (px)"},
      {"run.max_overlap_fraction=2", "[run] max_overlap_fraction = 2: must be in (0, 1]"},
      {"drive.speed_mm_s=1e7", "[drive] speed_mm_s = 10000000: must be in [0, 1000000] (mm/s)"},
      {"slider.push_dx_mm=-1e7", "[slider] push_dx_mm = -10000000: must be in [-1000000, 1000000] (mm)"},
  };
  for (const auto& [set, msg] : beyond) {
    try {
      (void)parse_scene("[slider]\n", kOrigin, {set});
      ADD_FAILURE() << set << " was accepted";
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find(msg), std::string::npos) << e.what();
    }
  }
}

// Work that needs more memory than any machine has is refused at load time, naming the key that
// asks for it (the one furthest from its default).
TEST(SceneKeys, ABedOrSignalsBeyondMemoryAreRefusedNamingTheKey) {
  const std::pair<std::vector<std::string>, const char*> cases[] = {
      {{"grains.diameter_mm=1e-5"}, "[grains] diameter_mm = 1e-05: the bed would hold"},
      {{"bed.floor_diameter_ratio=1e-12"}, "[bed] floor_diameter_ratio = 1e-12: the bed would hold"},
      {{"bed.length_mm=1e6", "bed.thickness_mm=1e4"}, "[bed] length_mm = 1000000: the bed would hold"},
      {{"bed.length_mm=1e3", "bed.thickness_mm=1e4", "grains.diameter_mm=0.001"}, "[grains] diameter_mm = 0.001"},
      {{"run.signal_every_mm=1e-12"}, "[run] signal_every_mm = 1e-12: the run would keep 1e+14 signal rows"},
      {{"output.frames_every_mm=1e-6"}, "[output] frames_every_mm = 1e-06: the run would write 1e+08 frames"},
      {{"output.recording_every_mm=1e-6"}, "[output] recording_every_mm = 1e-06: the run would record 1e+08 frames"},
  };
  for (const auto& [sets, msg] : cases) {
    try {
      (void)parse_scene("[slider]\n", kOrigin, sets);
      ADD_FAILURE() << sets[0] << " was accepted";
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find(msg), std::string::npos) << e.what();
    }
  }
  // the defaults and the shipped scale (a 3 m bed) pass
  EXPECT_NO_THROW((void)parse_scene("[slider]\n", kOrigin, {"bed.length_mm=3000"}));
}

TEST(SceneDocs, KeysAreUniqueAndDefaultsParse) {
  const auto docs = ss::scene_key_docs();
  for (size_t i = 0; i < docs.size(); ++i)
    for (size_t j = i + 1; j < docs.size(); ++j) EXPECT_NE(docs[i].key, docs[j].key);
  // Setting every key to its documented default changes nothing (except name and path).
  std::vector<std::string> sets;
  for (const auto& d : docs)
    if (d.key != "scene.name" && d.key != "bed.cache_dir" && d.key.rfind("slider.", 0) != 0)
      sets.push_back(d.key + "=" + d.default_value);
  const Scene s = parse_scene("", kOrigin, sets);
  const Scene def;
  EXPECT_DOUBLE_EQ(s.grains.diameter_m, def.grains.diameter_m);
  EXPECT_NEAR(s.contact.kt_over_kn, def.contact.kt_over_kn, 1e-6);
  EXPECT_DOUBLE_EQ(s.run.dt_over_tc, def.run.dt_over_tc);
  EXPECT_EQ(s.output.layers, def.output.layers);
  EXPECT_EQ(s.output.width_px, def.output.width_px);
}

}  // namespace
