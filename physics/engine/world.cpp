#include "physics/engine/world.h"

#include "physics/engine/isa.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <iostream>
#include <sstream>
#include <utility>

#ifdef _OPENMP
#include <omp.h>
#endif

// "no dependence between iterations" for GCC's vectorizer; clang (the fuzz build) has no such
// pragma and vectorizes these loops without it.
#if defined(__GNUC__) && !defined(__clang__)
#define SS_IVDEP _Pragma("GCC ivdep")
#else
#define SS_IVDEP
#endif

namespace ss {

namespace {

// Half kick + drift of the active grains, over runs of consecutive indices, with the two checks
// that need the new positions: too_fast = a speed above sqrt(jump2) or NaN (the blow-up guard),
// and if Check, moved = a grain further than sqrt(lim2) from its reference position (the
// neighbour list's skin/2 test).
//
// The checks are integer ORs so that the loop vectorizes: for a square q >= 0 (or NaN) and a
// limit Q > 0, "q > Q or q is NaN" is the top bit of bits(q) | (bits(Q) - bits(q)), since
// non-negative doubles order like their bit patterns and a NaN's pattern is above +inf's (or
// has the top bit set itself).
// Pred (contact.dashpot_velocity = predicted): also keeps each kick, (dt/2) a(n), in pvx, pvy, pw.
template <bool Check, bool Pred>
[[gnu::always_inline]] inline void drift_runs_body(GrainState& g, const std::vector<uint32_t>& runs, double h, double dt, double jump2,
                const double* __restrict xr, const double* __restrict yr, double lim2, int& too_fast_out,
                int& moved_out) {
  double* __restrict x = g.x.data();
  double* __restrict y = g.y.data();
  double* __restrict vx = g.vx.data();
  double* __restrict vy = g.vy.data();
  double* __restrict w = g.w.data();
  const double* __restrict fx = g.fx.data();
  const double* __restrict fy = g.fy.data();
  const double* __restrict tq = g.tq.data();
  const double* __restrict inv_m = g.inv_m.data();
  const double* __restrict inv_I = g.inv_I.data();
  double* __restrict pvx = g.pvx.data();
  double* __restrict pvy = g.pvy.data();
  double* __restrict pw = g.pw.data();
  const uint64_t J = std::bit_cast<uint64_t>(jump2), L = std::bit_cast<uint64_t>(lim2);
  uint64_t fast = 0, moved = 0;
  for (size_t k = 0; k + 1 < runs.size(); k += 2) {
    const uint32_t e = runs[k + 1];
SS_IVDEP
    for (uint32_t i = runs[k]; i < e; ++i) {
      const double kx = h * fx[i] * inv_m[i], ky = h * fy[i] * inv_m[i], kw = h * tq[i] * inv_I[i];
      vx[i] += kx;
      vy[i] += ky;
      w[i] += kw;
      if constexpr (Pred) {
        pvx[i] = kx;
        pvy[i] = ky;
        pw[i] = kw;
      }
      x[i] += dt * vx[i];
      y[i] += dt * vy[i];
      const uint64_t v2 = std::bit_cast<uint64_t>(vx[i] * vx[i] + vy[i] * vy[i]);
      fast |= v2 | (J - v2);
      if constexpr (Check) {
        const double ddx = x[i] - xr[i], ddy = y[i] - yr[i];
        const uint64_t d2 = std::bit_cast<uint64_t>(ddx * ddx + ddy * ddy);
        moved |= d2 | (L - d2);
      }
    }
  }
  too_fast_out = static_cast<int>(fast >> 63);
  moved_out = static_cast<int>(moved >> 63);
}

// Second half kick.
[[gnu::always_inline]] inline void kick_runs_body(GrainState& g, const std::vector<uint32_t>& runs, double h) {
  double* __restrict vx = g.vx.data();
  double* __restrict vy = g.vy.data();
  double* __restrict w = g.w.data();
  const double* __restrict fx = g.fx.data();
  const double* __restrict fy = g.fy.data();
  const double* __restrict tq = g.tq.data();
  const double* __restrict inv_m = g.inv_m.data();
  const double* __restrict inv_I = g.inv_I.data();
  for (size_t k = 0; k + 1 < runs.size(); k += 2) {
    const uint32_t e = runs[k + 1];
SS_IVDEP
    for (uint32_t i = runs[k]; i < e; ++i) {
      vx[i] += h * fx[i] * inv_m[i];
      vy[i] += h * fy[i] * inv_m[i];
      w[i] += h * tq[i] * inv_I[i];
    }
  }
}

// One copy of the kick and drift per instruction set (physics/engine/isa.h), the same bits.
template <bool Check, bool Pred, class... A>
void drift_runs_baseline(A&&... a) {
  drift_runs_body<Check, Pred>(std::forward<A>(a)...);
}
template <bool Check, bool Pred, class... A>
SS_TARGET_AVX2 void drift_runs_avx2(A&&... a) {
  drift_runs_body<Check, Pred>(std::forward<A>(a)...);
}
template <bool Check, bool Pred, class... A>
void drift_runs(A&&... a) {
  if (use_avx2()) drift_runs_avx2<Check, Pred>(std::forward<A>(a)...);
  else drift_runs_baseline<Check, Pred>(std::forward<A>(a)...);
}
void kick_runs_baseline(GrainState& g, const std::vector<uint32_t>& runs, double h) { kick_runs_body(g, runs, h); }
SS_TARGET_AVX2 void kick_runs_avx2(GrainState& g, const std::vector<uint32_t>& runs, double h) {
  kick_runs_body(g, runs, h);
}
void kick_runs(GrainState& g, const std::vector<uint32_t>& runs, double h) {
  if (use_avx2()) kick_runs_avx2(g, runs, h);
  else kick_runs_baseline(g, runs, h);
}

// runs (pairs [begin, end) of grain indices) cut into `parts` slices of nearly equal counts.
void slice_runs(const std::vector<uint32_t>& runs, int parts, std::vector<std::vector<uint32_t>>& out) {
  out.resize(static_cast<size_t>(parts));
  uint64_t total = 0;
  for (size_t k = 0; k + 1 < runs.size(); k += 2) total += runs[k + 1] - runs[k];
  size_t k = 0;
  uint32_t pos = runs.empty() ? 0 : runs[0];
  for (int t = 0; t < parts; ++t) {
    auto& o = out[static_cast<size_t>(t)];
    o.clear();
    uint64_t want = total * static_cast<uint64_t>(t + 1) / static_cast<uint64_t>(parts) -
                    total * static_cast<uint64_t>(t) / static_cast<uint64_t>(parts);
    while (want > 0 && k + 1 < runs.size()) {
      const uint32_t take = static_cast<uint32_t>(std::min<uint64_t>(want, runs[k + 1] - pos));
      o.push_back(pos);
      o.push_back(pos + take);
      pos += take;
      want -= take;
      if (pos == runs[k + 1]) {
        k += 2;
        if (k < runs.size()) pos = runs[k];
      }
    }
  }
}

// f(t) for t = 0 .. threads-1, each on its own thread (OpenMP), or one after the other when the
// build has no OpenMP (the results are the same either way).
std::atomic<bool> g_team_warned{false};  // the warning below: once per process

// OpenMP may grant a smaller team than asked (OMP_THREAD_LIMIT, OMP_DYNAMIC=true, a nested
// region): each thread of the team then takes every n-th part, so that every part is done
// exactly once and the results are those of `threads` parts, bit for bit; a warning says so once.
template <class F>
void on_threads(int threads, F&& f) {
#ifdef _OPENMP
  int granted = threads;
#pragma omp parallel num_threads(threads)
  {
    const int n = omp_get_num_threads();
#pragma omp master
    granted = n;
    for (int t = omp_get_thread_num(); t < threads; t += n) f(t);
  }
  if (granted < threads) {
    if (!g_team_warned.exchange(true))
      std::cerr << "sandslider: warning: OpenMP grants " << granted << " of the run.threads = " << threads
                << " threads asked (OMP_THREAD_LIMIT or OMP_DYNAMIC?); the " << threads
                << " parts of each loop are shared among them, with the same results" << std::endl;
  }
#else
  for (int t = 0; t < threads; ++t) f(t);
#endif
}

}  // namespace

void World::set_grain_friction(double mu) { grain_law_ = make_contact_law(scene_.contact, mu); }

World::World(const Scene& scene) : scene_(scene) {
  const auto& gp = scene_.grains;
  grain_law_ = make_contact_law(scene_.contact, scene_.contact.friction);
  predict_ = scene_.contact.dashpot_velocity == DashpotVelocity::Predicted;
  const double r_min = 0.5 * (1.0 - gp.polydispersity) * gp.diameter_m;
  r_max_ = std::max(0.5 * (1.0 + gp.polydispersity) * gp.diameter_m,
                    0.5 * scene_.bed.floor_diameter_ratio * gp.diameter_m);
  if (scene_.slider.enabled)
    r_max_ = std::max(r_max_, 0.5 * scene_.slider.disk_diameter_ratio * gp.diameter_m);
  // The stiffest pair is two of the smallest grains (m_eff = m_min / 2).
  const double m_min = areal_density() * M_PI * r_min * r_min;
  tc_min_ = grain_law_->contact_time(0.5 * m_min, r_min, r_min);
  dt_ = scene_.run.dt_over_tc * tc_min_;
  neighbors.configure(0.1 * gp.diameter_m, r_max_);
  set_threads(scene_.run.threads);
  wall_xlo = 0.0;
  wall_xhi = scene_.bed.length_m;
}

void World::init(bool from_reference) {
  if (from_reference)
    neighbors.rebuild_from_reference(grains, region);
  else
    neighbors.update(grains, region, true);
  for (auto& t : tools) t->on_rebuild(*this);
  find_wall_candidates();
  // the set-up evaluation sees full-step velocities: no predictor
  if (predict_) reset_predictor();
  compute_forces(0.0);
}

void World::reset_predictor() {
  for (auto* v : {&grains.pvx, &grains.pvy, &grains.pw}) v->assign(grains.size(), 0.0);
}

void World::find_wall_candidates() {
  // grains move at most skin/2 between list builds, so this holds until the next build
  wall_candidates_.clear();
  const double reach = neighbors.skin();
  for (uint32_t i : grains.active_list)
    if (grains.x[i] - grains.r[i] - reach < wall_xlo || grains.x[i] + grains.r[i] + reach > wall_xhi)
      wall_candidates_.push_back(i);
}

void World::compute_forces(double law_dt) {
  GrainState& g = grains;
  if (threads_ > 1) {
    pair_forces_threaded(law_dt);
    if (walls) wall_forces(law_dt);
    for (auto& t : tools) t->forces(*this, law_dt);
    return;
  }
  double* __restrict fx = g.fx.data();
  double* __restrict fy = g.fy.data();
  double* __restrict tq = g.tq.data();
  const double* __restrict m = g.m.data();
  const double grav = gravity_;
  const auto& runs = g.active_runs;
  for (size_t k = 0; k + 1 < runs.size(); k += 2) {
    const uint32_t e = runs[k + 1];
SS_IVDEP
    for (uint32_t i = runs[k]; i < e; ++i) {
      fx[i] = 0.0;
      fy[i] = -grav * m[i];
      tq[i] = 0.0;
    }
  }
  last_stats = ForceStats{};
  grain_law_->pair_forces(g, neighbors, law_dt, last_stats);
  if (walls) wall_forces(law_dt);
  for (auto& t : tools) t->forces(*this, law_dt);
}

void World::pair_forces_threaded(double law_dt) {
  GrainState& g = grains;
  NeighborList& nl = neighbors;
  const int T = threads_;
  if (!nl.transpose_current()) nl.build_transpose();
  const size_t K = nl.j.size();
  pair_out_.resize(K);
  thread_stats_.assign(static_cast<size_t>(T), ForceStats{});
  slice_runs(g.active_runs, T, run_slices_);
  // 1. the pairs, in T contiguous ranges of list entries: forces stored per entry
  on_threads(T, [&](int t) {
    const size_t k0 = K * static_cast<size_t>(t) / static_cast<size_t>(T);
    const size_t k1 = K * static_cast<size_t>(t + 1) / static_cast<size_t>(T);
    grain_law_->pair_entries(g, nl, law_dt, thread_stats_[static_cast<size_t>(t)], k0, k1, pair_out_);
  });
  // 2. per active grain, gravity then its pairs in list order (the entries where it is j come
  //    first: their rows are above its own), as the one-thread loop adds them
  const double grav = gravity_;
  on_threads(T, [&](int t) {
    const uint8_t* touching = nl.hist.touching.data();
    const uint32_t* start = nl.start.data();
    const uint32_t* in_start = nl.in_start.data();
    const uint32_t* in_k = nl.in_k.data();
    const double* ofx = pair_out_.fx.data();
    const double* ofy = pair_out_.fy.data();
    const double* oti = pair_out_.ti.data();
    const double* otj = pair_out_.tj.data();
    const auto& runs = run_slices_[static_cast<size_t>(t)];
    for (size_t r = 0; r + 1 < runs.size(); r += 2)
      for (uint32_t i = runs[r]; i < runs[r + 1]; ++i) {
        double fx = 0.0, fy = -grav * g.m[i], tq = 0.0;
        for (uint32_t p = in_start[i]; p < in_start[i + 1]; ++p) {
          const uint32_t k = in_k[p];
          if (touching[k]) {
            fx -= ofx[k];
            fy -= ofy[k];
            tq -= otj[k];
          }
        }
        for (uint32_t k = start[i]; k < start[i + 1]; ++k)
          if (touching[k]) {
            fx += ofx[k];
            fy += ofy[k];
            tq -= oti[k];
          }
        g.fx[i] = fx;
        g.fy[i] = fy;
        g.tq[i] = tq;
      }
  });
  // 3. statistics in list order (the first largest overlap wins, as in one thread)
  last_stats = ForceStats{};
  for (const ForceStats& st : thread_stats_) {
    last_stats.contacts += st.contacts;
    if (st.max_overlap_m > last_stats.max_overlap_m) {
      last_stats.max_overlap_m = st.max_overlap_m;
      last_stats.max_i = st.max_i;
      last_stats.max_j = st.max_j;
    }
  }
}

void World::wall_forces(double law_dt) {
  GrainState& g = grains;
  for (int side = 0; side < 2; ++side) {
    const double xw = side == 0 ? wall_xlo : wall_xhi;
    auto& hist = wall_hist[side];
    for (uint32_t i : wall_candidates_) {
      const double dx = g.x[i] - xw;
      if (std::fabs(dx) >= g.r[i]) continue;
      PairHistory& h = hist[i];
      PairInput in{dx, 0.0, dx * dx, g.r[i], 0.0, g.vx[i], g.vy[i], g.w[i], 0.0, g.m[i]};
      if (predict_) {
        in.dvx = g.pvx[i];
        in.dvy = g.pvy[i];
        in.dwi = g.pw[i];
      }
      const PairForce f = grain_law_->pair(in, h, law_dt);
      g.fx[i] += f.fx;
      g.fy[i] += f.fy;
      g.tq[i] -= g.r[i] * f.tor;
      g.tq[i] += f.roll;
    }
    // histories of grains that left the wall were ended by pair(); drop them
    for (auto it = hist.begin(); it != hist.end();) {
      const uint32_t i = it->first;
      if (std::fabs(g.x[i] - xw) >= g.r[i]) it = hist.erase(it);
      else ++it;
    }
  }
}

void World::step() {
  GrainState& g = grains;
  const double h = 0.5 * dt_, dt = dt_;
  const auto& runs = g.active_runs;
  // 1. half kick + drift, over runs of consecutive active grains (vectorizable), with the two
  //    checks that need the new positions: the blow-up guard (a grain that jumps a fraction of a
  //    diameter in one step; also NaN) and the neighbour list's skin/2 displacement test.
  const double jump = 0.25 * scene_.grains.diameter_m / dt_;
  const double jump2 = jump * jump;
  const double lim2 = neighbors.displacement_check_limit2(g);
  int too_fast = 0, moved = 0;
  // a loaded state replaces the grains without init(): its predictor arrays start empty
  if (predict_ && g.pvx.size() != g.size()) reset_predictor();
  auto drift = [&](const std::vector<uint32_t>& part, int& fast, int& far) {
    const double* xr = neighbors.x_ref.data();
    const double* yr = neighbors.y_ref.data();
    if (lim2 >= 0.0) {
      if (predict_) drift_runs<true, true>(g, part, h, dt, jump2, xr, yr, lim2, fast, far);
      else drift_runs<true, false>(g, part, h, dt, jump2, xr, yr, lim2, fast, far);
    } else {  // no usable reference positions: the list is rebuilt anyway
      if (predict_) drift_runs<false, true>(g, part, h, dt, jump2, nullptr, nullptr, lim2, fast, far);
      else drift_runs<false, false>(g, part, h, dt, jump2, nullptr, nullptr, lim2, fast, far);
      far = 1;
    }
  };
  if (threads_ > 1) {
    slice_runs(runs, threads_, run_slices_);
    std::vector<int> flags(2 * static_cast<size_t>(threads_), 0);
    on_threads(threads_, [&](int t) {
      drift(run_slices_[static_cast<size_t>(t)], flags[2 * static_cast<size_t>(t)],
            flags[2 * static_cast<size_t>(t) + 1]);
    });
    for (int t = 0; t < threads_; ++t) {
      too_fast |= flags[2 * static_cast<size_t>(t)];
      moved |= flags[2 * static_cast<size_t>(t) + 1];
    }
  } else {
    drift(runs, too_fast, moved);
  }
  // Stop before the neighbour list is rebuilt around positions that mean nothing (a NaN, or
  // kilometres away): name the first non-finite grain, else the fastest.
  if (too_fast) {
    double v2max = 0.0;
    uint32_t fastest = 0;
    for (uint32_t i : g.active_list) {
      const double v2 = g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i];
      if (std::isnan(v2)) {
        v2max = v2;
        fastest = i;
        break;
      }
      if (v2 > v2max) {
        v2max = v2;
        fastest = i;
      }
    }
    // the positions are already those of this step: count it, so that the state names it
    g.time_s += dt_;
    ++g.step;
    std::ostringstream os;
    os << "blow-up at step " << g.step << " (t = " << g.time_s << " s): grain " << fastest
       << " moves at (" << g.vx[fastest] * 1e3 << ", " << g.vy[fastest] * 1e3 << ") mm/s, "
       << std::sqrt(v2max) * dt_ / scene_.grains.diameter_m
       << " d in one step (limit 0.25 d); dt = " << dt_ << " s = " << dt_ / tc_min_
       << " t_c: reduce run.dt_over_tc or the loads";
    throw SimulationError(os.str());
  }
  for (auto& t : tools) t->first_half(*this, dt_);
  // 2. neighbours
  bool tool_rebuild = false;
  for (auto& t : tools) tool_rebuild = tool_rebuild || t->needs_rebuild(*this);
  if (neighbors.update_after_check(g, region, tool_rebuild, moved)) {
    for (auto& t : tools) t->on_rebuild(*this);
    find_wall_candidates();
  }
  // 3. forces
  compute_forces(dt_);
  // 4. half kick
  if (threads_ > 1) {  // run_slices_: cut from these runs by compute_forces just above
    on_threads(threads_, [&](int t) { kick_runs(g, run_slices_[static_cast<size_t>(t)], h); });
  } else {
    kick_runs(g, runs, h);
  }
  for (auto& t : tools) t->second_half(*this, dt_);
  g.time_s += dt_;
  ++g.step;
  // 5. health
  if ((g.step & 15) == 0 || last_stats.max_overlap_m > scene_.run.max_overlap_fraction * scene_.grains.diameter_m) {
    check_health();
    if (g.step % backup_interval() == 0) keep_last_good();
  }
}

void World::keep_last_good() {
  backup_.grains = grains;
  backup_.neighbors = neighbors;
  backup_.region = region;
  backup_.wall_hist[0] = wall_hist[0];
  backup_.wall_hist[1] = wall_hist[1];
  backup_.valid = true;
}

bool World::restore_last_good() {
  if (!backup_.valid) return false;
  std::swap(grains, backup_.grains);
  std::swap(neighbors, backup_.neighbors);
  std::swap(region, backup_.region);
  std::swap(wall_hist[0], backup_.wall_hist[0]);
  std::swap(wall_hist[1], backup_.wall_hist[1]);
  backup_.valid = false;
  last_stats = ForceStats{};  // the blown-up step's statistics do not describe the restored state
  find_wall_candidates();
  return true;
}

void World::check_health() const {
  const GrainState& g = grains;
  const double d = scene_.grains.diameter_m;
  if (last_stats.max_overlap_m > scene_.run.max_overlap_fraction * d) {
    // name the mobile grain of the pair first (a floor grain never moves)
    const uint32_t a = g.fixed[last_stats.max_i] ? last_stats.max_j : last_stats.max_i;
    const uint32_t b = a == last_stats.max_i ? last_stats.max_j : last_stats.max_i;
    std::ostringstream os;
    os << "blow-up at step " << g.step << " (t = " << g.time_s << " s): grains " << a << " and " << b
       << " overlap by " << last_stats.max_overlap_m / d << " d (limit run.max_overlap_fraction = "
       << scene_.run.max_overlap_fraction << "); grain " << a << " at (" << g.x[a] * 1e3 << ", " << g.y[a] * 1e3
       << ") mm moving at (" << g.vx[a] * 1e3 << ", " << g.vy[a] * 1e3
       << ") mm/s; reduce run.dt_over_tc or the loads";
    throw SimulationError(os.str());
  }
  for (uint32_t i : g.active_list) {
    if (!std::isfinite(g.x[i]) || !std::isfinite(g.y[i]) || !std::isfinite(g.vx[i]) || !std::isfinite(g.vy[i]) ||
        !std::isfinite(g.w[i])) {
      std::ostringstream os;
      os << "blow-up at step " << g.step << " (t = " << g.time_s << " s): grain " << i << " has a non-finite state x = "
         << g.x[i] << " y = " << g.y[i] << " vx = " << g.vx[i] << " vy = " << g.vy[i] << " w = " << g.w[i];
      throw SimulationError(os.str());
    }
  }
}

EnergyBudget World::energy() const {
  const GrainState& g = grains;
  EnergyBudget e;
  for (size_t i = 0; i < g.size(); ++i) {
    if (g.fixed[i]) continue;
    e.kinetic_J += 0.5 * g.m[i] * (g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i]);
    e.rotational_J += g.inv_I[i] > 0 ? 0.5 * g.w[i] * g.w[i] / g.inv_I[i] : 0.0;
    e.gravitational_J += g.m[i] * gravity_ * g.y[i];
  }
  // the springs of the touching grain pairs, as the law counts them (its energy())
  const auto& nl = neighbors;
  for (uint32_t i : nl.rows)
    for (uint32_t k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      const uint32_t j = nl.j[k];
      const double dx = g.x[i] - g.x[j], dy = g.y[i] - g.y[j];
      const double rs = g.r[i] + g.r[j];
      if (!nl.hist[k].touching || dx * dx + dy * dy >= rs * rs) continue;
      const PairInput in{dx, dy, dx * dx + dy * dy, g.r[i], g.r[j], g.vx[i] - g.vx[j], g.vy[i] - g.vy[j],
                         g.w[i], g.w[j], 0.0};
      PairEnergy pe;
      if (grain_law_->pair_energy(in, nl.hist[k], pe)) e.elastic_J += pe.elastic;
    }
  return e;
}

double World::max_speed_m_s() const {
  double v2 = 0.0;
  for (uint32_t i : grains.active_list)
    v2 = std::max(v2, grains.vx[i] * grains.vx[i] + grains.vy[i] * grains.vy[i]);
  return std::sqrt(v2);
}

}  // namespace ss
