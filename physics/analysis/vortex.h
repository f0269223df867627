// Vorticity and recirculation cells (vortices) of a velocity field on a grid (GridField), e.g. the
// time-averaged flow in the slider's frame.
//
// A vortex is a stagnation point of the field (V = 0, found where both components change sign
// over a cell and solved on the bilinear field by Newton's method) whose velocity gradient has
// complex eigenvalues lambda = lambda_r +- i lambda_i: a centre (lambda_r = 0) or a spiral. A
// saddle or a node (real eigenvalues), a shear flow (a zero eigenvalue) is none.
//
// Each candidate is then checked on the field itself: from the centre, rings one cell apart are
// tried outwards along +x; the streamline from each ring's seed is traced (RK4 along V/|V|) until
// it has wound once round the centre. A ring whose line comes round before it leaves the valid
// field is closed; the outermost closed ring is the vortex's extent. Its circulation is the
// integral of V . dl along that line, closed by the segment of the ray back to its seed (positive
// counter-clockwise), and equals the vorticity integrated over the area the line encloses.
#pragma once

#include <vector>

#include "physics/analysis/coarse_grain.h"

namespace ss {

// Vorticity dvy/dx - dvx/dy (1/s for m/s over m) at every node: central differences, one-sided
// at the edge of the valid field; NaN at a node without a valid neighbour on either axis.
std::vector<double> vorticity(const GridField& f);

struct VortexParams {
  double min_swirl_s = 0.0;   // swirling strength lambda_i below this is no vortex (1/s)
  int min_closed_rings = 1;   // fewer closed rings: a spiral point, listed in rejected only
  int max_rings = 0;          // rings tried outwards (0: up to the grid's half size)
  double step_cells = 0.05;   // tracing step, in cells
};

struct Vortex {
  double x_m = 0, y_m = 0;          // the stagnation point
  double swirl_s = 0;               // lambda_i: the angular speed of the rotation about it (1/s)
  double spiral_s = 0;              // lambda_r: > 0 spirals out, < 0 in, 0 a centre (1/s)
  double vorticity_s = 0;           // at the centre, from the gradient (1/s); its sign is the sense
  int closed_rings = 0;             // rings (one cell apart) whose streamline comes round
  double radius_m = 0;              // the outermost closed ring's seed distance
  double area_m2 = 0;               // area enclosed by that line
  double circulation_m2_s = 0;      // V . dl round that line (> 0 counter-clockwise)
  bool counter_clockwise() const { return vorticity_s > 0; }
};

struct VortexSearch {
  std::vector<Vortex> vortices;  // closed_rings >= min_closed_rings, strongest |circulation| first
  std::vector<Vortex> rejected;  // complex-eigenvalue stagnation points that fail the ring test,
                                 // or share a recirculation cell with a larger vortex
  int stagnation_points = 0;     // every stagnation point found, of any type
};

VortexSearch find_vortices(const GridField& f, const VortexParams& p = {});

}  // namespace ss
