// sandslider figure: the three figure kinds in PNG, PDF and SVG from a points.csv, each file valid
// (PNG decodes, PDF has its header and trailer, SVG is well-formed XML), and bad input refused.
#include <gtest/gtest.h>

#include "cli_run.h"
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "render/image.h"

namespace fs = std::filesystem;

namespace {

using cli_test::Result;
using cli_test::sh;

fs::path tmpdir(const std::string& name) { return cli_test::fresh_dir("figure", name); }

using cli_test::slurp;

// A points.csv as `sweep` writes it: 3 lengths x 5 pressures, 2 push heights x 3 dx, one angle row
// set per pressure (the columns the figures read, plus a few others).
void write_points(const fs::path& f) {
  std::ofstream o(f);
  o << "point,slider.mass_g,slider_length_mm,slider_mass_g,front_angle_deg,push_dx_mm,push_dy_mm,pressure_Pa,n_seeds,"
       "n_ok,n_failed,n_pending,lambda_over_l_mean,lambda_over_l_std,n_lambda,a_over_l_mean,a_over_l_std,"
       "wavelength_mm_mean,wavelength_mm_std,amplitude_mm_mean,amplitude_mm_std,periodicity_mean,periodicity_std,"
       "fraction_unstable,mean_theta_deg_mean\n";
  int k = 0;
  const double ls[] = {24, 48, 96};
  const double ps[] = {3, 10, 25, 60, 200};
  for (double l : ls)
    for (double P : ps) {
      const double lam = 5 + std::log10(P), a = 0.03 * std::exp(-std::pow(std::log(P / 25), 2) / 2);
      const double dx = (k % 3 - 1) * 25.0, dy = l == 24 ? -10 : (l == 48 ? 0 : 10);
      const double alpha = 30 + 15 * (k % 4);
      o << k++ << "," << P * l * 0.5e-3 / 9.81 << "," << l << "," << P * l * 0.5e-3 / 9.81 << "," << alpha << "," << dx
        << "," << dy << "," << P << ",6,6,0,0," << lam << ",0.3,6," << a << ",0.004," << lam * l << "," << 0.3 * l
        << "," << a * l << "," << 0.004 * l << ",0.5,0.1," << (a > 0.015 ? 1 : 0) << ",1.2\n";
    }
  // a point with no finished run and a stable one without a wavelength
  o << k++ << ",0.01,48,0.01,45,0,0,40,6,0,6,0,,,0,,,,,,,,,,\n";
  o << k++ << ",0.01,48,0.01,45,0,0,300,6,6,0,0,,,0,0.002,0.001,,,0.1,0.05,0.05,0.02,0,1\n";
}

// Minimal well-formedness check: every element closed in order, one root.
bool well_formed_xml(const std::string& s, std::string& why) {
  std::vector<std::string> stack;
  size_t i = 0, roots = 0;
  while ((i = s.find('<', i)) != std::string::npos) {
    if (s.compare(i, 4, "<!--") == 0) {
      i = s.find("-->", i);
      if (i == std::string::npos) return why = "unclosed comment", false;
      continue;
    }
    if (s.compare(i, 2, "<?") == 0 || s.compare(i, 2, "<!") == 0) {
      i = s.find('>', i);
      if (i == std::string::npos) return why = "unclosed declaration", false;
      continue;
    }
    size_t j = i + 1;
    char quote = 0;
    for (; j < s.size(); ++j) {
      if (quote) {
        if (s[j] == quote) quote = 0;
      } else if (s[j] == '"' || s[j] == '\'') {
        quote = s[j];
      } else if (s[j] == '>') {
        break;
      }
    }
    if (j >= s.size()) return why = "unclosed tag", false;
    std::string tag = s.substr(i + 1, j - i - 1);
    if (!tag.empty() && tag[0] == '/') {
      const std::string name = tag.substr(1, tag.find_first_of(" \t\n") - 1);
      if (stack.empty() || stack.back() != name) return why = "</" + name + "> does not match", false;
      stack.pop_back();
    } else {
      const std::string name = tag.substr(0, tag.find_first_of(" \t\n/"));
      if (stack.empty()) ++roots;
      if (tag.empty() || tag.back() != '/') stack.push_back(name);
    }
    i = j + 1;
  }
  if (!stack.empty()) return why = "<" + stack.back() + "> never closed", false;
  if (roots != 1) return why = std::to_string(roots) + " root elements", false;
  return true;
}

TEST(Figure, EveryKindInEveryFormatIsAValidFile) {
  const fs::path d = tmpdir("kinds");
  write_points(d / "points.csv");
  for (const char* kind : {"pressure", "push", "angle"}) {
    for (const char* ext : {"png", "pdf", "svg"}) {
      const fs::path f = d / (std::string(kind) + "." + ext);
      const Result r = sh("figure " + d.string() + " --kind " + kind + " --out " + f.string() + " --size 800x600");
      ASSERT_EQ(r.code, 0) << kind << " " << ext << "\n" << r.out;
      ASSERT_TRUE(fs::exists(f)) << f;
      EXPECT_FALSE(fs::exists(f.string() + ".tmp." + ext));
      const std::string bytes = slurp(f);
      if (std::string(ext) == "png") {
        ASSERT_GT(bytes.size(), 33u);
        EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
        EXPECT_EQ(bytes.substr(12, 4), "IHDR");
        const ss::Image img = ss::read_png(f.string());  // decodes
        EXPECT_EQ(img.width, 800);
        EXPECT_EQ(img.height, 600);
        size_t dark = 0, blue = 0, white = 0;
        for (int y = 0; y < img.height; ++y)
          for (int x = 0; x < img.width; ++x) {
            const ss::Rgba c = img.at(x, y);
            if (c.r < 80 && c.g < 80 && c.b < 80) ++dark;
            if (c.b > 140 && c.r < 110 && c.g < 160 && c.b > c.r + 60) ++blue;  // the first series
            if (c.r == 255 && c.g == 255 && c.b == 255) ++white;
          }
        EXPECT_GT(dark, 2000u) << kind << ": axes and text drawn";
        EXPECT_GT(blue, 50u) << kind << ": the first series drawn";
        EXPECT_GT(white, size_t(800 * 600 / 2)) << kind << ": a white background";
      } else if (std::string(ext) == "pdf") {
        EXPECT_EQ(bytes.rfind("%PDF-", 0), 0u);
        EXPECT_NE(bytes.find("%%EOF", bytes.size() > 64 ? bytes.size() - 64 : 0), std::string::npos);
        EXPECT_GT(bytes.size(), 1000u);
      } else {
        EXPECT_NE(bytes.find("<svg"), std::string::npos);
        std::string why;
        EXPECT_TRUE(well_formed_xml(bytes, why)) << kind << ": " << why;
        EXPECT_GT(bytes.size(), 5000u);
      }
    }
  }
  // the default output: the folder's figure_<kind>.png; results.csv leads to its points.csv
  std::ofstream(d / "results.csv") << "id\n";
  const Result def = sh("figure " + (d / "results.csv").string() + " --kind push");
  EXPECT_EQ(def.code, 0) << def.out;
  EXPECT_TRUE(fs::exists(d / "figure_push.png"));
}

// Pixels of the first series' colour (blue) and of the second's (red).
void count_series_pixels(const ss::Image& img, size_t& blue, size_t& red) {
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const ss::Rgba c = img.at(x, y);
      if (c.b > 140 && c.r < 110 && c.g < 160 && c.b > c.r + 60) ++blue;
      if (c.r > 170 && c.g < 90 && c.b < 90) ++red;
    }
}

// The scraping figure from a points.csv of fixed runs: per panel two quantities (heap and under;
// the whole slider and its spatula), each drawn, with standard errors over the seeds as error bars:
// a point of n seeds has an error bar 1/sqrt(n) of its standard deviation.
TEST(Figure, ScrapingDrawsTwoQuantitiesPerPanelWithStandardErrors) {
  const fs::path d = tmpdir("scraping");
  {
    std::ofstream o(d / "points.csv");
    o << "point,slider_length_mm,front_angle_deg,n_ok,fraction_unstable,n_scraping";
    const char* keys[] = {"efficiency", "under_share", "drag_over_heap_weight", "lift_over_heap_weight",
                          "spatula_drag_over_heap_weight", "spatula_lift_over_heap_weight"};
    for (const char* k : keys) o << ",scraping_" << k << "_mean,scraping_" << k << "_std";
    o << "\n";
    const double alphas[] = {10, 30, 60, 90};
    for (int p = 0; p < 4; ++p) {
      const double e = 0.4 + 0.1 * p;
      o << p << ",12," << alphas[p] << ",4,0,4," << e << ",0.08," << 0.9 - e << ",0.08,0.9,0.1,0.7,0.1,0.8,0.1,0.6,0.1\n";
    }
  }
  const fs::path f = d / "scraping.png";
  const Result r = sh("figure " + d.string() + " --kind scraping --out " + f.string() + " --size 800x600");
  ASSERT_EQ(r.code, 0) << r.out;
  size_t blue = 0, red = 0;  // heap and whole slider; under and spatula
  count_series_pixels(ss::read_png(f.string()), blue, red);
  EXPECT_GT(blue, 150u);
  EXPECT_GT(red, 150u);
  // the error bars are sd / sqrt(n_scraping): with 16 seeds instead of 4 they are half as long
  std::string table = slurp(d / "points.csv");
  for (size_t at = table.find(",4,0,4,"); at != std::string::npos; at = table.find(",4,0,4,", at))
    table.replace(at, 7, ",4,0,16,");
  std::ofstream(d / "points.csv") << table;
  const fs::path f16 = d / "scraping16.png";
  ASSERT_EQ(sh("figure " + d.string() + " --kind scraping --out " + f16.string() + " --size 800x600").code, 0);
  EXPECT_NE(slurp(f16), slurp(f));
  // a sweep of free runs has the columns, empty: refused, saying what the figure needs
  {
    const fs::path e = tmpdir("scraping_free");
    std::ofstream o(e / "points.csv");
    o << "point,slider_length_mm,front_angle_deg,n_ok,n_scraping,scraping_efficiency_mean,scraping_efficiency_std,"
         "scraping_under_share_mean,scraping_under_share_std,scraping_drag_over_heap_weight_mean,"
         "scraping_drag_over_heap_weight_std,scraping_lift_over_heap_weight_mean,scraping_lift_over_heap_weight_std,"
         "scraping_spatula_drag_over_heap_weight_mean,scraping_spatula_drag_over_heap_weight_std,"
         "scraping_spatula_lift_over_heap_weight_mean,scraping_spatula_lift_over_heap_weight_std\n"
         "0,12,30,2,0,,,,,,,,,,,,\n1,12,60,2,0,,,,,,,,,,,,\n";
    o.close();
    const Result r2 = sh("figure " + e.string() + " --kind scraping");
    EXPECT_EQ(r2.code, 2) << r2.out;
    EXPECT_NE(r2.out.find("slider.mode = \"fixed\""), std::string::npos) << r2.out;
    EXPECT_EQ(std::count(r2.out.begin(), r2.out.end(), '\n'), 1) << r2.out;
    EXPECT_FALSE(fs::exists(e / "figure_scraping.png"));
  }
}

// Two runs' slider_force_profile.csv (output.force_profile) as `run` writes them, one rotation-locked
// and one free: the force profile figure (paper Fig. 7) from the run folders.
void write_profile_run(const fs::path& dir, const std::string& mode, double scale) {
  fs::create_directories(dir);
  std::ofstream(dir / "summary.json") << "{\"slider_mode\": \"" << mode << "\"}\n";
  std::ofstream o(dir / "slider_force_profile.csv");
  o << "part,index,disk,s_mm,bx_mm,by_mm,mean_normal_N,std_normal_N,mean_fx_body_N,mean_fy_body_N,samples\n";
  for (int k = 5; k >= 1; --k) o << "spatula," << k << "," << 20 + k << "," << 0.6 * k << ",0,0," << scale * (6 - k) * 1e-6 << ",1e-6,0,0,100\n";
  o << "corner,0,20,0,4,0," << scale * 9e-6 << ",1e-6,0,0,100\n";
  for (int k = 1; k <= 13; ++k) o << "plate," << k << "," << 20 - k << "," << 0.6 * k << ",0,0," << scale * std::min(k, 4) * 1e-6 << ",1e-6,0,0,100\n";
}

TEST(Figure, ForceProfileFromRunFolders) {
  const fs::path d = tmpdir("profile");
  write_profile_run(d / "locked", "rotation_locked", 2.0);
  write_profile_run(d / "free", "free", 1.0);
  const fs::path f = d / "fig7.png";
  const Result r = sh("figure " + (d / "locked").string() + " " + (d / "free" / "slider_force_profile.csv").string() +
                      " --kind force_profile --out " + f.string() + " --size 800x600");
  ASSERT_EQ(r.code, 0) << r.out;
  size_t blue = 0, red = 0;
  count_series_pixels(ss::read_png(f.string()), blue, red);
  EXPECT_GT(blue, 50u);
  EXPECT_GT(red, 50u);
  // a sweep's folder is not a run's; a profile without its columns is refused
  write_points(d / "points.csv");
  const Result sw = sh("figure " + d.string() + " --kind force_profile");
  EXPECT_EQ(sw.code, 2) << sw.out;
  EXPECT_NE(sw.out.find("slider_force_profile.csv"), std::string::npos) << sw.out;
  fs::create_directories(d / "bad");
  std::ofstream(d / "bad" / "slider_force_profile.csv") << "part,s_mm\nplate,1\n";
  const Result bad = sh("figure " + (d / "bad").string() + " --kind force_profile");
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find("no column"), std::string::npos) << bad.out;
  // several inputs are for the force profile only
  const Result two = sh("figure " + d.string() + " " + d.string() + " --kind push");
  EXPECT_EQ(two.code, 2) << two.out;
}

TEST(Figure, BadInputIsRefusedWithOneLine) {
  const fs::path d = tmpdir("bad");
  write_points(d / "points.csv");
  std::ofstream(d / "other.csv") << "a,b\n1,2\n";
  struct Case {
    std::string args, expect;
    int code;
  };
  const Case cases[] = {
      {"figure " + (d / "none").string() + " --kind push", "none", 2},
      {"figure " + (d / "other.csv").string() + " --kind pressure", "pressure_Pa", 2},
      {"figure " + d.string(), "--kind", 2},  // no manifest naming the kind
      {"figure " + d.string() + " --kind push --out " + (d / "x.jpg").string(), ".png, .pdf or .svg", 2},
      {"figure " + d.string() + " --kind push --device mem --out " + (d / "x.pdf").string(), "mem", 2},
      {"figure " + d.string() + " --kind push --out " + (d / "no" / "x.png").string(), "no", 4},
      {"figure " + d.string() + " --kind push --size 10x10", "--size", 2},
      // a sweep of free runs has no scraping values
      {"figure " + d.string() + " --kind scraping", "no column scraping_efficiency_mean", 2},
  };
  for (const auto& c : cases) {
    const Result r = sh(c.args);
    EXPECT_EQ(r.code, c.code) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.args << "\n" << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  }
  // a pressure sweep (every point at dx = 0) drawn as the push figure: refused, naming the kind
  // that fits; the pressure figure of the same file is drawn
  {
    const fs::path pd = tmpdir("pressure_only");
    std::ofstream o(pd / "points.csv");
    o << "point,push_dx_mm,push_dy_mm,pressure_Pa,n_ok,amplitude_mm_mean,amplitude_mm_std,slider_length_mm,"
         "lambda_over_l_mean,lambda_over_l_std,a_over_l_mean,a_over_l_std,fraction_unstable\n";
    for (int k = 0; k < 4; ++k) o << k << ",0,0," << 10 * (k + 1) << ",4,0.5,0.1,12,4,0.2,0.04,0.01,1\n";
    o.close();
    const Result push = sh("figure " + pd.string() + " --kind push --out " + (pd / "p.png").string());
    EXPECT_EQ(push.code, 2) << push.out;
    EXPECT_NE(push.out.find("same push_dx_mm (0)"), std::string::npos) << push.out;
    EXPECT_NE(push.out.find("--kind pressure"), std::string::npos) << push.out;
    EXPECT_EQ(std::count(push.out.begin(), push.out.end(), '\n'), 1) << push.out;
    EXPECT_FALSE(fs::exists(pd / "p.png"));
    EXPECT_EQ(sh("figure " + pd.string() + " --kind pressure --out " + (pd / "q.png").string()).code, 0);
  }
  const Result k = sh("figure " + d.string() + " --kind fig7");
  EXPECT_EQ(k.code, 2) << k.out;
  EXPECT_NE(k.out.find("pressure (Fig. 5b), push (Fig. 4), angle (Fig. 6), scraping (Sec. III.C), force_profile (Fig. 7)"),
            std::string::npos)
      << k.out;
  const Result devs = sh("figure --devices");
  EXPECT_EQ(devs.code, 0);
  EXPECT_NE(devs.out.find("svg"), std::string::npos) << devs.out;
}

}  // namespace
