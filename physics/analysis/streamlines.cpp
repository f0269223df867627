#include "physics/analysis/streamlines.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace ss {

namespace {

bool direction(const GridField& f, double x, double y, double min_speed, double& ux, double& uy) {
  double vx, vy;
  if (!f.sample(x, y, vx, vy)) return false;
  const double s = std::hypot(vx, vy);
  if (!(s > 0) || s < min_speed) return false;
  ux = vx / s;
  uy = vy / s;
  return true;
}

// Samples of accepted lines, hashed on cells of size d_sep.
class SampleGrid {
 public:
  explicit SampleGrid(double cell) : cell_(cell) {}
  void add(double x, double y) { cells_[key(cx(x), cy(y))].push_back({x, y}); }
  // Is any stored sample closer than r (r <= cell) to (x, y)?
  bool any_within(double x, double y, double r) const {
    const long i = cx(x), j = cy(y);
    const double r2 = r * r;
    for (long dj = -1; dj <= 1; ++dj)
      for (long di = -1; di <= 1; ++di) {
        auto it = cells_.find(key(i + di, j + dj));
        if (it == cells_.end()) continue;
        for (const auto& p : it->second) {
          const double dx = p.x - x, dy = p.y - y;
          if (dx * dx + dy * dy < r2) return true;
        }
      }
    return false;
  }

 private:
  struct P { double x, y; };
  long cx(double x) const { return static_cast<long>(std::floor(x / cell_)); }
  long cy(double y) const { return static_cast<long>(std::floor(y / cell_)); }
  static long long key(long i, long j) { return (static_cast<long long>(i) << 32) ^ static_cast<unsigned int>(j); }
  double cell_;
  std::unordered_map<long long, std::vector<P>> cells_;
};

// Own samples of the line being traced, with their arc-length coordinate, for loop detection.
class OwnSamples {
 public:
  explicit OwnSamples(double cell) : cell_(cell) {}
  void add(double x, double y, double s) { cells_[key(cx(x), cy(y))].push_back({x, y, s}); }
  // A sample within r of (x, y) whose arc length differs from s by more than min_arc?
  bool loop(double x, double y, double s, double r, double min_arc) const {
    const long i = cx(x), j = cy(y);
    for (long dj = -1; dj <= 1; ++dj)
      for (long di = -1; di <= 1; ++di) {
        auto it = cells_.find(key(i + di, j + dj));
        if (it == cells_.end()) continue;
        for (const auto& p : it->second) {
          const double dx = p.x - x, dy = p.y - y;
          if (dx * dx + dy * dy < r * r && std::abs(p.s - s) > min_arc) return true;
        }
      }
    return false;
  }

 private:
  struct P { double x, y, s; };
  long cx(double x) const { return static_cast<long>(std::floor(x / cell_)); }
  long cy(double y) const { return static_cast<long>(std::floor(y / cell_)); }
  static long long key(long i, long j) { return (static_cast<long long>(i) << 32) ^ static_cast<unsigned int>(j); }
  double cell_;
  std::unordered_map<long long, std::vector<P>> cells_;
};

struct Vertex { double x, y; };

}  // namespace

bool rk4_step(const GridField& f, double& x, double& y, double h, double min_speed) {
  double k1x, k1y, k2x, k2y, k3x, k3y, k4x, k4y;
  if (!direction(f, x, y, min_speed, k1x, k1y)) return false;
  if (!direction(f, x + 0.5 * h * k1x, y + 0.5 * h * k1y, min_speed, k2x, k2y)) return false;
  if (!direction(f, x + 0.5 * h * k2x, y + 0.5 * h * k2y, min_speed, k3x, k3y)) return false;
  if (!direction(f, x + h * k3x, y + h * k3y, min_speed, k4x, k4y)) return false;
  x += h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
  y += h / 6.0 * (k1y + 2 * k2y + 2 * k3y + k4y);
  return true;
}

std::vector<Streamline> evenly_spaced_streamlines(const GridField& f, const StreamlineParams& p) {
  if (!(p.d_sep_m > 0) || !(p.d_test_fraction > 0) || p.d_test_fraction > 1 || !(p.step_fraction > 0))
    throw std::invalid_argument("streamlines: need d_sep_m > 0, 0 < d_test_fraction <= 1, step_fraction > 0");
  std::vector<Streamline> lines;
  if (f.nx < 2 || f.ny < 2) return lines;
  const double d_sep = p.d_sep_m, d_test = p.d_test_fraction * d_sep;
  const double h = p.step_fraction * d_sep;
  const double seed_clearance = d_sep * (1.0 - 1e-6);
  SampleGrid accepted(d_sep);

  auto seed_ok = [&](double x, double y) {
    double ux, uy;
    return f.inside(x, y) && direction(f, x, y, p.min_speed_m_s, ux, uy) && !accepted.any_within(x, y, seed_clearance);
  };

  // Traces both ways from (sx, sy); returns the line (possibly too short).
  auto trace = [&](double sx, double sy) {
    OwnSamples own(d_sep);
    std::vector<Vertex> fwd, bwd;
    bool closed = false;
    own.add(sx, sy, 0.0);
    for (int dir = +1; dir >= -1; dir -= 2) {
      std::vector<Vertex>& out = dir > 0 ? fwd : bwd;
      double x = sx, y = sy, s = 0.0;
      for (int k = 0; k < p.max_steps && s + h <= p.max_length_m + 1e-12; ++k) {
        double nxp = x, nyp = y;
        if (!rk4_step(f, nxp, nyp, dir * h, p.min_speed_m_s)) break;
        double ux, uy;
        if (!direction(f, nxp, nyp, p.min_speed_m_s, ux, uy)) break;
        if (accepted.any_within(nxp, nyp, d_test)) break;
        s += dir * h;
        if (own.loop(nxp, nyp, s, d_test, 2.0 * d_sep)) { closed = true; break; }
        out.push_back({nxp, nyp});
        own.add(nxp, nyp, s);
        x = nxp;
        y = nyp;
      }
      if (closed) break;  // a closed loop needs no backward half
    }
    Streamline L;
    L.closed = closed;
    std::vector<Vertex> all;
    all.reserve(fwd.size() + bwd.size() + 1);
    for (auto it = bwd.rbegin(); it != bwd.rend(); ++it) all.push_back(*it);
    all.push_back({sx, sy});
    all.insert(all.end(), fwd.begin(), fwd.end());
    for (const auto& v : all) {
      double vx = 0, vy = 0;
      f.sample(v.x, v.y, vx, vy);
      L.x_m.push_back(v.x);
      L.y_m.push_back(v.y);
      L.speed_m_s.push_back(std::hypot(vx, vy));
      L.angle_rad.push_back(std::atan2(vy, vx));
    }
    return L;
  };

  auto accept = [&](Streamline&& L) {
    for (size_t k = 0; k < L.size(); ++k) accepted.add(L.x_m[k], L.y_m[k]);
    lines.push_back(std::move(L));
  };

  // Seed grid: cell centres of a d_sep grid, in order from the middle row outwards so that the
  // first line sits in the middle of the domain.
  std::vector<Vertex> grid_seeds;
  {
    const int ni = std::max(1, static_cast<int>((f.x_max_m() - f.x0_m) / d_sep));
    const int nj = std::max(1, static_cast<int>((f.y_max_m() - f.y0_m) / d_sep));
    const double ox = f.x0_m + 0.5 * ((f.x_max_m() - f.x0_m) - (ni - 1) * d_sep);
    const double oy = f.y0_m + 0.5 * ((f.y_max_m() - f.y0_m) - (nj - 1) * d_sep);
    std::vector<int> rows;
    for (int k = 0; k < nj; ++k) rows.push_back(k);
    std::stable_sort(rows.begin(), rows.end(), [&](int a, int b) { return std::abs(2 * a - (nj - 1)) < std::abs(2 * b - (nj - 1)); });
    for (int j : rows)
      for (int i = 0; i < ni; ++i) grid_seeds.push_back({ox + i * d_sep, oy + j * d_sep});
  }

  size_t next_grid_seed = 0, queue_pos = 0;
  for (;;) {
    // Neighbour seeds of lines not yet processed.
    while (queue_pos < lines.size()) {
      const size_t li = queue_pos++;
      for (size_t k = 0; k < lines[li].size(); ++k) {
        for (int side = -1; side <= 1; side += 2) {
          const double a = lines[li].angle_rad[k];
          const double cx = lines[li].x_m[k] - side * d_sep * std::sin(a);
          const double cy = lines[li].y_m[k] + side * d_sep * std::cos(a);
          if (!seed_ok(cx, cy)) continue;
          Streamline L = trace(cx, cy);
          if (static_cast<int>(L.size()) >= p.min_points) accept(std::move(L));
        }
      }
    }
    // Queue exhausted: the next usable seed of the grid.
    bool found = false;
    while (next_grid_seed < grid_seeds.size()) {
      const Vertex s = grid_seeds[next_grid_seed++];
      if (!seed_ok(s.x, s.y)) continue;
      Streamline L = trace(s.x, s.y);
      if (static_cast<int>(L.size()) >= p.min_points) {
        accept(std::move(L));
        found = true;
        break;
      }
    }
    if (!found) break;
  }
  return lines;
}

}  // namespace ss
