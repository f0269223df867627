// Cundall-Strack: the law is in cundall_strack.h; here it is declared (its keys, its factory, its
// part of the bed hash) under the name "cundall_strack", and its pair loops are instantiated:
// without rolling resistance unless the scene asks for it (contact.rolling_friction > 0), so
// that the default pays nothing for it.
#include "physics/laws/cundall_strack.h"

#include <cmath>
#include <cstdio>

namespace ss {

namespace {

std::unique_ptr<ContactLaw> make_cundall_strack(const ContactParams& p, double friction) {
  if (p.rolling_friction > 0.0) {
    CundallStrackRolling law{p, p.kn_N_per_m, p.kt_over_kn * p.kn_N_per_m, friction, p.rolling_friction};
    return std::make_unique<LawAdapter<CundallStrackRolling>>(law, "cundall_strack");
  }
  CundallStrack law{p, p.kn_N_per_m, p.kt_over_kn * p.kn_N_per_m, friction};
  return std::make_unique<LawAdapter<CundallStrack>>(law, "cundall_strack");
}

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);  // as an ostream with precision 17
  return buf;
}

// The text beds have been cached under since before laws declared it: short tags, and the
// rolling friction (added later) only when on, after the engine's entries.
void bed_hash(const ContactParams& p, std::string& text, std::string& added) {
  auto put = [](std::string& to, const char* tag, double v) {
    to += tag;
    to += num(v);
  };
  put(text, ";kn=", p.kn_N_per_m);
  put(text, ";kt=", p.kt_over_kn);
  put(text, ";e=", p.restitution);
  put(text, ";gn=", p.gamma_n_per_s);
  put(text, ";gt=", p.tangential_damping_ratio);
  put(text, ";mu=", p.friction);
  if (p.rolling_friction > 0.0) put(added, ";mur=", p.rolling_friction);
}

LawSpec spec() {
  LawSpec s;
  s.name = "cundall_strack";
  s.make = make_cundall_strack;
  s.bed_hash = bed_hash;
  // name, unit, doc, lo, hi, lo_open, hi_open, sanity_hi, default (the field's), field
  s.keys = {
      {"kn_N_per_m", "N/m", "normal spring stiffness k_N", 0, 1e12, true, false, true, 0,
       [](ContactParams& c) -> double& { return c.kn_N_per_m; }},
      {"kt_over_kn", "", "tangential stiffness ratio k_T / k_N", 0, 10, false, false, true, 0,
       [](ContactParams& c) -> double& { return c.kt_over_kn; }},
      {"restitution", "", "normal restitution e_n of a pair (sets the normal dashpot)", 0, 1, true, false, false, 0,
       [](ContactParams& c) -> double& { return c.restitution; }},
      {"gamma_n_per_s", "1/s", "if > 0: LAMMPS-style damping eta_n = gamma_n m_eff instead of restitution", 0, 1e12,
       false, false, true, 0, [](ContactParams& c) -> double& { return c.gamma_n_per_s; }},
      {"tangential_damping_ratio", "", "tangential / normal damping eta_t / eta_n (LAMMPS gran/hooke: 0.5)", 0, 10,
       false, false, true, 0, [](ContactParams& c) -> double& { return c.tangential_damping_ratio; }},
      {"friction", "", "Coulomb coefficient mu (grain-grain, grain-floor)", 0, 10, false, false, true, 0,
       [](ContactParams& c) -> double& { return c.friction; }},
      {"rolling_friction", "",
       "rolling resistance mu_r (an addition to the paper's model; 0 = none): a torque up to mu_r R_r |F_n| "
       "against the relative rotation of a pair, R_r = r_i r_j / (r_i + r_j) (r_i at a wall), from a rolling "
       "spring with k_T and eta_t",
       0, 10, false, false, true, 0, [](ContactParams& c) -> double& { return c.rolling_friction; }},
  };
  return s;
}

}  // namespace

const LawSpec& cundall_strack_law() {
  static const LawSpec s = spec();
  return s;
}

double normal_damping(const ContactParams& p, double meff) {
  if (p.gamma_n_per_s > 0.0) return p.gamma_n_per_s * meff;
  const double le = std::log(p.restitution);
  const double zeta = -le / std::sqrt(M_PI * M_PI + le * le);
  return 2.0 * zeta * std::sqrt(meff * p.kn_N_per_m);
}

double collision_time(const ContactParams& p, double meff) {
  const double eta = normal_damping(p, meff);
  const double w2 = p.kn_N_per_m / meff - (eta / (2.0 * meff)) * (eta / (2.0 * meff));
  return M_PI / std::sqrt(w2);
}

}  // namespace ss
