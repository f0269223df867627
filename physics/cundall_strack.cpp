// Cundall-Strack (linear spring-dashpot normal force, tangential spring with history capped by
// Coulomb friction). The arithmetic follows LAMMPS gran/hooke/history term by term, so that our
// trajectories can be compared with LAMMPS's to round-off (bench/): the normal force is not
// clamped at zero (a slightly attractive end of contact, as in LAMMPS; the analytic restitution
// formula holds exactly), the tangential displacement is a 2-vector projected onto the current
// tangent line each step, and when sliding it is rescaled so that |F_t| = mu |F_n|.
#include <cmath>

#include "physics/pair_loop.h"

namespace ss {

struct CundallStrack {
  ContactParams p;
  double kn, kt, mu;

  void begin(const PairInput& in, PairHistory& h) const {
    h.sx = h.sy = 0.0;
    h.eta_n = normal_damping(p, in.meff);
    h.eta_t = p.tangential_damping_ratio * h.eta_n;
    h.touching = 1;
  }
  void end(PairHistory& h) const { h = PairHistory{}; }

  PairForce force(const PairInput& in, PairHistory& h, double dt) const {
    const double r = std::sqrt(in.rsq);
    const double rinv = 1.0 / r;
    const double rsqinv = 1.0 / in.rsq;
    // normal relative velocity (vnnr = vr . del)
    const double vnnr = in.vrx * in.dx + in.vry * in.dy;
    const double vn1 = in.dx * vnnr * rsqinv, vn2 = in.dy * vnnr * rsqinv;
    const double vt1 = in.vrx - vn1, vt2 = in.vry - vn2;
    const double wr3 = (in.radi * in.wi + in.radj * in.wj) * rinv;
    // normal force: spring on the overlap + dashpot
    const double damp = h.eta_n * vnnr * rsqinv;
    const double ccel = kn * (in.radi + in.radj - r) * rinv - damp;
    // relative tangential velocity at the contact
    const double vtr1 = vt1 + in.dy * wr3;
    const double vtr2 = vt2 - in.dx * wr3;
    // tangential spring: accumulate, then keep it in the tangent line. At dt = 0 (the set-up
    // force evaluation) the history is left as it is, as LAMMPS does (shearupdate = 0).
    const bool update = dt != 0.0;
    if (update) {
      h.sx += vtr1 * dt;
      h.sy += vtr2 * dt;
    }
    const double shrmag = std::sqrt(h.sx * h.sx + h.sy * h.sy);
    const double rsht = (h.sx * in.dx + h.sy * in.dy) * rsqinv;
    if (update) {
      h.sx -= rsht * in.dx;
      h.sy -= rsht * in.dy;
    }
    double fs1 = -(kt * h.sx + h.eta_t * vtr1);
    double fs2 = -(kt * h.sy + h.eta_t * vtr2);
    // Coulomb cap: rescale the spring so that the force sits on the cone
    const double fs = std::sqrt(fs1 * fs1 + fs2 * fs2);
    const double fnmax = mu * std::fabs(ccel * r);
    if (fs > fnmax) {
      if (shrmag != 0.0 && kt > 0.0) {
        const double ratio = fnmax / fs;
        h.sx = ratio * (h.sx + h.eta_t * vtr1 / kt) - h.eta_t * vtr1 / kt;
        h.sy = ratio * (h.sy + h.eta_t * vtr2 / kt) - h.eta_t * vtr2 / kt;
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
    PairForce f;
    f.fx = in.dx * ccel + fs1;
    f.fy = in.dy * ccel + fs2;
    f.tor = rinv * (in.dx * fs2 - in.dy * fs1);
    f.fn = ccel * r;
    f.ft = (-in.dy * fs1 + in.dx * fs2) * rinv;
    f.overlap = in.radi + in.radj - r;
    return f;
  }
};

namespace {
std::unique_ptr<ContactLaw> make_cundall_strack(const ContactParams& p, double friction) {
  CundallStrack law{p, p.kn_N_per_m, p.kt_over_kn * p.kn_N_per_m, friction};
  return std::make_unique<LawAdapter<CundallStrack>>(law, "cundall_strack");
}
}  // namespace

SANDSLIDER_REGISTER_LAW("cundall_strack", make_cundall_strack);

}  // namespace ss
