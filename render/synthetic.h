// A synthetic frame for benchmarks and rendering tests: a perturbed triangular lattice of
// polydisperse grains filling a rectangle above a row of fixed floor grains, with contacts
// between lattice neighbours whose normal forces grow with depth (hydrostatic-like) times an
// exponential random factor (the usual shape of granular force distributions), and optionally a
// slider resting on top. Cheap and deterministic; not a mechanical equilibrium.
#pragma once

#include <cstdint>

#include "physics/snapshot/snapshot.h"

namespace ss {

struct SyntheticPileParams {
  int grains = 20000;
  double aspect = 16.0 / 9.0;        // width / height of the pile
  double diameter_m = 0.5e-3;        // lattice spacing = mean diameter
  double radius_spread = 0.1;        // radii uniform in [(1 - spread) d/2, d/2]
  double jitter = 0.03;              // position jitter, fraction of d
  double areal_density_kg_m2 = 0.635;
  double gravity_m_s2 = 9.81;
  bool slider = true;                // a flat plate of disks on top, 1/3 of the width long
  double drive_speed_m_s = 0.04;
  uint32_t seed = 1;
};

FrameSnapshot synthetic_pile(const SyntheticPileParams& p);

}  // namespace ss
