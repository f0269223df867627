// Known-answer tests of the wake analysis (physics/analysis/analysis.h). Deterministic: fixed seeds.
#include "physics/analysis/analysis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <stdexcept>
#include <tuple>

namespace {

using ss::AnalysisOptions;
using ss::Signal;
using ss::WakeAnalysis;

constexpr double kPi = std::numbers::pi;
constexpr double d = 0.5e-3;  // grain diameter, m

Signal sample(double x0, double dx, double length, const std::function<double(double)>& f) {
  Signal s{x0, dx, {}};
  const auto n = static_cast<std::size_t>(std::floor(length / dx)) + 1;
  s.v.reserve(n);
  for (std::size_t i = 0; i < n; ++i) s.v.push_back(f(s.x(i)));
  return s;
}

void add_white_noise(Signal& s, double sigma, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, sigma);
  for (double& v : s.v) v += n(rng);
}

AnalysisOptions team_options() { return AnalysisOptions::for_grain_diameter(d); }

// ---------------------------------------------------------------- preprocessing

TEST(AnalysisSmoothing, MovingAverageKeepsLinesAndKillsItsOwnWavelength) {
  const double dx = d / 4;
  Signal line = sample(0, dx, 200 * d, [](double x) { return 3.0 + 2.0 * x; });
  Signal sm = ss::moving_average(line, 5 * d);
  ASSERT_EQ(sm.size(), line.size());
  for (std::size_t i = 20; i + 20 < sm.size(); ++i) EXPECT_NEAR(sm.v[i], line.v[i], 1e-12);
  // A sine whose wavelength equals the window (21 samples) averages to ~0.
  const double w = 21 * dx;
  Signal sine = sample(0, dx, 400 * d, [&](double x) { return std::sin(2 * kPi * x / w); });
  Signal z = ss::moving_average(sine, 5 * d);
  for (std::size_t i = 20; i + 20 < z.size(); ++i) EXPECT_NEAR(z.v[i], 0.0, 1e-9);
}

TEST(AnalysisSmoothing, GaussianHasTheVarianceOfTheBoxcar) {
  const double dx = d / 10;
  Signal spike{0, dx, std::vector<double>(2001, 0.0)};
  spike.v[1000] = 1.0;
  const Signal g = ss::gaussian_smooth(spike, 5 * d);
  double sum = 0, var = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    sum += g.v[i];
    var += g.v[i] * std::pow(g.x(i) - spike.x(1000), 2);
  }
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_NEAR(std::sqrt(var / sum), 5 * d / std::sqrt(12.0), 0.02 * 5 * d / std::sqrt(12.0));
}

TEST(AnalysisDetrend, RemovesAnExactLine) {
  Signal s = sample(0.1, 1e-4, 0.3, [](double x) { return -0.7 + 0.02 * x; });
  const ss::LineFit f = ss::fit_line(s);
  EXPECT_NEAR(f.slope, 0.02, 1e-10);
  EXPECT_NEAR(f.intercept, -0.7, 1e-10);
  for (double v : ss::detrend_linear(s).v) EXPECT_NEAR(v, 0.0, 1e-12);
}

TEST(AnalysisResample, LinearWhereSparseBinMeanWhereDense) {
  // Sparse, unordered: exact for a line.
  std::vector<double> x{0.3, 0.0, 0.1, 0.7, 1.0}, v;
  for (double xi : x) v.push_back(1 + 2 * xi);
  Signal s = ss::resample_uniform(x, v, 0.05);
  EXPECT_DOUBLE_EQ(s.x0_m, 0.0);
  ASSERT_EQ(s.size(), 21u);
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_NEAR(s.v[i], 1 + 2 * s.x(i), 1e-12);
  // Dense, noisy (a rear-corner trajectory recorded every step): bins average the noise.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> xd, vd;
  for (int i = 0; i < 200000; ++i) {
    xd.push_back(i * 1e-6);
    vd.push_back(std::sin(2 * kPi * xd.back() / 0.05) + n(rng));
  }
  Signal r = ss::resample_uniform(xd, vd, 1e-3);
  ASSERT_EQ(r.size(), 200u);
  double err = 0;
  for (std::size_t i = 1; i + 1 < r.size(); ++i)
    err = std::max(err, std::abs(r.v[i] - std::sin(2 * kPi * r.x(i) / 0.05)));
  EXPECT_LT(err, 0.2);  // 1000 samples per bin: noise 1/sqrt(1000) = 0.03
  // Explicit range, NaN skipped.
  Signal e = ss::resample_uniform({0.0, 0.5, NAN, 1.0}, {0.0, 1.0, 5.0, 2.0}, 0.25, 0.25, 0.75);
  ASSERT_EQ(e.size(), 3u);
  EXPECT_NEAR(e.v[0], 0.5, 1e-12);
  EXPECT_NEAR(e.v[2], 1.5, 1e-12);
  EXPECT_THROW(ss::resample_uniform({0.0}, {1.0}, 0.1), std::invalid_argument);
  EXPECT_THROW(ss::resample_uniform({0.0, 1.0}, {1.0}, 0.1), std::invalid_argument);
  EXPECT_THROW(ss::resample_uniform({0.0, 1.0}, {1.0, 2.0}, 0.0), std::invalid_argument);
}

TEST(AnalysisHelpers, SliceSteadyPartAndMeanOver) {
  Signal s = sample(1.0, 0.01, 1.0, [](double x) { return x; });  // x in [1, 2]
  EXPECT_NEAR(ss::mean_over(s, 1.2, 1.4), 1.3, 1e-12);
  EXPECT_TRUE(std::isnan(ss::mean_over(s, 3.0, 4.0)));
  Signal st = ss::steady_part(s, 0.25, 0.1);
  EXPECT_NEAR(st.x0_m, 1.25, 1e-12);
  EXPECT_NEAR(st.x_last(), 1.9, 1e-12);
  EXPECT_NEAR(ss::mean(st), 1.575, 1e-12);
  EXPECT_TRUE(ss::steady_part(s, 0.8, 0.5).empty());
}

TEST(AnalysisAcf, PerfectSineAndItsFirstPeak) {
  const double lam = 37.3;  // samples, not an integer
  std::vector<double> v(2000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::sin(2 * kPi * i / lam);
  const auto r = ss::autocorrelation(v, 1000);
  EXPECT_NEAR(r[0], 1.0, 1e-12);
  for (double x : r) EXPECT_LE(std::abs(x), 1.0 + 1e-12);
  const ss::AcfPeak p = ss::first_acf_peak(r);
  ASSERT_TRUE(p.found);
  EXPECT_NEAR(p.lag, lam, 0.05);
  EXPECT_NEAR(p.min_lag, lam / 2, 1.0);
  EXPECT_GT(p.height, 0.99);
}

TEST(AnalysisPeriodogram, FindsTheSinePeak) {
  Signal s = sample(0, 1e-4, 1.0, [](double x) { return std::cos(2 * kPi * x / 0.0613); });
  EXPECT_NEAR(ss::periodogram_peak_wavelength(s, 0.005, 0.5), 0.0613, 0.0613 * 0.005);
}

// ---------------------------------------------------------------- the wake

// The brief's reference case: lambda = 5 l with l = 24 d, a = 0.02 l, white noise, a trend.
TEST(AnalyseWake, SinePlusNoisePlusTrend) {
  const double lam = 120 * d, a = 0.48 * d;
  Signal s = sample(0, d / 4, 20 * lam, [&](double x) {
    return a * std::sin(2 * kPi * x / lam + 0.4) + 0.01 * x + 2e-4;
  });
  add_white_noise(s, 0.2 * a, 42);
  const WakeAnalysis w = ss::analyse_wake(s, team_options());
  ASSERT_TRUE(w.has_wavelength) << w.reason;
  EXPECT_NEAR(w.wavelength_m, lam, 0.02 * lam);
  EXPECT_NEAR(w.amplitude_m, a, 0.05 * a);
  EXPECT_NEAR(w.amplitude_rms_m, a, 0.05 * a);
  EXPECT_GT(w.periodicity, 0.7);
  EXPECT_FALSE(w.stable) << w.reason;
  EXPECT_TRUE(w.wavelength_consistent);
  EXPECT_NEAR(w.wavelength_periodogram_m, lam, 0.03 * lam);
  EXPECT_NEAR(w.wavelength_cycles_m, lam, 0.02 * lam);
  EXPECT_GE(w.cycles, 17);
  EXPECT_LE(w.cycles, 19);
  EXPECT_GT(w.wavelength_err_m, 0.0);
  EXPECT_LT(w.wavelength_err_m, 0.02 * lam);
  EXPECT_LT(w.amplitude_err_m, 0.05 * a);
  EXPECT_NEAR(w.trend_slope, 0.01, 1e-3);
  EXPECT_NEAR(w.skip_start_used_m, lam, 0.02 * lam);  // auto: one wavelength dropped
  EXPECT_NEAR(w.steady_from_m, w.skip_start_used_m, d);
}

class WavelengthAndSampling : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(WavelengthAndSampling, RecoversLambdaAndAmplitude) {
  const auto [lam_over_d, dx_over_d] = GetParam();
  const double lam = lam_over_d * d, a = 0.5 * d;
  Signal s = sample(0.013, dx_over_d * d, 15 * lam,
                    [&](double x) { return a * std::cos(2 * kPi * x / lam) - 3e-3 * x; });
  // The bed's roughness is a property of the surface, not of the sampling: the same noise per
  // unit length (per-sample sigma ~ 1/sqrt(dx)), 0.05 a per sample at dx = d/4.
  add_white_noise(s, 0.05 * a * std::sqrt(0.25 / dx_over_d), 1234);
  AnalysisOptions o = team_options();
  o.skip_end_m = 0.3 * lam;
  const WakeAnalysis w = ss::analyse_wake(s, o);
  ASSERT_TRUE(w.has_wavelength) << w.reason;
  EXPECT_NEAR(w.wavelength_m, lam, 0.02 * lam);
  EXPECT_NEAR(w.amplitude_m, a, 0.05 * a);
  EXPECT_FALSE(w.stable);
  EXPECT_NEAR(w.steady_to_m, s.x_last() - 0.3 * lam, dx_over_d * d + 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Grid, WavelengthAndSampling,
                         ::testing::Combine(::testing::Values(40.0, 97.0, 250.0, 600.0),
                                            ::testing::Values(0.1, 0.25, 0.7)));

// The paper's signals are anharmonic: a slow rise and a sharp drop, and narrow bumps.
TEST(AnalyseWake, SawtoothGivesItsPeriod) {
  const double lam = 150 * d, a = 0.6 * d;
  Signal s = sample(0, d / 5, 12 * lam, [&](double x) {
    const double ph = x / lam - std::floor(x / lam);
    return a * (2 * ph - 1);  // peak-to-trough 2a
  });
  add_white_noise(s, 0.05 * a, 5);
  const WakeAnalysis w = ss::analyse_wake(s, team_options());
  ASSERT_TRUE(w.has_wavelength) << w.reason;
  EXPECT_NEAR(w.wavelength_m, lam, 0.02 * lam);
  EXPECT_NEAR(w.wavelength_periodogram_m, lam, 0.03 * lam);
  EXPECT_NEAR(w.amplitude_m, a, 0.05 * a);  // 5 d smoothing rounds the drop a little
  EXPECT_NEAR(w.amplitude_rms_m, a * std::sqrt(2.0 / 3.0), 0.05 * a);  // sqrt2 rms underestimates
  EXPECT_FALSE(w.stable);
}

TEST(AnalyseWake, NarrowBumpsWithFlatTroughs) {
  // A bump of width 0.3 lambda per period on a flat bed: the mean sits near the troughs.
  const double lam = 110 * d, a = 0.5 * d;
  Signal s = sample(0, d / 4, 14 * lam, [&](double x) {
    const double ph = x / lam - std::floor(x / lam);
    return ph < 0.3 ? 2 * a * std::pow(std::sin(kPi * ph / 0.3), 2) : 0.0;
  });
  add_white_noise(s, 0.05 * a, 77);
  const WakeAnalysis w = ss::analyse_wake(s, team_options());
  ASSERT_TRUE(w.has_wavelength) << w.reason;
  EXPECT_NEAR(w.wavelength_m, lam, 0.02 * lam);
  EXPECT_NEAR(w.amplitude_m, a, 0.05 * a);
  EXPECT_GE(w.cycles, 11);
  EXPECT_FALSE(w.stable);
}

TEST(AnalyseWake, HarmonicsAndWanderingPeriod) {
  // sin + strong second and third harmonics, and each cycle 5 % longer or shorter at random.
  std::mt19937_64 rng(99);
  std::normal_distribution<double> jitter(0.0, 0.05);
  const double lam = 130 * d, a = 0.5 * d, dx = d / 4;
  Signal s{0, dx, {}};
  double x = 0;
  while (x < 25 * lam) {
    const double len = lam * (1 + jitter(rng));
    for (double u = 0; u < len; u += dx) {
      const double p = 2 * kPi * u / len;
      s.v.push_back(a * (std::sin(p) + 0.4 * std::sin(2 * p + 1) + 0.2 * std::sin(3 * p)) / 1.3);
    }
    x += len;
  }
  add_white_noise(s, 0.1 * a, 3);
  const WakeAnalysis w = ss::analyse_wake(s, team_options());
  ASSERT_TRUE(w.has_wavelength) << w.reason;
  EXPECT_NEAR(w.wavelength_m, lam, 0.04 * lam);
  EXPECT_NEAR(w.wavelength_cycles_m, lam, 0.03 * lam);
  EXPECT_NEAR(w.wavelength_std_m, 0.05 * lam, 0.02 * lam);
  EXPECT_FALSE(w.stable);
}

TEST(AnalyseWake, PureNoiseHasNoWavelength) {
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    Signal s = sample(0, d / 4, 3000 * d, [](double) { return 0.0; });
    add_white_noise(s, 0.3 * d, seed);
    // Correlated noise as well (grain-scale roughness, correlation length 2 d).
    if (seed % 2 == 0) {
      const double c = std::exp(-(d / 4) / (2 * d));
      for (std::size_t i = 1; i < s.size(); ++i) s.v[i] = c * s.v[i - 1] + s.v[i];
    }
    const WakeAnalysis w = ss::analyse_wake(s, team_options());
    EXPECT_FALSE(w.has_wavelength) << "seed " << seed << " lambda " << w.wavelength_m;
    EXPECT_TRUE(std::isnan(w.wavelength_m));
    EXPECT_LT(w.periodicity, 0.3) << "seed " << seed;
    EXPECT_TRUE(w.stable) << "seed " << seed;
    EXPECT_NE(w.reason.find("periodicity"), std::string::npos) << w.reason;
    EXPECT_GT(w.amplitude_m, 0.0);  // the amplitude of the fluctuations is still reported
  }
}

TEST(AnalyseWake, FloorComparison) {
  Signal floor = sample(0, d / 4, 3000 * d, [](double) { return 0.0; });
  add_white_noise(floor, 0.05 * d, 11);
  // The same roughness as the floor: rms/floor ~ 1, stable however periodic it may look.
  Signal same = floor;
  add_white_noise(same, 1e-9, 12);
  WakeAnalysis w = ss::analyse_wake(same, team_options(), &floor);
  EXPECT_NEAR(w.rms_over_floor, 1.0, 0.01);
  EXPECT_TRUE(w.stable);
  EXPECT_GT(w.floor_amplitude_m, 0.0);
  // Ripples 10x the floor roughness: unstable, rms/floor ~ 10.
  const double lam = 100 * d;
  Signal rip = sample(0, d / 4, 3000 * d, [&](double x) { return 0.3 * d * std::sin(2 * kPi * x / lam); });
  for (std::size_t i = 0; i < rip.size(); ++i) rip.v[i] += floor.v[i];
  w = ss::analyse_wake(rip, team_options(), &floor);
  EXPECT_FALSE(w.stable) << w.reason;
  EXPECT_GT(w.rms_over_floor, 5.0);
  EXPECT_NEAR(w.noise_floor_m, std::max(0.1 * d, 1.5 * w.floor_amplitude_m), 1e-15);
  // Periodic but below the floor's amplitude: a wavelength, yet stable.
  Signal faint = sample(0, d / 4, 3000 * d, [&](double x) { return 0.005 * d * std::sin(2 * kPi * x / lam); });
  for (std::size_t i = 0; i < faint.size(); ++i) faint.v[i] += 0.01 * floor.v[i];
  AnalysisOptions o = team_options();
  o.min_amplitude_m = 0;
  w = ss::analyse_wake(faint, o, &floor);
  EXPECT_TRUE(w.has_wavelength) << w.reason;
  EXPECT_NEAR(w.wavelength_m, lam, 0.02 * lam);
  EXPECT_GT(w.noise_floor_m, w.amplitude_m);
  EXPECT_TRUE(w.stable);
  EXPECT_NE(w.reason.find("noise floor"), std::string::npos) << w.reason;
}

TEST(AnalyseWake, AbsoluteAmplitudeMinimum) {
  const double lam = 100 * d;
  Signal s = sample(0, d / 4, 20 * lam, [&](double x) { return 0.03 * d * std::sin(2 * kPi * x / lam); });
  WakeAnalysis w = ss::analyse_wake(s, team_options());  // min amplitude 0.1 d
  EXPECT_TRUE(w.has_wavelength);
  EXPECT_TRUE(w.stable);
  AnalysisOptions o = team_options();
  o.min_amplitude_m = 0.01 * d;
  w = ss::analyse_wake(s, o);
  EXPECT_FALSE(w.stable) << w.reason;
}

TEST(AnalyseWake, DampedOscillationIsStable) {
  // Oscillations that die out within 2 cycles, then the bed's roughness only.
  const double lam = 120 * d, a = 0.8 * d;
  for (unsigned seed : {21u, 22u, 23u}) {
    Signal s = sample(0, d / 4, 25 * lam, [&](double x) {
      return x < 2 * lam ? a * std::exp(-x / (0.7 * lam)) * std::sin(2 * kPi * x / lam) : 0.0;
    });
    add_white_noise(s, 0.1 * d, seed);
    const WakeAnalysis w = ss::analyse_wake(s, team_options());
    EXPECT_TRUE(w.stable) << "seed " << seed << ": " << w.reason;
    // Also with the transient kept (no skip): the damped burst must not look sustained.
    AnalysisOptions o = team_options();
    o.skip_start_m = 0;
    const WakeAnalysis w0 = ss::analyse_wake(s, o);
    EXPECT_TRUE(w0.stable) << "seed " << seed << " (no skip): " << w0.reason;
  }
}

TEST(AnalyseWake, TooShortHasNoWavelengthAndSaysWhy) {
  const double lam = 120 * d, a = 0.5 * d;
  // Full cycles are counted between up-crossings of the mean, and the one at x = 0 does not
  // count (the signal was never below the mean before it): N.4 periods give N - 1 cycles.
  for (double ncyc : {1.5, 2.5, 3.4, 4.4}) {
    Signal s = sample(0, d / 4, ncyc * lam, [&](double x) { return a * std::sin(2 * kPi * x / lam); });
    AnalysisOptions o = team_options();
    o.skip_start_m = 0;
    const WakeAnalysis w = ss::analyse_wake(s, o);
    if (ncyc < 4) {
      EXPECT_FALSE(w.has_wavelength) << ncyc;
      EXPECT_TRUE(std::isnan(w.wavelength_m));
      EXPECT_TRUE(w.stable);
      EXPECT_NE(w.reason.find("cycle"), std::string::npos) << w.reason;
    } else {
      EXPECT_TRUE(w.has_wavelength) << ncyc << ": " << w.reason;
      EXPECT_NEAR(w.wavelength_m, lam, 0.02 * lam);
    }
  }
  // With the default first-lambda skip, 4.4 periods leave fewer than 3 cycles.
  Signal s = sample(0, d / 4, 4.4 * lam, [&](double x) { return a * std::sin(2 * kPi * x / lam); });
  const WakeAnalysis w = ss::analyse_wake(s, team_options());
  EXPECT_FALSE(w.has_wavelength);
  EXPECT_NE(w.reason.find("cycle"), std::string::npos) << w.reason;
  // Shorter than anything: no crash.
  Signal tiny{0, d, {1.0, 2.0, 3.0}};
  const WakeAnalysis t = ss::analyse_wake(tiny, team_options());
  EXPECT_FALSE(t.has_wavelength);
  EXPECT_TRUE(t.stable);
  EXPECT_FALSE(t.reason.empty());
}

TEST(AnalyseWake, LambdaUncertaintyShrinksWithMoreCycles) {
  auto jittered = [](int ncycles, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> jitter(0.0, 0.05);
    const double lam = 100 * d, dx = d / 4;
    Signal s{0, dx, {}};
    for (int c = 0; c < ncycles; ++c) {
      const double len = lam * (1 + jitter(rng));
      for (double u = 0; u < len; u += dx) s.v.push_back(0.5 * d * std::sin(2 * kPi * u / len));
    }
    add_white_noise(s, 0.05 * d, seed + 1);
    return ss::analyse_wake(s, team_options());
  };
  const WakeAnalysis few = jittered(8, 17), many = jittered(64, 17);
  ASSERT_TRUE(few.has_wavelength) << few.reason;
  ASSERT_TRUE(many.has_wavelength) << many.reason;
  EXPECT_LT(many.wavelength_err_m, 0.6 * few.wavelength_err_m);
  // err = raw std / sqrt(n)
  EXPECT_NEAR(many.wavelength_err_m, many.wavelength_std_m / std::sqrt(many.cycles), 1e-15);
  EXPECT_NEAR(many.wavelength_std_m, 0.05 * 100 * d, 0.015 * 100 * d);
  EXPECT_NEAR(many.wavelength_m, 100 * d, 0.02 * 100 * d);
}

TEST(AnalyseWake, ConstantAndDegenerateSignals) {
  Signal c = sample(0, d / 4, 1000 * d, [](double) { return 8.4e-3; });
  WakeAnalysis w = ss::analyse_wake(c, team_options());
  EXPECT_FALSE(w.has_wavelength);
  EXPECT_TRUE(w.stable);
  EXPECT_EQ(w.periodicity, 0.0);
  EXPECT_EQ(w.cycles, 0);
  EXPECT_NEAR(w.amplitude_m, 0.0, 1e-15);
  EXPECT_NEAR(w.mean_m, 8.4e-3, 1e-15);
  EXPECT_FALSE(w.reason.empty());
  // A pure line: flat after detrending.
  Signal line = sample(0, d / 4, 1000 * d, [](double x) { return 0.1 * x; });
  w = ss::analyse_wake(line, team_options());
  EXPECT_TRUE(w.stable);
  EXPECT_FALSE(w.has_wavelength);
  // Empty signal and a flat floor.
  Signal empty{0, d, {}};
  w = ss::analyse_wake(empty, team_options());
  EXPECT_TRUE(w.stable);
  Signal rip = sample(0, d / 4, 2000 * d, [](double x) { return 0.3 * d * std::sin(x / (20 * d)); });
  w = ss::analyse_wake(rip, team_options(), &c);
  EXPECT_TRUE(std::isnan(w.rms_over_floor));  // a flat floor: the ratio is undefined
  EXPECT_EQ(w.floor_amplitude_m, 0.0);
  EXPECT_FALSE(w.stable) << w.reason;
  // Bad input is an error, not a silent result.
  Signal bad = c;
  bad.v[10] = NAN;
  EXPECT_THROW(ss::analyse_wake(bad, team_options()), std::invalid_argument);
  Signal nodx{0, 0.0, {1.0, 2.0}};
  EXPECT_THROW(ss::analyse_wake(nodx, team_options()), std::invalid_argument);
  AnalysisOptions o = team_options();
  o.smoothing_width_m = -1;
  EXPECT_THROW(ss::analyse_wake(c, o), std::invalid_argument);
}

TEST(AnalyseWake, NoiseBiasOfPeakToTroughAndTheExtremumSmoothingKnob) {
  // max - min per cycle picks up the noise extremes: a is biased upwards by roughness (here
  // smoothed noise 0.1 a, broad peaks). The sqrt(2) rms estimate is not; extremum smoothing over
  // lambda/20 removes most of the bias.
  const double lam = 600 * d, a = 0.5 * d;
  Signal s = sample(0, d / 4, 20 * lam, [&](double x) { return a * std::sin(2 * kPi * x / lam); });
  add_white_noise(s, 0.1 * a * std::sqrt(21.0), 3);
  AnalysisOptions o = team_options();
  const WakeAnalysis w0 = ss::analyse_wake(s, o);
  o.extremum_smoothing_over_lambda = 0.05;
  const WakeAnalysis w1 = ss::analyse_wake(s, o);
  EXPECT_GT(w0.amplitude_m, 1.1 * a);
  EXPECT_NEAR(w0.amplitude_rms_m, a, 0.03 * a);
  EXPECT_NEAR(w1.amplitude_m, a, 0.05 * a);
  EXPECT_NEAR(w1.wavelength_m, w0.wavelength_m, 1e-12);
}

TEST(AnalyseWake, GaussianSmoothingGivesTheSameAnswer) {
  const double lam = 120 * d, a = 0.48 * d;
  Signal s = sample(0, d / 4, 20 * lam, [&](double x) { return a * std::sin(2 * kPi * x / lam); });
  add_white_noise(s, 0.2 * a, 8);
  AnalysisOptions o = team_options();
  o.smoothing = ss::Smoothing::gaussian;
  const WakeAnalysis w = ss::analyse_wake(s, o);
  ASSERT_TRUE(w.has_wavelength);
  EXPECT_NEAR(w.wavelength_m, lam, 0.02 * lam);
  EXPECT_NEAR(w.amplitude_m, a, 0.05 * a);
}

}  // namespace
