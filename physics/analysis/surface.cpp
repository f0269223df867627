#include "physics/analysis/surface.h"

#include <cmath>
#include <limits>

namespace ss {

SurfaceProfile surface_profile(const GrainState& g, double x0_m, double x1_m, double bin_m, bool include_fixed) {
  SurfaceProfile s;
  s.x0_m = x0_m;
  s.bin_m = bin_m;
  const size_t nb = static_cast<size_t>(std::max(0.0, std::floor((x1_m - x0_m) / bin_m)));
  s.top_m.assign(nb, -std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < g.size(); ++i) {
    if (g.fixed[i] && !include_fixed) continue;
    const double r = g.r[i];
    const double lo = (g.x[i] - r - x0_m) / bin_m - 0.5, hi = (g.x[i] + r - x0_m) / bin_m - 0.5;
    const long k0 = std::max(0L, static_cast<long>(std::ceil(lo)));
    const long k1 = std::min(static_cast<long>(nb) - 1, static_cast<long>(std::floor(hi)));
    for (long k = k0; k <= k1; ++k) {
      const double xc = x0_m + (k + 0.5) * bin_m;
      const double dx = xc - g.x[i];
      const double top = g.y[i] + std::sqrt(std::max(0.0, r * r - dx * dx));
      if (top > s.top_m[static_cast<size_t>(k)]) s.top_m[static_cast<size_t>(k)] = top;
    }
  }
  for (double& t : s.top_m)
    if (std::isinf(t)) t = std::numeric_limits<double>::quiet_NaN();
  return s;
}

double mean_height(const SurfaceProfile& s, double xa_m, double xb_m) {
  double sum = 0;
  long n = 0;
  for (size_t k = 0; k < s.top_m.size(); ++k) {
    const double xc = s.x0_m + (k + 0.5) * s.bin_m;
    if (xc < xa_m || xc > xb_m || std::isnan(s.top_m[k])) continue;
    sum += s.top_m[k];
    ++n;
  }
  return n ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace ss
