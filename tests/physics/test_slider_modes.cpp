// The slider's modes against analytic mechanics, on a slider in a world without grains (gravity,
// the drive and a kick are the only forces), and the force profile (output.force_profile) on the
// small slider scene: its places, its sum against the weight, a resumed run, and that asking for it
// changes nothing of the run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dem_fixtures.h"
#include "physics/analysis/force_profile.h"
#include "physics/experiment/experiment.h"
#include "physics/tools/slider.h"

namespace {

using ss_test::cached_bed_options;

ss::Scene slider_scene(const std::vector<std::string>& set) {
  return ss::parse_scene(ss_test::kSmallSliderScene, "modes_test", set);
}

// A slider alone in a world: placed at height y_m, the drive started (its spring pulls
// horizontally at the plate middle), stepped `steps` times by dt with the tool's own halves.
struct Lone {
  ss::Scene scene;
  std::unique_ptr<ss::World> world;
  std::unique_ptr<ss::Slider> slider;
  explicit Lone(std::vector<std::string> set) {
    set.push_back("window.enabled=false");
    scene = slider_scene(set);
    world = std::make_unique<ss::World>(scene);
    slider = std::make_unique<ss::Slider>(scene, scene.contact);
    slider->set_state(*world, 0.02, 0.01, 0.0, 0.0, 0.0, 0.0);
    slider->start_drive(scene.drive.speed_m_s);
  }
  void step(int steps, double dt) {
    for (int k = 0; k < steps; ++k) {
      slider->first_half(*world, dt);
      slider->forces(*world, dt);
      slider->second_half(*world, dt);
    }
  }
  double energy() const {
    const ss::Slider& s = *slider;
    return s.kinetic_energy_J() + s.potential_energy_J(9.81);
  }
};

constexpr double kDt = 1e-5, kG = 9.81;

// y_locked: the plate middle slides on a vertical line. With the centre of mass b ahead of it,
// gravity turns the slider nose down about that point: alpha(0) = -m g b / (I + m b^2) at rest,
// y never moves, and the line's force does no work (the energy stays).
TEST(SliderModes, YLockedHoldsTheHeightWhileGravityTurnsAnOffsetCentreOfMass) {
  Lone a({"slider.mode=y_locked", "slider.com_dx_mm=2", "drive.speed_mm_s=0", "drive.spring_N_per_m=1e-9"});
  ss::Slider& s = *a.slider;
  const double y0 = s.y, e0 = a.energy(), b = 2e-3, m = s.mass(), I = s.inertia();
  const double alpha0 = -m * kG * b / (I + m * b * b);
  a.step(100, kDt);  // 1 ms: theta ~ 1e-3 rad
  const double t = 100 * kDt;
  EXPECT_EQ(s.y, y0);
  EXPECT_NEAR(s.theta / (0.5 * alpha0 * t * t), 1.0, 1e-3);
  EXPECT_NEAR(s.vy, b * std::cos(s.theta) * s.omega, 1e-15);
  // a swing to tens of degrees: still at y0, the energy kept to the integrator's accuracy
  a.step(3000, kDt);
  EXPECT_EQ(s.y, y0);
  EXPECT_LT(s.theta, -0.3);
  EXPECT_NEAR(a.energy(), e0, 1e-4 * m * kG * b);
}

// A kick on the spatula tip (centre of mass at the plate middle): y_locked turns as the free slider
// does, theta'' = -x_tip f / I, and stays at its height; the free slider falls by (g + f/m) t^2 / 2,
// rotation_locked falls the same without turning.
TEST(SliderModes, AKickTurnsYLockedAndFreeAlikeAndOnlyTheFreeAndRotationLockedFall) {
  const int n = 200;
  const double t = n * kDt;
  struct Out {
    double y, theta, y0;
  };
  auto kicked = [&](const char* mode) {
    Lone a({std::string("slider.mode=") + mode, "kick.at_mm=[1e-9]", "kick.force_over_mg=5", "drive.speed_mm_s=40",
            "drive.spring_N_per_m=1e-9"});
    const double y0 = a.slider->y;
    a.step(n, kDt);
    return Out{a.slider->y, a.slider->theta, y0};
  };
  Lone probe({"kick.at_mm=[1e-9]"});
  const double m = probe.slider->mass(), I = probe.slider->inertia(), f = 5 * m * kG;
  const double alpha = -probe.slider->kick_bx() * f / I;
  const double fall = -0.5 * (kG + f / m) * t * t;
  const Out yl = kicked("y_locked"), fr = kicked("free"), rl = kicked("rotation_locked");
  EXPECT_EQ(yl.y, yl.y0);
  EXPECT_NEAR(yl.theta / (0.5 * alpha * t * t), 1.0, 0.02);
  EXPECT_NEAR(fr.theta / (0.5 * alpha * t * t), 1.0, 0.02);
  EXPECT_NEAR((fr.y - fr.y0) / fall, 1.0, 0.02);
  EXPECT_EQ(rl.theta, 0.0);
  EXPECT_NEAR((rl.y - rl.y0) / fall, 1.0, 0.02);
}

// Before the drive, y_locked rests like a free slider (y0 is where it settled on the bed).
TEST(SliderModes, YLockedIsFreeUntilTheDriveStarts) {
  ss::Scene s = slider_scene({"slider.mode=y_locked", "window.enabled=false"});
  ss::World w(s);
  ss::Slider sl(s, s.contact);
  sl.set_state(w, 0.02, 0.01, 0.0, 0.0, 0.0, 0.0);
  for (int k = 0; k < 100; ++k) {
    sl.first_half(w, kDt);
    sl.forces(w, kDt);
    sl.second_half(w, kDt);
  }
  EXPECT_NEAR(sl.y - 0.01, -0.5 * kG * 1e-6, 1e-9);
  EXPECT_FALSE(sl.y_held());
}

TEST(ForceProfile, PlacesRunFromTheFrontCornerAlongTheSpatulaAndThePlate) {
  const ss::Scene s = slider_scene({"slider.front_angle_deg=60", "slider.lid=true"});
  const auto disks = ss::slider_geometry(s);
  const auto places = ss::profile_places(disks, s);
  ASSERT_EQ(places.size(), disks.size());
  const double a = 60 * M_PI / 180, l = s.slider.length_m;
  int corners = 0;
  double last_plate = -1;
  for (size_t k = 0; k < disks.size(); ++k) {
    const auto& p = places[k];
    EXPECT_NEAR(std::hypot(p.nx, p.ny), 1.0, 1e-12) << k;
    if (p.part == "corner") {
      ++corners;
      EXPECT_NEAR(disks[k].bx, 0.5 * l, 1e-12);
      EXPECT_EQ(p.s_m, 0.0);
    } else if (p.part == "spatula") {
      EXPECT_NEAR(p.s_m, std::hypot(disks[k].bx - 0.5 * l, disks[k].by), 1e-12);
      // normal across the spatula, pointing back into the slider
      EXPECT_NEAR(p.nx * std::cos(a) + p.ny * std::sin(a), 0.0, 1e-12);
      EXPECT_LT(p.nx, 0.0);
    } else if (p.part == "plate") {
      EXPECT_NEAR(p.s_m, 0.5 * l - disks[k].bx, 1e-12);
      EXPECT_EQ(p.ny, 1.0);
      last_plate = std::max(last_plate, p.s_m);
    } else if (p.part == "lid") {
      EXPECT_LT(p.ny, -0.9);  // grains on the lid push down
    }
  }
  EXPECT_EQ(corners, 1);
  EXPECT_NEAR(last_plate, l, 1e-12);  // the rear corner is the plate's far end
}

// Over a rotation-locked drive the grains carry the slider's weight: the mean vertical forces on
// the disks add up to m g (up to the mean vertical acceleration over the stretch, tiny here).
TEST(ForceProfile, TheMeanForcesCarryTheWeightAndAskingForThemChangesNothing) {
  const std::vector<std::string> base = {"slider.mode=rotation_locked", "run.distance_mm=3"};
  std::vector<std::string> with = base;
  with.insert(with.end(), {"output.force_profile=true", "output.force_profile_from_mm=1"});
  ss::Experiment ex(slider_scene(with));
  ex.prepare(cached_bed_options(), nullptr);
  const ss::ExperimentResult r = ex.run(nullptr);
  ASSERT_FALSE(r.force_profile.empty());
  double fy = 0, normal_bottom = 0;
  for (const auto& row : r.force_profile) {
    fy += row.mean_fy_body_N;
    if (row.place.part == "plate" || row.place.part == "corner") normal_bottom += row.mean_normal_N;
    EXPECT_GT(row.samples, 10000u);
    EXPECT_GE(row.std_normal_N, 0.0);
  }
  const double mg = ex.slider().mass() * 9.81;
  EXPECT_NEAR(fy / mg, 1.0, 0.02);
  EXPECT_GT(normal_bottom / mg, 0.8);  // the plate carries it (no heap on the spatula yet)
  EXPECT_EQ(r.summary.at("force_profile_samples").get<uint64_t>(), r.force_profile.front().samples);

  ss::Experiment plain(slider_scene(base));
  plain.prepare(cached_bed_options(), nullptr);
  const ss::ExperimentResult p = plain.run(nullptr);
  ASSERT_EQ(p.signals.size(), r.signals.size());
  for (size_t k = 0; k < p.signals.size(); ++k) {
    EXPECT_EQ(p.signals[k].y_minus_y0_m, r.signals[k].y_minus_y0_m) << k;
    EXPECT_EQ(p.signals[k].pull_force_N, r.signals[k].pull_force_N) << k;
  }
  EXPECT_TRUE(p.force_profile.empty());

  // stopped half way, checkpointed and resumed: the same profile to the last bit
  ss::Experiment half(slider_scene(with));
  half.prepare(cached_bed_options(), nullptr);
  half.set_stop_at_step(12000);
  (void)half.run(nullptr);
  ASSERT_TRUE(half.interrupted());
  const std::string cp = ss_test::temp_path("profile-checkpoint");
  half.save_checkpoint(cp, {});
  auto resumed = ss::Experiment::resume(slider_scene(with), cp);
  const ss::ExperimentResult q = resumed->run(nullptr);
  std::remove(cp.c_str());
  ASSERT_EQ(q.force_profile.size(), r.force_profile.size());
  for (size_t k = 0; k < q.force_profile.size(); ++k) {
    EXPECT_EQ(q.force_profile[k].mean_normal_N, r.force_profile[k].mean_normal_N) << k;
    EXPECT_EQ(q.force_profile[k].std_normal_N, r.force_profile[k].std_normal_N) << k;
    EXPECT_EQ(q.force_profile[k].samples, r.force_profile[k].samples) << k;
  }
}

}  // namespace
