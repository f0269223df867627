// Contact laws are plug-ins (in the spirit of LAMMPS pair styles and Box2D's contact listener).
// A law is one file (docs/architecture.md, "Add a contact law"). It declares, in a LawSpec:
//   - its name (scene key [contact] law) and its scene keys (LawKey: name, unit, bounds, default;
//     registered in the scene's key table, validated, shown by `sandslider keys`);
//   - make(): the law for one family of pairs (grain-grain and walls, or a tool's, with its mu);
//   - optionally bed_hash(): its part of the settled bed's cache key (default: every key's value).
// The law itself is a plain struct with inline begin/force/end, a contact_time() (which sets dt)
// and, for the energy account, energy() of one touching pair; the pair loop is a template over
// it (LawAdapter, physics/engine/pair_loop.h), so the hot loop has no virtual call.
// Registration is the explicit list in contact_law.cpp (one line per law); a test or a plug-in
// adds one more with add_contact_law() before it loads a scene.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "physics/scene/scene.h"

namespace ss {

// Per-pair history, stored in the neighbour list entry (and in the bed file).
struct PairHistory {
  double sx = 0.0, sy = 0.0;   // tangential spring displacement (a vector kept in the tangent plane)
  double eta_n = 0.0;          // normal dashpot coefficient of this pair [kg/s], set in begin()
  double eta_t = 0.0;          // tangential dashpot coefficient [kg/s]
  double sr = 0.0;             // rolling spring displacement [m] (contact.rolling_friction > 0 only)
  uint8_t touching = 0;
};

// Geometry and kinematics of one pair, i against j. del = x_i - x_j, vr = v_i - v_j.
// For a wall or a fixed grain j, meff is the mass of i (j has infinite mass).
struct PairInput {
  double dx, dy;     // del
  double rsq;        // |del|^2
  double radi, radj; // radii (radj = 0 for a plane wall)
  double vrx, vry;   // relative velocity
  double wi, wj;     // angular velocities (counter-clockwise)
  double meff;       // effective mass (needed by begin() only: the pair loop fills it lazily)
  // What the dashpots add to the velocities above (contact.dashpot_velocity): zero in the
  // half-step scheme; with `predicted`, (dt/2) times the accelerations of the last step, so
  // that vr + dv estimates v(n+1). A law's springs integrate vr; its rate terms use vr + dv.
  double dvx = 0.0, dvy = 0.0;  // of the relative velocity
  double dwi = 0.0, dwj = 0.0;  // of the angular velocities
};

// Result on i (j gets the opposite force). Torques: tau_i = -radi * tor + roll,
// tau_j = -radj * tor - roll.
struct PairForce {
  double fx = 0, fy = 0;
  double tor = 0;
  double fn = 0;     // normal force along n = del/|del| (positive = repulsive)
  double ft = 0;     // tangential force along t = (-n_y, n_x)
  double overlap = 0;  // radi + radj - |del| (> 0 while touching)
  double roll = 0;     // rolling-resistance torque: tau_i += roll, tau_j -= roll (0 without it)
};

// What one touching pair holds and loses (the energy account, physics/analysis/energy.h).
struct PairEnergy {
  double elastic = 0;    // energy stored in the pair's springs [J]
  double elastic_t = 0;  // the part of `elastic` in springs whose work is in `power` (tangential, rolling)
  double power = 0;      // power the pair's forces take out of the relative motion [W]
};

// The type-erased handle the world holds. The pair loop of a law is instantiated once, in the
// law's own file, through LawAdapter (pair_loop.h).
struct GrainState;
class NeighborList;
struct ForceStats;
struct PairOutputs;

class ContactLaw {
 public:
  virtual ~ContactLaw() = default;
  virtual std::string name() const = 0;
  // All pairs of the list (both grains or one of them active): forces and torques added to the
  // grain arrays, begin/end called as pairs close and open.
  virtual void pair_forces(GrainState& g, NeighborList& nl, double dt, ForceStats& stats) const = 0;
  // The same over the list entries [k0, k1) only, with each touching entry's force written into
  // `out` at its index k instead of being added to the grains, so that threads can share the
  // list; the world then adds them up per grain in list order (World::step, threads > 1).
  virtual void pair_entries(GrainState& g, NeighborList& nl, double dt, ForceStats& stats, size_t k0, size_t k1,
                            PairOutputs& out) const = 0;
  // One pair (walls, slider disks): begin/force/end handled through `h`. Returns zero force when
  // the pair does not touch (and ends its history).
  virtual PairForce pair(const PairInput& in, PairHistory& h, double dt) const = 0;
  // The contact time of a pair of effective mass meff and radii radi, radj (radj = 0: a wall):
  // the world's dt is run.dt_over_tc times the shortest, that of two of the smallest grains.
  virtual double contact_time(double meff, double radi, double radj) const = 0;
  // The energy terms of one touching pair in the state `in`, h (read only; dt = 0, no dv).
  // False when the law has none: the energy account then reports its residual only.
  virtual bool pair_energy(const PairInput& in, const PairHistory& h, PairEnergy& e) const = 0;
  virtual bool has_energy() const = 0;
};

// A scene key of a law: [contact] <name>, a number in file units (= SI: a law's keys have no
// scale) within [lo, hi] (each end open or closed; both finite: every numeric key is bounded).
// `field` reads it from a named field of ContactParams (Cundall-Strack's, which other code
// reads too); without one the value lives in ContactParams::values under the key's name, which
// law_value() reads.
struct LawKey {
  std::string_view name, unit, doc;
  double lo, hi;
  bool lo_open = false, hi_open = false;
  bool sanity_hi = false;  // hi is a bound of sanity, not of the model (messages name lo alone)
  double default_value = 0.0;
  double& (*field)(ContactParams&) = nullptr;
};

using LawFactory = std::unique_ptr<ContactLaw> (*)(const ContactParams&, double friction);

struct LawSpec {
  std::string_view name;  // [contact] law = "<name>"
  std::vector<LawKey> keys;
  // The law for one family of pairs; `friction` lets the slider use its own mu.
  LawFactory make = nullptr;
  // The law's part of the bed hash (physics/experiment/bed.cpp), appended to `text`; `added`
  // takes what was added after beds were cached, written after the engine's own entries. Null:
  // every key as ";<name>=<value>".
  void (*bed_hash)(const ContactParams& p, std::string& text, std::string& added) = nullptr;
};

// The laws, in registration order: the explicit list of contact_law.cpp, then those added.
const std::vector<const LawSpec*>& contact_laws();
// Adds a law (a test's, a plug-in's) before scenes are loaded; replaces one of the same name.
void add_contact_law(const LawSpec& spec);
// The law of that name, or null.
const LawSpec* find_contact_law(std::string_view name);
// Bumped by add_contact_law(): the scene's key table is rebuilt when it changes.
uint64_t contact_laws_generation();
// The value of a law's key kept in ContactParams::values (its default when not set).
double law_value(const ContactParams& p, std::string_view key);
// The law's part of the bed hash (its bed_hash(), or the default).
void law_bed_hash(const ContactParams& p, std::string& text, std::string& added);

// The law of the scene (p.law), for a family of pairs with Coulomb coefficient `friction`.
std::unique_ptr<ContactLaw> make_contact_law(const ContactParams& p, double friction);
std::vector<std::string> contact_law_names();

// Cundall-Strack's (physics/laws/cundall_strack.cpp), used by tests and the LAMMPS bench too:
// the normal dashpot of a pair from the restitution (or LAMMPS gamma_n if given), and the
// collision time t_c = pi / omega_d of a pair of effective mass meff.
double normal_damping(const ContactParams& p, double meff);
double collision_time(const ContactParams& p, double meff);

}  // namespace ss

