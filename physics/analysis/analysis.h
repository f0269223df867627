// Analysis of the wake: wavelength, amplitude, periodicity and the stable/unstable verdict
// of a signal sampled on a uniform x grid (SI: metres). Pure functions, no dependency on
// the rest of the engine. Definitions, formulas and thresholds: docs/analysis.md.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace ss {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A signal on a uniform grid: sample i is at x = x0_m + i * dx_m (dx_m > 0).
struct Signal {
  double x0_m = 0.0;
  double dx_m = 0.0;
  std::vector<double> v;

  std::size_t size() const { return v.size(); }
  bool empty() const { return v.empty(); }
  double x(std::size_t i) const { return x0_m + static_cast<double>(i) * dx_m; }
  double x_last() const { return empty() ? x0_m : x(v.size() - 1); }
  double length_m() const { return static_cast<double>(v.size()) * dx_m; }  // n * dx
};

// ---- preprocessing -------------------------------------------------------------------

enum class Smoothing { none, moving_average, gaussian };

// Centred moving average over `width_m`: odd window of n = 2*round(width/(2 dx)) + 1 samples,
// truncated at the ends (mean of the samples it still covers). n = 1 returns the input.
Signal moving_average(const Signal& s, double width_m);
// Gaussian with the same variance as a moving average of `width_m`: sigma = width / sqrt(12);
// kernel truncated at 4 sigma and renormalised at the ends.
Signal gaussian_smooth(const Signal& s, double width_m);
Signal smooth(const Signal& s, double width_m, Smoothing kind);

struct LineFit {
  double intercept = 0.0;  // value at x = 0
  double slope = 0.0;      // per metre
};
LineFit fit_line(const Signal& s);       // least squares on (x_i, v_i)
Signal detrend_linear(const Signal& s);  // s - fitted line (zero mean, zero slope)

// Resample an irregular series (x_i, v_i) onto a uniform grid of step dx_m from x_from_m to
// x_to_m (default: the data range). Grid point x_j takes the mean of the samples in
// [x_j - dx/2, x_j + dx/2) when there are any (dense data: a bin average, no aliasing of the
// step-by-step noise), otherwise the linear interpolation between the nearest samples on either
// side (sparse data), or the nearest sample beyond the data range. Order of the input does not
// matter (sorted by x internally); non-finite pairs are skipped.
// Throws std::invalid_argument on size mismatch, dx_m <= 0, or fewer than 2 finite samples.
Signal resample_uniform(const std::vector<double>& x_m, const std::vector<double>& v,
                        double dx_m, double x_from_m = kNaN, double x_to_m = kNaN);

// The samples with x in [from_m, to_m] (x0 adjusted). Empty when the interval misses the grid.
Signal slice(const Signal& s, double from_m, double to_m);
// Drop skip_start_m at the start and skip_end_m at the end.
Signal steady_part(const Signal& s, double skip_start_m, double skip_end_m);
// Mean of the samples with x in [from_m, to_m]; NaN when there are none.
double mean_over(const Signal& s, double from_m, double to_m);
double mean(const Signal& s);  // NaN when empty
double rms(const Signal& s);   // sqrt(mean(v^2)), about 0 (not about the mean); NaN when empty

// ---- building blocks (exposed for tests and for other signals: theta, y, S_h) ----------

// Normalised autocorrelation of v (taken as is: detrend first) for lags 0..max_lag:
//   r(k) = sum_{i<n-k} v_i v_{i+k} / sqrt( sum_{i<n-k} v_i^2 * sum_{i>=k} v_i^2 )
// in [-1, 1], r(0) = 1, and r(lambda) = 1 for a perfectly periodic signal whatever its length.
// Computed by FFT, O(n log n). Zero-energy overlap gives r = 0.
std::vector<double> autocorrelation(const std::vector<double>& v, std::size_t max_lag);

struct AcfPeak {
  bool found = false;          // a maximum after a minimum, both with the given prominence
  double min_lag = kNaN;       // lag of the first minimum (samples)
  double lag = kNaN;           // lag of the next maximum, parabolic-refined (samples)
  double height = 0.0;         // r at that maximum (sample value, not interpolated)
};
// Walk r(k) from k = 0: the first minimum is the lowest point before r rises by `prominence`
// above it; the peak is the highest point after it before r falls by `prominence` below it.
// A peak still rising at the last lag is not confirmed (found = false).
AcfPeak first_acf_peak(const std::vector<double>& acf, double prominence = 0.05);

// Wavelength of the highest peak of the Hann-windowed periodogram of s (detrended by the
// caller), with wavelengths restricted to [min_wavelength_m, max_wavelength_m]; zero-padded
// FFT (>= 8x) and parabolic refinement. NaN when the band is empty or the signal is flat.
double periodogram_peak_wavelength(const Signal& s, double min_wavelength_m,
                                   double max_wavelength_m);

// Cycles between successive up-crossings of the mean, with hysteresis: an up-crossing counts
// only if the signal went below mean - h_lo before and rises above mean + h_hi after, where
// h_lo = hysteresis * rms of the samples below the mean and h_hi = hysteresis * rms of those
// above. The crossing position is linearly interpolated. When crossing_smoothing_m > 0 the
// crossings are found on a copy of s smoothed by a moving average of that width (no spurious
// noise cycles); the peak-to-trough heights are taken on s, or on s smoothed over
// extremum_smoothing_m when that is > 0.
struct Cycles {
  std::vector<double> upcrossings_m;   // x of the up-crossings (n_cycles + 1 of them, or none)
  std::vector<double> lengths_m;       // upcrossing[j+1] - upcrossing[j]
  std::vector<double> peak_to_trough;  // max - min of the samples within each cycle
  int count() const { return static_cast<int>(lengths_m.size()); }
};
Cycles find_cycles(const Signal& s, double hysteresis = 0.3, double crossing_smoothing_m = 0.0,
                   double extremum_smoothing_m = 0.0);

// ---- the wake ------------------------------------------------------------------------

struct AnalysisOptions {
  // Smoothing applied to the whole signal before the steady part is cut. Caller: 5 d.
  double smoothing_width_m = 0.0;
  Smoothing smoothing = Smoothing::moving_average;
  // Transient dropped at the start. NaN (default): one wavelength estimated by a first pass on
  // the whole signal (nothing when that pass finds no periodicity >= threshold). 0: none.
  double skip_start_m = kNaN;
  // Dropped at the end (the part near the end of the track / under the slider).
  double skip_end_m = 0.0;
  double periodicity_threshold = 0.3;  // unstable needs periodicity >= this
  int min_cycles = 3;                  // ... and at least this many full cycles
  double floor_amplitude_factor = 1.5; // ... and a > factor * floor amplitude (if a floor given)
  double min_amplitude_m = 0.0;        // ... and a > this absolute minimum. Caller: 0.1 d.
  double crossing_hysteresis = 0.3;    // see find_cycles
  // Crossings of a periodic wake (periodicity >= threshold) are found after a further moving
  // average over this fraction of the ACF wavelength; 0 disables.
  double crossing_smoothing_over_lambda = 0.25;
  // Peaks and troughs of a periodic wake are taken after a further moving average over this
  // fraction of the ACF wavelength (less noise in max - min); 0 disables.
  double extremum_smoothing_over_lambda = 0.0;
  double acf_prominence = 0.05;        // see first_acf_peak
  // A wavelength needs the mean cycle length to agree with the ACF: |mean / lambda_acf - 1| <= this
  // (rejects correlated noise that happens to have an ACF bump).
  double cycle_consistency_tolerance = 0.2;
  // Periodogram cross-check, a warning only: |lambda_periodogram / lambda_acf - 1| <= this.
  double consistency_tolerance = 0.15;

  // The team defaults for grains of mean diameter d_m: smoothing 5 d, min amplitude 0.1 d.
  static AnalysisOptions for_grain_diameter(double d_m);
};

struct WakeAnalysis {
  // Wavelength: from the ACF (first peak after the first minimum), only when the signal is
  // periodic (periodicity >= threshold) with >= min_cycles cycles whose mean length agrees with
  // it (cycle_consistency_tolerance); NaN otherwise.
  bool has_wavelength = false;
  double wavelength_m = kNaN;
  double wavelength_err_m = kNaN;          // std(cycle lengths) / sqrt(cycles)
  double wavelength_std_m = kNaN;          // std(cycle lengths), raw spread
  double wavelength_acf_m = kNaN;          // ACF candidate even when not accepted
  double wavelength_periodogram_m = kNaN;  // cross-check
  double wavelength_cycles_m = kNaN;       // mean cycle length
  bool wavelength_consistent = false;      // periodogram agrees with the ACF within tolerance

  // Amplitude: half the mean peak-to-trough height per cycle; with no cycle, half max - min of
  // the steady part. Always computed: for a stable wake it is the amplitude of the fluctuations.
  // Biased upwards by roughness (docs/analysis.md, "Known biases").
  double amplitude_m = kNaN;
  double amplitude_err_m = kNaN;      // std(peak-to-trough) / (2 sqrt(cycles)); NaN if < 2
  double amplitude_rms_m = kNaN;      // sqrt(2) * rms of the smoothed detrended steady part

  double periodicity = 0.0;           // height of the first ACF peak; 0 when there is none
  double rms_m = kNaN;                // rms of the smoothed detrended steady part
  double rms_over_floor = kNaN;       // rms_m / floor's rms_m; NaN without a floor
  double floor_amplitude_m = kNaN;    // the floor analysed the same way; NaN without a floor
  double noise_floor_m = 0.0;         // amplitude threshold used: max(min_amplitude, factor*floor)
  int cycles = 0;                     // full cycles in the steady part

  double mean_m = kNaN;               // mean of the (unsmoothed) steady part, before detrending
  double trend_slope = 0.0;           // slope removed by detrending (dimensionless)
  double steady_from_m = kNaN, steady_to_m = kNaN;  // x range of the steady part
  double skip_start_used_m = 0.0;

  bool stable = true;
  std::string reason;  // why stable / unstable / no wavelength, in words
};

// Analyse a wake. `floor` (optional): the untouched surface, analysed the same way (same
// smoothing, cut to the same x range when it covers it, detrended).
// Throws std::invalid_argument on dx <= 0, non-finite samples or invalid options.
WakeAnalysis analyse_wake(const Signal& s, const AnalysisOptions& opt,
                          const Signal* floor = nullptr);

}  // namespace ss
