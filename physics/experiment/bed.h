// The bed: deposition of polydisperse grains over a monolayer of fixed large grains, settling under
// gravity until at rest, and a cache of settled beds keyed by a hash of what shapes them.
//
// Geometry: x from 0 to bed.length (side walls there), the floor grains' centres at y = D_f/2,
// so the floor's top is at y = D_f (D_f = floor_diameter_ratio d). Heights h are measured from
// the floor's top: h0 = mean surface height - D_f.
//
// At rest: every mobile grain slower than bed.rest_speed_mm_s, after at least settle_min_time_s.
#pragma once

#include <atomic>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "physics/scene/scene.h"

namespace ss {

class World;

// fraction in [0,1] (or < 0 when unknown), and a short status text
using ProgressFn = std::function<void(double fraction, const std::string& status)>;

struct BedInfo {
  size_t grains = 0, floor_grains = 0;
  double length_m = 0, thickness_m = 0, floor_top_m = 0, surface_y_m = 0;
  double packing_fraction = 0;
  double settle_time_s = 0;
  uint64_t steps = 0;
  double dt_s = 0, tc_s = 0;
  double wall_seconds = 0, grain_steps_per_second = 0;
  double max_speed_m_s = 0;
  std::string hash, file;
  bool from_cache = false;
  // settling continued from a partial state left by an interrupted one ("" = from the deposit)
  std::string continued_from;
  // a partial state that was there but could not be used (why), so settling started over
  std::string partial_refused;
  nlohmann::json to_json() const;
  static BedInfo from_json(const nlohmann::json& j);
};

// Adds the floor and the loose grains (seeded) to an empty world.
void deposit_bed(World& w);
// Integrates until at rest (see above). Throws SimulationError if not at rest by settle_max_time_s.
BedInfo settle_bed(World& w, const ProgressFn& progress);
// Measures h0, packing fraction etc. of the world's current grains.
void measure_bed(const World& w, BedInfo& info);

// Hash (16 hex digits) of every parameter that shapes the settled bed.
std::string bed_hash(const Scene& s);
std::string default_cache_dir(const Scene& s);

struct BedOptions {
  std::string cache_dir;   // "" = default_cache_dir
  bool rebuild = false;    // ignore the cache (and any partial state)
  // Raised (Ctrl-C, SIGTERM): settling stops at a step boundary, within 100 steps.
  const std::atomic<bool>* stop = nullptr;
  // > 0: stop as the flag would once settling reaches step k since the deposit (tests).
  uint64_t stop_at_step = 0;
};

// Settling stopped by BedOptions::stop. What was settled so far is kept as a partial state,
// CACHE/bed-<hash>.partial.state (header kind "bed_partial"): never a cached bed, which is
// bed-<hash>.state with kind "bed". The next prepare_bed of the same scene continues from it
// and ends bitwise identical to a settling never interrupted; `rebuild` starts over.
struct BedInterrupted : std::runtime_error {
  std::string partial_file;  // where the partial state is ("" when it could not be written)
  std::string write_error;   // why it could not be written
  double time_s = 0;         // simulated settling time reached
  uint64_t steps = 0;        // settling steps since the deposit
  BedInterrupted(const std::string& what, std::string partial, std::string werr, double t, uint64_t n)
      : std::runtime_error(what), partial_file(std::move(partial)), write_error(std::move(werr)), time_s(t), steps(n) {}
};

// The partial-state file prepare_bed keeps for an interrupted settling of this scene.
std::string partial_bed_file(const Scene& s, const std::string& cache_dir);

// Loads the bed for this scene from the cache, or deposits, settles and caches it. The world
// must be built from `s` and empty. Throws BedInterrupted (see above), SimulationError (not
// settled), StateFileError (a cached bed that cannot be read), StateWriteError (the bed cannot
// be written to the cache).
BedInfo prepare_bed(World& w, const BedOptions& opt, const ProgressFn& progress);

}  // namespace ss
