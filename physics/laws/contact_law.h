// Contact laws are plug-ins (in the spirit of LAMMPS pair styles and Box2D's contact listener):
// begin (a pair starts touching: history created), force (force and torques of a touching pair
// from its double-precision geometry and history), end (the pair opens: history erased).
//
// A law is a plain struct with inline begin/force/end; the pair loop is a template over it, so the
// hot loop has no virtual call. Adding a law = one new .cpp that defines the struct and registers
// it with SANDSLIDER_REGISTER_LAW; the stepper (world.cpp) is not touched.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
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
};

using LawFactory = std::function<std::unique_ptr<ContactLaw>(const ContactParams&, double friction)>;

// Registry of laws by name ("cundall_strack", ...). `friction` lets the slider use its own mu.
bool register_contact_law(const std::string& name, LawFactory f);
std::unique_ptr<ContactLaw> make_contact_law(const ContactParams& p, double friction);
std::vector<std::string> contact_law_names();

// Normal dashpot of a pair from the restitution (or LAMMPS gamma_n if given).
double normal_damping(const ContactParams& p, double meff);
// Collision time t_c = pi / omega_d of a pair of effective mass meff.
double collision_time(const ContactParams& p, double meff);

}  // namespace ss

#define SANDSLIDER_CONCAT2(a, b) a##b
#define SANDSLIDER_CONCAT(a, b) SANDSLIDER_CONCAT2(a, b)
#define SANDSLIDER_REGISTER_LAW(NAME, FACTORY) \
  static const bool SANDSLIDER_CONCAT(ss_law_registered_, __LINE__) = ::ss::register_contact_law(NAME, FACTORY)
