// A tiny 2D DEM for the documentation pictures (not the project's engine): polydisperse disks on
// a row of fixed floor grains between two walls, linear spring-dashpot normal force, a viscous
// tangential force capped by Coulomb friction, gravity; a kinematic slider (disks moving at a
// constant velocity, as in the paper's fixed "scraping" mode) ploughs the surface. It fills
// FrameSnapshots with contacts and slider-disk forces, so the renderer's pictures show physically
// plausible force chains, a heap and a flow.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "physics/snapshot/snapshot.h"

namespace ss::toy {

struct Params {
  double d = 0.5e-3;            // mean diameter
  double poly = 0.2;            // diameters in [(1-poly) d, (1+poly) d]
  double length = 60e-3;        // bed length (walls at 0 and length)
  double thickness = 8.4e-3;    // target bed thickness
  double areal_density = 0.635; // kg/m^2 (rho d, rho = 1270 kg/m^3)
  double kn = 1000.0;
  double restitution = 0.5;
  double mu = 0.5;
  double g = 9.81;
  double dt = 2e-6;
  uint32_t seed = 1;
};

class World {
 public:
  explicit World(const Params& p) : p_(p) {
    std::mt19937 rng(p.seed);
    std::uniform_real_distribution<double> U(0, 1);
    // floor: fixed grains of 1.5 d, touching, centres at y = 0
    const double rf = 0.75 * p.d;
    for (double x = rf; x < p.length; x += 2 * rf) add(x, 0.0, rf, true);
    nfixed_ = x_.size();
    // grains on a loose lattice, to be settled
    const double a = 1.05 * p.d * (1 + p.poly);
    const int cols = static_cast<int>((p.length - a) / a);
    const double packing = 0.82, area = p.length * p.thickness * packing;
    const int n = static_cast<int>(area / (M_PI * 0.25 * p.d * p.d));
    for (int k = 0; k < n; ++k) {
      const int i = k % cols, j = k / cols;
      const double r = 0.5 * p.d * (1 - p.poly + 2 * p.poly * U(rng));
      add(0.5 * a + i * a + 0.5 * a * (j % 2) * 0.5 + 0.05 * a * U(rng), rf + a + j * a, r, false);
    }
  }

  size_t size() const { return x_.size(); }
  double time() const { return t_; }

  // Slider: disks given relative to (sx, sy); moves at (svx, 0).
  void set_slider(const std::vector<std::pair<double, double>>& rel, double r, double sx, double sy, double svx) {
    srel_ = rel;
    sr_ = r;
    sx_ = sx;
    sy_ = sy;
    svx_ = svx;
    sfx_.assign(rel.size(), 0.0);
    sfy_.assign(rel.size(), 0.0);
  }
  bool has_tool() const { return !srel_.empty(); }

  // Settles with extra viscous damping until the kinetic energy per grain is small.
  void settle(double max_time) {
    const double t_end = t_ + max_time;
    while (t_ < t_end) {
      for (int k = 0; k < 500; ++k) step(60.0);
      double vmax = 0;
      for (size_t i = nfixed_; i < size(); ++i) vmax = std::max(vmax, std::hypot(vx_[i], vy_[i]));
      if (vmax < 1e-3 && t_ > 0.05) break;
    }
  }

  void run(double duration) {
    const double t_end = t_ + duration;
    while (t_ < t_end) step(0.0);
  }

  double surface_y() const {
    std::vector<double> tops;
    for (size_t i = nfixed_; i < size(); ++i) tops.push_back(y_[i] + r_[i]);
    std::sort(tops.begin(), tops.end());
    return tops.empty() ? 0.0 : tops[tops.size() * 97 / 100];
  }

  FrameSnapshot snapshot(double drive_speed) const {
    FrameSnapshot s;
    s.scene_name = "toy DEM (docs)";
    s.time_s = t_;
    s.drive_speed_m_s = drive_speed;
    s.mean_diameter_m = p_.d;
    s.x_m = x_; s.y_m = y_; s.r_m = r_; s.vx_m_s = vx_; s.vy_m_s = vy_; s.omega_rad_s = w_;
    s.fixed.assign(size(), 0);
    for (size_t i = 0; i < nfixed_; ++i) s.fixed[i] = 1;
    s.active.assign(size(), 1);
    s.contacts = contacts_;
    if (has_tool()) {
      s.has_tool = true;
      s.tool_x_m = sx_;
      s.tool_y_m = sy_;
      s.tool_vx_m_s = svx_;
      for (size_t k = 0; k < srel_.size(); ++k) {
        SnapshotToolDisk d;
        d.x_m = sx_ + srel_[k].first;
        d.y_m = sy_ + srel_[k].second;
        d.r_m = sr_;
        d.fx_N = sfx_[k];
        d.fy_N = sfy_[k];
        s.tool_disks.push_back(d);
      }
    }
    return s;
  }

 private:
  void add(double x, double y, double r, bool fixed) {
    x_.push_back(x); y_.push_back(y); r_.push_back(r);
    vx_.push_back(0); vy_.push_back(0); w_.push_back(0);
    m_.push_back(fixed ? 0.0 : p_.areal_density * M_PI * r * r);
  }

  // Force on i from a contact with a body at (xj, yj), radius rj, velocity (vxj, vyj), spin wj,
  // effective mass meff. Returns false when not touching.
  bool pair(size_t i, double xj, double yj, double rj, double vxj, double vyj, double wj, double meff, double& fx, double& fy,
            double& torque_i, double& fn_out, double& nx, double& ny) const {
    const double dx = x_[i] - xj, dy = y_[i] - yj, dist2 = dx * dx + dy * dy, rs = r_[i] + rj;
    if (dist2 >= rs * rs) return false;
    const double dist = std::sqrt(dist2);
    nx = dx / dist;
    ny = dy / dist;
    const double delta = rs - dist;
    const double lne = std::log(p_.restitution);
    const double gamma = 2.0 * std::sqrt(meff * p_.kn) * (-lne) / std::sqrt(M_PI * M_PI + lne * lne);
    const double rvx = vx_[i] - vxj, rvy = vy_[i] - vyj;
    const double vn = rvx * nx + rvy * ny;
    double fn = p_.kn * delta - gamma * vn;
    if (fn < 0) fn = 0;
    // tangential: t = n rotated +90 deg; relative tangential velocity at the contact point
    const double tx = -ny, ty = nx;
    // contact-point velocities: v_i - w_i r_i t and v_j + w_j r_j t
    const double vt = rvx * tx + rvy * ty - w_[i] * r_[i] - wj * rj;
    double ft = -gamma * 4.0 * vt;
    const double cap = p_.mu * fn;
    ft = std::clamp(ft, -cap, cap);
    fx = fn * nx + ft * tx;
    fy = fn * ny + ft * ty;
    torque_i = -ft * r_[i];  // (-r_i n) x (ft t)
    fn_out = fn;
    return true;
  }

  void step(double extra_damping) {
    const size_t n = size();
    std::vector<double> fx(n, 0.0), fy(n, 0.0), tq(n, 0.0);
    contacts_.clear();
    std::fill(sfx_.begin(), sfx_.end(), 0.0);  // the snapshot reads the last step's forces
    std::fill(sfy_.begin(), sfy_.end(), 0.0);
    // cell list
    const double cell = 2.0 * 0.75 * p_.d + 1e-9;
    const int nxc = static_cast<int>(p_.length / cell) + 3;
    double ymax = 0;
    for (size_t i = 0; i < n; ++i) ymax = std::max(ymax, y_[i]);
    const int nyc = static_cast<int>((ymax + cell) / cell) + 3;
    head_.assign(static_cast<size_t>(nxc) * nyc, -1);
    next_.assign(n, -1);
    auto cx = [&](double x) { return std::clamp(static_cast<int>(x / cell) + 1, 0, nxc - 1); };
    auto cy = [&](double y) { return std::clamp(static_cast<int>(y / cell) + 1, 0, nyc - 1); };
    for (size_t i = 0; i < n; ++i) {
      const size_t c = static_cast<size_t>(cy(y_[i])) * nxc + cx(x_[i]);
      next_[i] = head_[c];
      head_[c] = static_cast<int>(i);
    }
    for (size_t i = 0; i < n; ++i) {
      if (m_[i] == 0) continue;
      const int ci = cx(x_[i]), cj = cy(y_[i]);
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int a = ci + di, b = cj + dj;
          if (a < 0 || b < 0 || a >= nxc || b >= nyc) continue;
          for (int j = head_[static_cast<size_t>(b) * nxc + a]; j >= 0; j = next_[j]) {
            if (static_cast<size_t>(j) == i) continue;
            if (m_[j] != 0 && static_cast<size_t>(j) < i) continue;  // mobile pairs once
            const double meff = m_[j] == 0 ? m_[i] : m_[i] * m_[j] / (m_[i] + m_[j]);
            double f_x, f_y, t_i, fn, nx, ny;
            if (!pair(i, x_[j], y_[j], r_[j], vx_[j], vy_[j], w_[j], meff, f_x, f_y, t_i, fn, nx, ny)) continue;
            fx[i] += f_x; fy[i] += f_y; tq[i] += t_i;
            fx[j] -= f_x; fy[j] -= f_y; tq[j] += t_i * r_[j] / r_[i];
            contacts_.push_back({static_cast<int32_t>(i), j, fn, 0.0, nx, ny});
          }
        }
      // walls at x = 0 and x = length
      const double over_l = r_[i] - x_[i], over_r = x_[i] + r_[i] - p_.length;
      const double gw = std::sqrt(m_[i] * p_.kn);
      if (over_l > 0) fx[i] += std::max(0.0, p_.kn * over_l - gw * vx_[i]);
      if (over_r > 0) fx[i] -= std::max(0.0, p_.kn * over_r + gw * vx_[i]);
      // slider
      for (size_t k = 0; k < srel_.size(); ++k) {
        const double xs = sx_ + srel_[k].first, ys = sy_ + srel_[k].second;
        if (std::abs(xs - x_[i]) > sr_ + r_[i] || std::abs(ys - y_[i]) > sr_ + r_[i]) continue;
        double f_x, f_y, t_i, fn, nx, ny;
        if (!pair(i, xs, ys, sr_, svx_, 0.0, 0.0, m_[i], f_x, f_y, t_i, fn, nx, ny)) continue;
        fx[i] += f_x; fy[i] += f_y; tq[i] += t_i;
        sfx_[k] -= f_x; sfy_[k] -= f_y;
        contacts_.push_back({static_cast<int32_t>(i), -1 - static_cast<int32_t>(k), fn, 0.0, nx, ny});
      }
    }
    // integrate (semi-implicit Euler)
    for (size_t i = 0; i < n; ++i) {
      if (m_[i] == 0) continue;
      const double inv = 1.0 / m_[i], inertia = 0.5 * m_[i] * r_[i] * r_[i];
      vx_[i] += p_.dt * (fx[i] * inv - extra_damping * vx_[i]);
      vy_[i] += p_.dt * (fy[i] * inv - p_.g - extra_damping * vy_[i]);
      w_[i] += p_.dt * (tq[i] / inertia - extra_damping * w_[i]);
      x_[i] += p_.dt * vx_[i];
      y_[i] += p_.dt * vy_[i];
    }
    sx_ += p_.dt * svx_;
    t_ += p_.dt;
  }

  Params p_;
  std::vector<double> x_, y_, r_, vx_, vy_, w_, m_;
  size_t nfixed_ = 0;
  std::vector<int> head_, next_;
  std::vector<SnapshotContact> contacts_;
  std::vector<std::pair<double, double>> srel_;
  double sr_ = 0, sx_ = 0, sy_ = 0, svx_ = 0;
  std::vector<double> sfx_, sfy_;
  double t_ = 0;
};

// The paper's slider outline as disks of radius r: a bottom plate of length l, a front spatula
// at alpha (degrees) of length l/4 and a rear plate at 45 degrees of length l/4; positions
// relative to the middle of the bottom plate.
inline std::vector<std::pair<double, double>> slider_outline(double l, double alpha_deg, double r) {
  std::vector<std::pair<double, double>> out;
  const int nb = std::max(2, static_cast<int>(std::round(l / (2 * r))));
  for (int k = 0; k <= nb; ++k) out.push_back({-0.5 * l + k * l / nb, 0.0});
  const double a = alpha_deg * M_PI / 180, ls = 0.25 * l;
  const int ns = std::max(1, static_cast<int>(std::round(ls / (2 * r))));
  for (int k = 1; k <= ns; ++k) out.push_back({0.5 * l + k * ls / ns * std::cos(a), k * ls / ns * std::sin(a)});
  const double b = M_PI / 4;
  for (int k = 1; k <= ns; ++k) out.push_back({-0.5 * l - k * ls / ns * std::cos(b), k * ls / ns * std::sin(b)});
  return out;
}

}  // namespace ss::toy
