// The response of the slider to a kick (or to the start of the drive): the growth rate per cycle
// of the oscillation that follows and its wavelength, from the successive swings of a signal on
// the travel axis (the pitch theta, or the wake's height).
//
// A swing is the height from one extremum to the next (peak to trough or trough to peak). The
// extrema are found with a hysteresis equal to the noise floor: a turn counts only once the signal
// has come back from it by more than the floor, so noise below the floor makes no extrema. The
// growth per cycle sigma is twice the least-squares slope of ln(swing) against the swing's index
// (two swings per cycle): sigma < 0 is a damped response, sigma >= 0 a sustained or growing one;
// exp(sigma) is the ratio of one cycle's amplitude to the previous one's. The wavelength is twice
// the mean distance between successive extrema. Definitions and their biases: docs/analysis.md,
// "Kick responses".
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "physics/analysis/analysis.h"

namespace ss {

struct ResponseOptions {
  double smoothing_m = 0.0;  // moving average over this width before the extrema are found
  double noise_floor = 0.0;  // hysteresis of the extrema and smallest swing counted (signal units)
  int max_swings = 6;        // at most this many swings are fitted (three cycles)
  int min_swings = 3;        // fewer: no error bar (two swings still give a growth from their ratio)
};

struct Response {
  double from_m = kNaN, to_m = kNaN;  // the stretch analysed
  int swings = 0;                     // swings fitted
  double cycles = 0.0;                // swings / 2
  double growth_per_cycle = kNaN;     // sigma; NaN without a swing
  bool upper_bound = false;           // one swing only: growth_per_cycle is 2 ln(floor / swing), a bound
  double growth_err = kNaN;           // standard error of sigma; NaN below min_swings
  double wavelength_m = kNaN;         // twice the mean spacing of the extrema
  double wavelength_err_m = kNaN;     // twice the standard error of that mean; NaN below 3 spacings
  double first_swing = kNaN;          // the first swing (signal units)
  // the median swing starting in the stretch's second half, 0 without one: what the response
  // settles to (the noise for a damped one, its own swing for a sustained one)
  double late_swing = kNaN;
  std::vector<double> extrema_x_m, extrema_v;  // the extrema that bound the swings fitted
  std::string reason;                 // what was measured, or why not, in words
};

// The response within [from_m, to_m] of s. The extremum at the stretch's first sample (the level
// the kick started from) is not a turn of the response and is dropped.
// Throws std::invalid_argument for a non-uniform signal or bad options.
Response fit_response(const Signal& s, double from_m, double to_m, const ResponseOptions& o);

// The mean of the finite growth rates of several responses (a bound counted at its value), and its
// standard error: the spread of the responses over sqrt(n) for n >= 2, the one response's own
// error for n = 1.
struct GrowthMean {
  double mean = kNaN, err = kNaN;
  int n = 0;
};
GrowthMean mean_growth(const std::vector<Response>& r);

// The kick responses of one run, as summary.json's object "kick": the start of the drive (x = 0)
// and each kick, fitted on the pitch and on the wake over the stretch up to the next kick or
// window_over_l slider lengths, whichever comes first. The headline growth_per_cycle, growth_err,
// wavelength_mm, lambda_over_l and cycles are the pitch's, over the kicks when any was fitted,
// else the start's.
struct KickSetup {
  double slider_length_m = 0, grain_diameter_m = 0;
  std::vector<double> at_m;  // drive distances of the kicks
  std::vector<double> x_m;   // the slider's travel at each kick (the signals' axis)
  double window_over_l = 10.0;     // a response is followed this far at most
  // Both signals are smoothed over max(5 d, smoothing_over_l l): a wavelength of 2 l keeps 90 %
  // of its swing, the grain-scale bumps do not make extrema.
  double smoothing_over_l = 0.5;
  // Noise floors, as swings: a grain's bump under one end tilts the slider by about d / l, so
  // the pitch's floor is theta_floor_over_d_per_l d / l [rad]; the wake's is wake_floor_over_d d.
  double theta_floor_over_d_per_l = 0.5;
  double wake_floor_over_d = 0.2;
};
nlohmann::json kick_responses_json(const Signal& theta_rad, const Signal& wake_m, const KickSetup& k);

}  // namespace ss
