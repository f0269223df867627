// The grain-grain pair loop, a template over a contact law (see contact_law.h). Instantiated in
// each law's own .cpp through LawAdapter, so that adding a law touches nothing else.
#pragma once

#include <algorithm>
#include <cmath>

#include "physics/contact_law.h"
#include "physics/grains.h"
#include "physics/neighbors.h"

namespace ss {

struct ForceStats {
  double max_overlap_m = 0.0;   // largest overlap this step
  uint32_t max_i = 0, max_j = 0;
  uint64_t contacts = 0;        // touching pairs this step
};

inline double effective_mass(const GrainState& g, uint32_t i, uint32_t j) {
  if (g.inv_m[i] == 0.0) return g.m[j];
  if (g.inv_m[j] == 0.0) return g.m[i];
  return g.m[i] * g.m[j] / (g.m[i] + g.m[j]);
}

template <class Law>
void pair_loop(const Law& law, GrainState& g, NeighborList& nl, double dt, ForceStats& st) {
  const double* x = g.x.data();
  const double* y = g.y.data();
  const double* r = g.r.data();
  for (uint32_t i : nl.rows) {
    const bool ai = g.active[i];
    const uint32_t kend = nl.start[i + 1];
    for (uint32_t k = nl.start[i]; k < kend; ++k) {
      const uint32_t j = nl.j[k];
      const bool aj = g.active[j];
      PairHistory& h = nl.hist[k];
      const double dx = x[i] - x[j], dy = y[i] - y[j];
      const double rsq = dx * dx + dy * dy;
      const double radsum = r[i] + r[j];
      if (rsq >= radsum * radsum) {
        if (h.touching) law.end(h);
        continue;
      }
      PairInput in{dx, dy, rsq, r[i], r[j], g.vx[i] - g.vx[j], g.vy[i] - g.vy[j], g.w[i], g.w[j], 0.0};
      if (!h.touching) {
        in.meff = effective_mass(g, i, j);
        law.begin(in, h);
      }
      const PairForce f = law.force(in, h, dt);
      if (ai) {
        g.fx[i] += f.fx;
        g.fy[i] += f.fy;
        g.tq[i] -= r[i] * f.tor;
      }
      if (aj) {
        g.fx[j] -= f.fx;
        g.fy[j] -= f.fy;
        g.tq[j] -= r[j] * f.tor;
      }
      ++st.contacts;
      if (f.overlap > st.max_overlap_m) {
        st.max_overlap_m = f.overlap;
        st.max_i = i;
        st.max_j = j;
      }
    }
  }
}

template <class Law>
class LawAdapter final : public ContactLaw {
 public:
  explicit LawAdapter(Law law, std::string name) : law_(std::move(law)), name_(std::move(name)) {}
  std::string name() const override { return name_; }
  void pair_forces(GrainState& g, NeighborList& nl, double dt, ForceStats& st) const override {
    pair_loop(law_, g, nl, dt, st);
  }
  PairForce pair(const PairInput& in, PairHistory& h, double dt) const override {
    const double radsum = in.radi + in.radj;
    if (in.rsq >= radsum * radsum) {
      if (h.touching) law_.end(h);
      return {};
    }
    if (!h.touching) law_.begin(in, h);
    return law_.force(in, h, dt);
  }
  const Law& law() const { return law_; }

 private:
  Law law_;
  std::string name_;
};

}  // namespace ss
