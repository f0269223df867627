// Wake analysis: see analysis.h and docs/analysis.md.
#include "physics/analysis/analysis.h"

#include "physics/io/number_text.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

namespace ss {
namespace {

using cplx = std::complex<double>;
constexpr std::size_t kMinSteadySamples = 8;

std::size_t next_pow2(std::size_t n) {
  std::size_t m = 1;
  while (m < n) m <<= 1;
  return m;
}

// In-place iterative radix-2 FFT; inverse without the 1/n factor.
void fft(std::vector<cplx>& a, bool inverse) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double ang = 2 * std::numbers::pi / static_cast<double>(len) * (inverse ? 1 : -1);
    const std::size_t half = len / 2;
    // Twiddles computed directly (no recurrence drift).
    std::vector<cplx> w(half);
    for (std::size_t k = 0; k < half; ++k) w[k] = std::polar(1.0, ang * static_cast<double>(k));
    for (std::size_t i = 0; i < n; i += len)
      for (std::size_t k = 0; k < half; ++k) {
        const cplx u = a[i + k], v = a[i + k + half] * w[k];
        a[i + k] = u + v;
        a[i + k + half] = u - v;
      }
  }
}

void check_signal(const Signal& s, const char* what) {
  if (!std::isfinite(s.x0_m))
    throw std::invalid_argument(std::string(what) + ": x0_m is not finite");
  if (s.size() > 1 && !(s.dx_m > 0 && std::isfinite(s.dx_m)))
    throw std::invalid_argument(std::string(what) + ": dx_m = " + fmt("%g", s.dx_m) +
                                " must be > 0");
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!std::isfinite(s.v[i]))
      throw std::invalid_argument(std::string(what) + ": sample " + std::to_string(i) +
                                  " (x = " + fmt("%g m", s.x(i)) + ") is not finite");
}

void check_options(const AnalysisOptions& o) {
  auto bad = [](const char* key, double v) {
    throw std::invalid_argument(std::string("analysis option ") + key + " = " + fmt("%g", v) +
                                " is invalid");
  };
  if (!(o.smoothing_width_m >= 0) || !std::isfinite(o.smoothing_width_m))
    bad("smoothing_width_m", o.smoothing_width_m);
  if (!std::isnan(o.skip_start_m) && !(o.skip_start_m >= 0 && std::isfinite(o.skip_start_m)))
    bad("skip_start_m", o.skip_start_m);
  if (!(o.skip_end_m >= 0) || !std::isfinite(o.skip_end_m)) bad("skip_end_m", o.skip_end_m);
  if (!std::isfinite(o.periodicity_threshold))
    bad("periodicity_threshold", o.periodicity_threshold);
  if (o.min_cycles < 1) bad("min_cycles", o.min_cycles);
  if (!(o.floor_amplitude_factor >= 0) || !std::isfinite(o.floor_amplitude_factor))
    bad("floor_amplitude_factor", o.floor_amplitude_factor);
  if (!(o.min_amplitude_m >= 0) || !std::isfinite(o.min_amplitude_m))
    bad("min_amplitude_m", o.min_amplitude_m);
  if (!(o.crossing_hysteresis >= 0) || !std::isfinite(o.crossing_hysteresis))
    bad("crossing_hysteresis", o.crossing_hysteresis);
  if (!(o.crossing_smoothing_over_lambda >= 0) || !std::isfinite(o.crossing_smoothing_over_lambda))
    bad("crossing_smoothing_over_lambda", o.crossing_smoothing_over_lambda);
  if (!(o.acf_prominence >= 0) || !std::isfinite(o.acf_prominence))
    bad("acf_prominence", o.acf_prominence);
  if (!(o.consistency_tolerance >= 0)) bad("consistency_tolerance", o.consistency_tolerance);
  if (!(o.cycle_consistency_tolerance >= 0))
    bad("cycle_consistency_tolerance", o.cycle_consistency_tolerance);
}

struct MeanStd {
  double mean = kNaN, std = kNaN;  // std: sample standard deviation (n - 1), NaN if n < 2
};
MeanStd mean_std(const std::vector<double>& v) {
  MeanStd r;
  if (v.empty()) return r;
  r.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  if (v.size() < 2) return r;
  double ss = 0;
  for (double x : v) ss += (x - r.mean) * (x - r.mean);
  r.std = std::sqrt(ss / static_cast<double>(v.size() - 1));
  return r;
}

// Everything measured on one prepared (smoothed, cut) signal.
struct Measured {
  bool flat = false;
  double rms = kNaN;
  double slope = 0.0;
  AcfPeak peak;
  double lambda_acf = kNaN, lambda_pgram = kNaN;
  Cycles cycles;
  double amplitude = kNaN, amplitude_err = kNaN;
};

Measured measure(const Signal& sm, const AnalysisOptions& o, bool full) {
  Measured m;
  const LineFit fit = fit_line(sm);
  m.slope = fit.slope;
  const Signal det = detrend_linear(sm);
  m.rms = rms(det);
  const double scale = rms(sm);
  if (!(m.rms > 1e-12 * scale) || m.rms == 0.0) {
    m.flat = true;
    m.rms = 0.0;
    m.amplitude = 0.0;
    return m;
  }
  m.peak = first_acf_peak(autocorrelation(det.v, det.size() / 2), o.acf_prominence);
  if (m.peak.found) m.lambda_acf = m.peak.lag * det.dx_m;
  if (!full) return m;
  m.lambda_pgram = periodogram_peak_wavelength(
      det, std::max(4 * det.dx_m, 2 * o.smoothing_width_m), det.length_m() / 2);
  const bool periodic = m.peak.found && m.peak.height >= o.periodicity_threshold;
  m.cycles = find_cycles(det, o.crossing_hysteresis,
                         periodic ? o.crossing_smoothing_over_lambda * m.lambda_acf : 0.0,
                         periodic ? o.extremum_smoothing_over_lambda * m.lambda_acf : 0.0);
  if (m.cycles.count() > 0) {
    const MeanStd p = mean_std(m.cycles.peak_to_trough);
    m.amplitude = p.mean / 2;
    m.amplitude_err = p.std / (2 * std::sqrt(static_cast<double>(m.cycles.count())));
  } else {
    const auto [lo, hi] = std::minmax_element(det.v.begin(), det.v.end());
    m.amplitude = (*hi - *lo) / 2;
  }
  return m;
}

}  // namespace

// ---------------------------------------------------------------- preprocessing

Signal moving_average(const Signal& s, double width_m) {
  if (s.size() < 2 || !(width_m > 0)) return s;
  const auto half = static_cast<std::ptrdiff_t>(std::llround(width_m / (2 * s.dx_m)));
  if (half <= 0) return s;
  const auto n = static_cast<std::ptrdiff_t>(s.size());
  const double mu = mean(s);  // prefix sums of deviations: no loss of the ripples to an offset
  std::vector<double> pre(s.size() + 1, 0.0);
  for (std::ptrdiff_t i = 0; i < n; ++i) pre[i + 1] = pre[i] + (s.v[i] - mu);
  Signal r{s.x0_m, s.dx_m, std::vector<double>(s.size())};
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, i - half);
    const std::ptrdiff_t hi = std::min<std::ptrdiff_t>(n - 1, i + half);
    r.v[i] = mu + (pre[hi + 1] - pre[lo]) / static_cast<double>(hi - lo + 1);
  }
  return r;
}

Signal gaussian_smooth(const Signal& s, double width_m) {
  if (s.size() < 2 || !(width_m > 0)) return s;
  const double sigma = width_m / std::sqrt(12.0) / s.dx_m;  // in samples
  if (sigma < 0.3) return s;
  const auto half = static_cast<std::ptrdiff_t>(std::ceil(4 * sigma));
  std::vector<double> k(static_cast<std::size_t>(2 * half + 1));
  for (std::ptrdiff_t j = -half; j <= half; ++j)
    k[j + half] = std::exp(-0.5 * (j / sigma) * (j / sigma));
  const auto n = static_cast<std::ptrdiff_t>(s.size());
  Signal r{s.x0_m, s.dx_m, std::vector<double>(s.size())};
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    double num = 0, den = 0;
    const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(-half, -i);
    const std::ptrdiff_t hi = std::min<std::ptrdiff_t>(half, n - 1 - i);
    for (std::ptrdiff_t j = lo; j <= hi; ++j) {
      num += k[j + half] * s.v[i + j];
      den += k[j + half];
    }
    r.v[i] = num / den;
  }
  return r;
}

Signal smooth(const Signal& s, double width_m, Smoothing kind) {
  switch (kind) {
    case Smoothing::moving_average: return moving_average(s, width_m);
    case Smoothing::gaussian: return gaussian_smooth(s, width_m);
    case Smoothing::none: break;
  }
  return s;
}

LineFit fit_line(const Signal& s) {
  LineFit f;
  const std::size_t n = s.size();
  if (n == 0) return f;
  const double mu = mean(s);
  if (n == 1) {
    f.intercept = mu;
    return f;
  }
  const double ic = (static_cast<double>(n) - 1) / 2;  // centre index
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double u = static_cast<double>(i) - ic;
    sxy += u * (s.v[i] - mu);
    sxx += u * u;
  }
  const double slope_per_sample = sxy / sxx;
  f.slope = slope_per_sample / s.dx_m;
  f.intercept = mu - f.slope * (s.x0_m + ic * s.dx_m);
  return f;
}

Signal detrend_linear(const Signal& s) {
  Signal r = s;
  const std::size_t n = s.size();
  if (n == 0) return r;
  // Same fit, evaluated in centred coordinates for precision.
  const double mu = mean(s);
  const double ic = (static_cast<double>(n) - 1) / 2;
  const double slope_per_sample = fit_line(s).slope * s.dx_m;
  for (std::size_t i = 0; i < n; ++i)
    r.v[i] = (s.v[i] - mu) - slope_per_sample * (static_cast<double>(i) - ic);
  return r;
}

Signal resample_uniform(const std::vector<double>& x_m, const std::vector<double>& v,
                        double dx_m, double x_from_m, double x_to_m) {
  if (x_m.size() != v.size())
    throw std::invalid_argument("resample_uniform: " + std::to_string(x_m.size()) +
                                " x values but " + std::to_string(v.size()) + " values");
  if (!(dx_m > 0) || !std::isfinite(dx_m))
    throw std::invalid_argument("resample_uniform: dx_m = " + fmt("%g", dx_m) + " must be > 0");
  std::vector<std::pair<double, double>> p;
  p.reserve(x_m.size());
  for (std::size_t i = 0; i < x_m.size(); ++i)
    if (std::isfinite(x_m[i]) && std::isfinite(v[i])) p.emplace_back(x_m[i], v[i]);
  if (p.size() < 2)
    throw std::invalid_argument("resample_uniform: fewer than 2 finite samples");
  std::stable_sort(p.begin(), p.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  const double from = std::isnan(x_from_m) ? p.front().first : x_from_m;
  const double to = std::isnan(x_to_m) ? p.back().first : x_to_m;
  if (!(to >= from))
    throw std::invalid_argument("resample_uniform: empty range [" + fmt("%g", from) + ", " +
                                fmt("%g", to) + "]");
  const auto n = static_cast<std::size_t>(std::floor((to - from) / dx_m + 1e-9)) + 1;
  Signal r{from, dx_m, std::vector<double>(n, 0.0)};
  std::vector<std::size_t> count(n, 0);
  for (const auto& [x, val] : p) {
    const double j = std::floor((x - from) / dx_m + 0.5);
    if (j >= 0 && j < static_cast<double>(n)) {
      r.v[static_cast<std::size_t>(j)] += val;
      ++count[static_cast<std::size_t>(j)];
    }
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (count[j] > 0) {
      r.v[j] /= static_cast<double>(count[j]);
      continue;
    }
    const double xj = r.x(j);
    const auto it = std::lower_bound(p.begin(), p.end(), xj,
                                     [](const auto& a, double x) { return a.first < x; });
    if (it == p.begin()) {
      r.v[j] = p.front().second;
    } else if (it == p.end()) {
      r.v[j] = p.back().second;
    } else {
      const auto& b = *it;
      const auto& a = *(it - 1);
      r.v[j] = b.first > a.first
                   ? a.second + (b.second - a.second) * (xj - a.first) / (b.first - a.first)
                   : b.second;
    }
  }
  return r;
}

Signal slice(const Signal& s, double from_m, double to_m) {
  Signal r{s.x0_m, s.dx_m, {}};
  if (s.empty() || !(to_m >= from_m)) return r;
  const double tol = 1e-9;  // in samples: endpoints on the grid are included
  const double ia = std::max(0.0, std::ceil((from_m - s.x0_m) / s.dx_m - tol));
  const double ib = std::min(static_cast<double>(s.size()) - 1,
                             std::floor((to_m - s.x0_m) / s.dx_m + tol));
  if (!(ib >= ia)) return r;
  const auto a = static_cast<std::size_t>(ia), b = static_cast<std::size_t>(ib);
  r.x0_m = s.x(a);
  r.v.assign(s.v.begin() + static_cast<std::ptrdiff_t>(a),
             s.v.begin() + static_cast<std::ptrdiff_t>(b) + 1);
  return r;
}

Signal steady_part(const Signal& s, double skip_start_m, double skip_end_m) {
  return slice(s, s.x0_m + skip_start_m, s.x_last() - skip_end_m);
}

double mean(const Signal& s) {
  if (s.empty()) return kNaN;
  return std::accumulate(s.v.begin(), s.v.end(), 0.0) / static_cast<double>(s.size());
}

double rms(const Signal& s) {
  if (s.empty()) return kNaN;
  double q = 0;
  for (double x : s.v) q += x * x;
  return std::sqrt(q / static_cast<double>(s.size()));
}

double mean_over(const Signal& s, double from_m, double to_m) {
  return mean(slice(s, from_m, to_m));
}

// ---------------------------------------------------------------- building blocks

std::vector<double> autocorrelation(const std::vector<double>& v, std::size_t max_lag) {
  const std::size_t n = v.size();
  if (n == 0) return {};
  max_lag = std::min(max_lag, n - 1);
  const std::size_t m = next_pow2(2 * n);
  std::vector<cplx> a(m, 0.0);
  for (std::size_t i = 0; i < n; ++i) a[i] = v[i];
  fft(a, false);
  for (auto& c : a) c = std::norm(c);
  fft(a, true);
  std::vector<double> pre(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) pre[i + 1] = pre[i] + v[i] * v[i];
  std::vector<double> r(max_lag + 1, 0.0);
  for (std::size_t k = 0; k <= max_lag; ++k) {
    const double head = pre[n - k], tail = pre[n] - pre[k];
    const double den = std::sqrt(head * tail);
    if (den > 0) r[k] = std::clamp(a[k].real() / static_cast<double>(m) / den, -1.0, 1.0);
  }
  if (pre[n] > 0) r[0] = 1.0;
  return r;
}

AcfPeak first_acf_peak(const std::vector<double>& acf, double prominence) {
  AcfPeak p;
  if (acf.size() < 3) return p;
  bool descending = true;
  double mn = acf[0], mx = 0;
  std::size_t mn_k = 0, mx_k = 0;
  for (std::size_t k = 1; k < acf.size(); ++k) {
    const double r = acf[k];
    if (descending) {
      if (r < mn) {
        mn = r;
        mn_k = k;
      } else if (r > mn + prominence) {
        descending = false;
        p.min_lag = static_cast<double>(mn_k);
        mx = r;
        mx_k = k;
      }
    } else {
      if (r > mx) {
        mx = r;
        mx_k = k;
      } else if (r < mx - prominence) {
        p.found = true;
        break;
      }
    }
  }
  if (!p.found) {
    p.min_lag = kNaN;
    return p;
  }
  p.height = mx;
  double off = 0;
  if (mx_k > 0 && mx_k + 1 < acf.size()) {
    const double a = acf[mx_k - 1], b = acf[mx_k], c = acf[mx_k + 1];
    const double den = a - 2 * b + c;
    if (den < 0) off = std::clamp(0.5 * (a - c) / den, -0.5, 0.5);
  }
  p.lag = static_cast<double>(mx_k) + off;
  return p;
}

double periodogram_peak_wavelength(const Signal& s, double min_wavelength_m,
                                   double max_wavelength_m) {
  const std::size_t n = s.size();
  if (n < 4 || !(max_wavelength_m >= min_wavelength_m) || !(min_wavelength_m > 0)) return kNaN;
  const std::size_t m = next_pow2(8 * n);
  std::vector<cplx> a(m, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double w =
        0.5 * (1 - std::cos(2 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n - 1)));
    a[i] = w * s.v[i];
  }
  fft(a, false);
  const double span = static_cast<double>(m) * s.dx_m;  // q-th bin is wavelength span / q
  const auto q_lo = static_cast<std::size_t>(std::max(1.0, std::ceil(span / max_wavelength_m)));
  const auto q_hi = static_cast<std::size_t>(
      std::min(static_cast<double>(m / 2 - 1), std::floor(span / min_wavelength_m)));
  if (q_lo > q_hi) return kNaN;
  std::size_t best = q_lo;
  double pbest = -1;
  for (std::size_t q = q_lo; q <= q_hi; ++q) {
    const double pw = std::norm(a[q]);
    if (pw > pbest) {
      pbest = pw;
      best = q;
    }
  }
  if (!(pbest > 0)) return kNaN;
  // Gaussian (log-parabolic) interpolation of the peak bin.
  double off = 0;
  const double pa = std::norm(a[best - 1]), pc = std::norm(a[best + 1]);
  if (pa > 0 && pc > 0) {
    const double la = std::log(pa), lb = std::log(pbest), lc = std::log(pc);
    const double den = la - 2 * lb + lc;
    if (den < 0) off = std::clamp(0.5 * (la - lc) / den, -0.5, 0.5);
  }
  return span / (static_cast<double>(best) + off);
}

Cycles find_cycles(const Signal& s0, double hysteresis, double crossing_smoothing_m,
                   double extremum_smoothing_m) {
  Cycles c;
  const std::size_t n = s0.size();
  if (n < 3) return c;
  const Signal cs = moving_average(s0, crossing_smoothing_m);  // crossings on cs
  const Signal s = moving_average(s0, extremum_smoothing_m);   // extremes on s
  const double mu = mean(cs);
  double qlo = 0, qhi = 0;
  std::size_t nlo = 0, nhi = 0;
  for (double x : cs.v) {
    const double u = x - mu;
    if (u < 0) {
      qlo += u * u;
      ++nlo;
    } else if (u > 0) {
      qhi += u * u;
      ++nhi;
    }
  }
  if (nlo == 0 || nhi == 0) return c;
  const double h_lo = hysteresis * std::sqrt(qlo / static_cast<double>(nlo));
  const double h_hi = hysteresis * std::sqrt(qhi / static_cast<double>(nhi));
  bool armed = false;
  double cand = kNaN;
  for (std::size_t i = 0; i < n; ++i) {
    const double u = cs.v[i] - mu;
    if (u < -h_lo) {
      armed = true;
      cand = kNaN;
    }
    if (armed && i > 0) {
      const double up = cs.v[i - 1] - mu;
      if (up < 0 && u >= 0) cand = s.x(i - 1) + s.dx_m * (-up) / (u - up);
    }
    if (armed && u > h_hi && !std::isnan(cand)) {
      c.upcrossings_m.push_back(cand);
      armed = false;
      cand = kNaN;
    }
  }
  if (c.upcrossings_m.size() < 2) {
    c.upcrossings_m.clear();
    return c;
  }
  for (std::size_t j = 0; j + 1 < c.upcrossings_m.size(); ++j) {
    const double xa = c.upcrossings_m[j], xb = c.upcrossings_m[j + 1];
    c.lengths_m.push_back(xb - xa);
    const auto ia = static_cast<std::size_t>(std::ceil((xa - s.x0_m) / s.dx_m));
    const auto ib = std::min(n, static_cast<std::size_t>(std::ceil((xb - s.x0_m) / s.dx_m)));
    double lo = s.v[ia], hi = s.v[ia];
    for (std::size_t i = ia; i < ib; ++i) {
      lo = std::min(lo, s.v[i]);
      hi = std::max(hi, s.v[i]);
    }
    c.peak_to_trough.push_back(hi - lo);
  }
  return c;
}

// ---------------------------------------------------------------- the wake

AnalysisOptions AnalysisOptions::for_grain_diameter(double d_m) {
  AnalysisOptions o;
  o.smoothing_width_m = 5 * d_m;
  o.min_amplitude_m = 0.1 * d_m;
  return o;
}

WakeAnalysis analyse_wake(const Signal& s, const AnalysisOptions& opt, const Signal* floor) {
  check_signal(s, "wake signal");
  check_options(opt);
  if (floor) check_signal(*floor, "floor signal");

  WakeAnalysis w;
  w.noise_floor_m = opt.min_amplitude_m;
  const Signal sm = smooth(s, opt.smoothing_width_m, opt.smoothing);

  // Transient: given, or one wavelength from a first pass over the whole signal.
  double skip = opt.skip_start_m;
  if (std::isnan(skip)) {
    skip = 0;
    const Signal whole = steady_part(sm, 0, opt.skip_end_m);
    if (whole.size() >= kMinSteadySamples) {
      const Measured first = measure(whole, opt, false);
      if (!first.flat && first.peak.found && first.peak.height >= opt.periodicity_threshold)
        skip = first.lambda_acf;
    }
  }
  w.skip_start_used_m = skip;
  const double from = s.x0_m + skip, to = s.x_last() - opt.skip_end_m;
  const Signal st = slice(sm, from, to);
  if (st.size() < kMinSteadySamples) {
    w.reason = "steady part too short: " + std::to_string(st.size()) +
               " samples left after dropping " + fmt("%.4g mm", skip * 1e3) + " at the start and " +
               fmt("%.4g mm", opt.skip_end_m * 1e3) + " at the end (0 full cycles)";
    w.cycles = 0;
    return w;
  }
  w.steady_from_m = st.x0_m;
  w.steady_to_m = st.x_last();
  w.mean_m = mean(slice(s, from, to));

  const Measured m = measure(st, opt, true);
  w.trend_slope = m.slope;
  w.rms_m = m.rms;
  w.amplitude_rms_m = std::sqrt(2.0) * m.rms;
  w.amplitude_m = m.amplitude;
  w.amplitude_err_m = m.amplitude_err;
  w.periodicity = m.peak.found ? m.peak.height : 0.0;
  w.wavelength_acf_m = m.lambda_acf;
  w.wavelength_periodogram_m = m.lambda_pgram;
  w.cycles = m.cycles.count();
  if (w.cycles > 0) {
    const MeanStd l = mean_std(m.cycles.lengths_m);
    w.wavelength_cycles_m = l.mean;
    w.wavelength_std_m = l.std;
  }

  // The floor, analysed the same way over the same x range when it covers it.
  if (floor) {
    const Signal fsm = smooth(*floor, opt.smoothing_width_m, opt.smoothing);
    Signal fst = slice(fsm, w.steady_from_m, w.steady_to_m);
    if (fst.size() < kMinSteadySamples) fst = fsm;
    if (fst.size() >= kMinSteadySamples) {
      const Measured f = measure(fst, opt, true);
      w.floor_amplitude_m = f.amplitude;
      if (f.rms > 0) w.rms_over_floor = m.rms / f.rms;
      w.noise_floor_m = std::max(opt.min_amplitude_m, opt.floor_amplitude_factor * f.amplitude);
    }
  }

  // Verdict.
  std::vector<std::string> fails;
  const bool periodic = !m.flat && m.peak.found && w.periodicity >= opt.periodicity_threshold;
  if (m.flat) {
    fails.push_back("flat signal (nothing left after detrending), periodicity 0");
  } else if (!m.peak.found) {
    fails.push_back("periodicity 0: no autocorrelation maximum after its first minimum within "
                    "half the steady part");
  } else if (!periodic) {
    fails.push_back("periodicity " + fmt("%.2f", w.periodicity) + " < " +
                    fmt("%.2f", opt.periodicity_threshold));
  }
  const bool enough_cycles = w.cycles >= opt.min_cycles;
  if (!enough_cycles)
    fails.push_back(std::to_string(w.cycles) + " full cycle(s) in the steady part (need " +
                    std::to_string(opt.min_cycles) + ")");
  const bool cycles_agree =
      enough_cycles && std::isfinite(m.lambda_acf) &&
      std::abs(w.wavelength_cycles_m / m.lambda_acf - 1) <= opt.cycle_consistency_tolerance;
  if (periodic && enough_cycles && !cycles_agree)
    fails.push_back("mean cycle length " + fmt("%.4g mm", w.wavelength_cycles_m * 1e3) +
                    " disagrees with the autocorrelation wavelength " +
                    fmt("%.4g mm", m.lambda_acf * 1e3) + " (not a regular train)");
  w.has_wavelength = periodic && enough_cycles && cycles_agree;
  if (w.has_wavelength) {
    w.wavelength_m = m.lambda_acf;
    w.wavelength_err_m = w.wavelength_std_m / std::sqrt(static_cast<double>(w.cycles));
  }
  const bool above = w.amplitude_m > w.noise_floor_m;
  if (!above)
    fails.push_back("amplitude " + fmt("%.4g mm", w.amplitude_m * 1e3) + " <= noise floor " +
                    fmt("%.4g mm", w.noise_floor_m * 1e3));
  w.wavelength_consistent =
      std::isfinite(m.lambda_acf) && std::isfinite(m.lambda_pgram) &&
      std::abs(m.lambda_pgram / m.lambda_acf - 1) <= opt.consistency_tolerance;

  w.stable = !(w.has_wavelength && above);
  if (w.stable) {
    w.reason = "stable: ";
    for (std::size_t i = 0; i < fails.size(); ++i) w.reason += (i ? "; " : "") + fails[i];
  } else {
    w.reason = "ripples: periodicity " + fmt("%.2f", w.periodicity) + " >= " +
               fmt("%.2f", opt.periodicity_threshold) + ", " + std::to_string(w.cycles) +
               " cycles, amplitude " + fmt("%.4g mm", w.amplitude_m * 1e3) + " > noise floor " +
               fmt("%.4g mm", w.noise_floor_m * 1e3);
  }
  if (w.has_wavelength && !w.wavelength_consistent)
    w.reason += "; warning: periodogram peak at " +
                fmt("%.4g mm", w.wavelength_periodogram_m * 1e3) +
                " disagrees with the ACF wavelength " + fmt("%.4g mm", w.wavelength_m * 1e3);
  return w;
}

}  // namespace ss
