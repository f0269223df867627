#include "app/pick.h"

#include <cmath>
#include <limits>

namespace ss::app {

namespace {

void fill_contacts(const FrameSnapshot& f, Pick& p) {
  // as the force of the other body on the picked one: F = fn n + ft t, n from the other to the
  // picked one, t = n turned +90 deg (for j the snapshot's n flips, fn and ft stay)
  const bool grain = p.kind == Pick::Kind::grain;
  const int32_t me = grain ? static_cast<int32_t>(p.index) : -1 - static_cast<int32_t>(p.index);
  for (const auto& c : f.contacts) {
    PickContact k;
    if (grain && c.i == me) k.other = c.j, k.nx = c.nx, k.ny = c.ny;
    else if (c.j == me) k.other = c.i, k.nx = -c.nx, k.ny = -c.ny;
    else continue;
    k.other_id = k.other >= 0 ? f.id_of(static_cast<size_t>(k.other)) : k.other;
    k.fn_N = c.fn_N;
    k.ft_N = c.ft_N;
    k.fx_N = c.fn_N * k.nx - c.ft_N * k.ny;
    k.fy_N = c.fn_N * k.ny + c.ft_N * k.nx;
    p.sum_fx_N += k.fx_N;
    p.sum_fy_N += k.fy_N;
    p.contacts.push_back(k);
  }
}

}  // namespace

Pick pick_at(const FrameSnapshot& f, double px, double py) {
  Pick p;
  int best = 0;  // 0 = none; grain i as i + 1, slider disk k as -1 - k
  double bd = std::numeric_limits<double>::infinity();
  double nd = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < f.grain_count(); ++i) {
    const double d = std::hypot(f.x_m[i] - px, f.y_m[i] - py);
    if (d <= f.r_m[i] && d < bd) bd = d, best = int(i) + 1;
    if (d - f.r_m[i] < nd) nd = d - f.r_m[i], p.nearest = int(i) + 1;
  }
  for (size_t k = 0; k < f.tool_disks.size(); ++k) {
    const auto& s = f.tool_disks[k];
    const double d = std::hypot(s.x_m - px, s.y_m - py);
    if (d <= s.r_m && d < bd) bd = d, best = -1 - int(k);
    if (d - s.r_m < nd) nd = d - s.r_m, p.nearest = -1 - int(k);
  }
  p.nearest_m = p.nearest != 0 ? nd : 0.0;
  if (best == 0) return p;
  p.nearest = 0;
  p.nearest_m = 0;
  if (best > 0) {
    p.kind = Pick::Kind::grain;
    p.index = size_t(best - 1);
    p.id = f.id_of(p.index);
  } else {
    p.kind = Pick::Kind::slider_disk;
    p.index = size_t(-1 - best);
  }
  fill_contacts(f, p);
  return p;
}

Pick pick_id(const FrameSnapshot& f, int32_t id) {
  Pick p;
  for (size_t i = 0; i < f.grain_count(); ++i)
    if (f.id_of(i) == id) {
      p.kind = Pick::Kind::grain;
      p.index = i;
      p.id = id;
      fill_contacts(f, p);
      break;
    }
  return p;
}

double grain_weight_N(double density_kg_m3, double thickness_m, double r_m) {
  return density_kg_m3 * thickness_m * M_PI * r_m * r_m * 9.81;
}

}  // namespace ss::app
