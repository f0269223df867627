// Evenly spaced streamlines (Jobard & Lefer 1997) of a GridField, integrated by fixed-step RK4
// on the bilinearly interpolated field with arc-length-normalised steps.
//
// Lines start from seeds at d_sep beside the vertices of existing lines (and, when those run out,
// from a seed grid of spacing d_sep); a seed is used only if no sample of another line is closer
// than d_sep. A line is traced both ways from its seed and stops when it
//   leaves the grid, enters a masked cell, reaches speed < min_speed (or a point where the field
//   is undefined), comes closer than d_test to another line, closes into a loop (comes back within
//   d_test of its own start after travelling > 2 d_sep), or reaches max_length / max_steps.
#pragma once

#include <cstddef>
#include <vector>

#include "physics/analysis/coarse_grain.h"

namespace ss {

struct StreamlineParams {
  double d_sep_m = 1e-3;        // separation between neighbouring lines
  double d_test_fraction = 0.5; // d_test = d_test_fraction * d_sep
  double step_fraction = 0.1;   // RK4 step (arc length) = step_fraction * d_sep
  double min_speed_m_s = 1e-6;  // terminal speed
  double max_length_m = 1.0;    // per direction from the seed
  int max_steps = 100000;       // per direction from the seed
  int min_points = 3;           // shorter lines are dropped (their seed is tried once only)
};

struct Streamline {
  std::vector<double> x_m, y_m;      // vertices in order along the flow
  std::vector<double> speed_m_s;     // |V| at each vertex
  std::vector<double> angle_rad;     // flow direction atan2(vy, vx) at each vertex
  bool closed = false;               // stopped by loop closure
  size_t size() const { return x_m.size(); }
};

// One RK4 step of length h (arc length) along the unit direction field V/|V| (h < 0: backward).
// Returns false (and leaves x, y) if the field is undefined or slower than min_speed at any stage.
bool rk4_step(const GridField& f, double& x, double& y, double h, double min_speed_m_s = 0.0);

// The evenly spaced set of streamlines.
std::vector<Streamline> evenly_spaced_streamlines(const GridField& f, const StreamlineParams& p);

}  // namespace ss
