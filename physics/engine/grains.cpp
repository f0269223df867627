#include "physics/engine/grains.h"

#include <cmath>

namespace ss {

uint32_t GrainState::add(double x_m, double y_m, double r_m, double areal_density, bool is_fixed) {
  const double mass = areal_density * M_PI * r_m * r_m;
  x.push_back(x_m);
  y.push_back(y_m);
  vx.push_back(0.0);
  vy.push_back(0.0);
  w.push_back(0.0);
  fx.push_back(0.0);
  fy.push_back(0.0);
  tq.push_back(0.0);
  r.push_back(r_m);
  m.push_back(mass);
  inv_m.push_back(is_fixed ? 0.0 : 1.0 / mass);
  inv_I.push_back(is_fixed ? 0.0 : 2.0 / (mass * r_m * r_m));
  fixed.push_back(is_fixed ? 1 : 0);
  active.push_back(0);
  return static_cast<uint32_t>(x.size() - 1);
}

void GrainState::reserve(size_t n) {
  for (auto* v : {&x, &y, &vx, &vy, &w, &fx, &fy, &tq, &r, &m, &inv_m, &inv_I}) v->reserve(n);
  fixed.reserve(n);
  active.reserve(n);
}

}  // namespace ss
