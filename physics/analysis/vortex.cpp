#include "physics/analysis/vortex.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "physics/analysis/streamlines.h"

namespace ss {

std::vector<double> vorticity(const GridField& f) {
  std::vector<double> w(static_cast<size_t>(f.nx) * f.ny, std::numeric_limits<double>::quiet_NaN());
  auto ok = [&](int i, int j) { return i >= 0 && j >= 0 && i < f.nx && j < f.ny && f.valid[f.index(i, j)]; };
  // d(comp)/d(axis) at (i, j): central where both neighbours are valid, else one-sided
  auto deriv = [&](const std::vector<double>& c, int i, int j, int di, int dj, double& out) {
    const bool a = ok(i - di, j - dj), b = ok(i + di, j + dj);
    if (a && b) out = (c[f.index(i + di, j + dj)] - c[f.index(i - di, j - dj)]) / (2 * f.dx_m);
    else if (b) out = (c[f.index(i + di, j + dj)] - c[f.index(i, j)]) / f.dx_m;
    else if (a) out = (c[f.index(i, j)] - c[f.index(i - di, j - dj)]) / f.dx_m;
    else return false;
    return true;
  };
  for (int j = 0; j < f.ny; ++j)
    for (int i = 0; i < f.nx; ++i) {
      if (!ok(i, j)) continue;
      double dvy_dx, dvx_dy;
      if (deriv(f.vy, i, j, 1, 0, dvy_dx) && deriv(f.vx, i, j, 0, 1, dvx_dy)) w[f.index(i, j)] = dvy_dx - dvx_dy;
    }
  return w;
}

namespace {

struct Cell {
  double u[4], v[4];  // corners 00, 10, 01, 11
  void at(double tx, double ty, double& uo, double& vo) const {
    const double w00 = (1 - tx) * (1 - ty), w10 = tx * (1 - ty), w01 = (1 - tx) * ty, w11 = tx * ty;
    uo = w00 * u[0] + w10 * u[1] + w01 * u[2] + w11 * u[3];
    vo = w00 * v[0] + w10 * v[1] + w01 * v[2] + w11 * v[3];
  }
  // d/dtx and d/dty of the bilinear interpolant of c
  static void grad(const double* c, double tx, double ty, double& dx, double& dy) {
    dx = (1 - ty) * (c[1] - c[0]) + ty * (c[3] - c[2]);
    dy = (1 - tx) * (c[2] - c[0]) + tx * (c[3] - c[1]);
  }
};

bool straddles_zero(const double* c) {
  const double lo = std::min({c[0], c[1], c[2], c[3]}), hi = std::max({c[0], c[1], c[2], c[3]});
  return lo <= 0 && hi >= 0 && hi > lo;
}

// Traces the streamline from (sx, sy) until it has gone once round (xc, yc). On success: the
// circulation round the line closed along the ray back to the seed, and the area it encloses.
bool ring_closes(const GridField& f, double xc, double yc, double sx, double sy, double h, double& circ,
                 double& area) {
  const double r = std::hypot(sx - xc, sy - yc);
  const int max_steps = static_cast<int>(20.0 * 2 * M_PI * r / h) + 200;
  double x = sx, y = sy, ux, uy;
  if (!f.sample(x, y, ux, uy)) return false;
  double ang = std::atan2(y - yc, x - xc), wind = 0;
  double c = 0, a2 = 0;  // circulation, twice the signed area (shoelace about the centre)
  for (int k = 0; k < max_steps; ++k) {
    double nx = x, ny = y, nux, nuy;
    if (!rk4_step(f, nx, ny, h, 0.0) || !f.sample(nx, ny, nux, nuy)) return false;
    const double na = std::atan2(ny - yc, nx - xc);
    double da = na - ang;
    if (da > M_PI) da -= 2 * M_PI;
    if (da < -M_PI) da += 2 * M_PI;
    const double nwind = wind + da;
    double t = 1.0;  // the part of this step before the line crosses the ray again
    const bool done = std::fabs(nwind) >= 2 * M_PI;
    if (done) t = (2 * M_PI - std::fabs(wind)) / std::max(1e-300, std::fabs(nwind) - std::fabs(wind));
    const double ex = x + t * (nx - x), ey = y + t * (ny - y);
    const double eux = ux + t * (nux - ux), euy = uy + t * (nuy - uy);
    c += 0.5 * ((ux + eux) * (ex - x) + (uy + euy) * (ey - y));
    a2 += (x - xc) * (ey - yc) - (ex - xc) * (y - yc);
    if (done) {
      // back along the ray from where the line crossed it to the seed
      double su, sv;
      f.sample(sx, sy, su, sv);
      c += 0.5 * ((eux + su) * (sx - ex) + (euy + sv) * (sy - ey));
      a2 += (ex - xc) * (sy - yc) - (sx - xc) * (ey - yc);
      circ = nwind > 0 ? c : -c;  // c runs along the flow: positive whichever way the line turns
      area = 0.5 * std::fabs(a2);
      return true;
    }
    x = nx; y = ny; ux = nux; uy = nuy; ang = na; wind = nwind;
  }
  return false;
}

}  // namespace

VortexSearch find_vortices(const GridField& f, const VortexParams& p) {
  VortexSearch out;
  if (f.nx < 2 || f.ny < 2) return out;
  std::vector<Vortex> found;
  for (int j = 0; j + 1 < f.ny; ++j)
    for (int i = 0; i + 1 < f.nx; ++i) {
      const size_t q[4] = {f.index(i, j), f.index(i + 1, j), f.index(i, j + 1), f.index(i + 1, j + 1)};
      if (!f.valid[q[0]] || !f.valid[q[1]] || !f.valid[q[2]] || !f.valid[q[3]]) continue;
      Cell c;
      for (int k = 0; k < 4; ++k) { c.u[k] = f.vx[q[k]]; c.v[k] = f.vy[q[k]]; }
      if (!straddles_zero(c.u) || !straddles_zero(c.v)) continue;
      // Newton on the bilinear field from the cell's middle
      double tx = 0.5, ty = 0.5;
      bool ok = false;
      for (int it = 0; it < 30; ++it) {
        double u, v, ux, uy, vx, vy;
        c.at(tx, ty, u, v);
        Cell::grad(c.u, tx, ty, ux, uy);
        Cell::grad(c.v, tx, ty, vx, vy);
        const double det = ux * vy - uy * vx;
        if (!(std::fabs(det) > 1e-300)) break;
        const double dtx = (u * vy - v * uy) / det, dty = (v * ux - u * vx) / det;
        tx -= dtx; ty -= dty;
        if (!std::isfinite(tx) || !std::isfinite(ty) || tx < -0.5 || tx > 1.5 || ty < -0.5 || ty > 1.5) break;
        if (std::fabs(dtx) + std::fabs(dty) < 1e-12) { ok = true; break; }
      }
      const double eps = 1e-9;
      if (!ok || tx < -eps || tx > 1 + eps || ty < -eps || ty > 1 + eps) continue;
      // the velocity gradient there, in 1/s
      double a, b, cc, d;
      Cell::grad(c.u, tx, ty, a, b);
      Cell::grad(c.v, tx, ty, cc, d);
      a /= f.dx_m; b /= f.dx_m; cc /= f.dx_m; d /= f.dx_m;
      const double det = a * d - b * cc;
      if (!(std::fabs(det) > 0)) continue;  // a line of zeros (shear): no isolated point
      const double x = f.x0_m + (i + tx) * f.dx_m, y = f.y0_m + (j + ty) * f.dx_m;
      bool dup = false;
      for (const auto& v : found) dup |= std::hypot(v.x_m - x, v.y_m - y) < 0.5 * f.dx_m;
      if (dup) continue;
      ++out.stagnation_points;
      const double tr = a + d, disc = tr * tr - 4 * det;
      if (disc >= 0) {
        found.push_back({x, y});  // a saddle or a node: remembered only against duplicates
        found.back().swirl_s = -1;
        continue;
      }
      Vortex v;
      v.x_m = x; v.y_m = y;
      v.swirl_s = 0.5 * std::sqrt(-disc);
      v.spiral_s = 0.5 * tr;
      v.vorticity_s = cc - b;
      found.push_back(v);
    }
  const int max_rings = p.max_rings > 0 ? p.max_rings : std::max(f.nx, f.ny) / 2;
  const double h = p.step_cells * f.dx_m;
  for (Vortex& v : found) {
    if (v.swirl_s < 0) continue;
    if (v.swirl_s < p.min_swirl_s) { out.rejected.push_back(v); continue; }
    for (int k = 1; k <= max_rings; ++k) {
      double circ = 0, area = 0;
      const double r = k * f.dx_m;
      if (!ring_closes(f, v.x_m, v.y_m, v.x_m + r, v.y_m, h, circ, area)) break;
      v.closed_rings = k;
      v.radius_m = r;
      v.circulation_m2_s = circ;
      v.area_m2 = area;
    }
    (v.closed_rings >= p.min_closed_rings ? out.vortices : out.rejected).push_back(v);
  }
  auto by_strength = [](const Vortex& a, const Vortex& b) {
    return std::fabs(a.circulation_m2_s) > std::fabs(b.circulation_m2_s);
  };
  // a noisy field can hold two stagnation points in one recirculation cell: two points either of
  // which lies inside the other's outermost closed line are one vortex, the one whose line
  // encloses more (it describes the whole cell)
  std::sort(out.vortices.begin(), out.vortices.end(), [](const Vortex& a, const Vortex& b) { return a.area_m2 > b.area_m2; });
  std::vector<Vortex> kept;
  for (const Vortex& v : out.vortices) {
    bool same = false;
    for (const Vortex& k : kept) same |= std::hypot(v.x_m - k.x_m, v.y_m - k.y_m) < std::max(k.radius_m, v.radius_m);
    (same ? out.rejected : kept).push_back(v);
  }
  out.vortices = std::move(kept);
  std::sort(out.vortices.begin(), out.vortices.end(), by_strength);
  std::sort(out.rejected.begin(), out.rejected.end(), by_strength);
  return out;
}

}  // namespace ss
