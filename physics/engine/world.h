// The world: the model (Scene, fixed for a run) and the data that change every step (grains,
// neighbour list with histories, tools). One pipeline, followed in World::step():
//
//   1. half kick + drift of the active grains and of the tools        (velocity Verlet, part 1)
//   2. neighbour list rebuilt if a grain moved more than skin/2 or the window moved
//   3. forces: gravity, grain-grain pairs (contact-law plug-in), walls, tools
//   4. half kick of the active grains and of the tools                (velocity Verlet, part 2)
//   5. health check: NaN or overlap beyond max_overlap_fraction d stops the run
//
// Only the grains inside the active region are integrated (docs/design.md, "Numbers that decide the architecture").
#pragma once

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "physics/laws/contact_law.h"
#include "physics/engine/grains.h"
#include "physics/engine/neighbors.h"
#include "physics/engine/pair_loop.h"
#include "physics/scene/scene.h"
#include "physics/tools/tool.h"

namespace ss {

// Raised when the state blows up; the message names the grain, the step and the values.
struct SimulationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct EnergyBudget {
  double kinetic_J = 0, rotational_J = 0, gravitational_J = 0, elastic_J = 0;
  double total() const { return kinetic_J + rotational_J + gravitational_J + elastic_J; }
};

class World {
 public:
  explicit World(const Scene& scene);

  // --- the model (fixed) ---
  const Scene& scene() const { return scene_; }
  double dt() const { return dt_; }
  double tc_min() const { return tc_min_; }
  double gravity() const { return gravity_; }
  const ContactLaw& grain_law() const { return *grain_law_; }
  // The grain-grain (and grain-floor, side-wall) Coulomb coefficient of the law, contact.friction
  // unless changed here: bed.settle_friction settles a bed with another one (the packing), and
  // puts contact.friction back before the bed is saved.
  void set_grain_friction(double mu);
  double areal_density() const { return scene_.grains.density_kg_m3 * scene_.grains.diameter_m; }

  // --- the data ---
  GrainState grains;
  NeighborList neighbors;
  ActiveRegion region;           // default: everything
  // side walls (planes x = const), enabled by default at the bed's ends
  bool walls = true;
  double wall_xlo = 0.0, wall_xhi = 0.0;
  std::unordered_map<uint32_t, PairHistory> wall_hist[2];
  std::vector<std::unique_ptr<Tool>> tools;
  ForceStats last_stats;

  // Call after grains are added or loaded (computes the first forces).
  // from_reference: rebuild the list from the saved reference positions (exact continuation).
  void init(bool from_reference = false);
  void step();
  void run(uint64_t steps) {
    for (uint64_t s = 0; s < steps; ++s) step();
  }
  void set_gravity(double g) { gravity_ = g; }
  void set_dt(double dt) { dt_ = dt; }
  // Threads of the force loop and the integration (scene key run.threads). Any count gives the
  // same bits: the pair forces are stored per list entry and added up per grain in list order.
  int threads() const { return threads_; }
  void set_threads(int n) { threads_ = n < 1 ? 1 : n; }

  EnergyBudget energy() const;
  double max_speed_m_s() const;   // of the active grains
  double r_max() const { return r_max_; }

  // Health check (done every few steps by step()); throws SimulationError.
  void check_health() const;
  // The last state that passed a health check (kept every backup_interval() steps), swapped back
  // in after a blow-up so that it can be written. False if there is none.
  bool restore_last_good();
  // Grains within reach of a side wall; called at every list build (and after a load).
  void find_wall_candidates();
  // A backup copies the whole bed, while a step costs only the active window: one backup every
  // kBackupInterval steps while the active grains are at least 1/kBackupActiveShare of the bed,
  // proportionally fewer on a longer bed, so that their cost per step does not grow with the bed
  // (docs/performance.md, "Run time independent of bed length"). A multiple of kBackupInterval.
  static constexpr uint64_t kBackupInterval = 4096;
  static constexpr uint64_t kBackupActiveShare = 8;
  uint64_t backup_interval() const {
    const uint64_t active = std::max<uint64_t>(grains.active_list.size(), 1);
    return kBackupInterval * std::max<uint64_t>(1, grains.size() / (kBackupActiveShare * active));
  }

 private:
  // law_dt: the time step the contact law uses to advance tangential springs (0 at set-up,
  // as LAMMPS does, so that a first force evaluation does not move the histories).
  void compute_forces(double law_dt);
  void wall_forces(double law_dt);
  // threads > 1: the pair forces per entry (threads share the list), then per grain
  void pair_forces_threaded(double law_dt);
  PairOutputs pair_out_;
  std::vector<ForceStats> thread_stats_;
  std::vector<std::vector<uint32_t>> run_slices_;  // active_runs cut into one slice per thread
  int threads_ = 1;

  struct Backup {
    bool valid = false;
    GrainState grains;
    NeighborList neighbors;
    ActiveRegion region;
    std::unordered_map<uint32_t, PairHistory> wall_hist[2];
  } backup_;
  void keep_last_good();
  std::vector<uint32_t> wall_candidates_;  // active grains within reach of a wall (per list build)
  // contact.dashpot_velocity = predicted: grains.pvx, pvy, pw kept by the drift (zeroed here)
  bool predict_ = false;
  void reset_predictor();

  Scene scene_;
  std::unique_ptr<ContactLaw> grain_law_;
  double dt_ = 1e-6, tc_min_ = 0.0, gravity_ = 9.81, r_max_ = 0.0;
};

}  // namespace ss
