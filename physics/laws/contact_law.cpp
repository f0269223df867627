#include "physics/laws/contact_law.h"

#include <cmath>
#include <map>
#include <stdexcept>

namespace ss {

namespace {
std::map<std::string, LawFactory>& registry() {
  static std::map<std::string, LawFactory> r;
  return r;
}
}  // namespace

bool register_contact_law(const std::string& name, LawFactory f) {
  registry()[name] = std::move(f);
  return true;
}

std::unique_ptr<ContactLaw> make_contact_law(const ContactParams& p, double friction) {
  auto it = registry().find(p.law);
  if (it == registry().end()) {
    std::string known;
    for (const auto& [k, v] : registry()) known += (known.empty() ? "" : ", ") + k;
    throw std::runtime_error("unknown contact law \"" + p.law + "\" (known: " + known + ")");
  }
  return it->second(p, friction);
}

std::vector<std::string> contact_law_names() {
  std::vector<std::string> out;
  for (const auto& [k, v] : registry()) out.push_back(k);
  return out;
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
