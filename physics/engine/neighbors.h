// Neighbours: a uniform cell list with a skin feeding a half Verlet list (pair i<j stored once,
// in row i, sorted by j) that also holds each pair's tangential history. The list is rebuilt
// when an active grain has moved more than skin/2 since the last build, or when the active
// region has moved by more than skin/2; histories are merged across rebuilds, and those of pairs
// that leave the list while touching (both grains frozen) are kept aside until they come back.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "physics/laws/contact_law.h"
#include "physics/engine/grains.h"

namespace ss {

// The region whose mobile grains are integrated. xlo > xhi means "everything".
struct ActiveRegion {
  double xlo = 1.0, xhi = 0.0;
  bool all() const { return xlo > xhi; }
};

// The histories of the list's pairs as structure of arrays (entry k of NeighborList::j), so that
// the pair loop can gather and scatter them in blocks. Reading an entry gives a PairHistory.
struct PairHistories {
  std::vector<double> sx, sy, eta_n, eta_t, sr;
  std::vector<uint8_t> touching;

  size_t size() const { return touching.size(); }
  PairHistory operator[](size_t k) const {
    PairHistory h;
    h.sx = sx[k];
    h.sy = sy[k];
    h.eta_n = eta_n[k];
    h.eta_t = eta_t[k];
    h.sr = sr[k];
    h.touching = touching[k];
    return h;
  }
  void set(size_t k, const PairHistory& h) {
    sx[k] = h.sx;
    sy[k] = h.sy;
    eta_n[k] = h.eta_n;
    eta_t[k] = h.eta_t;
    sr[k] = h.sr;
    touching[k] = h.touching;
  }
  // n entries, all PairHistory{}
  void assign(size_t n) {
    for (auto* v : {&sx, &sy, &eta_n, &eta_t, &sr}) v->assign(n, 0.0);
    touching.assign(n, 0);
  }
  void clear() { assign(0); }
  void swap(PairHistories& o) {
    sx.swap(o.sx);
    sy.swap(o.sy);
    eta_n.swap(o.eta_n);
    eta_t.swap(o.eta_t);
    sr.swap(o.sr);
    touching.swap(o.touching);
  }
};

class NeighborList {
 public:
  // skin: extra distance beyond contact [m]; r_max: largest grain radius present.
  void configure(double skin_m, double r_max_m);

  // Rebuilds from the current positions if needed (or if force). Returns true if rebuilt.
  bool update(GrainState& g, const ActiveRegion& region, bool force = false);
  // The same, for a caller that has already checked every active grain's displacement since
  // the last build against skin/2 (displacement_check_limit2()): `moved` = one went further.
  bool update_after_check(GrainState& g, const ActiveRegion& region, bool force, bool moved);
  // (skin/2)^2, or -1 when the reference positions do not match the grains (rebuild needed)
  double displacement_check_limit2(const GrainState& g) const {
    return x_ref.size() == g.size() && builds > 0 ? 0.25 * skin_ * skin_ : -1.0;
  }
  // Rebuilds from the positions at the last build (x_ref): used after loading a saved state, so
  // that the continued run uses exactly the list the uninterrupted one had.
  void rebuild_from_reference(GrainState& g, const ActiveRegion& region);

  // rows: start[i]..start[i+1] in j/hist, for every grain index i
  std::vector<uint32_t> start;
  std::vector<uint32_t> j;
  PairHistories hist;
  std::vector<uint32_t> rows;      // grains with a non-empty row, ascending
  std::vector<uint32_t> i_of;      // the row (grain i) of each entry k: the pair is (i_of[k], j[k])

  // The list transposed, for the threaded force loop: the entries whose j is grain g, in list
  // order, are in_k[in_start[g] .. in_start[g + 1]). Built on demand for the current list.
  std::vector<uint32_t> in_start, in_k;
  bool transpose_current() const { return transpose_build_ == builds && in_start.size() == start.size(); }
  void build_transpose();

  // Every pair history with touching = 1 (list and aside), for saving.
  struct SavedPair {
    uint32_t i, j;
    PairHistory h;
  };
  std::vector<SavedPair> touching_pairs() const;
  // Replaces all histories (after load); the next rebuild places them in the list.
  void set_histories(const std::vector<SavedPair>& pairs);

  // reference positions of the last build (for the displacement check, and saved in beds)
  std::vector<double> x_ref, y_ref;
  ActiveRegion built_region;
  uint64_t builds = 0;
  double skin() const { return skin_; }

  // grains candidate for contact with anything this build (active or within reach of active)
  std::vector<uint32_t> candidates;

 private:
  void build(GrainState& g, const ActiveRegion& region, const double* xs, const double* ys);
  bool needs_rebuild(const GrainState& g, const ActiveRegion& region) const;
  bool region_needs_rebuild(const GrainState& g, const ActiveRegion& region) const;
  static uint64_t key(uint32_t i, uint32_t j) { return (uint64_t(i) << 32) | j; }

  double skin_ = 0.0;
  double r_max_ = 0.0;
  uint64_t transpose_build_ = ~uint64_t(0);  // `builds` when in_start/in_k were made
  std::unordered_map<uint64_t, PairHistory> aside_;
  // scratch
  std::vector<int32_t> cell_head_, cell_next_;
  std::vector<uint32_t> new_start_, new_j_;
  PairHistories new_hist_;
};

}  // namespace ss
