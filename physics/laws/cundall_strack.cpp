// Cundall-Strack: the law is in cundall_strack.h; here it is registered (and its pair loops
// instantiated) under the name "cundall_strack": without rolling resistance unless the scene
// asks for it (contact.rolling_friction > 0), so that the default pays nothing for it.
#include "physics/laws/cundall_strack.h"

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
}  // namespace

SANDSLIDER_REGISTER_LAW("cundall_strack", make_cundall_strack);

}  // namespace ss
