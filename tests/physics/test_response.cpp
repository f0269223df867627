// Kick responses (physics/analysis/response.h): the growth per cycle and the wavelength recovered from
// synthetic damped, sustained and growing oscillations with noise, and a kick on a small scene
// that changes the slider's response while a scene without kicks runs the very same bits.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "dem_fixtures.h"
#include "physics/analysis/energy.h"
#include "physics/experiment/experiment.h"
#include "physics/analysis/response.h"

namespace {

// A damped (sigma < 0), sustained (0) or growing (> 0) oscillation of wavelength lambda, starting
// at x0 from a kick-like dip, with a trend and deterministic noise of rms `noise`, sampled every dx.
ss::Signal oscillation(double sigma, double lambda, double amp, double noise, double x0 = 0.0, double len = 0.6,
                       double dx = 0.25e-3, uint64_t seed = 7) {
  ss::Signal s;
  s.dx_m = dx;
  const size_t n = static_cast<size_t>(len / dx);
  uint64_t st = seed;
  auto uniform = [&] {
    st = st * 6364136223846793005ULL + 1442695040888963407ULL;
    return double(st >> 11) / double(1ULL << 53);
  };
  for (size_t i = 0; i < n; ++i) {
    const double x = i * dx;
    double v = 0.01 + 0.002 * x;
    if (x >= x0) v += -amp * std::exp(sigma * (x - x0) / lambda) * std::sin(2 * M_PI * (x - x0) / lambda);
    // noise: a sum of uniforms (near Gaussian), rms `noise`
    double e = 0;
    for (int k = 0; k < 12; ++k) e += uniform();
    v += noise * (e - 6.0);
    s.v.push_back(v);
  }
  return s;
}

ss::ResponseOptions options(double floor) {
  ss::ResponseOptions o;
  o.smoothing_m = 6e-3;
  o.noise_floor = floor;
  return o;
}

TEST(KickResponse, RecoversTheGrowthAndWavelengthOfADampedOscillation) {
  const double lambda = 60e-3;
  for (uint64_t seed : {1, 2, 3}) {
    const ss::Signal s = oscillation(-0.5, lambda, 1.0, 0.02, 0.05, 0.6, 0.25e-3, seed);
    const ss::Response r = ss::fit_response(s, 0.05, 0.05 + 10 * 12e-3, options(0.1));
    ASSERT_GE(r.swings, 3) << r.reason;
    EXPECT_NEAR(r.growth_per_cycle, -0.5, 0.12) << r.reason;
    EXPECT_TRUE(std::isfinite(r.growth_err));
    EXPECT_LT(std::fabs(r.growth_per_cycle + 0.5), 3 * r.growth_err + 0.05);
    EXPECT_NEAR(r.wavelength_m / lambda, 1.0, 0.05);
    EXPECT_FALSE(r.upper_bound);
  }
}

TEST(KickResponse, SustainedAndGrowingOscillationsHaveNonNegativeGrowth) {
  const double lambda = 50e-3;
  const ss::Response flat = ss::fit_response(oscillation(0.0, lambda, 1.0, 0.02), 0.0, 0.3, options(0.1));
  EXPECT_EQ(flat.swings, 6);  // max_swings: three cycles
  EXPECT_NEAR(flat.growth_per_cycle, 0.0, 0.05);
  EXPECT_NEAR(flat.wavelength_m / lambda, 1.0, 0.05);
  // a sustained response settles to its own swing
  EXPECT_NEAR(flat.late_swing / flat.first_swing, 1.0, 0.1);
  const ss::Response grow = ss::fit_response(oscillation(0.3, lambda, 0.3, 0.01), 0.0, 0.3, options(0.05));
  EXPECT_NEAR(grow.growth_per_cycle, 0.3, 0.08) << grow.reason;
  EXPECT_GT(grow.growth_per_cycle, 0.0);
}

TEST(KickResponse, NoiseBelowTheFloorMakesNoSwingAndAQuickDecayGivesABound) {
  // noise alone, well below the floor: no extrema, no growth
  const ss::Response quiet = ss::fit_response(oscillation(0.0, 50e-3, 0.0, 0.01), 0.0, 0.3, options(0.2));
  EXPECT_EQ(quiet.swings, 0);
  EXPECT_TRUE(std::isnan(quiet.growth_per_cycle));
  // damped by e^-4 per cycle: the second swing is below the floor, sigma is bounded from above
  const ss::Response fast = ss::fit_response(oscillation(-4.0, 50e-3, 1.0, 0.005, 0.02), 0.02, 0.3, options(0.1));
  ASSERT_EQ(fast.swings, 1) << fast.reason;
  EXPECT_TRUE(fast.upper_bound);
  EXPECT_NEAR(fast.growth_per_cycle, 2 * std::log(0.1 / fast.first_swing), 1e-12);
  EXPECT_GT(fast.growth_per_cycle, -4.0);  // a bound above the truth
  EXPECT_EQ(fast.late_swing, 0.0);          // it ends in the noise
}

TEST(KickResponse, MeanGrowthIsTheSpreadOverTheResponses) {
  ss::Response a, b, c, none;
  a.growth_per_cycle = -0.2;
  b.growth_per_cycle = -0.4;
  c.growth_per_cycle = -0.6;
  a.growth_err = 0.1;
  const ss::GrowthMean m = ss::mean_growth({a, b, none, c});
  EXPECT_EQ(m.n, 3);
  EXPECT_NEAR(m.mean, -0.4, 1e-12);
  EXPECT_NEAR(m.err, 0.2 / std::sqrt(3.0), 1e-12);
  const ss::GrowthMean one = ss::mean_growth({a, none});
  EXPECT_EQ(one.n, 1);
  EXPECT_DOUBLE_EQ(one.err, 0.1);
  EXPECT_THROW(ss::fit_response(oscillation(0, 0.05, 1, 0), 0, 0.1, options(0.0)), std::invalid_argument);
}

// The small slider scene of dem_fixtures.h with 12 mm of drive (the kick at 4 mm).
ss::Scene kicked_scene(std::vector<std::string> set) {
  set.insert(set.begin(), "run.distance_mm=12");
  return ss::parse_scene(ss_test::kSmallSliderScene, "kick", set);
}

ss::ExperimentResult run_scene(const std::vector<std::string>& set, ss::EnergyReport* e = nullptr) {
  ss::Experiment ex(kicked_scene(set));
  ex.prepare(ss_test::cached_bed_options(), nullptr);
  ss::ExperimentResult r = ex.run(nullptr);
  if (e) *e = ex.energy_account()->report(ex.world(), &ex.slider());
  return r;
}

TEST(KickResponse, AKickTipsTheSliderAndNoKickChangesNothing) {
  const ss::ExperimentResult plain = run_scene({});
  const ss::ExperimentResult empty = run_scene({"kick.at_mm=[]", "kick.force_over_mg=5"});
  ASSERT_EQ(plain.signals.size(), empty.signals.size());
  for (size_t i = 0; i < plain.signals.size(); ++i) {
    ASSERT_EQ(plain.signals[i].theta_rad, empty.signals[i].theta_rad) << i;
    ASSERT_EQ(plain.signals[i].y_minus_y0_m, empty.signals[i].y_minus_y0_m) << i;
  }
  ss::EnergyReport e;
  const ss::ExperimentResult kicked = run_scene({"kick.at_mm=[4]", "kick.force_over_mg=3", "kick.duration_ms=20"}, &e);
  // the same until the kick, then nose down: the lowest pitch within 2 mm after the kick is lower
  double min_plain = 1e9, min_kick = 1e9;
  for (size_t i = 0; i < kicked.signals.size(); ++i) {
    const auto& k = kicked.signals[i];
    if (k.drive_x_m < 3.9e-3) {
      ASSERT_EQ(k.theta_rad, plain.signals[i].theta_rad) << "before the kick, row " << i;
    }
    if (k.drive_x_m >= 4e-3 && k.drive_x_m < 6e-3) {
      min_kick = std::min(min_kick, k.theta_rad);
      min_plain = std::min(min_plain, plain.signals[i].theta_rad);
    }
  }
  EXPECT_LT(min_kick, min_plain - 0.2 * M_PI / 180.0);
  // summary.json: the start and the kick, each fitted
  const auto& k = kicked.summary["kick"];
  ASSERT_EQ(k["responses"].size(), 2u);
  EXPECT_EQ(k["responses"][0]["kind"], "start");
  EXPECT_EQ(k["responses"][1]["kind"], "kick");
  EXPECT_NEAR(k["responses"][1]["at_mm"].get<double>(), 4.0, 1e-9);
  EXPECT_EQ(k["kicks"].get<int>(), 1);
  for (const char* key : {"growth_per_cycle", "growth_err", "wavelength_mm", "lambda_over_l", "cycles"})
    EXPECT_TRUE(k.contains(key)) << key;
  // the kick's work is in the energy account, which still closes
  EXPECT_LT(std::fabs(e.relative_error), 0.03) << "imposed (kick) work " << e.imposed_work_J << " J";
  EXPECT_GT(std::fabs(e.imposed_work_J), 0.0);
}

TEST(KickResponse, KickKeysAreCheckedAgainstTheTrack) {
  EXPECT_THROW(kicked_scene({"kick.at_mm=[4, 3]"}), ss::SceneError);
  EXPECT_THROW(kicked_scene({"kick.at_mm=[12]"}), ss::SceneError);
  EXPECT_THROW(kicked_scene({"kick.at_mm=[-1]"}), ss::SceneError);
  EXPECT_THROW(kicked_scene({"kick.at_mm=[a]"}), ss::SceneError);
  EXPECT_THROW(kicked_scene({"kick.force_over_mg=0"}), ss::SceneError);
  EXPECT_THROW(kicked_scene({"kick.duration_ms=-1"}), ss::SceneError);
  const ss::Scene s = kicked_scene({"kick.at_mm=2,5.5"});
  ASSERT_EQ(s.kick.at_m.size(), 2u);
  EXPECT_DOUBLE_EQ(s.kick.at_m[1], 5.5e-3);
  try {
    kicked_scene({"kick.at_mm=[4, 3]"});
  } catch (const ss::SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("[kick] at_mm = [4, 3]"), std::string::npos) << e.what();
  }
}

}  // namespace
