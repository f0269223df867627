// The grain-grain pair loop, a template over a contact law (see contact_law.h). Instantiated in
// each law's own .cpp through LawAdapter, so that adding a law touches nothing else.
//
// The loop runs in blocks of list entries, in three passes:
//   1. gather: for PairBlock::kSize list entries at a time, in list order, the touching test;
//      pairs that start or stop touching get the law's begin()/end() here (rare); the touching
//      pairs are packed into the block (structure of arrays: geometry, velocities, history);
//   2. the law's forces over the whole block: a law may provide
//        void force_block(PairBlock& b, double dt) const;
//      (branch-free arithmetic over the lanes, which the compiler vectorizes); a law without it
//      gets its scalar force() called lane by lane (force_block_of below);
//   3. scatter, in list order: forces and torques added to the grains, histories written back.
// The additions to each grain's force happen in the same order as in a plain loop over the
// list, so the result does not depend on the block size, nor on which of the two paths of
// pass 2 a law takes.
#pragma once

#include <algorithm>
#include <concepts>
#include <cmath>
#include <cstdint>
#include <vector>

#include "physics/laws/contact_law.h"
#include "physics/engine/grains.h"
#include "physics/engine/neighbors.h"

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

// A block of touching pairs, lane l = pair (i[l], j[l]) of list entry k[l]. Inputs as in
// PairInput (meff is not given: begin() has already run); the history in sx, sy, eta_n, eta_t;
// the law writes the force on i (fx, fy; j gets the opposite), tor (tau_i = -radi tor,
// tau_j = -radj tor), the overlap, the new spring sx_out, sy_out, and may change eta_n, eta_t.
// A law with rolling resistance (LawRolls below) also reads the rolling spring sr and writes
// sr_out and the rolling torque roll (tau_i += roll, tau_j -= roll); for the other laws these
// lanes are neither gathered nor scattered, so that a scene without it pays nothing for it.
struct PairBlock {
  static constexpr int kSize = 64;
  alignas(64) double dx[kSize], dy[kSize], rsq[kSize], radi[kSize], radj[kSize];
  alignas(64) double vrx[kSize], vry[kSize], wi[kSize], wj[kSize];
  // PairInput's dvx, dvy, dwi, dwj, gathered only when `pred` (contact.dashpot_velocity =
  // predicted); otherwise they are zero and not read.
  alignas(64) double dvx[kSize], dvy[kSize], dwi[kSize], dwj[kSize];
  alignas(64) double sx[kSize], sy[kSize], eta_n[kSize], eta_t[kSize];
  alignas(64) double fx[kSize], fy[kSize], tor[kSize], overlap[kSize];
  alignas(64) double sx_out[kSize], sy_out[kSize];
  // rolling laws only; sr zeroed so that the scalar fallback's history() never reads garbage
  alignas(64) double sr[kSize] = {}, sr_out[kSize], roll[kSize], rflag[kSize];
  alignas(64) double flag[kSize];  // scratch for the law
  // more scratch for the law (in the block, so that the vectorizer sees it apart from the rest)
  static constexpr int kScratch = 11;
  alignas(64) double scratch[kScratch][kSize];
  uint32_t i[kSize], j[kSize], k[kSize];
  int n = 0;
  bool pred = false;

  PairInput input(int l) const {
    PairInput in{dx[l], dy[l], rsq[l], radi[l], radj[l], vrx[l], vry[l], wi[l], wj[l], 0.0};
    if (pred) {
      in.dvx = dvx[l];
      in.dvy = dvy[l];
      in.dwi = dwi[l];
      in.dwj = dwj[l];
    }
    return in;
  }
  PairHistory history(int l) const {
    PairHistory h;
    h.sx = sx[l];
    h.sy = sy[l];
    h.eta_n = eta_n[l];
    h.eta_t = eta_t[l];
    h.sr = sr[l];
    h.touching = 1;
    return h;
  }
  // lane l from the scalar law's result
  void store(int l, const PairForce& f, const PairHistory& h) {
    fx[l] = f.fx;
    fy[l] = f.fy;
    tor[l] = f.tor;
    overlap[l] = f.overlap;
    sx_out[l] = h.sx;
    sy_out[l] = h.sy;
    eta_n[l] = h.eta_n;
    eta_t[l] = h.eta_t;
    sr_out[l] = h.sr;
    roll[l] = f.roll;
  }
};

// A law with rolling resistance says so with `static constexpr bool kRolling = true;`.
template <class Law>
concept LawRolls = requires { requires Law::kRolling; };

template <class Law>
concept HasForceBlock = requires(const Law& law, PairBlock& b, double dt) { law.force_block(b, dt); };

// Pass 2 for any law: its own block version, or its scalar force() lane by lane.
template <class Law>
inline void force_block_of(const Law& law, PairBlock& b, double dt) {
  if constexpr (HasForceBlock<Law>) {
    law.force_block(b, dt);
  } else {
    for (int l = 0; l < b.n; ++l) {
      PairHistory h = b.history(l);
      const PairForce f = law.force(b.input(l), h, dt);
      b.store(l, f, h);
    }
  }
}

// Per list entry k (for the threaded loop): the force on i (j gets the opposite) and the two
// torque terms, tau_i = -ti[k] and tau_j = -tj[k]; set for the touching entries only.
struct PairOutputs {
  std::vector<double> fx, fy, ti, tj;
  void resize(size_t n) {
    for (auto* v : {&fx, &fy, &ti, &tj}) v->resize(n);
  }
};

// The block's histories written back, and its statistics, in list order.
template <bool Rolls>
inline void finish_block(const PairBlock& b, PairHistories& H, ForceStats& st) {
  for (int l = 0; l < b.n; ++l) {
    const uint32_t k = b.k[l];
    H.sx[k] = b.sx_out[l];
    H.sy[k] = b.sy_out[l];
    H.eta_n[k] = b.eta_n[l];
    H.eta_t[k] = b.eta_t[l];
    if constexpr (Rolls) H.sr[k] = b.sr_out[l];
    if (b.overlap[l] > st.max_overlap_m) {
      st.max_overlap_m = b.overlap[l];
      st.max_i = b.i[l];
      st.max_j = b.j[l];
    }
  }
  st.contacts += static_cast<uint64_t>(b.n);
}

// Pass 3 of the threaded loop: the block's forces stored per entry.
template <bool Rolls>
inline void store_block(const PairBlock& b, PairOutputs& out) {
  for (int l = 0; l < b.n; ++l) {
    const uint32_t k = b.k[l];
    out.fx[k] = b.fx[l];
    out.fy[k] = b.fy[l];
    if constexpr (Rolls) {
      out.ti[k] = b.radi[l] * b.tor[l] - b.roll[l];
      out.tj[k] = b.radj[l] * b.tor[l] + b.roll[l];
    } else {
      out.ti[k] = b.radi[l] * b.tor[l];
      out.tj[k] = b.radj[l] * b.tor[l];
    }
  }
}

// Pass 3: forces, torques and histories of the block's pairs, in list order.
template <bool Rolls>
inline void scatter_block(const PairBlock& b, GrainState& g, PairHistories& H, ForceStats& st) {
  double* fx = g.fx.data();
  double* fy = g.fy.data();
  double* tq = g.tq.data();
  const uint8_t* active = g.active.data();
  for (int l = 0; l < b.n; ++l) {
    const uint32_t i = b.i[l], j = b.j[l];
    if (active[i]) {
      fx[i] += b.fx[l];
      fy[i] += b.fy[l];
      // with rolling, the pair's torque summed first, as store_block() does for the threads
      if constexpr (Rolls) tq[i] -= b.radi[l] * b.tor[l] - b.roll[l];
      else tq[i] -= b.radi[l] * b.tor[l];
    }
    if (active[j]) {
      fx[j] -= b.fx[l];
      fy[j] -= b.fy[l];
      if constexpr (Rolls) tq[j] -= b.radj[l] * b.tor[l] + b.roll[l];
      else tq[j] -= b.radj[l] * b.tor[l];
    }
  }
  finish_block<Rolls>(b, H, st);
}

// Pass 1 over the list entries [kb, kb + m), m <= kSize: the touching test of every entry, which
// packs the touching ones into the block's lanes as it goes (each entry's values are stored in
// lane n, and n advances only if it touches: no branch; the store addresses do depend on the
// earlier tests, but with 8 stores per entry the loads of the j grains still overlap, see
// docs/performance.md); then begin()/end() for the pairs that start or stop touching, then the
// rest of the lanes' inputs gathered lane by lane.
template <class Law>
inline void gather_block(const Law& law, GrainState& g, NeighborList& nl, size_t kb, int m, PairBlock& b) {
  const double* x = g.x.data();
  const double* y = g.y.data();
  const double* r = g.r.data();
  const double* vx = g.vx.data();
  const double* vy = g.vy.data();
  const double* w = g.w.data();
  const uint32_t* I = nl.i_of.data() + kb;
  const uint32_t* J = nl.j.data() + kb;
  PairHistories& H = nl.hist;
  uint8_t* touching = H.touching.data() + kb;
  uint8_t touch[PairBlock::kSize];
  int n = 0;
  for (int e = 0; e < m; ++e) {
    const uint32_t i = I[e], j = J[e];
    const double dx = x[i] - x[j], dy = y[i] - y[j];
    const double rsq = dx * dx + dy * dy;
    const double ri = r[i], rj = r[j];
    const double radsum = ri + rj;
    const uint8_t t = !(rsq >= radsum * radsum);  // as LawAdapter::pair (NaN counts as touching)
    touch[e] = t;
    b.i[n] = i;
    b.j[n] = j;
    b.k[n] = static_cast<uint32_t>(kb + e);
    b.dx[n] = dx;
    b.dy[n] = dy;
    b.rsq[n] = rsq;
    b.radi[n] = ri;
    b.radj[n] = rj;
    n += t;
  }
  b.n = n;
  for (int e = 0; e < m; ++e) {
    if (touch[e] != touching[e]) [[unlikely]] {
      const uint32_t i = I[e], j = J[e];
      PairHistory h = H[kb + e];
      if (touch[e]) {
        const double dx = x[i] - x[j], dy = y[i] - y[j];
        PairInput in{dx, dy, dx * dx + dy * dy, r[i], r[j], vx[i] - vx[j], vy[i] - vy[j], w[i], w[j],
                     effective_mass(g, i, j)};
        law.begin(in, h);
      } else {
        law.end(h);
      }
      H.set(kb + e, h);
    }
  }
  for (int l = 0; l < n; ++l) {
    const uint32_t k = b.k[l], i = b.i[l], j = b.j[l];
    b.vrx[l] = vx[i] - vx[j];
    b.vry[l] = vy[i] - vy[j];
    b.wi[l] = w[i];
    b.wj[l] = w[j];
    b.sx[l] = H.sx[k];
    b.sy[l] = H.sy[k];
    b.eta_n[l] = H.eta_n[k];
    b.eta_t[l] = H.eta_t[k];
  }
  if constexpr (LawRolls<Law>)
    for (int l = 0; l < n; ++l) b.sr[l] = H.sr[b.k[l]];
  b.pred = !g.pvx.empty();
  if (b.pred) {
    const double* pvx = g.pvx.data();
    const double* pvy = g.pvy.data();
    const double* pw = g.pw.data();
    for (int l = 0; l < n; ++l) {
      const uint32_t i = b.i[l], j = b.j[l];
      b.dvx[l] = pvx[i] - pvx[j];
      b.dvy[l] = pvy[i] - pvy[j];
      b.dwi[l] = pw[i];
      b.dwj[l] = pw[j];
    }
  }
}

// Passes 1-3 over the list entries [k0, k1): forces added to the grains, or with `out` stored
// per entry.
template <class Law>
void pair_loop_entries(const Law& law, GrainState& g, NeighborList& nl, double dt, ForceStats& st, size_t k0,
                       size_t k1, PairBlock& b, PairOutputs* out = nullptr) {
  for (size_t kb = k0; kb < k1; kb += PairBlock::kSize) {
    const int m = static_cast<int>(std::min<size_t>(PairBlock::kSize, k1 - kb));
    gather_block(law, g, nl, kb, m, b);
    if (b.n == 0) continue;
    force_block_of(law, b, dt);
    if (out) {
      store_block<LawRolls<Law>>(b, *out);
      finish_block<LawRolls<Law>>(b, nl.hist, st);
    } else {
      scatter_block<LawRolls<Law>>(b, g, nl.hist, st);
    }
  }
  b.n = 0;
}

template <class Law>
void pair_loop(const Law& law, GrainState& g, NeighborList& nl, double dt, ForceStats& st) {
  PairBlock b;
  pair_loop_entries(law, g, nl, dt, st, 0, nl.j.size(), b);
}

// A law may give the energy account the terms of one touching pair:
//   PairEnergy energy(const PairInput& in, const PairHistory& h) const;
template <class Law>
concept LawHasEnergy = requires(const Law& l, const PairInput& in, const PairHistory& h) {
  { l.energy(in, h) } -> std::same_as<PairEnergy>;
};

// The law as the world holds it. A law gives begin/force/end and
//   double contact_time(double meff, double radi, double radj) const;
template <class Law>
class LawAdapter final : public ContactLaw {
 public:
  explicit LawAdapter(Law law, std::string name) : law_(std::move(law)), name_(std::move(name)) {}
  std::string name() const override { return name_; }
  void pair_forces(GrainState& g, NeighborList& nl, double dt, ForceStats& st) const override {
    pair_loop(law_, g, nl, dt, st);
  }
  void pair_entries(GrainState& g, NeighborList& nl, double dt, ForceStats& st, size_t k0, size_t k1,
                    PairOutputs& out) const override {
    PairBlock b;
    pair_loop_entries(law_, g, nl, dt, st, k0, k1, b, &out);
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
  double contact_time(double meff, double radi, double radj) const override {
    return law_.contact_time(meff, radi, radj);
  }
  bool pair_energy(const PairInput& in, const PairHistory& h, PairEnergy& e) const override {
    if constexpr (LawHasEnergy<Law>) {
      e = law_.energy(in, h);
      return true;
    } else {
      return false;
    }
  }
  bool has_energy() const override { return LawHasEnergy<Law>; }
  const Law& law() const { return law_; }

 private:
  Law law_;
  std::string name_;
};

}  // namespace ss
