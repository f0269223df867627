// The Tool interface: a rigid body of disks driven over the bed (the slider, physics/tools/slider.h).
// World::step() (physics/engine/world.h) steps it at the points named below; everything after the
// step — snapshots and the recording, the energy account, the Box2D scene queries, the renderer,
// the experiment's frames — reads it through this interface alone, never through its class.
// A new tool is one class that implements it (docs/architecture.md, "Recipe: add a tool").
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "physics/laws/contact_law.h"

namespace ss {

class World;

// The tool's reference point and its motion (what snapshots record as the tool's pose): for the
// slider the plate middle and the pitch, and the centre of mass's velocity.
struct ToolPose {
  double x_m = 0, y_m = 0, theta_rad = 0;
  double vx_m_s = 0, vy_m_s = 0, omega_rad_s = 0;
};

// One of the tool's rigid disks at this instant, in the world.
struct ToolDisk {
  double x_m = 0, y_m = 0, r_m = 0;
  double vx_m_s = 0, vy_m_s = 0, omega_rad_s = 0;  // velocity of its centre, its spin
  double fx_N = 0, fy_N = 0;                        // force of the grains on it, last force evaluation
};

// A tool-grain candidate pair with its contact history (the energy account reads the touching ones).
struct ToolPair {
  uint32_t disk, grain;
  PairHistory h;
};

// A touching tool-grain pair of the last force evaluation.
struct ToolContact {
  uint32_t disk, grain;
  double fn, ft, nx, ny;  // normal from the disk to the grain
};

// The work done on a tool by its drive and by any force it imposes (a held height, a kick), kept
// by the energy account (physics/analysis/energy.h) from one step to the next. A tool makes its own
// meter (it alone knows its drive); this base is the tool without either: both works stay zero.
// save()/load() write into and read from the account's checkpoint object (keys of the meter's
// choosing besides drive_work and imposed_work), so that a resumed run keeps the balance.
class ToolWorkMeter {
 public:
  virtual ~ToolWorkMeter() = default;
  virtual void begin(const World&) {}       // readings at the start (after World::init())
  virtual void after_step(const World&) {}  // once after every World::step()
  double drive_work_J() const { return drive_J_; }
  double imposed_work_J() const { return imposed_J_; }
  virtual void save(nlohmann::json& j) const;
  virtual void load(const nlohmann::json& j);

 protected:
  double drive_J_ = 0, imposed_J_ = 0;
};

class Tool {
 public:
  virtual ~Tool() = default;

  // --- stepping: called at the matching points of World::step() ---
  virtual void first_half(World& w, double dt) = 0;   // half kick + drift
  virtual void forces(World& w, double dt) = 0;       // contact forces with the grains
  virtual void second_half(World& w, double dt) = 0;  // half kick
  // true if the tool moved far enough that the neighbour candidates must be rebuilt
  virtual bool needs_rebuild(const World&) const { return false; }
  virtual void on_rebuild(World&) {}
  // Its whole state as bytes, for checkpoints (continuation must be bitwise identical).
  virtual void save(std::string& out) const = 0;
  // grains: how many grains the state being loaded holds; every grain index the tool saved is
  // checked against it. Throws std::runtime_error on a bad size or an index out of range.
  virtual void load(const std::string& in, size_t grains) = 0;

  // --- what the rest of the code reads ---
  // Its name ("slider"): recorded with every frame, shown by the shell.
  virtual std::string kind() const = 0;
  virtual ToolPose pose() const = 0;
  // Its rigid disks, in the order contacts name them (a snapshot's contact j = -1 - k is disk k).
  virtual size_t disk_count() const = 0;
  virtual ToolDisk disk(size_t k) const = 0;
  virtual const std::vector<ToolContact>& contacts() const = 0;
  // false while the contact list is not known (a state saved before checkpoints held it)
  virtual bool contacts_known() const { return true; }
  virtual const std::vector<ToolPair>& pairs() const = 0;
  // The Coulomb coefficient of its contacts with the grains (the energy account's tally).
  virtual double grain_friction() const = 0;

  // --- energy (physics/analysis/energy.h) ---
  virtual double kinetic_energy_J() const = 0;
  virtual double potential_energy_J(double gravity_m_s2) const = 0;
  virtual std::unique_ptr<ToolWorkMeter> make_work_meter() const { return std::make_unique<ToolWorkMeter>(); }

  // --- probes: the tool's own columns of signals.csv (names with their unit, e.g. "pull_force_N"),
  // and their values now, in that order ---
  virtual std::vector<std::string> probe_names() const { return {}; }
  virtual std::vector<double> probe_values(const World&) const { return {}; }
};

}  // namespace ss
