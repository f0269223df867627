// The bodies of the libFuzzer targets for what comes after the readers of fuzz_targets.h, and for
// the app's parsers of user input:
// - world: a scene the reader accepted, built into a world and deposited (where a scene the reader
//   accepts could still abort or overflow). Each input stays cheap by construction: the bed is clamped to 12 x 2 grain diameters
//   and the floor grains to at least half a grain, whatever the scene says.
// - sweep: the sweep TOML reader (load_sweep), over a real folder holding a tiny scene.
// - options: render's value parsers --frames, --camera and --size (app/replay.h,
//   app/render_options.h): one line each, the first byte chooses which.
// The contract as in fuzz_targets.h: a refusal is the reader's own error with a one-line message;
// anything else (another exception, a sanitizer report, an abort) is a finding.
#pragma once

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/render_options.h"
#include "app/replay.h"
#include "app/sweep.h"
#include "physics/engine/world.h"
#include "physics/experiment/bed.h"
#include "physics/scene/scene.h"
#include "tests/fuzz/fuzz_targets.h"

namespace sandslider_fuzz {

inline void one_line(const std::exception& e, const char* what) {
  const std::string w = e.what();
  check(!w.empty() && w.find('\n') == std::string::npos, what);
}

// ---- world: scene text (then, after a NUL byte, --set lines as in scene()) -> World + deposit
inline int world(const uint8_t* data, size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  const size_t nul = in.find('\0');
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
  ss::Scene s;
  try {
    s = ss::parse_scene(in.substr(0, nul), "fuzz.toml", sets);
  } catch (const ss::SceneError& e) {
    one_line(e, "SceneError is one line");
    return 0;
  }
  // a few grains, whatever the scene asked for
  const double d = s.grains.diameter_m;
  s.bed.length_m = 12 * d;
  s.bed.thickness_m = std::min(s.bed.thickness_m, 2 * d);
  s.bed.floor_diameter_ratio = std::max(s.bed.floor_diameter_ratio, 0.5);
  s.run.threads = 1;
  try {
    ss::World w(s);
    ss::deposit_bed(w);
    const size_t n = w.grains.size();
    check(n > 0 && n < 1000, "a clamped bed has a few grains");
    for (size_t i = 0; i < n; ++i)
      check(std::isfinite(w.grains.x[i]) && std::isfinite(w.grains.y[i]) && w.grains.r[i] > 0, "grain placed");
    w.run(2);
  } catch (const ss::SceneError& e) {
    one_line(e, "SceneError is one line");
  } catch (const ss::SimulationError& e) {
    one_line(e, "SimulationError is one line");
  }
  return 0;
}

// ---- sweep files: the bytes as DIR/sweep.toml beside DIR/tiny.toml (a valid 5 mm scene)
inline int sweep(const uint8_t* data, size_t size) {
  static const std::filesystem::path dir = [] {
    const auto p = std::filesystem::temp_directory_path() / ("sandslider-fuzz-sweep-" + std::to_string(getpid()));
    std::filesystem::create_directories(p / "cache");
    std::ofstream(p / "tiny.toml") << "[bed]\nlength_mm = 5\nthickness_mm = 1\n[contact]\nkn_N_per_m = 100\n";
    return p;
  }();
  const std::string file = (dir / "sweep.toml").string();
  {
    std::ofstream f(file, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const ss::app::Sweep s = ss::app::load_sweep(file, (dir / "cache").string());
    check(!s.runs.empty(), "an accepted sweep has runs");
    check(s.runs.size() <= 100000, "an accepted sweep has a bounded number of runs");
    // what --slurm and collect do with an accepted sweep
    (void)ss::app::manifest_json(s).dump();
    (void)ss::app::slurm_script(s, dir.string() + "/out");
  } catch (const ss::app::SweepError& e) {
    one_line(e, "SweepError is one line");
  }
  return 0;
}

// ---- render's option values: byte 0 chooses --frames (0), --camera (1) or --size (2)
inline int options(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string v(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    switch (data[0] % 3) {
      case 0: {
        const ss::app::FrameRange r = ss::app::parse_frame_range(v);
        check(r.step >= 1, "--frames: a step of at least 1");
        check(r.to_end || r.last >= r.first, "--frames: a range that does not run backwards");
        break;
      }
      case 1: {
        const ss::Camera c = ss::app::parse_camera(v, 640, 360);
        (void)c;
        break;
      }
      default: {
        int w = 0, h = 0;
        ss::app::parse_size(v, w, h);
        check(w >= 1 && h >= 1 && w <= 16384 && h <= 16384, "--size within [1, 16384]");
      }
    }
  } catch (const std::invalid_argument& e) {
    one_line(e, "invalid_argument is one line");
  }
  return 0;
}

}  // namespace sandslider_fuzz
