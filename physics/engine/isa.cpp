#include "physics/engine/isa.h"

#include <cstdlib>
#include <stdexcept>

namespace ss {

namespace {
Isa detect() {
#if SS_HAVE_AVX2_COPY
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2")) return Isa::avx2;
#endif
  return Isa::baseline;
}

// The CPU's best, unless SANDSLIDER_ISA asks for less. A value we do not know is ignored here
// (this runs before main(), where an error could not be reported properly); main() refuses it
// with isa_environment_error().
bool initial_choice() {
  const char* e = std::getenv("SANDSLIDER_ISA");
  return best_isa() == Isa::avx2 && !(e && std::string(e) == "baseline");
}
}  // namespace

Isa best_isa() {
  static const Isa best = detect();
  return best;
}

namespace detail {
bool g_use_avx2 = initial_choice();
}

Isa isa_in_use() { return detail::g_use_avx2 ? Isa::avx2 : Isa::baseline; }

Isa set_isa(Isa want) {
  detail::g_use_avx2 = want == Isa::avx2 && best_isa() == Isa::avx2;
  return isa_in_use();
}

const char* isa_name(Isa isa) { return isa == Isa::avx2 ? "avx2" : "baseline"; }

Isa parse_isa(const std::string& s) {
  if (s == "baseline") return Isa::baseline;
  if (s == "avx2") return Isa::avx2;
  throw std::invalid_argument("SANDSLIDER_ISA = \"" + s + "\": unknown (baseline or avx2)");
}

std::string isa_environment_error() {
  const char* e = std::getenv("SANDSLIDER_ISA");
  if (!e || !*e) return {};
  try {
    parse_isa(e);
  } catch (const std::invalid_argument& err) {
    return err.what();
  }
  return {};
}

}  // namespace ss
