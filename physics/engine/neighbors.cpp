#include "physics/engine/neighbors.h"

#include <algorithm>
#include <cmath>

namespace ss {

void NeighborList::configure(double skin_m, double r_max_m) {
  skin_ = skin_m;
  r_max_ = r_max_m;
}

bool NeighborList::region_needs_rebuild(const GrainState& g, const ActiveRegion& region) const {
  if (builds == 0 || x_ref.size() != g.size()) return true;
  if (region.all() != built_region.all()) return true;
  const double half = 0.5 * skin_;
  return !region.all() &&
         (std::abs(region.xlo - built_region.xlo) > half || std::abs(region.xhi - built_region.xhi) > half);
}

bool NeighborList::needs_rebuild(const GrainState& g, const ActiveRegion& region) const {
  if (region_needs_rebuild(g, region)) return true;
  const double half = 0.5 * skin_;
  const double lim = half * half;
  for (uint32_t i : g.active_list) {
    const double dx = g.x[i] - x_ref[i], dy = g.y[i] - y_ref[i];
    if (dx * dx + dy * dy > lim) return true;
  }
  return false;
}

bool NeighborList::update(GrainState& g, const ActiveRegion& region, bool force) {
  if (!force && !needs_rebuild(g, region)) return false;
  build(g, region, g.x.data(), g.y.data());
  return true;
}

bool NeighborList::update_after_check(GrainState& g, const ActiveRegion& region, bool force, bool moved) {
  if (!force && !moved && !region_needs_rebuild(g, region)) return false;
  build(g, region, g.x.data(), g.y.data());
  return true;
}

void NeighborList::rebuild_from_reference(GrainState& g, const ActiveRegion& region) {
  if (x_ref.size() != g.size()) {
    build(g, region, g.x.data(), g.y.data());
    return;
  }
  const std::vector<double> xs = x_ref, ys = y_ref;
  build(g, region, xs.data(), ys.data());
}

void NeighborList::build(GrainState& g, const ActiveRegion& region, const double* xs, const double* ys) {
  const size_t n = g.size();
  const double reach = 2.0 * r_max_ + skin_;

  // 1. Active flags (constant until the next build) and contact candidates.
  g.active_list.clear();
  g.active_runs.clear();
  candidates.clear();
  for (size_t i = 0; i < n; ++i) {
    const bool in = region.all() || (xs[i] >= region.xlo && xs[i] <= region.xhi);
    const uint8_t act = (!g.fixed[i] && in) ? 1 : 0;
    if (g.active[i] && !act) {  // leaving the window: frozen where it is
      g.vx[i] = g.vy[i] = g.w[i] = 0.0;
      if (!g.pvx.empty()) g.pvx[i] = g.pvy[i] = g.pw[i] = 0.0;
    }
    g.active[i] = act;
    if (act) {
      g.active_list.push_back(static_cast<uint32_t>(i));
      if (g.active_runs.empty() || g.active_runs.back() != i) {
        g.active_runs.push_back(static_cast<uint32_t>(i));
        g.active_runs.push_back(static_cast<uint32_t>(i));
      }
      ++g.active_runs.back();
    }
    if (region.all() || (xs[i] >= region.xlo - reach && xs[i] <= region.xhi + reach))
      candidates.push_back(static_cast<uint32_t>(i));
  }

  // 2. Cell list over the candidates' bounding box.
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (uint32_t i : candidates) {
    xmin = std::min(xmin, xs[i]);
    xmax = std::max(xmax, xs[i]);
    ymin = std::min(ymin, ys[i]);
    ymax = std::max(ymax, ys[i]);
  }
  new_start_.assign(n + 1, 0);
  new_j_.clear();
  if (!candidates.empty()) {
    const double cell = reach;
    const int64_t ncx = static_cast<int64_t>((xmax - xmin) / cell) + 1;
    const int64_t ncy = static_cast<int64_t>((ymax - ymin) / cell) + 1;
    cell_head_.assign(static_cast<size_t>(ncx * ncy), -1);
    cell_next_.resize(n);
    auto cx_of = [&](double x) { return std::min<int64_t>(ncx - 1, static_cast<int64_t>((x - xmin) / cell)); };
    auto cy_of = [&](double y) { return std::min<int64_t>(ncy - 1, static_cast<int64_t>((y - ymin) / cell)); };
    // Insert in descending order so that each cell's chain runs in ascending index order
    // (deterministic, and cache-friendly for a bed sorted by x).
    for (size_t k = candidates.size(); k-- > 0;) {
      const uint32_t i = candidates[k];
      const int64_t c = cy_of(ys[i]) * ncx + cx_of(xs[i]);
      cell_next_[i] = cell_head_[static_cast<size_t>(c)];
      cell_head_[static_cast<size_t>(c)] = static_cast<int32_t>(i);
    }
    // 3. Half list: pair (i, j), i < j, in row i, kept if at least one grain is active.
    for (uint32_t i : candidates) {
      const size_t row_begin = new_j_.size();
      const int64_t cx = cx_of(xs[i]), cy = cy_of(ys[i]);
      for (int64_t yy = std::max<int64_t>(0, cy - 1); yy <= std::min(ncy - 1, cy + 1); ++yy) {
        for (int64_t xx = std::max<int64_t>(0, cx - 1); xx <= std::min(ncx - 1, cx + 1); ++xx) {
          for (int32_t j = cell_head_[static_cast<size_t>(yy * ncx + xx)]; j >= 0; j = cell_next_[j]) {
            if (static_cast<uint32_t>(j) <= i) continue;
            if (!g.active[i] && !g.active[j]) continue;
            const double dx = xs[i] - xs[j], dy = ys[i] - ys[j];
            const double cut = g.r[i] + g.r[j] + skin_;
            if (dx * dx + dy * dy < cut * cut) new_j_.push_back(static_cast<uint32_t>(j));
          }
        }
      }
      std::sort(new_j_.begin() + static_cast<std::ptrdiff_t>(row_begin), new_j_.end());
      new_start_[i + 1] = static_cast<uint32_t>(new_j_.size() - row_begin);
    }
  }
  for (size_t i = 0; i < n; ++i) new_start_[i + 1] += new_start_[i];

  // 4. Merge histories: same pair -> same history; pairs leaving while touching are kept aside.
  // Only rows that are non-empty in the old list (rows, ascending) or may be in the new one
  // (candidates, ascending) can hold entries: the merge visits their union, not every grain of
  // the bed, so that a rebuild costs what the window costs on a bed of any length.
  new_hist_.assign(new_j_.size());
  const bool had_list = start.size() == n + 1;
  const std::vector<uint32_t> no_rows;
  const std::vector<uint32_t>& old_rows = had_list ? rows : no_rows;
  size_t ro = 0, rc = 0;
  while (ro < old_rows.size() || rc < candidates.size()) {
    size_t i;
    if (rc >= candidates.size() || (ro < old_rows.size() && old_rows[ro] < candidates[rc])) {
      i = old_rows[ro++];
    } else if (ro >= old_rows.size() || candidates[rc] < old_rows[ro]) {
      i = candidates[rc++];
    } else {
      i = old_rows[ro++];
      ++rc;
    }
    uint32_t ok = had_list ? start[i] : 0, oe = had_list ? start[i + 1] : 0;
    uint32_t nk = new_start_[i], ne = new_start_[i + 1];
    while (ok < oe || nk < ne) {
      if (nk >= ne || (ok < oe && j[ok] < new_j_[nk])) {
        if (hist.touching[ok]) aside_[key(static_cast<uint32_t>(i), j[ok])] = hist[ok];
        ++ok;
      } else if (ok >= oe || new_j_[nk] < j[ok]) {
        if (!aside_.empty()) {
          auto it = aside_.find(key(static_cast<uint32_t>(i), new_j_[nk]));
          if (it != aside_.end()) {
            new_hist_.set(nk, it->second);
            aside_.erase(it);
          }
        }
        ++nk;
      } else {
        new_hist_.set(nk, hist[ok]);
        ++ok;
        ++nk;
      }
    }
  }
  start.swap(new_start_);
  j.swap(new_j_);
  hist.swap(new_hist_);
  rows.clear();
  i_of.resize(j.size());
  for (uint32_t i : candidates)
    if (start[i + 1] > start[i]) {
      rows.push_back(i);
      std::fill(i_of.begin() + start[i], i_of.begin() + start[i + 1], i);
    }

  x_ref.assign(xs, xs + n);
  y_ref.assign(ys, ys + n);
  built_region = region;
  ++builds;
}

void NeighborList::build_transpose() {
  const size_t n = start.empty() ? 0 : start.size() - 1;
  in_start.assign(n + 1, 0);
  for (uint32_t jj : j) ++in_start[jj + 1];
  for (size_t g = 0; g < n; ++g) in_start[g + 1] += in_start[g];
  in_k.resize(j.size());
  std::vector<uint32_t> fill(in_start.begin(), in_start.end() - (n > 0 ? 1 : 0));
  for (size_t k = 0; k < j.size(); ++k) in_k[fill[j[k]]++] = static_cast<uint32_t>(k);
  transpose_build_ = builds;
}

std::vector<NeighborList::SavedPair> NeighborList::touching_pairs() const {
  std::vector<SavedPair> out;
  if (start.size() >= 2) {
    for (size_t i = 0; i + 1 < start.size(); ++i)
      for (uint32_t k = start[i]; k < start[i + 1]; ++k)
        if (hist.touching[k]) out.push_back({static_cast<uint32_t>(i), j[k], hist[k]});
  }
  for (const auto& [k, h] : aside_)
    if (h.touching) out.push_back({static_cast<uint32_t>(k >> 32), static_cast<uint32_t>(k & 0xffffffffu), h});
  std::sort(out.begin(), out.end(), [](const SavedPair& a, const SavedPair& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
  return out;
}

void NeighborList::set_histories(const std::vector<SavedPair>& pairs) {
  start.clear();
  j.clear();
  hist.clear();
  rows.clear();
  i_of.clear();
  in_start.clear();
  in_k.clear();
  aside_.clear();
  for (const auto& p : pairs) aside_[key(p.i, p.j)] = p.h;
}

}  // namespace ss
