// Cundall-Strack: the law is in cundall_strack.h; here it is registered (and its pair loop
// instantiated) under the name "cundall_strack".
#include "physics/cundall_strack.h"

namespace ss {

namespace {
std::unique_ptr<ContactLaw> make_cundall_strack(const ContactParams& p, double friction) {
  CundallStrack law{p, p.kn_N_per_m, p.kt_over_kn * p.kn_N_per_m, friction};
  return std::make_unique<LawAdapter<CundallStrack>>(law, "cundall_strack");
}
}  // namespace

SANDSLIDER_REGISTER_LAW("cundall_strack", make_cundall_strack);

}  // namespace ss
