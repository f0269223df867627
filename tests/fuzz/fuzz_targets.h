// The bodies of the libFuzzer targets (tests/fuzz/fuzz_*.cpp) for the three readers of user
// files: the scene parser, the state reader (beds, partial beds, checkpoints) and the recording
// reader. The same bodies run in the ordinary test suite over the seed corpora and every saved
// crash (tests/physics/test_fuzz_regressions.cpp), so a crash found once stays fixed.
//
// A body returns normally for any input the reader refuses with its own error type (that is
// the contract: one clear message, never a crash); any other exception escapes and libFuzzer
// reports it, as it reports ASan/UBSan findings.
//
// Checksums: a mutated file almost never passes the section checksums, so the fuzzer would only
// exercise the checksum test. When the first byte of the input is odd, the body first rewrites
// every checksum to match (the byte is dropped), so that the parsers behind the checksums are
// fuzzed too; when even, the bytes are read as they are.
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <zlib.h>

#include "physics/experiment/experiment.h"
#include "physics/io/recording.h"
#include "physics/scene/scene.h"
#include "physics/tools/slider.h"
#include "physics/io/state_io.h"
#include "physics/engine/world.h"

namespace sandslider_fuzz {

// The scene the state seeds were made with (tests/fuzz/make_seeds.sh): a 14 mm bed, a 2 mm slider.
inline const char* kStateScene =
    "[bed]\nlength_mm = 14\nthickness_mm = 1\n[contact]\nkn_N_per_m = 100\n"
    "[slider]\nlength_mm = 2\nmass_g = 0.002\n[run]\ndistance_mm = 1\nrest_time_s = 0.002\n"
    "[window]\nahead_mm = 1.5\nbehind_mm = 1.5\n[output]\nrecording_every_mm = 0.25\n";

inline void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz: contract broken: %s\n", what);
    std::abort();
  }
}

// ---- scene: the TOML text, then (after a NUL byte) --set overrides, one per line
inline int scene(const uint8_t* data, size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  const size_t nul = in.find('\0');
  const std::string text = in.substr(0, nul);
  std::vector<std::string> sets;
  if (nul != std::string::npos) {
    size_t p = nul + 1;
    while (p <= in.size() && sets.size() < 8) {
      size_t e = in.find('\n', p);
      if (e == std::string::npos) e = in.size();
      sets.push_back(in.substr(p, e - p));
      p = e + 1;
    }
  }
  try {
    const ss::Scene s = ss::parse_scene(text, "fuzz.toml", sets);
    // what the loader promises of a scene it accepts
    check(s.grains.diameter_m > 0 && std::isfinite(s.grains.diameter_m), "diameter");
    check(s.run.dt_over_tc > 0 && s.run.dt_over_tc <= 0.2, "dt_over_tc");
    check(s.contact.kn_N_per_m > 0 && std::isfinite(s.contact.kn_N_per_m), "kn");
    check(s.bed.length_m >= 10 * s.grains.diameter_m, "bed length");
    check(!s.slider.enabled || s.slider.mass_kg > 0, "mass");
  } catch (const ss::SceneError& e) {
    const std::string w = e.what();
    check(!w.empty() && w.find('\n') == std::string::npos, "SceneError is one line");
  }
  return 0;
}

// ---- state files: walk the sections as the reader does and make each checksum match
inline void fix_state_checksums(std::string& b) {
  if (b.size() < 24) return;
  uint32_t hlen;
  std::memcpy(&hlen, b.data() + 20, 4);
  size_t pos = 24 + static_cast<size_t>(hlen);
  while (pos + 12 <= b.size()) {
    uint64_t len;
    std::memcpy(&len, b.data() + pos + 4, 8);
    if (len > b.size() - pos - 12 || b.size() - pos - 12 - len < 8) return;
    const uint64_t sum = ss::fnv1a(b.substr(pos + 12, len));
    std::memcpy(b.data() + pos + 12 + len, &sum, 8);
    pos += 12 + len + 8;
  }
}

// An in-memory file with a path (/proc/self/fd/N), for the readers that take a path.
struct MemFile {
  int fd = -1;
  std::string path;
  explicit MemFile(const std::string& bytes) {
    fd = static_cast<int>(::memfd_create("sandslider-fuzz", MFD_CLOEXEC));
    check(fd >= 0, "memfd_create");
    size_t off = 0;
    while (off < bytes.size()) {
      const ssize_t k = ::write(fd, bytes.data() + off, bytes.size() - off);
      check(k > 0, "memfd write");
      off += static_cast<size_t>(k);
    }
    path = "/proc/self/fd/" + std::to_string(fd);
  }
  ~MemFile() { ::close(fd); }
};

// first byte: bit 0 fix checksums, bit 1 read as a checkpoint (Experiment::resume) instead of a
// bed (load_state into a world without tools); then a few steps from the loaded state
inline int state(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t mode = data[0];
  std::string b(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (mode & 1) fix_state_checksums(b);
  static const ss::Scene sc = ss::parse_scene(kStateScene, "fuzz-state.toml");
  try {
    if (mode & 2) {
      MemFile f(b);
      std::unique_ptr<ss::Experiment> ex = ss::Experiment::resume(sc, f.path);
      ex->world().run(3);
    } else {
      ss::World w(sc);
      (void)ss::load_state_bytes(w, b, "fuzz.state");
      w.run(3);
    }
  } catch (const ss::StateFileError& e) {
    check(std::strlen(e.what()) > 0, "StateFileError has a message");
  } catch (const ss::SimulationError&) {
    // a loaded state that blows up is stopped by the guard: a clear error, not a crash
  }
  return 0;
}

// ---- recordings
inline uint32_t crc32_of(const char* p, size_t n) {
  return static_cast<uint32_t>(crc32_z(0L, reinterpret_cast<const Bytef*>(p), n));
}

inline void fix_recording_checksums(std::string& b) {
  if (b.size() < 24) return;
  uint32_t n;
  std::memcpy(&n, b.data() + 20, 4);
  if (n > b.size() || 24ull + n + 4 > b.size()) return;
  const uint32_t hc = crc32_of(b.data() + 16, 8 + n);
  std::memcpy(b.data() + 24 + n, &hc, 4);
  size_t pos = 24 + n + 4;
  while (pos + 64 <= b.size()) {
    uint64_t stored;
    std::memcpy(&stored, b.data() + pos + 16, 8);
    const bool end = std::memcmp(b.data() + pos, "END ", 4) == 0;
    if (!end && stored <= b.size() - pos - 64) {
      const uint32_t pc = crc32_of(b.data() + pos + 64, stored);
      std::memcpy(b.data() + pos + 56, &pc, 4);
    }
    const uint32_t rc = crc32_of(b.data() + pos, 60);
    std::memcpy(b.data() + pos + 60, &rc, 4);
    if (end || stored > b.size() - pos - 64) return;
    pos += 64 + stored;
  }
}

// first byte: bit 0 fix checksums, bit 1 verify payloads while scanning
inline int recording(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t mode = data[0];
  std::string b(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (mode & 1) fix_recording_checksums(b);
  MemFile f(b);
  try {
    ss::RecordingReader r(f.path, (mode & 2) != 0);
    (void)r.metadata().dump();
    check(r.damaged() == !r.damage().empty(), "damage flag");
    for (size_t k = 0; k < r.frames() && k < 64; ++k) {
      try {
        const ss::FrameSnapshot s = r.read(k);
        // what a consumer (renderer, exporters) relies on
        const size_t n = s.x_m.size();
        check(s.y_m.size() == n && s.r_m.size() == n && s.vx_m_s.size() == n && s.vy_m_s.size() == n &&
                  s.omega_rad_s.size() == n && s.fixed.size() == n && s.active.size() == n,
              "grain arrays of one length");
        for (const auto& c : s.contacts) {
          check(c.i >= 0 && static_cast<size_t>(c.i) < n, "contact i names a grain");
          check(c.j < 0 ? static_cast<size_t>(-1 - static_cast<int64_t>(c.j)) < s.tool_disks.size()
                        : static_cast<size_t>(c.j) < n,
                "contact j names a grain or a slider disk");
        }
      } catch (const ss::RecordingError& e) {
        check(std::strlen(e.what()) > 0, "RecordingError has a message");
      }
    }
    std::string first;
    (void)r.verify(&first);
  } catch (const ss::RecordingError& e) {
    check(std::strlen(e.what()) > 0, "RecordingError has a message");
  }
  return 0;
}

}  // namespace sandslider_fuzz
