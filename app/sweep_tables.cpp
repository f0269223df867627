// The runs on disk (summary.json or error.txt in runs/<id>/) and the tables made of them:
// results.csv (one row a run) and points.csv (one row a point, over its seeds); the CSV and
// text helpers they and `figure` share.
#include "app/sweep.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <toml++/toml.h>

#include "app/common.h"
#include "app/sweep_detail.h"

namespace fs = std::filesystem;

namespace ss::app {

using namespace sweep_detail;

namespace sweep_detail {

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:,+@%") ==
                        std::string::npos)
    return s;
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

double num_or_nan(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return kNaN;
  return j[key].get<double>();
}

}  // namespace sweep_detail

namespace {

// The value as a CSV cell: strings without their quotes.
std::string display_value(const std::string& toml_value) {
  if (toml_value.size() >= 2 && toml_value.front() == '"' && toml_value.back() == '"') {
    try {
      auto t = toml::parse("v = " + toml_value);
      if (auto s = t["v"].value<std::string>()) return *s;
    } catch (const toml::parse_error&) {
    }
  }
  return toml_value;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Text helpers

std::string fmt_double(double v) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
  std::string out = "\"";
  for (char c : v) {
    if (c == '"') out += '"';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out + "\"";
}

std::vector<std::string> csv_split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool q = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (q) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur += '"';
          ++i;
        } else {
          q = false;
        }
      } else {
        cur += c;
      }
    } else if (c == '"') {
      q = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Runs on disk and the tables

std::string run_dir(const std::string& out, const SweepRun& r) { return out + "/runs/" + r.id; }

RunRecord read_run(const std::string& out, const SweepRun& r) {
  RunRecord rec;
  const std::string dir = run_dir(out, r);
  {
    std::ifstream in(dir + "/summary.json");
    if (in) {
      try {
        rec.summary = nlohmann::json::parse(in);
        rec.status = RunStatus::Ok;
        return rec;
      } catch (const nlohmann::json::exception&) {
        rec.summary = nullptr;  // not finished writing (cannot happen: written atomically): pending
      }
    }
  }
  std::ifstream err(dir + "/error.txt");
  if (err) {
    rec.status = RunStatus::Failed;
    std::string first;
    std::getline(err, first);
    std::getline(err, rec.error);
    if (first.rfind("exit_code=", 0) == 0)
      rec.exit_code = std::atoi(first.c_str() + 10);
    else if (first.rfind("signal=", 0) == 0)
      rec.exit_code = -std::atoi(first.c_str() + 7);
  }
  return rec;
}

namespace {

// The scraping test's values of summary.json that the tables carry (fixed runs only):
// results.csv has the first four, points.csv the mean and std of each over the seeds, and
// n_scraping, the seeds with an efficiency.
constexpr const char* kScrapingKeys[] = {"scraping_efficiency",
                                         "scraping_under_share",
                                         "scraping_drag_over_heap_weight",
                                         "scraping_lift_over_heap_weight",
                                         "scraping_spatula_drag_over_heap_weight",
                                         "scraping_spatula_lift_over_heap_weight"};
constexpr size_t kScrapingResultKeys = 4;

struct Stat {
  size_t n = 0;
  double sum = 0, sum2 = 0;
  void add(double v) {
    if (!std::isfinite(v)) return;
    ++n;
    sum += v;
    sum2 += v * v;
  }
  double mean() const { return n ? sum / double(n) : kNaN; }
  // sample standard deviation (n - 1); NaN below two values
  double sd() const {
    if (n < 2) return kNaN;
    const double m = mean();
    return std::sqrt(std::max(0.0, (sum2 - double(n) * m * m) / double(n - 1)));
  }
};

}  // namespace

Tally write_tables(const Sweep& s, const std::string& out) {
  Tally tally;
  std::vector<RunRecord> recs;
  recs.reserve(s.runs.size());
  for (const auto& r : s.runs) recs.push_back(read_run(out, r));

  std::ostringstream res;
  res << "id,point";
  for (const auto& k : s.keys) res << "," << csv_field(k);
  res << ",seed,wavelength_mm,amplitude_mm,lambda_over_l,a_over_l,pressure_Pa,mean_theta_deg,periodicity,stable,"
         "growth_per_cycle,growth_err,kick_lambda_over_l,scraping_efficiency,scraping_under_share,"
         "scraping_drag_over_heap_weight,scraping_lift_over_heap_weight,wall_seconds,status,error\n";
  for (size_t i = 0; i < s.runs.size(); ++i) {
    const SweepRun& r = s.runs[i];
    const RunRecord& rec = recs[i];
    res << csv_field(r.id) << "," << r.point;
    for (const auto& k : s.keys) res << "," << csv_field(display_value(s.param(r.point, k)));
    res << "," << r.seed;
    const nlohmann::json& j = rec.summary;
    const bool ok = rec.status == RunStatus::Ok;
    auto col = [&](const char* key) { return ok ? fmt_double(num_or_nan(j, key)) : std::string(); };
    res << "," << col("wavelength_mm") << "," << col("amplitude_mm") << "," << col("lambda_over_l") << ","
        << col("a_over_l") << ","
        << (ok && j.contains("pressure_Pa") ? col("pressure_Pa") : fmt_double(r.pressure_Pa)) << ","
        << col("mean_theta_deg") << "," << col("periodicity") << ",";
    if (ok && j.contains("stable") && j["stable"].is_boolean()) res << (j["stable"].get<bool>() ? "true" : "false");
    // the kick response (summary.json "kick"; absent in runs made before kicks existed)
    const nlohmann::json kick = ok && j.contains("kick") && j["kick"].is_object() ? j["kick"] : nlohmann::json::object();
    auto kcol = [&](const char* key) { return ok ? fmt_double(num_or_nan(kick, key)) : std::string(); };
    res << "," << kcol("growth_per_cycle") << "," << kcol("growth_err") << "," << kcol("lambda_over_l");
    // the scraping test (fixed runs only; empty for the others)
    for (size_t q = 0; q < kScrapingResultKeys; ++q) res << "," << col(kScrapingKeys[q]);
    res << "," << col("wall_seconds") << ",";
    switch (rec.status) {
      case RunStatus::Ok: res << "ok,"; ++tally.ok; break;
      case RunStatus::Failed: {
        std::string e = rec.exit_code < 0 ? "signal " + std::to_string(-rec.exit_code) : "exit " + std::to_string(rec.exit_code);
        if (!rec.error.empty()) e += ": " + rec.error;
        res << "failed," << csv_field(e);
        ++tally.failed;
        break;
      }
      case RunStatus::Pending: res << "pending,"; ++tally.pending; break;
    }
    res << "\n";
  }

  std::ostringstream pts;
  pts << "point";
  for (const auto& k : s.keys) pts << "," << csv_field(k);
  pts << ",slider_length_mm,slider_mass_g,front_angle_deg,push_dx_mm,push_dy_mm,pressure_Pa,n_seeds,n_ok,n_failed,"
         "n_pending,lambda_over_l_mean,lambda_over_l_std,n_lambda,a_over_l_mean,a_over_l_std,wavelength_mm_mean,"
         "wavelength_mm_std,amplitude_mm_mean,amplitude_mm_std,periodicity_mean,periodicity_std,fraction_unstable,"
         "mean_theta_deg_mean,growth_per_cycle_mean,growth_per_cycle_se,n_growth";
  for (const char* key : kScrapingKeys) pts << "," << key << "_mean," << key << "_std";
  pts << ",n_scraping\n";
  for (size_t p = 0; p < s.points.size(); ++p) {
    const SweepRun* first = nullptr;
    size_t n = 0, ok = 0, failed = 0, pending = 0, unstable = 0;
    Stat lam, al, wl, am, per, th, gr;
    std::vector<Stat> scr(std::size(kScrapingKeys));
    for (size_t i = 0; i < s.runs.size(); ++i) {
      if (s.runs[i].point != p) continue;
      if (!first) first = &s.runs[i];
      ++n;
      const RunRecord& rec = recs[i];
      if (rec.status == RunStatus::Failed) ++failed;
      if (rec.status == RunStatus::Pending) ++pending;
      if (rec.status != RunStatus::Ok) continue;
      ++ok;
      const auto& j = rec.summary;
      lam.add(num_or_nan(j, "lambda_over_l"));
      al.add(num_or_nan(j, "a_over_l"));
      wl.add(num_or_nan(j, "wavelength_mm"));
      am.add(num_or_nan(j, "amplitude_mm"));
      per.add(num_or_nan(j, "periodicity"));
      th.add(num_or_nan(j, "mean_theta_deg"));
      if (j.contains("kick") && j["kick"].is_object()) gr.add(num_or_nan(j["kick"], "growth_per_cycle"));
      for (size_t q = 0; q < scr.size(); ++q) scr[q].add(num_or_nan(j, kScrapingKeys[q]));
      if (j.contains("stable") && j["stable"].is_boolean() && !j["stable"].get<bool>()) ++unstable;
    }
    pts << p;
    for (const auto& k : s.keys) pts << "," << csv_field(display_value(s.param(p, k)));
    const auto f = fmt_double;
    pts << "," << f(first ? first->length_mm : kNaN) << "," << f(first ? first->mass_g : kNaN) << ","
        << f(first ? first->front_angle_deg : kNaN) << "," << f(first ? first->push_dx_mm : kNaN) << ","
        << f(first ? first->push_dy_mm : kNaN) << "," << f(first ? first->pressure_Pa : kNaN) << "," << n << "," << ok
        << "," << failed << "," << pending << "," << f(lam.mean()) << "," << f(lam.sd()) << "," << lam.n << ","
        << f(al.mean()) << "," << f(al.sd()) << "," << f(wl.mean()) << "," << f(wl.sd()) << "," << f(am.mean()) << ","
        << f(am.sd()) << "," << f(per.mean()) << "," << f(per.sd()) << ","
        << (ok ? f(double(unstable) / double(ok)) : std::string()) << "," << f(th.mean()) << "," << f(gr.mean()) << ","
        << f(gr.n >= 2 ? gr.sd() / std::sqrt(double(gr.n)) : kNaN) << "," << gr.n;
    for (const Stat& q : scr) pts << "," << f(q.mean()) << "," << f(q.sd());
    pts << "," << scr.front().n << "\n";
  }
  write_text_atomic(out + "/results.csv", res.str());
  write_text_atomic(out + "/points.csv", pts.str());
  return tally;
}

}  // namespace ss::app
