// Cundall-Strack (linear spring-dashpot normal force, tangential spring with history capped by
// Coulomb friction). The arithmetic follows LAMMPS gran/hooke/history term by term, so that our
// trajectories can be compared with LAMMPS's to round-off (bench/): the normal force is not
// clamped at zero (a slightly attractive end of contact, as in LAMMPS; the analytic restitution
// formula holds exactly), the tangential displacement is a 2-vector projected onto the current
// tangent line each step, and when sliding it is rescaled so that |F_t| = mu |F_n|.
//
// The dashpots see vr + dv (PairInput): with contact.dashpot_velocity = half_step dv = 0 and the
// arithmetic is LAMMPS's; with `predicted` they see the estimate of v(n+1), while the tangential
// spring still advances with v(n+1/2) (the midpoint rule of its displacement).
//
// Two paths, the same bits: force() for one pair (walls, tools), and force_block() for the pair
// loop (pair_loop.h), which runs the shared arithmetic (core()) over a block of pairs without
// branches, so that the compiler vectorizes it (with AVX2 where the CPU has it, physics/engine/isa.h),
// then the Coulomb cap (cap(), the exact cone test) on the few pairs near or on the cone.
//
// Rolling resistance (contact.rolling_friction = mu_r > 0, an addition to the paper's model, off
// by default): CundallStrackLaw<true>. A rolling spring-dashpot in the manner of LAMMPS's
// granular `rolling sds`, with the tangential spring's k_T and eta_t: the rolling displacement
// s_r advances with v_r = R_r (w_i - w_j), R_r = r_i r_j / (r_i + r_j) (r_i for a plane wall), its
// force F_r = -(k_T s_r + eta_t v_r) is capped at mu_r |F_n| (the spring rescaled onto the cap,
// as the Coulomb one is), and it acts as the torque M_r = R_r F_r on i, -M_r on j: no force, so
// it resists relative rotation (a grain rolling on another) and not a rigid rotation of the
// pair. Its largest torque is mu_r R_r |F_n|: a disk on a plane slope rests while
// tan(slope) < mu_r, one in a seat of grains of its size while tan(slope) < mu_r / 2 (R_r = r / 2).
// CundallStrackLaw<false> (CundallStrack) has none of its arithmetic, nor its history traffic.
#pragma once

#include <cmath>

#include "physics/engine/isa.h"
#include "physics/engine/pair_loop.h"

namespace ss {

// False only when |F_t| = sqrt(fsq) is certainly not above fnmax: fsq <= (1 - 1e-7) fnmax^2 with
// both squares far from underflow and overflow (the margin dwarfs the few ulps of rounding in
// fsq, fnmax^2 and the sqrt). NaN gives true, so it takes the exact path.
inline bool near_cone(double fsq, double fnmax) {
  const double fn2 = fnmax * fnmax;
  return !(fsq <= 0.9999999 * fn2) | (fn2 < 1e-290) | (fsq > 1e290);
}

template <bool Rolling>
struct CundallStrackLaw {
  static constexpr bool kRolling = Rolling;
  ContactParams p;
  double kn, kt, mu;
  double mur = 0.0;  // rolling friction mu_r (Rolling only)

  void begin(const PairInput& in, PairHistory& h) const {
    h.sx = h.sy = h.sr = 0.0;
    h.eta_n = normal_damping(p, in.meff);
    h.eta_t = p.tangential_damping_ratio * h.eta_n;
    h.touching = 1;
  }
  void end(PairHistory& h) const { h = PairHistory{}; }

  // Everything up to the Coulomb test, for one pair (inlined in both paths).
  struct Core {
    double r, rinv, ccel, vtr1, vtr2, vdt1, vdt2, sx, sy, fs1, fs2, fsq, fnmax;
  };
  // Pred: the dashpots add dv (dvx, dvy, dwi, dwj) to the velocities; !Pred: dv is not read.
  template <bool Update, bool Pred>
  static inline Core core(double dx, double dy, double rsq, double radi, double radj, double vrx, double vry,
                          double wi, double wj, double dvx, double dvy, double dwi, double dwj, double sx,
                          double sy, double eta_n, double eta_t, double kn, double kt, double mu, double dt) {
    Core c;
    c.r = std::sqrt(rsq);
    c.rinv = 1.0 / c.r;
    const double rsqinv = 1.0 / rsq;
    // normal relative velocity (vnnr = vr . del)
    const double vnnr = vrx * dx + vry * dy;
    const double vn1 = dx * vnnr * rsqinv, vn2 = dy * vnnr * rsqinv;
    const double vt1 = vrx - vn1, vt2 = vry - vn2;
    const double wr3 = (radi * wi + radj * wj) * c.rinv;
    // normal force: spring on the overlap + dashpot
    double vnnr_d = vnnr;
    if constexpr (Pred) vnnr_d += dvx * dx + dvy * dy;
    const double damp = eta_n * vnnr_d * rsqinv;
    c.ccel = kn * (radi + radj - c.r) * c.rinv - damp;
    // relative tangential velocity at the contact (the spring's), and the dashpot's
    c.vtr1 = vt1 + dy * wr3;
    c.vtr2 = vt2 - dx * wr3;
    c.vdt1 = c.vtr1;
    c.vdt2 = c.vtr2;
    if constexpr (Pred) {
      const double dn = (dvx * dx + dvy * dy) * rsqinv;
      const double dwr3 = (radi * dwi + radj * dwj) * c.rinv;
      c.vdt1 += dvx - dx * dn + dy * dwr3;
      c.vdt2 += dvy - dy * dn - dx * dwr3;
    }
    // tangential spring: accumulate, then keep it in the tangent line. At dt = 0 (the set-up
    // force evaluation) the history is left as it is, as LAMMPS does (shearupdate = 0).
    if (Update) {
      sx += c.vtr1 * dt;
      sy += c.vtr2 * dt;
    }
    const double rsht = (sx * dx + sy * dy) * rsqinv;
    if (Update) {
      sx -= rsht * dx;
      sy -= rsht * dy;
    }
    c.sx = sx;
    c.sy = sy;
    c.fs1 = -(kt * sx + eta_t * c.vdt1);
    c.fs2 = -(kt * sy + eta_t * c.vdt2);
    c.fsq = c.fs1 * c.fs1 + c.fs2 * c.fs2;
    c.fnmax = mu * std::fabs(c.ccel * c.r);
    return c;
  }

  template <bool Update, bool Pred>
  Core core_of(const PairInput& in, const PairHistory& h, double dt) const {
    return core<Update, Pred>(in.dx, in.dy, in.rsq, in.radi, in.radj, in.vrx, in.vry, in.wi, in.wj, in.dvx, in.dvy,
                              in.dwi, in.dwj, h.sx, h.sy, h.eta_n, h.eta_t, kn, kt, mu, dt);
  }

  // LAMMPS's Coulomb cap, on core()'s values: when |F_t| > fnmax the spring (sx, sy) is
  // rescaled so that the force sits on the cone. LAMMPS's test is sqrt(fs1^2 + fs2^2) > fnmax;
  // the sqrt is taken only for pairs near the cone. shrmag2: |s|^2 after the increment, before
  // the projection (LAMMPS's shrmag, only compared with zero; sqrt(a) == 0 exactly when a == 0).
  // Shared by force() and force_block(), so that both give the same bits.
  static inline void cap(double fsq, double fnmax, double shrmag2, double kt, double eta_t, double vdt1,
                         double vdt2, double& sx, double& sy, double& fs1, double& fs2) {
    if (!(near_cone(fsq, fnmax) && std::sqrt(fsq) > fnmax)) return;
    const double fs = std::sqrt(fsq);
    if (shrmag2 != 0.0 && kt > 0.0) {
      const double ratio = fnmax / fs;
      sx = ratio * (sx + eta_t * vdt1 / kt) - eta_t * vdt1 / kt;
      sy = ratio * (sy + eta_t * vdt2 / kt) - eta_t * vdt2 / kt;
      fs1 *= ratio;
      fs2 *= ratio;
    } else if (kt == 0.0 && fs > 0.0) {
      // no spring at all: a pure dashpot capped by friction
      const double ratio = fnmax / fs;
      fs1 *= ratio;
      fs2 *= ratio;
    } else {
      // no stretch yet: no tangential force, as LAMMPS gran/hooke/history
      fs1 = fs2 = 0.0;
    }
  }

  // The rolling spring-dashpot of one pair (see the top of this file), shared by force() and
  // force_lanes() so that both give the same bits. fn_abs = |F_n|; dwi, dwj as in PairInput
  // (read only when Pred). Writes the new spring and the torque on i, and returns whether the
  // spring sits on its cap. With Spring = false (the vectorized lanes) a capped spring is left
  // uncapped, and frc, vrd are handed out: force_block() then moves the few capped springs with
  // on_cap(), because GCC keeps a loop scalar when that arithmetic has to go under a condition.
  template <bool Update, bool Pred, bool Spring = true>
  [[gnu::always_inline]] static inline bool rolling(double radi, double radj, double wi, double wj, double dwi,
                                                    double dwj, double sr, double eta_t, double kt, double mur,
                                                    double fn_abs, double dt, double& sr_out, double& roll,
                                                    double* frc_out = nullptr, double* vrd_out = nullptr) {
    // Branch-free for the vectorizer, which measurably gave up on each of: a division under a
    // condition (`radj > 0 ? radi radj / (radi + radj) : radi`), std::fmin (a libm call), a
    // select on `capped` for the force, and forms of R_r that round as r_i r_j / (r_i + r_j).
    // With the first, a run with rolling resistance took 1.8x the time of one without; now 1.2x.
    // R_r = r_i r_j / (r_i + r_j), or r_i at a wall (r_j = 0, q = 0).
    const double q = radj / (radi + radj), wall = radj > 0.0 ? 0.0 : 1.0;
    const double rr = radi * (q + wall);
    const double vr = rr * (wi - wj);
    double vrd = vr;
    if constexpr (Pred) vrd += rr * (dwi - dwj);
    double s = sr;
    if constexpr (Update) s += vr * dt;
    const double fr = -(kt * s + eta_t * vrd);
    const double frmax = mur * fn_abs;
    const bool capped = std::fabs(fr) > frmax;
    // the capped force: fr clamped to [-frmax, frmax] (max then min: maxpd, minpd)
    const double lo = fr < -frmax ? -frmax : fr;
    const double frc = lo > frmax ? frmax : lo;
    roll = rr * frc;
    const bool moved = capped & (kt > 0.0);
    if constexpr (Spring) {
      sr_out = moved ? on_cap(frc, eta_t, vrd, kt) : s;
    } else {
      sr_out = s;
      *frc_out = frc;
      *vrd_out = vrd;
    }
    return moved;
  }
  // on the cap the spring moves to where it gives the capped force (as the Coulomb one does)
  static inline double on_cap(double frc, double eta_t, double vrd, double kt) { return -(frc + eta_t * vrd) / kt; }
  // rolling() of one pair, its history's spring updated (as core_of() is to core())
  template <bool Update, bool Pred>
  double rolling_of(const PairInput& in, PairHistory& h, double fn_abs, double dt) const {
    double roll;
    rolling<Update, Pred>(in.radi, in.radj, in.wi, in.wj, in.dwi, in.dwj, h.sr, h.eta_t, kt, mur, fn_abs, dt, h.sr,
                          roll);
    return roll;
  }

  PairForce force(const PairInput& in, PairHistory& h, double dt) const {
    const bool update = dt != 0.0;
    const bool pred = in.dvx != 0.0 || in.dvy != 0.0 || in.dwi != 0.0 || in.dwj != 0.0;
    const Core c = update ? (pred ? core_of<true, true>(in, h, dt) : core_of<true, false>(in, h, dt))
                          : (pred ? core_of<false, true>(in, h, dt) : core_of<false, false>(in, h, dt));
    const double shx = update ? h.sx + c.vtr1 * dt : h.sx, shy = update ? h.sy + c.vtr2 * dt : h.sy;
    h.sx = c.sx;
    h.sy = c.sy;
    double fs1 = c.fs1, fs2 = c.fs2;
    cap(c.fsq, c.fnmax, shx * shx + shy * shy, kt, h.eta_t, c.vdt1, c.vdt2, h.sx, h.sy, fs1, fs2);
    PairForce f;
    f.fx = in.dx * c.ccel + fs1;
    f.fy = in.dy * c.ccel + fs2;
    f.tor = c.rinv * (in.dx * fs2 - in.dy * fs1);
    f.fn = c.ccel * c.r;
    f.ft = (-in.dy * fs1 + in.dx * fs2) * c.rinv;
    f.overlap = in.radi + in.radj - c.r;
    if constexpr (Rolling) {
      const double fn_abs = std::fabs(f.fn);
      f.roll = update ? (pred ? rolling_of<true, true>(in, h, fn_abs, dt) : rolling_of<true, false>(in, h, fn_abs, dt))
                      : (pred ? rolling_of<false, true>(in, h, fn_abs, dt) : rolling_of<false, false>(in, h, fn_abs, dt));
    }
    return f;
  }

  // The contact time t_c of the linear spring-dashpot (collision_time()), which sets dt.
  double contact_time(double meff, double, double) const { return collision_time(p, meff); }

  // The energy terms of one touching pair (the energy account, physics/analysis/energy.h), read
  // only: its springs' energy 1/2 k_N overlap^2 + 1/2 k_T (|s|^2 + s_r^2), and the power of its
  // dissipative forces, eta_n v_n^2 - F_t . v_t (- M_r (w_i - w_j) with rolling resistance).
  PairEnergy energy(const PairInput& in, const PairHistory& h) const {
    PairEnergy t;
    const double dx = in.dx, dy = in.dy, radi = in.radi, radj = in.radj, vrx = in.vrx, vry = in.vry;
    const double wi = in.wi, wj = in.wj;
    const double rsq = in.rsq;
    const double r = std::sqrt(rsq);
    const double overlap = radi + radj - r;
    t.elastic_t = 0.5 * kt * (h.sx * h.sx + h.sy * h.sy + h.sr * h.sr);
    t.elastic = 0.5 * kn * overlap * overlap + t.elastic_t;
    const double rinv = 1.0 / r, rsqinv = 1.0 / rsq;
    const double vnnr = vrx * dx + vry * dy;
    const double vt1 = vrx - dx * vnnr * rsqinv, vt2 = vry - dy * vnnr * rsqinv;
    const double wr3 = (radi * wi + radj * wj) * rinv;
    const double vtr1 = vt1 + dy * wr3, vtr2 = vt2 - dx * wr3;
    // normal dashpot: force -eta_n v_n along del, power eta_n v_n^2
    t.power = h.eta_n * vnnr * vnnr * rsqinv;
    // tangential force (spring + dashpot, on the Coulomb cone if beyond it) against the slip. Its
    // power is the tangential dissipation plus the rate of change of the spring's energy; the
    // account subtracts the latter from states (a contact on the cone is not told apart from a
    // sticking one reliably from the state alone: its stored spring sits on the cone).
    const double ccel = kn * overlap * rinv - h.eta_n * vnnr * rsqinv;
    const double fnmax = mu * std::fabs(ccel * r);
    double fs1 = -(kt * h.sx + h.eta_t * vtr1), fs2 = -(kt * h.sy + h.eta_t * vtr2);
    const double fs = std::sqrt(fs1 * fs1 + fs2 * fs2);
    if (fs > fnmax) {
      const double ratio = fs > 0 ? fnmax / fs : 0.0;
      fs1 *= ratio;
      fs2 *= ratio;
    }
    t.power -= fs1 * vtr1 + fs2 * vtr2;
    if (mur > 0.0) {
      // rolling resistance: the law's own torque M on i (-M on j) with its spring left as it is
      // (dt = 0), power M (w_i - w_j)
      double sr = h.sr, roll = 0.0;
      rolling<false, false>(radi, radj, wi, wj, 0.0, 0.0, h.sr, h.eta_t, kt, mur, std::fabs(ccel * r), 0.0, sr,
                            roll);
      t.power -= roll * (wi - wj);
    }
    return t;
  }

  // What force_lanes() keeps of core() in the block's scratch for the lanes near the cone, so
  // that their cap needs no second core().
  enum Kept { kCcel, kRinv, kFs1, kFs2, kFsq, kFnmax, kVdt1, kVdt2, kShrmag2, kFrc, kVrd, kKept };
  static_assert(kKept <= PairBlock::kScratch);

  // The pair loop's pass 2: the shared arithmetic over all lanes (vectorized, branch-free), the
  // force of every lane as if inside the cone; flag = near the cone.
  template <bool Update, bool Pred>
  [[gnu::always_inline]] inline void force_lanes(PairBlock& b, double dt) const {
    const int n = b.n;
    const double kn_ = kn, kt_ = kt, mu_ = mu;
    for (int l = 0; l < n; ++l) {
      // without Pred the block's dv lanes are not gathered: pass zeros, which core() does not read
      const Core c = core<Update, Pred>(b.dx[l], b.dy[l], b.rsq[l], b.radi[l], b.radj[l], b.vrx[l], b.vry[l], b.wi[l],
                                        b.wj[l], Pred ? b.dvx[l] : 0.0, Pred ? b.dvy[l] : 0.0,
                                        Pred ? b.dwi[l] : 0.0, Pred ? b.dwj[l] : 0.0, b.sx[l], b.sy[l],
                                        b.eta_n[l], b.eta_t[l], kn_, kt_, mu_, dt);
      b.fx[l] = b.dx[l] * c.ccel + c.fs1;
      b.fy[l] = b.dy[l] * c.ccel + c.fs2;
      b.tor[l] = c.rinv * (b.dx[l] * c.fs2 - b.dy[l] * c.fs1);
      b.overlap[l] = b.radi[l] + b.radj[l] - c.r;
      b.sx_out[l] = c.sx;
      b.sy_out[l] = c.sy;
      if constexpr (Rolling)
        b.rflag[l] = rolling<Update, Pred, false>(b.radi[l], b.radj[l], b.wi[l], b.wj[l], Pred ? b.dwi[l] : 0.0,
                                                  Pred ? b.dwj[l] : 0.0, b.sr[l], b.eta_t[l], kt_, mur,
                                                  std::fabs(c.ccel * c.r), dt, b.sr_out[l], b.roll[l],
                                                  &b.scratch[kFrc][l], &b.scratch[kVrd][l])
                         ? 1.0
                         : 0.0;
      b.flag[l] = near_cone(c.fsq, c.fnmax) ? 1.0 : 0.0;
      const double shx = Update ? b.sx[l] + c.vtr1 * dt : b.sx[l], shy = Update ? b.sy[l] + c.vtr2 * dt : b.sy[l];
      b.scratch[kCcel][l] = c.ccel;
      b.scratch[kRinv][l] = c.rinv;
      b.scratch[kFs1][l] = c.fs1;
      b.scratch[kFs2][l] = c.fs2;
      b.scratch[kFsq][l] = c.fsq;
      b.scratch[kFnmax][l] = c.fnmax;
      b.scratch[kVdt1][l] = c.vdt1;
      b.scratch[kVdt2][l] = c.vdt2;
      b.scratch[kShrmag2][l] = shx * shx + shy * shy;
    }
  }
  // One copy of pass 2's lanes per instruction set (physics/engine/isa.h), the same bits.
  template <bool Update, bool Pred>
  void force_lanes_baseline(PairBlock& b, double dt) const {
    force_lanes<Update, Pred>(b, dt);
  }
  template <bool Update, bool Pred>
  SS_TARGET_AVX2 void force_lanes_avx2(PairBlock& b, double dt) const {
    force_lanes<Update, Pred>(b, dt);
  }
  template <bool Update, bool Pred>
  void force_lanes_isa(PairBlock& b, double dt) const {
    if (use_avx2()) force_lanes_avx2<Update, Pred>(b, dt);
    else force_lanes_baseline<Update, Pred>(b, dt);
  }

  // The lanes whose flag is set, into `out` (listed without branches, so that the scan does
  // not mispredict); returns how many.
  static inline int flagged(const double* flag, int n, int* out) {
    int m = 0;
    for (int l = 0; l < n; ++l) {
      out[m] = l;
      m += flag[l] != 0.0;
    }
    return m;
  }

  // Rolling laws: the springs of the lanes on their cap moved as force() moves them, from the
  // kept frc and vrd.
  void rolling_caps(PairBlock& b) const {
    int on[PairBlock::kSize];
    const int m = flagged(b.rflag, b.n, on);
    for (int q = 0; q < m; ++q) {
      const int l = on[q];
      b.sr_out[l] = on_cap(b.scratch[kFrc][l], b.eta_t[l], b.scratch[kVrd][l], kt);
    }
  }
  template <bool Update, bool Pred>
  void lanes_and_rolling_caps(PairBlock& b, double dt) const {
    force_lanes_isa<Update, Pred>(b, dt);
    if constexpr (Rolling) rolling_caps(b);
  }

  // Pass 2: the lanes, then the cap of force() on the few near the cone, from the values the
  // lanes kept.
  void force_block(PairBlock& b, double dt) const {
    if (dt != 0.0) {
      if (b.pred) lanes_and_rolling_caps<true, true>(b, dt);
      else lanes_and_rolling_caps<true, false>(b, dt);
    } else {
      if (b.pred) lanes_and_rolling_caps<false, true>(b, dt);
      else lanes_and_rolling_caps<false, false>(b, dt);
    }
    int near[PairBlock::kSize];
    const int m = flagged(b.flag, b.n, near);
    for (int q = 0; q < m; ++q) {
      const int l = near[q];
      const auto& k = b.scratch;
      double fs1 = k[kFs1][l], fs2 = k[kFs2][l];
      cap(k[kFsq][l], k[kFnmax][l], k[kShrmag2][l], kt, b.eta_t[l], k[kVdt1][l], k[kVdt2][l], b.sx_out[l],
          b.sy_out[l], fs1, fs2);
      b.fx[l] = b.dx[l] * k[kCcel][l] + fs1;
      b.fy[l] = b.dy[l] * k[kCcel][l] + fs2;
      b.tor[l] = k[kRinv][l] * (b.dx[l] * fs2 - b.dy[l] * fs1);
    }
  }
};

using CundallStrack = CundallStrackLaw<false>;
using CundallStrackRolling = CundallStrackLaw<true>;

// The law's declaration (its keys, its factory, its part of the bed hash): cundall_strack.cpp.
const LawSpec& cundall_strack_law();

}  // namespace ss
