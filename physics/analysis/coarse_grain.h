// Coarse-grained velocity field in the slider frame, time-averaged as a ratio of averages, and the
// time-averaged force on each slider disk (coarse-graining after Goldhirsch, Granular Matter 12, 239
// (2010), and Weinhart et al., Granular Matter 14, 289 (2012)).
//
// Kernel: 2D Gaussian phi(r) = exp(-r^2 / 2w^2) / (2 pi w^2), cut off at 3w and renormalised so
// that its integral over the disk r < 3w is 1. Each grain contributes its area pi r_i^2 as its
// "mass" (every grain is a disk of the same thickness and density, so the constant cancels in
// V = j / rho and rho is the local packing fraction).
//
// Slider frame: x' = x - x_s(t), y' = y (or y - y_s(t) with follow_y), V' = V - U_s(t), U_s the
// slider's instantaneous velocity (horizontal component only unless follow_y). Without a slider
// in the snapshot the frame is the lab frame.
//
// Time average: sum_t j'(r) / sum_t rho(r) (a ratio of averages, not an average of ratios).
// Cells whose mean packing fraction is below mask_fraction x the bulk value (the 90th percentile
// of the cells' mean packing fractions) are masked: no velocity there.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "physics/snapshot/snapshot.h"

namespace ss {

// A vector field sampled at the nodes of a regular grid: node (i, j) at (x0 + i dx, y0 + j dx).
// valid[n] = 0 marks a masked node. This is all the streamline tracer needs.
struct GridField {
  int nx = 0, ny = 0;
  double x0_m = 0, y0_m = 0, dx_m = 1;
  std::vector<double> vx, vy;    // nx * ny, index i + nx * j
  std::vector<uint8_t> valid;    // nx * ny

  size_t index(int i, int j) const { return static_cast<size_t>(i) + static_cast<size_t>(nx) * j; }
  double x_max_m() const { return x0_m + (nx - 1) * dx_m; }
  double y_max_m() const { return y0_m + (ny - 1) * dx_m; }
  bool inside(double x, double y) const { return x >= x0_m && y >= y0_m && x <= x_max_m() && y <= y_max_m(); }
  // Bilinear interpolation at (x, y). Returns false outside the grid or when any of the four
  // surrounding nodes is masked.
  bool sample(double x, double y, double& vx_out, double& vy_out) const;
  // Makes an nx x ny grid with every node valid and the field f(x, y) -> (vx, vy).
  template <class F>
  static GridField from_function(int nx, int ny, double x0, double y0, double dx, F f) {
    GridField g;
    g.nx = nx; g.ny = ny; g.x0_m = x0; g.y0_m = y0; g.dx_m = dx;
    g.vx.resize(static_cast<size_t>(nx) * ny); g.vy.resize(g.vx.size()); g.valid.assign(g.vx.size(), 1);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        auto [u, v] = f(x0 + i * dx, y0 + j * dx);
        g.vx[g.index(i, j)] = u; g.vy[g.index(i, j)] = v;
      }
    return g;
  }
};

struct FlowFieldParams {
  // Grid in the slider frame (x' relative to the slider's plate middle, y absolute or relative).
  double x_min_m = -0.03, x_max_m = 0.03;
  double y_min_m = 0.0, y_max_m = 0.012;
  double cell_m = 0.25e-3;         // node spacing
  double kernel_width_m = 0.25e-3; // w: about 0.5 d for velocity fields (REFERENCE §4.1)
  double mask_fraction = 0.2;      // mask nodes with mean packing fraction < this x bulk
  bool follow_y = false;           // y' = y - y_s and V'_y = V_y - U_s,y as well
  bool include_fixed = true;       // floor grains are part of the material (V = 0 in the lab)
};

class FlowField {
 public:
  explicit FlowField(const FlowFieldParams& p = {});

  // Adds one snapshot's momentum and density to the running sums.
  void accumulate(const FrameSnapshot& s);
  void clear();

  const FlowFieldParams& params() const { return p_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int frames() const { return frames_; }
  double node_x(int i) const { return p_.x_min_m + i * p_.cell_m; }
  double node_y(int j) const { return p_.y_min_m + j * p_.cell_m; }

  // Time-averaged packing fraction at node (i, j): sum_t rho / frames.
  double density(int i, int j) const;
  // How many grains, over all frames, reached node (i, j) within the kernel's cut-off: how much
  // the average there rests on.
  double samples(int i, int j) const { return n_[idx(i, j)]; }
  // The bulk packing fraction used for masking (90th percentile of nonzero node densities).
  double bulk_density() const;
  bool masked(int i, int j) const;
  // Ratio-of-averages velocity in the slider frame at node (i, j); (0, 0) where masked.
  void velocity(int i, int j, double& vx, double& vy) const;

  // The velocity field with the mask applied, ready for streamlines().
  GridField velocity_grid() const;

 private:
  FlowFieldParams p_;
  int nx_ = 0, ny_ = 0;
  int frames_ = 0;
  std::vector<double> rho_, jx_, jy_, n_;  // sums over frames
  mutable double bulk_cache_ = -1.0;   // bulk_density(), recomputed after accumulate()
  size_t idx(int i, int j) const { return static_cast<size_t>(i) + static_cast<size_t>(nx_) * j; }
};

// Time-averaged force of the grains on each slider disk, in the slider's body frame (so that a
// pitching slider averages consistently); forces are rotated back by the current pitch to draw.
class SliderForceProfile {
 public:
  void accumulate(const FrameSnapshot& s);
  void clear();
  int frames() const { return frames_; }
  size_t size() const { return fx_body_.size(); }
  // Mean force on disk k in the body frame (x along the bottom plate, y up from it).
  double fx_body_N(size_t k) const { return frames_ ? fx_body_[k] / frames_ : 0.0; }
  double fy_body_N(size_t k) const { return frames_ ? fy_body_[k] / frames_ : 0.0; }
  // Mean force on disk k rotated into the lab frame by pitch theta.
  void force_lab(size_t k, double theta_rad, double& fx, double& fy) const;

 private:
  int frames_ = 0;
  std::vector<double> fx_body_, fy_body_;
};

}  // namespace ss
