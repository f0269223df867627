// The project's one hash: FNV-1a, 64 bits, of a byte string, optionally continuing from an earlier
// value (so that several strings hash as one). State-file section checksums, bed hashes (the
// cache's names), sweep run ids and scene digests all use it.
#pragma once

#include <cstdint>
#include <string_view>

namespace ss {

constexpr uint64_t kFnv1aBasis = 1469598103934665603ull;

inline uint64_t fnv1a(std::string_view bytes, uint64_t h = kFnv1aBasis) {
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace ss
