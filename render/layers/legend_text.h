// Numbers for legends and labels, shared by the layers.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "physics/io/number_text.h"

namespace ss::legend_text {

using ss::fmt;
// Short number for a legend: 3 significant digits, no trailing zeros.
inline std::string num(double v) { return fmt("%.3g", v); }

// The largest of 1, 2, 5 x 10^k not above v.
inline double nice_floor(double v) {
  if (!(v > 0)) return 0;
  const double e = std::pow(10.0, std::floor(std::log10(v)));
  const double m = v / e;
  return (m >= 5 ? 5 : m >= 2 ? 2 : 1) * e;
}

inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = static_cast<size_t>(q * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

}  // namespace ss::legend_text
