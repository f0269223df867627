// The instruction set of the engine's hot loops, chosen once at run time: the build stays
// baseline x86-64 (SSE2), so the binary runs on any x86-64, and the few loops that gain from
// wider lanes (the contact law's block arithmetic, the kick and drift) have a second copy
// compiled for AVX2, taken when the CPU has it.
//
// Both copies compute the very same bits: the physics library is built with -ffp-contract=off
// (no fused multiply-add in one copy and not in the other), IEEE sqrt and division are exact in
// any lane width, and no loop reorders a sum. tests/physics/test_pair_loop.cpp checks it (blocks
// and whole runs in both copies).
//
// SANDSLIDER_ISA=baseline (or avx2) in the environment overrides the choice (docs/performance.md).
#pragma once

#include <string>

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#define SS_HAVE_AVX2_COPY 1
// Compiles one function for AVX2 (the functions it inlines come along).
#define SS_TARGET_AVX2 __attribute__((target("avx2")))
#else
#define SS_HAVE_AVX2_COPY 0
#define SS_TARGET_AVX2
#endif

namespace ss {

enum class Isa { baseline, avx2 };

namespace detail {
extern bool g_use_avx2;
}

// The hot-loop test: one load of a flag set before any run.
inline bool use_avx2() { return detail::g_use_avx2; }

Isa isa_in_use();
// What the CPU can run (and this build has a copy for).
Isa best_isa();
// For tests and benches: asks for `want`, gets at most best_isa(); returns what is in use.
// Not to be called while a step runs on another thread.
Isa set_isa(Isa want);
const char* isa_name(Isa isa);
// "baseline" or "avx2" (as SANDSLIDER_ISA); throws std::invalid_argument naming the value otherwise.
Isa parse_isa(const std::string& s);
// The message for a SANDSLIDER_ISA the engine does not know (it then uses the CPU's best), or "".
// The command line refuses such a value with it.
std::string isa_environment_error();

}  // namespace ss
