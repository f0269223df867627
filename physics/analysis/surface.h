// The free surface of the bed: for bins of width `bin` along x, the height of the top of the
// highest grain above the bin centre (what a vertical ray from above hits first), in double.
#pragma once

#include <vector>

#include "physics/engine/grains.h"

namespace ss {

struct SurfaceProfile {
  double x0_m = 0, bin_m = 0;      // bin k is centred at x0 + (k + 0.5) bin
  std::vector<double> top_m;       // NaN where no grain covers the bin centre
};

// Mobile grains only (fixed floor grains are ignored unless include_fixed).
SurfaceProfile surface_profile(const GrainState& g, double x0_m, double x1_m, double bin_m, bool include_fixed = false);
// Mean of the finite bins in [xa, xb].
double mean_height(const SurfaceProfile& s, double xa_m, double xb_m);

}  // namespace ss
