// sandslider analyze: the whole wake gives what analyse_wake gives on the same samples (the numbers
// of summary.json), stretches see where a wake is periodic and where not, and bad files are refused
// with the file, line and value.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <vector>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_run.h"
#include "physics/analysis/analysis.h"

namespace fs = std::filesystem;

namespace {

using cli_test::sh;
using cli_test::slurp;

fs::path tmpdir(const std::string& name) { return cli_test::fresh_dir("analyze", name); }

constexpr double kD = 0.5;  // mm, the sample spacing = grain diameter

// A reproducible rough floor: uniform noise from a fixed LCG, smoothed over 3 samples by the
// grains' own size (~0.05 mm rms), with no period of its own.
double rough(double x) {
  const uint64_t k = static_cast<uint64_t>(std::llround(x * 8.0));
  auto u = [](uint64_t n) {
    uint64_t z = n * 6364136223846793005ull + 1442695040888963407ull;
    z ^= z >> 33;
    z *= 0xff51afd7ed558ccdull;
    z ^= z >> 33;
    return double(z >> 11) / double(1ull << 53) - 0.5;
  };
  return 0.06 * (u(k) + u(k + 1) + u(k + 2)) / 3.0 * 3.0;
}

// A run folder: topography.csv (x from d/2, step d, to length_mm) and summary.json with l = 12 mm.
// periodic_to_mm: the wake is a 60 mm sine of amplitude 0.5 mm up to there, rough floor after.
ss::Signal write_run(const fs::path& dir, double length_mm, double periodic_to_mm) {
  std::ofstream o(dir / "topography.csv");
  o << "x_mm,h_minus_h0_mm,initial_h_minus_h0_mm\n" << std::setprecision(10);
  ss::Signal s;
  s.x0_m = 0.5 * kD * 1e-3;
  s.dx_m = kD * 1e-3;
  for (double x = 0.5 * kD; x < length_mm; x += kD) {
    const double h = (x < periodic_to_mm ? 0.5 * std::sin(2 * M_PI * x / 60.0) : 0.0) + rough(x + 7.0);
    o << x << ',' << h << ',' << rough(x) << '\n';
    s.v.push_back(h * 1e-3);
  }
  std::ofstream(dir / "summary.json") << "{\"slider_length_mm\": 12.0}\n";
  return s;
}

TEST(Analyze, WholeWakeGivesTheRunsAnalysis) {
  const fs::path d = tmpdir("whole");
  const ss::Signal s = write_run(d, 600, 1e9);
  const auto r = sh("analyze " + d.string() + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["stretches"].size(), 1u);
  const auto& w = j["stretches"][0];
  EXPECT_NEAR(j["grain_diameter_mm"].get<double>(), kD, 1e-9);
  // the same analysis in-process on the same samples (the file has 10 digits)
  ss::Signal floor = s;
  for (size_t k = 0; k < floor.size(); ++k) floor.v[k] = rough(floor.x(k) * 1e3) * 1e-3;
  const ss::WakeAnalysis a = ss::analyse_wake(s, ss::AnalysisOptions::for_grain_diameter(kD * 1e-3), &floor);
  EXPECT_NEAR(w["periodicity"].get<double>(), a.periodicity, 1e-6);
  EXPECT_NEAR(w["wavelength_mm"].get<double>(), a.wavelength_m * 1e3, 1e-4);
  EXPECT_NEAR(w["amplitude_mm"].get<double>(), a.amplitude_m * 1e3, 1e-5);
  EXPECT_EQ(w["cycles"].get<int>(), a.cycles);
  EXPECT_EQ(w["stable"].get<bool>(), a.stable);
  // and what that is: a 60 mm train of amplitude 0.5 mm, l = 12 mm
  EXPECT_GT(a.periodicity, 0.8);
  EXPECT_FALSE(a.stable);
  EXPECT_NEAR(w["wavelength_mm"].get<double>(), 60.0, 1.5);
  EXPECT_NEAR(w["lambda_over_l"].get<double>(), 5.0, 0.15);
  EXPECT_NEAR(w["amplitude_mm"].get<double>(), 0.5, 0.1);
}

// --kicks: a pitch that a kick at 120 mm sets swinging (lambda 60 mm = 5 l, decaying by e^-0.5 per
// cycle) is fitted as the run would, from signals.csv and the kick's place in summary.json.
TEST(Analyze, KicksRefitThePitchAfterEachKick) {
  const fs::path d = tmpdir("kicks");
  write_run(d, 300, 0);
  {
    std::ofstream o(d / "signals.csv");
    o << "x_mm,t_s,y_minus_y0_mm,theta_deg,heap_grains\n" << std::setprecision(10);
    for (double x = 0; x <= 300; x += 0.25) {
      const double th = 1.0 + (x >= 120 ? -3.0 * std::exp(-0.5 * (x - 120) / 60.0) * std::sin(2 * M_PI * (x - 120) / 60.0) : 0.0);
      o << x << ',' << x / 40.0 << ",0," << th + 0.05 * rough(x) << ",0\n";
    }
  }
  std::ofstream(d / "summary.json")
      << R"({"slider_length_mm": 12.0, "kick": {"growth_per_cycle": -0.5, "growth_err": 0.1, "n_fitted": 1, "from": "kicks",)"
      << R"( "lambda_over_l": 5.0, "responses": [{"kind": "start", "at_mm": 0, "x_mm": 0},)"
      << R"( {"kind": "kick", "at_mm": 120, "x_mm": 120}]}})" << "\n";
  const auto r = sh("analyze " + d.string() + " --kicks --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out.substr(0, r.out.rfind('}') + 1));
  ASSERT_EQ(j["responses"].size(), 2u);
  const auto& k = j["responses"][1];
  EXPECT_EQ(k["kind"], "kick");
  EXPECT_NEAR(k["theta"]["growth_per_cycle"].get<double>(), -0.5, 0.12) << k.dump();
  EXPECT_NEAR(k["theta"]["wavelength_mm"].get<double>(), 60.0, 3.0);
  EXPECT_EQ(j["from"], "kicks");
  EXPECT_DOUBLE_EQ(j["growth_per_cycle"].get<double>(), k["theta"]["growth_per_cycle"].get<double>());
  // the plain analysis of a folder with a kick response names it on stderr
  const auto plain = sh("analyze " + d.string());
  EXPECT_EQ(plain.code, 0);
  EXPECT_NE(plain.out.find("kick response"), std::string::npos) << plain.out;
  // a folder without signals.csv is refused naming the file
  fs::remove(d / "signals.csv");
  const auto bad = sh("analyze " + d.string() + " --kicks");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("signals.csv"), std::string::npos) << bad.out;
}

TEST(Analyze, StretchesTellAPeriodicPartFromARoughOne) {
  const fs::path d = tmpdir("stretches");
  write_run(d, 600, 300);  // ripples over the first half only
  const auto r = sh("analyze " + d.string() + " --window-mm 200 --step-mm 100 --out " + (d / "s.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::istringstream in(slurp(d / "s.csv"));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("from_mm,to_mm,periodicity,wavelength_mm,lambda_over_l,amplitude_mm,a_over_l", 0), 0u) << line;
  std::vector<std::pair<double, double>> rows;  // from_mm, periodicity
  while (std::getline(in, line)) {
    double from = 0, to = 0, per = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf", &from, &to, &per), 3) << line;
    EXPECT_NEAR(to - from, 200.0, 1e-6);
    rows.push_back({from, per});
  }
  // windows from 0.25 mm every 100 mm while they fit the 600 mm wake: 0.25 ... 400.25
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_NEAR(rows[0].first, 0.25, 1e-9);
  EXPECT_GT(rows[0].second, 0.8) << "the first 200 mm are a clean train";
  EXPECT_LT(rows[4].second, 0.3) << "the last 200 mm are the rough floor only";
  // --from-mm / --to-mm cut the wake before it is analysed
  const auto tail = sh("analyze " + d.string() + " --from-mm 350 --json");
  ASSERT_EQ(tail.code, 0) << tail.out;
  const auto j = nlohmann::json::parse(tail.out);
  EXPECT_NEAR(j["stretches"][0]["from_mm"].get<double>(), 350.25, 1e-9);
  EXPECT_TRUE(j["stretches"][0]["stable"].get<bool>());
}

TEST(Analyze, BadFilesAndOptionsAreRefusedWithFileLineAndValue) {
  const fs::path d = tmpdir("bad");
  write_run(d, 100, 1e9);
  auto r = sh("analyze " + d.string() + " --window-mm 500");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--window-mm 500"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("longer than the wake"), std::string::npos) << r.out;
  r = sh("analyze " + d.string() + " --from-mm 50 --to-mm 20");
  EXPECT_EQ(r.code, 2) << r.out;
  {
    std::ofstream(d / "topography.csv", std::ios::app) << "100.25,0.1,abc\n";
  }
  r = sh("analyze " + d.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find((d / "topography.csv").string() + ": line"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("column 3: \"abc\" is not a number"), std::string::npos) << r.out;
  std::ofstream(d / "other.csv") << "x_mm,theta_deg\n1,2\n";
  r = sh("analyze " + (d / "other.csv").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("other.csv: line 1: expected the header"), std::string::npos) << r.out;
  r = sh("analyze " + (d / "missing").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("missing: cannot open"), std::string::npos) << r.out;
}

}  // namespace
