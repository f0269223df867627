#include "physics/analysis/coarse_grain.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ss {

bool GridField::sample(double x, double y, double& vx_out, double& vy_out) const {
  if (nx < 2 || ny < 2 || !inside(x, y)) return false;
  double fx = (x - x0_m) / dx_m, fy = (y - y0_m) / dx_m;
  int i = std::min(static_cast<int>(fx), nx - 2), j = std::min(static_cast<int>(fy), ny - 2);
  double tx = fx - i, ty = fy - j;
  size_t a = index(i, j), b = index(i + 1, j), c = index(i, j + 1), d = index(i + 1, j + 1);
  if (!valid[a] || !valid[b] || !valid[c] || !valid[d]) return false;
  double w00 = (1 - tx) * (1 - ty), w10 = tx * (1 - ty), w01 = (1 - tx) * ty, w11 = tx * ty;
  vx_out = w00 * vx[a] + w10 * vx[b] + w01 * vx[c] + w11 * vx[d];
  vy_out = w00 * vy[a] + w10 * vy[b] + w01 * vy[c] + w11 * vy[d];
  return true;
}

FlowField::FlowField(const FlowFieldParams& p) : p_(p) {
  if (!(p.cell_m > 0) || !(p.kernel_width_m > 0) || !(p.x_max_m > p.x_min_m) || !(p.y_max_m > p.y_min_m))
    throw std::invalid_argument("FlowField: need cell_m > 0, kernel_width_m > 0, x_max > x_min, y_max > y_min");
  nx_ = static_cast<int>(std::floor((p.x_max_m - p.x_min_m) / p.cell_m + 1e-9)) + 1;
  ny_ = static_cast<int>(std::floor((p.y_max_m - p.y_min_m) / p.cell_m + 1e-9)) + 1;
  if (static_cast<double>(nx_) * ny_ > 5e7)
    throw std::invalid_argument("FlowField: grid of " + std::to_string(nx_) + " x " + std::to_string(ny_) + " nodes is too large");
  clear();
}

void FlowField::clear() {
  frames_ = 0;
  bulk_cache_ = -1.0;
  rho_.assign(static_cast<size_t>(nx_) * ny_, 0.0);
  jx_.assign(rho_.size(), 0.0);
  jy_.assign(rho_.size(), 0.0);
  n_.assign(rho_.size(), 0.0);
}

void FlowField::accumulate(const FrameSnapshot& s) {
  const double w = p_.kernel_width_m, cut = 3.0 * w, cut2 = cut * cut;
  // Normalisation of the Gaussian truncated at 3w: its integral over r < 3w is 1 - exp(-4.5).
  const double norm = 1.0 / (2.0 * M_PI * w * w * (1.0 - std::exp(-4.5)));
  const double inv2w2 = 1.0 / (2.0 * w * w);
  double xs = 0, ys = 0, ux = 0, uy = 0;
  if (s.has_tool) {
    xs = s.tool_x_m;
    ux = s.tool_vx_m_s;
    if (p_.follow_y) { ys = s.tool_y_m; uy = s.tool_vy_m_s; }
  }
  const size_t n = s.grain_count();
  for (size_t g = 0; g < n; ++g) {
    if (!p_.include_fixed && g < s.fixed.size() && s.fixed[g]) continue;
    const double x = s.x_m[g] - xs, y = s.y_m[g] - ys;
    if (x < p_.x_min_m - cut || x > p_.x_max_m + cut || y < p_.y_min_m - cut || y > p_.y_max_m + cut) continue;
    const double area = M_PI * s.r_m[g] * s.r_m[g];
    const double vx = s.vx_m_s[g] - ux, vy = s.vy_m_s[g] - uy;
    int i0 = std::max(0, static_cast<int>(std::ceil((x - cut - p_.x_min_m) / p_.cell_m)));
    int i1 = std::min(nx_ - 1, static_cast<int>(std::floor((x + cut - p_.x_min_m) / p_.cell_m)));
    int j0 = std::max(0, static_cast<int>(std::ceil((y - cut - p_.y_min_m) / p_.cell_m)));
    int j1 = std::min(ny_ - 1, static_cast<int>(std::floor((y + cut - p_.y_min_m) / p_.cell_m)));
    for (int j = j0; j <= j1; ++j) {
      const double dy = node_y(j) - y;
      for (int i = i0; i <= i1; ++i) {
        const double dx = node_x(i) - x, r2 = dx * dx + dy * dy;
        if (r2 > cut2) continue;
        const double m = area * norm * std::exp(-r2 * inv2w2);
        const size_t k = idx(i, j);
        rho_[k] += m;
        jx_[k] += m * vx;
        jy_[k] += m * vy;
        n_[k] += 1.0;
      }
    }
  }
  ++frames_;
  bulk_cache_ = -1.0;
}

double FlowField::density(int i, int j) const { return frames_ ? rho_[idx(i, j)] / frames_ : 0.0; }

double FlowField::bulk_density() const {
  if (bulk_cache_ >= 0) return bulk_cache_;
  bulk_cache_ = 0.0;
  if (!frames_) return 0.0;
  std::vector<double> d;
  d.reserve(rho_.size());
  for (double r : rho_)
    if (r > 0) d.push_back(r / frames_);
  if (d.empty()) return 0.0;
  size_t k = static_cast<size_t>(0.9 * (d.size() - 1));
  std::nth_element(d.begin(), d.begin() + k, d.end());
  return bulk_cache_ = d[k];
}

bool FlowField::masked(int i, int j) const {
  const double bulk = bulk_density();
  return !(bulk > 0) || density(i, j) < p_.mask_fraction * bulk;
}

void FlowField::velocity(int i, int j, double& vx, double& vy) const {
  vx = vy = 0.0;
  if (masked(i, j)) return;
  const size_t k = idx(i, j);
  vx = jx_[k] / rho_[k];
  vy = jy_[k] / rho_[k];
}

GridField FlowField::velocity_grid() const {
  GridField g;
  g.nx = nx_; g.ny = ny_; g.x0_m = p_.x_min_m; g.y0_m = p_.y_min_m; g.dx_m = p_.cell_m;
  g.vx.assign(rho_.size(), 0.0);
  g.vy.assign(rho_.size(), 0.0);
  g.valid.assign(rho_.size(), 0);
  const double thr = p_.mask_fraction * bulk_density();
  if (!(thr > 0)) return g;
  for (size_t k = 0; k < rho_.size(); ++k) {
    if (rho_[k] / frames_ < thr) continue;
    g.valid[k] = 1;
    g.vx[k] = jx_[k] / rho_[k];
    g.vy[k] = jy_[k] / rho_[k];
  }
  return g;
}

void SliderForceProfile::accumulate(const FrameSnapshot& s) {
  if (!s.has_tool) return;
  if (fx_body_.size() != s.tool_disks.size()) {
    if (frames_ != 0)
      throw std::invalid_argument("SliderForceProfile: the slider changed from " + std::to_string(fx_body_.size()) +
                                  " to " + std::to_string(s.tool_disks.size()) + " disks");
    fx_body_.assign(s.tool_disks.size(), 0.0);
    fy_body_.assign(s.tool_disks.size(), 0.0);
  }
  const double c = std::cos(s.tool_theta_rad), sn = std::sin(s.tool_theta_rad);
  for (size_t k = 0; k < s.tool_disks.size(); ++k) {
    const auto& d = s.tool_disks[k];
    fx_body_[k] += c * d.fx_N + sn * d.fy_N;   // R(-theta) f
    fy_body_[k] += -sn * d.fx_N + c * d.fy_N;
  }
  ++frames_;
}

void SliderForceProfile::clear() {
  frames_ = 0;
  fx_body_.clear();
  fy_body_.clear();
}

void SliderForceProfile::force_lab(size_t k, double theta_rad, double& fx, double& fy) const {
  const double bx = fx_body_N(k), by = fy_body_N(k), c = std::cos(theta_rad), sn = std::sin(theta_rad);
  fx = c * bx - sn * by;
  fy = sn * bx + c * by;
}

}  // namespace ss
