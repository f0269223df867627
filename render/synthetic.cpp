#include "render/synthetic.h"

#include <cmath>
#include <random>

namespace ss {

FrameSnapshot synthetic_pile(const SyntheticPileParams& p) {
  FrameSnapshot s;
  s.scene_name = "synthetic pile";
  s.mean_diameter_m = p.diameter_m;
  s.drive_speed_m_s = p.drive_speed_m_s;
  const double d = p.diameter_m, dy = d * std::sqrt(3.0) / 2.0;
  const int cols = std::max(2, static_cast<int>(std::lround(std::sqrt(p.grains * p.aspect * std::sqrt(3.0) / 2.0))));
  const int rows = std::max(1, (p.grains + cols - 1) / cols);
  std::mt19937 rng(p.seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::exponential_distribution<double> E(1.0);
  // floor: fixed grains of 1.5 d under row 0
  const double floor_r = 0.75 * d;
  const int nfloor = static_cast<int>(std::ceil(cols * d / (2 * floor_r))) + 1;
  for (int i = 0; i < nfloor; ++i) {
    s.x_m.push_back(i * 2 * floor_r);
    s.y_m.push_back(-floor_r);
    s.r_m.push_back(floor_r);
    s.fixed.push_back(1);
  }
  const size_t first = s.x_m.size();
  int placed = 0;
  for (int j = 0; j < rows && placed < p.grains; ++j)
    for (int i = 0; i < cols && placed < p.grains; ++i, ++placed) {
      s.x_m.push_back((i + 0.5 * (j % 2) + 0.25) * d + p.jitter * d * (U(rng) - 0.5));
      s.y_m.push_back(0.5 * d + j * dy + p.jitter * d * (U(rng) - 0.5));
      s.r_m.push_back(0.5 * d * (1.0 - p.radius_spread * U(rng)));
      s.fixed.push_back(0);
    }
  const size_t n = s.x_m.size();
  s.vx_m_s.assign(n, 0.0);
  s.vy_m_s.assign(n, 0.0);
  s.omega_rad_s.assign(n, 0.0);
  s.active.assign(n, 1);
  const double top = 0.5 * d + (rows - 1) * dy;
  const double weight_per_depth = p.areal_density_kg_m2 * p.gravity_m_s2 * d;  // N per metre of depth
  auto add = [&](size_t a, size_t b) {
    const double ddx = s.x_m[a] - s.x_m[b], ddy = s.y_m[a] - s.y_m[b], dist = std::hypot(ddx, ddy);
    if (dist > s.r_m[a] + s.r_m[b] + 0.12 * d || dist <= 0) return;
    const double depth = top - 0.5 * (s.y_m[a] + s.y_m[b]) + d;
    SnapshotContact c;
    c.i = static_cast<int32_t>(a);
    c.j = static_cast<int32_t>(b);
    c.fn_N = weight_per_depth * depth * E(rng);
    c.nx = ddx / dist;
    c.ny = ddy / dist;
    s.contacts.push_back(c);
  };
  // lattice neighbours: right, upper-left, upper-right
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) {
      const size_t a = first + static_cast<size_t>(j) * cols + i;
      if (a >= n) break;
      if (i + 1 < cols && a + 1 < n) add(a + 1, a);
      const int shift = j % 2;  // odd rows are shifted right by half a spacing
      for (int di : {shift - 1, shift}) {
        const int ii = i + di;
        const size_t b = first + static_cast<size_t>(j + 1) * cols + ii;
        if (ii >= 0 && ii < cols && b < n) add(b, a);
      }
    }
  // grains of row 0 on the floor
  for (int i = 0; i < cols && first + i < n; ++i) {
    const size_t a = first + i;
    const size_t f = static_cast<size_t>(std::lround(s.x_m[a] / (2 * floor_r)));
    if (f < first) add(a, f);
  }
  if (p.slider) {
    s.has_tool = true;
    const double len = cols * d / 3.0, rs = 0.6 * d;
    s.tool_x_m = 0.5 * cols * d;
    s.tool_y_m = top + 0.5 * d + rs;
    s.tool_vx_m_s = p.drive_speed_m_s;
    for (double x = -0.5 * len; x <= 0.5 * len; x += 2 * rs) {
      SnapshotToolDisk sd;
      sd.x_m = s.tool_x_m + x;
      sd.y_m = s.tool_y_m;
      sd.r_m = rs;
      sd.fy_N = weight_per_depth * d * E(rng);
      s.tool_disks.push_back(sd);
    }
    // a front spatula at 45 degrees
    for (int k = 1; k < 8; ++k) {
      SnapshotToolDisk sd;
      sd.x_m = s.tool_x_m + 0.5 * len + k * 2 * rs / std::sqrt(2.0);
      sd.y_m = s.tool_y_m + k * 2 * rs / std::sqrt(2.0);
      sd.r_m = rs;
      s.tool_disks.push_back(sd);
    }
    // the heap: grains near the surface in front of the slider move with it
    const double x_front = s.tool_x_m + 0.5 * len;
    for (size_t g = first; g < n; ++g) {
      const double ahead = s.x_m[g] - x_front, below = top - s.y_m[g];
      if (ahead > -2 * d && ahead < 6 * d && below < 4 * d) {
        const double f = std::exp(-below / (2 * d)) * std::exp(-std::max(0.0, ahead) / (6 * d));
        s.vx_m_s[g] = p.drive_speed_m_s * f;
        s.vy_m_s[g] = 0.3 * p.drive_speed_m_s * f;
      }
    }
  }
  return s;
}

}  // namespace ss
