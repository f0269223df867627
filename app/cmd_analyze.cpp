// sandslider analyze RUN_DIR|topography.csv [--from-mm X] [--to-mm Y] [--window-mm W [--step-mm S]]
// Re-analyses a run's wake with the analysis the run itself used (physics/analysis/analysis.h, the team
// options for the grain diameter), over the whole wake or over stretches of it: is a wake
// periodic all along, or in bursts? The grain diameter is the file's sample spacing (the run
// samples the wake every d); the untouched bed (initial_h_minus_h0_mm) is the floor, cut alike.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "app/common.h"
#include "app/sweep.h"  // csv_split
#include "physics/analysis/analysis.h"
#include "physics/experiment/experiment.h"
#include "physics/analysis/response.h"

namespace ss::app {
namespace {

struct AnalyzeOptions {
  std::string input;
  double from_mm = -std::numeric_limits<double>::infinity();
  double to_mm = std::numeric_limits<double>::infinity();
  double window_mm = 0, step_mm = 0;
  std::string out;
  bool json = false;
  // --kicks: the kick responses instead of the wake's stretches
  bool kicks = false;
  KickSetup kick;
};

struct Wake {
  std::string path;
  Signal topo, floor;
  double slider_length_mm = kNaN;  // from the run folder's summary.json, when there is one
};

// topography.csv as the run writes it: x_mm,h_minus_h0_mm,initial_h_minus_h0_mm on a uniform grid
Wake read_wake(const std::string& input) {
  Wake w;
  std::error_code ec;
  const bool dir = std::filesystem::is_directory(input, ec);
  w.path = dir ? input + "/topography.csv" : input;
  std::ifstream in(w.path);
  if (!in) fail(kBadInput, w.path + ": cannot open (give a run folder or its topography.csv)");
  std::string line;
  if (!std::getline(in, line) || line.rfind("x_mm,h_minus_h0_mm,initial_h_minus_h0_mm", 0) != 0)
    fail(kBadInput, w.path + ": line 1: expected the header x_mm,h_minus_h0_mm,initial_h_minus_h0_mm of a run's "
                             "topography.csv, found \"" + line.substr(0, 80) + "\"");
  std::vector<double> x;
  for (size_t ln = 2; std::getline(in, line); ++ln) {
    if (line.empty()) continue;
    double v[3];
    std::istringstream ls(line);
    std::string cell;
    for (int k = 0; k < 3; ++k) {
      if (!std::getline(ls, cell, ',')) fail(kBadInput, w.path + ": line " + std::to_string(ln) + ": expected 3 columns");
      char* end = nullptr;
      v[k] = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || *end != '\0' || !std::isfinite(v[k]))
        fail(kBadInput, w.path + ": line " + std::to_string(ln) + ", column " + std::to_string(k + 1) + ": \"" + cell +
                            "\" is not a number");
    }
    x.push_back(v[0]);
    w.topo.v.push_back(v[1] * 1e-3);
    w.floor.v.push_back(v[2] * 1e-3);
  }
  if (x.size() < 16) fail(kBadInput, w.path + ": " + std::to_string(x.size()) + " samples, too short a wake to analyse (16 at least)");
  const double dx = (x.back() - x.front()) / double(x.size() - 1);
  for (size_t k = 1; k < x.size(); ++k)
    if (std::fabs(x[k] - x[k - 1] - dx) > 1e-6 * dx + 1e-9)
      fail(kBadInput, w.path + ": line " + std::to_string(k + 2) + ": x_mm " + std::to_string(x[k]) +
                          " breaks the uniform spacing " + std::to_string(dx) + " mm of the wake");
  if (!(dx > 0)) fail(kBadInput, w.path + ": x_mm does not increase");
  w.topo.x0_m = w.floor.x0_m = x.front() * 1e-3;
  w.topo.dx_m = w.floor.dx_m = dx * 1e-3;
  if (dir) {
    std::ifstream js(input + "/summary.json");
    if (js) {
      try {
        const nlohmann::json j = nlohmann::json::parse(js);
        if (j.contains("slider_length_mm") && j["slider_length_mm"].is_number()) w.slider_length_mm = j["slider_length_mm"];
      } catch (const std::exception&) {
        // λ/l is then left out; the wake itself is all the analysis needs
      }
    }
  }
  return w;
}

// The samples of s from index i0 (inclusive) to i1 (exclusive).
Signal slice(const Signal& s, size_t i0, size_t i1) {
  Signal o;
  o.dx_m = s.dx_m;
  o.x0_m = s.x(i0);
  o.v.assign(s.v.begin() + static_cast<std::ptrdiff_t>(i0), s.v.begin() + static_cast<std::ptrdiff_t>(i1));
  return o;
}

// the first sample at or after x [m] (x rounded to a millionth of a sample: no float surprises)
size_t index_at(const Signal& s, double x) {
  const double k = std::ceil((x - s.x0_m) / s.dx_m - 1e-6);
  return k <= 0 ? 0 : std::min(s.size(), static_cast<size_t>(k));
}

// The keys of summary.json that describe the wake (wake_summary_json, the run's own), for one stretch.
nlohmann::json analyse(const Wake& w, size_t i0, size_t i1) {
  const Signal t = slice(w.topo, i0, i1), f = slice(w.floor, i0, i1);
  const bool too_short = t.size() < 16;
  WakeAnalysis a;
  if (too_short)
    a.reason = "stretch too short to analyse";
  else  // the run's options: AnalysisOptions::for_grain_diameter(d), with d the sample spacing
    a = analyse_wake(t, AnalysisOptions::for_grain_diameter(w.topo.dx_m), &f);
  nlohmann::json j = wake_summary_json(a, w.slider_length_mm * 1e-3);
  if (too_short) j["periodicity"] = nullptr;  // not measured (summary.json's short wake says 0)
  j["from_mm"] = t.x0_m * 1e3;
  j["to_mm"] = (t.x0_m + t.length_m()) * 1e3;
  // the candidates behind the verdict, also where it rejects them (not in summary.json)
  j["wavelength_acf_mm"] = json_number(a.wavelength_acf_m * 1e3);
  j["cycle_mean_mm"] = json_number(a.wavelength_cycles_m * 1e3);
  return j;
}

std::string cell(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_string()) {
    std::string s = v.get<std::string>();
    for (char& c : s)
      if (c == ',' || c == '"') c = ';';
    return s;
  }
  std::ostringstream os;
  os << std::setprecision(10) << v.get<double>();
  return os.str();
}

const char* kColumns[] = {"from_mm",      "to_mm",    "periodicity",    "wavelength_mm", "lambda_over_l", "amplitude_mm",
                          "a_over_l",     "rms_over_floor", "cycles",   "stable",        "wavelength_acf_mm", "cycle_mean_mm", "reason"};

// The run's summary.json (an empty object when the folder has none or it cannot be read).
nlohmann::json read_summary(const std::string& dir) {
  std::ifstream js(dir + "/summary.json");
  if (!js) return nlohmann::json::object();
  try {
    return nlohmann::json::parse(js);
  } catch (const std::exception&) {
    return nlohmann::json::object();
  }
}

// signals.csv's x_mm and theta_deg, as the pitch on a uniform grid of the file's own spacing [rad]
Signal read_theta(const std::string& path, double dx_m) {
  std::ifstream in(path);
  if (!in) fail(kBadInput, path + ": cannot open (the kick responses need the run's signals.csv)");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> head = csv_split(line);
  const auto col = [&](const char* name) {
    const auto it = std::find(head.begin(), head.end(), name);
    if (it == head.end()) fail(kBadInput, path + ": line 1: no column " + std::string(name) + " (not a run's signals.csv)");
    return static_cast<size_t>(it - head.begin());
  };
  const size_t cx = col("x_mm"), ct = col("theta_deg");
  std::vector<double> x, v;
  for (size_t ln = 2; std::getline(in, line); ++ln) {
    if (line.empty()) continue;
    const std::vector<std::string> cells = csv_split(line);
    if (cells.size() <= std::max(cx, ct)) fail(kBadInput, path + ": line " + std::to_string(ln) + ": too few columns");
    double xv = 0, tv = 0;
    for (auto [cell, out] : {std::pair<const std::string*, double*>{&cells[cx], &xv}, {&cells[ct], &tv}}) {
      char* end = nullptr;
      *out = std::strtod(cell->c_str(), &end);
      if (end == cell->c_str() || *end != '\0' || !std::isfinite(*out))
        fail(kBadInput, path + ": line " + std::to_string(ln) + ": \"" + *cell + "\" is not a number");
    }
    x.push_back(xv * 1e-3);
    v.push_back(tv * M_PI / 180.0);
  }
  if (x.size() < 3) fail(kBadInput, path + ": " + std::to_string(x.size()) + " rows, too few for a response");
  // the run's own grid (summary.json's signal_every_mm), so that the refit is the run's fit;
  // else the rows' mean spacing
  const double dx = dx_m > 0 ? dx_m : (x.back() - x.front()) / double(x.size() - 1);
  if (!(dx > 0)) fail(kBadInput, path + ": x_mm does not increase");
  return resample_uniform(x, v, dx, 0.0);
}

void run_kicks(const AnalyzeOptions& o) {
  std::error_code ec;
  if (!std::filesystem::is_directory(o.input, ec)) fail(kBadInput, "analyze --kicks: " + o.input + " is not a run folder");
  const nlohmann::json sum = read_summary(o.input);
  const Wake w = read_wake(o.input);
  KickSetup k = o.kick;
  if (!std::isfinite(w.slider_length_mm))
    fail(kBadInput, o.input + "/summary.json: no slider_length_mm (the kick responses are in units of l)");
  k.slider_length_m = w.slider_length_mm * 1e-3;
  k.grain_diameter_m = w.topo.dx_m;
  if (sum.contains("kick") && sum["kick"].contains("responses"))
    for (const auto& r : sum["kick"]["responses"])
      if (r.value("kind", std::string()) == "kick") {
        k.at_m.push_back(r.value("at_mm", 0.0) * 1e-3);
        k.x_m.push_back(r.value("x_mm", 0.0) * 1e-3);
      }
  const double every = sum.contains("signal_every_mm") && sum["signal_every_mm"].is_number()
                           ? sum["signal_every_mm"].get<double>() * 1e-3 : 0.0;
  const Signal theta = read_theta(o.input + "/signals.csv", every);
  const nlohmann::json j = kick_responses_json(theta, w.topo, k);
  std::ostringstream os;
  const bool json = o.json || (o.out.size() > 5 && o.out.substr(o.out.size() - 5) == ".json");
  if (json) {
    os << j.dump(2) << "\n";
  } else {
    os << "kind,at_mm,x_mm,to_mm,theta_growth_per_cycle,theta_growth_err,theta_lambda_over_l,theta_swings,"
          "theta_first_swing_deg,wake_growth_per_cycle,wake_growth_err,wake_lambda_over_l,wake_swings,wake_first_swing_mm\n";
    for (const auto& r : j["responses"]) {
      const auto& t = r["theta"];
      const auto& wk = r["wake"];
      os << cell(r["kind"]) << "," << cell(r["at_mm"]) << "," << cell(r["x_mm"]) << "," << cell(r["to_mm"]) << ","
         << cell(t["growth_per_cycle"]) << "," << cell(t["growth_err"]) << "," << cell(t["lambda_over_l"]) << ","
         << cell(t["swings"]) << "," << cell(t["first_swing_deg"]) << "," << cell(wk["growth_per_cycle"]) << ","
         << cell(wk["growth_err"]) << "," << cell(wk["lambda_over_l"]) << "," << cell(wk["swings"]) << ","
         << cell(wk["first_swing_mm"]) << "\n";
    }
  }
  if (o.out.empty()) {
    std::cout << os.str() << std::flush;
  } else {
    try {
      write_text_atomic(o.out, os.str());
    } catch (const std::exception& e) {
      fail(kOutput, e.what());
    }
  }
  std::cerr << "analyze: growth per cycle " << cell(j["growth_per_cycle"]) << " +- " << cell(j["growth_err"]) << " over "
            << j["n_fitted"].get<int>() << " response(s) of the " << j["from"].get<std::string>() << " (pitch), lambda/l "
            << cell(j["lambda_over_l"]) << std::endl;
}

void print_kick_headline(const std::string& input);

void run_analyze(const AnalyzeOptions& o) {
  if (o.input.empty()) fail(kBadInput, "analyze: give a run folder or its topography.csv");
  if (o.kicks) return run_kicks(o);
  if (o.window_mm < 0 || !std::isfinite(o.window_mm))
    fail(kBadInput, "analyze: --window-mm " + std::to_string(o.window_mm) + " must be > 0");
  if (o.step_mm < 0 || !std::isfinite(o.step_mm)) fail(kBadInput, "analyze: --step-mm " + std::to_string(o.step_mm) + " must be > 0");
  if (o.step_mm > 0 && o.window_mm == 0) fail(kBadInput, "analyze: --step-mm needs --window-mm");
  if (!(o.to_mm > o.from_mm))
    fail(kBadInput, "analyze: --to-mm " + std::to_string(o.to_mm) + " must be above --from-mm " + std::to_string(o.from_mm));
  const Wake w = read_wake(o.input);
  // samples [i0, i1) of the wake; stretches of n samples every m samples within it
  const size_t i0 = std::isfinite(o.from_mm) ? index_at(w.topo, o.from_mm * 1e-3) : 0;
  const size_t i1 = std::isfinite(o.to_mm) ? index_at(w.topo, o.to_mm * 1e-3) : w.topo.size();
  if (i1 <= i0) fail(kBadInput, "analyze: no sample of " + w.path + " lies in the range asked for");
  std::vector<nlohmann::json> rows;
  if (o.window_mm > 0) {
    const size_t n = static_cast<size_t>(std::llround(o.window_mm * 1e-3 / w.topo.dx_m));
    const size_t m = o.step_mm > 0 ? std::max<size_t>(1, static_cast<size_t>(std::llround(o.step_mm * 1e-3 / w.topo.dx_m))) : n;
    if (n == 0 || i0 + n > i1)
      fail(kBadInput, "analyze: --window-mm " + std::to_string(o.window_mm) + " is longer than the wake analysed (" +
                          std::to_string(double(i1 - i0) * w.topo.dx_m * 1e3) + " mm)");
    for (size_t a = i0; a + n <= i1; a += m) rows.push_back(analyse(w, a, a + n));
  } else {
    rows.push_back(analyse(w, i0, i1));
  }
  std::ostringstream os;
  const bool json = o.json || (o.out.size() > 5 && o.out.substr(o.out.size() - 5) == ".json");
  if (json) {
    nlohmann::json j;
    j["topography"] = w.path;
    j["grain_diameter_mm"] = w.topo.dx_m * 1e3;
    j["slider_length_mm"] = json_number(w.slider_length_mm);
    j["stretches"] = rows;
    os << j.dump(2) << "\n";
  } else {
    for (size_t k = 0; k < std::size(kColumns); ++k) os << (k ? "," : "") << kColumns[k];
    os << "\n";
    for (const auto& r : rows) {
      for (size_t k = 0; k < std::size(kColumns); ++k) os << (k ? "," : "") << cell(r[kColumns[k]]);
      os << "\n";
    }
  }
  if (o.out.empty()) {
    std::cout << os.str() << std::flush;
    print_kick_headline(o.input);
    return;
  }
  try {
    write_text_atomic(o.out, os.str());
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  std::cerr << "analyze: " << rows.size() << " stretch" << (rows.size() == 1 ? "" : "es") << " -> " << o.out << std::endl;
}

// After the wake's table: the run's kick response as summary.json has it (stderr, one line).
void print_kick_headline(const std::string& input) {
  std::error_code ec;
  if (!std::filesystem::is_directory(input, ec)) return;
  const nlohmann::json sum = read_summary(input);
  if (!sum.contains("kick") || !sum["kick"].is_object()) return;
  const auto& k = sum["kick"];
  std::cerr << "analyze: kick response (summary.json; --kicks for each): growth per cycle "
            << cell(k.value("growth_per_cycle", nlohmann::json())) << " +- " << cell(k.value("growth_err", nlohmann::json()))
            << " over " << k.value("n_fitted", 0) << " response(s) of the " << k.value("from", std::string("start"))
            << ", lambda/l " << cell(k.value("lambda_over_l", nlohmann::json())) << std::endl;
}

}  // namespace

void add_analyze_command(CLI::App& app) {
  auto o = std::make_shared<AnalyzeOptions>();
  CLI::App* c = app.add_subcommand(
      "analyze", "Re-analyse a run's wake (periodicity, wavelength, amplitude, verdict) over the whole of it or stretch by stretch");
  c->footer(
      "The analysis is the one `run` wrote into summary.json (docs/analysis.md), with the grain diameter taken\n"
      "from the wake's sample spacing; analysing the whole wake gives summary.json's numbers again.\n"
      "Each stretch is analysed as a wake of its own (as the run does, its first wavelength is dropped as a\n"
      "transient when a first pass finds one).\n"
      "Output: CSV on stdout, or --out FILE.csv / FILE.json. Example, 30 slider lengths at a time:\n"
      "  sandslider analyze runs/RS --window-mm 360 --step-mm 120");
  c->add_option("input", o->input, "run folder (its topography.csv, and summary.json for l) or a topography.csv")->required();
  c->add_option("--from-mm", o->from_mm, "start of the wake analysed [mm] (default: its start)");
  c->add_option("--to-mm", o->to_mm, "end of the wake analysed [mm] (default: its end)");
  c->add_option("--window-mm", o->window_mm, "analyse stretches of this length [mm] instead of the whole");
  c->add_option("--step-mm", o->step_mm, "start of one stretch to the next [mm] (default: --window-mm, no overlap)");
  c->add_option("--out,-o", o->out, "write FILE.csv or FILE.json (atomically) instead of CSV on stdout");
  c->add_flag("--json", o->json, "JSON on stdout instead of CSV");
  c->add_flag("--kicks", o->kicks,
              "the kick responses instead (needs a run folder: signals.csv, topography.csv, summary.json): one row per "
              "response, the start of the drive and each kick, fitted on the pitch and on the wake");
  c->add_option("--smoothing-over-l", o->kick.smoothing_over_l, "--kicks: moving average over this many l (at least 5 d)")
      ->default_val(0.5)
      ->check(CLI::PositiveNumber);
  c->add_option("--theta-floor", o->kick.theta_floor_over_d_per_l,
                "--kicks: the pitch's noise floor, a swing in units of d/l rad")
      ->default_val(0.5)
      ->check(CLI::PositiveNumber);
  c->add_option("--wake-floor-over-d", o->kick.wake_floor_over_d, "--kicks: the wake's noise floor, a swing in units of d")
      ->default_val(0.2)
      ->check(CLI::PositiveNumber);
  c->add_option("--window-over-l", o->kick.window_over_l, "--kicks: follow each response this many l at most")
      ->default_val(10.0)
      ->check(CLI::PositiveNumber);
  c->callback([o] {
    try {
      run_analyze(*o);
    } catch (const std::invalid_argument& e) {
      fail(kBadInput, std::string("analyze: ") + e.what());
    }
  });
}

}  // namespace ss::app
