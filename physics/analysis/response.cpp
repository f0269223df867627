#include "physics/analysis/response.h"

#include "physics/io/number_text.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace ss {



Response fit_response(const Signal& s0, double from_m, double to_m, const ResponseOptions& o) {
  if (!(s0.dx_m > 0)) throw std::invalid_argument("fit_response: the signal's dx must be > 0");
  if (!(o.noise_floor > 0)) throw std::invalid_argument("fit_response: noise_floor must be > 0");
  if (o.max_swings < 2 || o.min_swings < 2) throw std::invalid_argument("fit_response: max_swings and min_swings must be >= 2");
  Response r;
  // smoothed over the whole signal first, so that the stretch's ends are not truncated averages
  const Signal sm = moving_average(s0, o.smoothing_m);
  const Signal s = slice(sm, from_m, to_m);
  r.from_m = from_m;
  r.to_m = to_m;
  if (s.size() < 3) {
    r.reason = "stretch too short";
    return r;
  }
  // extrema with hysteresis (a turn is confirmed once the signal has left it by more than the floor)
  const double h = o.noise_floor;
  std::vector<size_t> ext;
  int state = 0;  // 0: undecided, +1: looking for a maximum, -1: for a minimum
  size_t imax = 0, imin = 0;
  for (size_t i = 1; i < s.size(); ++i) {
    const double v = s.v[i];
    if (v > s.v[imax]) imax = i;
    if (v < s.v[imin]) imin = i;
    if (state >= 0 && v < s.v[imax] - h) {
      ext.push_back(imax);
      state = -1;
      imin = i;
    } else if (state <= 0 && v > s.v[imin] + h) {
      ext.push_back(imin);
      state = +1;
      imax = i;
    }
  }
  // The turn in progress at the end counts when the signal has turned back from it at all: the
  // response overshot to it and then came back by less than the floor (it settled there).
  if (state != 0) {
    const size_t last = state > 0 ? imax : imin;
    if (last + 1 < s.size() && (ext.empty() || ext.back() != last)) ext.push_back(last);
  }
  if (!ext.empty() && ext.front() == 0) ext.erase(ext.begin());  // where the kick started from
  // What the response settles to: the median swing of those that start in the stretch's second
  // half (all of them, not only the fitted ones); 0 when the signal has no turn there above the
  // floor. A damped response ends in the noise; a sustained one keeps a swing of its own.
  {
    std::vector<double> late;
    const size_t half = s.size() / 2;
    for (size_t j = 0; j + 1 < ext.size(); ++j)
      if (ext[j] >= half) late.push_back(std::fabs(s.v[ext[j + 1]] - s.v[ext[j]]));
    if (!late.empty()) {
      std::sort(late.begin(), late.end());
      const size_t m = late.size();
      r.late_swing = m % 2 ? late[m / 2] : 0.5 * (late[m / 2 - 1] + late[m / 2]);
    } else {
      r.late_swing = 0.0;
    }
  }
  if (ext.size() > static_cast<size_t>(o.max_swings) + 1) ext.resize(static_cast<size_t>(o.max_swings) + 1);
  for (size_t k : ext) {
    r.extrema_x_m.push_back(s.x(k));
    r.extrema_v.push_back(s.v[k]);
  }
  const int n = ext.size() < 2 ? 0 : static_cast<int>(ext.size()) - 1;
  r.swings = n;
  r.cycles = 0.5 * n;
  if (n == 0) {
    r.reason = "no swing above the noise floor " + fmt("%.4g", h);
    return r;
  }
  std::vector<double> ln(n);
  for (int j = 0; j < n; ++j) ln[j] = std::log(std::fabs(r.extrema_v[j + 1] - r.extrema_v[j]));
  r.first_swing = std::exp(ln[0]);
  // spacing of the extrema: half a wavelength each
  {
    const int m = static_cast<int>(r.extrema_x_m.size()) - 1;
    double sum = 0, sum2 = 0;
    for (int j = 0; j < m; ++j) {
      const double dx = r.extrema_x_m[j + 1] - r.extrema_x_m[j];
      sum += dx;
      sum2 += dx * dx;
    }
    const double mean = sum / m;
    r.wavelength_m = 2 * mean;
    if (m >= 3) r.wavelength_err_m = 2 * std::sqrt(std::max(0.0, (sum2 - m * mean * mean) / (m - 1)) / m);
  }
  if (n == 1) {
    // the next swing was below the floor: the amplitude fell by more than floor / first swing
    // within half a cycle, so sigma < 2 ln(floor / first swing); that bound stands for it
    r.growth_per_cycle = 2 * std::log(h / r.first_swing);
    r.upper_bound = true;
    r.reason = "one swing above the noise floor " + fmt("%.4g", h) + ": damped within a cycle, growth per cycle below " +
               fmt("%.3f", r.growth_per_cycle);
    return r;
  }
  // least squares of ln(swing) on the swing's index
  double jm = 0.5 * (n - 1), lm = 0;
  for (double v : ln) lm += v;
  lm /= n;
  double sxx = 0, sxy = 0;
  for (int j = 0; j < n; ++j) {
    sxx += (j - jm) * (j - jm);
    sxy += (j - jm) * (ln[j] - lm);
  }
  const double slope = sxy / sxx;
  r.growth_per_cycle = 2 * slope;
  if (n >= o.min_swings && n >= 3) {
    double ss = 0;
    for (int j = 0; j < n; ++j) {
      const double e = ln[j] - (lm + slope * (j - jm));
      ss += e * e;
    }
    r.growth_err = 2 * std::sqrt(ss / (n - 2) / sxx);
  }
  r.reason = std::to_string(n) + " swings above the noise floor " + fmt("%.4g", h) + ": growth per cycle " +
             fmt("%.3f", r.growth_per_cycle) + (std::isfinite(r.growth_err) ? " +- " + fmt("%.3f", r.growth_err) : "") +
             (r.growth_per_cycle < 0 ? " (damped)" : " (sustained)");
  return r;
}

GrowthMean mean_growth(const std::vector<Response>& rs) {
  GrowthMean g;
  double sum = 0, sum2 = 0;
  const Response* only = nullptr;
  for (const auto& r : rs)
    if (std::isfinite(r.growth_per_cycle)) {
      sum += r.growth_per_cycle;
      sum2 += r.growth_per_cycle * r.growth_per_cycle;
      ++g.n;
      only = &r;
    }
  if (g.n == 0) return g;
  g.mean = sum / g.n;
  if (g.n == 1)
    g.err = only->growth_err;
  else
    g.err = std::sqrt(std::max(0.0, (sum2 - g.n * g.mean * g.mean) / (g.n - 1)) / g.n);
  return g;
}

namespace {

nlohmann::json response_json(const Response& r, double l, double unit, const char* swing_key) {
  return {{"growth_per_cycle", json_number(r.growth_per_cycle)},
          {"growth_err", json_number(r.growth_err)},
          {"upper_bound", r.upper_bound},
          {"wavelength_mm", json_number(r.wavelength_m * 1e3)},
          {"wavelength_err_mm", json_number(r.wavelength_err_m * 1e3)},
          {"lambda_over_l", json_number(r.wavelength_m / l)},
          {"swings", r.swings},
          {"cycles", r.cycles},
          {swing_key, json_number(r.first_swing * unit)},
          {std::string(swing_key) == "first_swing_deg" ? "late_swing_deg" : "late_swing_mm", json_number(r.late_swing * unit)},
          {"reason", r.reason}};
}
}  // namespace

nlohmann::json kick_responses_json(const Signal& theta, const Signal& wake, const KickSetup& k) {
  const double l = k.slider_length_m, d = k.grain_diameter_m;
  ResponseOptions ot, ow;
  ot.smoothing_m = ow.smoothing_m = std::max(5 * d, k.smoothing_over_l * l);
  ot.noise_floor = k.theta_floor_over_d_per_l * d / l;
  ow.noise_floor = k.wake_floor_over_d * d;
  std::vector<double> xs = {0.0}, ats = {0.0};
  for (size_t i = 0; i < k.x_m.size(); ++i) {
    xs.push_back(k.x_m[i]);
    ats.push_back(k.at_m[i]);
  }
  const double end_t = theta.empty() ? 0.0 : theta.x_last(), end_w = wake.empty() ? 0.0 : wake.x_last();
  nlohmann::json list = nlohmann::json::array();
  std::vector<Response> kicked, start;
  double lam_sum = 0;
  int lam_n = 0;
  for (size_t i = 0; i < xs.size(); ++i) {
    const double to = std::min(xs[i] + k.window_over_l * l, i + 1 < xs.size() ? xs[i + 1] : 1e300);
    const Response rt = theta.size() >= 3 ? fit_response(theta, xs[i], std::min(to, end_t), ot) : Response{};
    const Response rw = wake.size() >= 3 ? fit_response(wake, xs[i], std::min(to, end_w), ow) : Response{};
    (i == 0 ? start : kicked).push_back(rt);
    list.push_back({{"kind", i == 0 ? "start" : "kick"},
                    {"at_mm", ats[i] * 1e3},
                    {"x_mm", xs[i] * 1e3},
                    {"to_mm", std::min(to, end_t) * 1e3},
                    {"theta", response_json(rt, l, 180.0 / 3.14159265358979323846, "first_swing_deg")},
                    {"wake", response_json(rw, l, 1e3, "first_swing_mm")}});
  }
  const GrowthMean gk = mean_growth(kicked);
  const bool use_kicks = gk.n > 0;
  const GrowthMean g = use_kicks ? gk : mean_growth(start);
  int cycles = 0;
  for (const auto& r : use_kicks ? kicked : start)
    if (std::isfinite(r.wavelength_m)) {
      lam_sum += r.wavelength_m;
      ++lam_n;
      cycles += r.swings;
    }
  const double lam = lam_n ? lam_sum / lam_n : kNaN;
  // the late swing over the first, averaged over the same responses
  double lf_sum = 0;
  int lf_n = 0;
  for (const auto& r : use_kicks ? kicked : start)
    if (std::isfinite(r.late_swing) && r.first_swing > 0) {
      lf_sum += r.late_swing / r.first_swing;
      ++lf_n;
    }
  return {{"signal", "theta"},
          {"from", use_kicks ? "kicks" : "start"},
          {"growth_per_cycle", json_number(g.mean)},
          {"growth_err", json_number(g.err)},
          {"n_fitted", g.n},
          {"wavelength_mm", json_number(lam * 1e3)},
          {"lambda_over_l", json_number(lam / l)},
          {"cycles", 0.5 * cycles},
          {"late_over_first", json_number(lf_n ? lf_sum / lf_n : kNaN)},
          {"kicks", k.at_m.size()},
          {"smoothing_mm", ot.smoothing_m * 1e3},
          {"theta_floor_deg", ot.noise_floor * 180.0 / 3.14159265358979323846},
          {"wake_floor_mm", ow.noise_floor * 1e3},
          {"window_over_l", k.window_over_l},
          {"responses", list}};
}

}  // namespace ss
