// The energy account of a run (docs/hard_cases.md): what went in, where it is, and what was
// dissipated, so that a run can show a closed balance
//
//   W_drive (+ W_imposed) + W_gravity = dE_kinetic + dE_elastic + D_contacts + L_window
//
//   W_drive    work of the tool's drive, from its ToolWorkMeter (physics/tools/tool.h); the
//              slider's: the drive spring, sum over steps of F_pull * dx_push (trapezoid)
//   W_imposed  work of a force the tool imposes, from the same meter; the slider's: mode fixed,
//              the force that holds its height while it is lowered to slider.fixed_depth_mm
//              (m g - the grains' vertical force, times dy), and kicks (kick.*), the downward
//              force on the spatula tip (-F dy_tip)
//   W_gravity  -(change of m g y) over the mobile grains and the tool (Tool::potential_energy_J)
//   E_kinetic  translation + rotation of the mobile grains and of the tool (Tool::kinetic_energy_J)
//   E_elastic  1/2 k_N overlap^2 + 1/2 k_T |s|^2 of every touching contact (grain pairs in the
//              neighbour list and those set aside, side walls, the tool's disks)
//   D_contacts energy dissipated by the contacts: the normal dashpot's eta_n v_n^2 and the
//              tangential force's -F_t . v_t (F_t spring + dashpot, capped on the Coulomb cone; v_t
//              the slip velocity at the contact), integrated per step (trapezoid, from the step-end
//              state), minus the change of the tangential springs' energy (which -F_t . v_t also
//              contains while a contact sticks)
//   L_window   kinetic energy of the grains frozen when they left the active window (their
//              velocity is set to zero then: docs/design.md)
//
// Everything but the works, D_contacts and L_window comes from states (start and end); these are
// accumulated after every World::step(). The residual D_residual = W_drive + W_imposed + W_gravity -
// dE_kinetic - dE_elastic is what the states say was dissipated; balance_error = D_residual -
// D_contacts - L_window is what the integrator created (< 0) or lost (> 0) beyond the physics,
// plus the small parts neither term covers (the normal springs' work integrated by the step, the
// tangential springs projected onto a turning tangent line, springs erased when a contact opens).
//
// The elastic and dissipation terms of each contact are the law's own (its energy(), e.g.
// physics/laws/cundall_strack.h); for a law without one the tally is not available
// (tally_available = false) and only the residual is reported. The account reads the state and never changes it: a run with
// the account on is bitwise the run without it.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

namespace ss {

class World;
class Tool;
class ToolWorkMeter;

struct EnergyState {
  double kinetic_J = 0, potential_J = 0, elastic_J = 0;
  double elastic_t_J = 0;  // the tangential (and rolling) springs' part of elastic_J
  double total() const { return kinetic_J + potential_J + elastic_J; }
};

// The state energies of the mobile grains, the tool (may be null) and every touching contact.
EnergyState energy_state(const World& w, const Tool* t);
// eta_n v_n^2 - F_t . v_t summed over the touching contacts in the present state [W] (see above).
double dissipation_power(const World& w, const Tool* t);

struct EnergyReport {
  double drive_work_J = 0, gravity_work_J = 0;
  double imposed_work_J = 0;         // mode fixed: work of the force that imposes the height; and kicks' work
  double delta_kinetic_J = 0, delta_elastic_J = 0;
  double dissipated_residual_J = 0;  // W_drive + W_imposed + W_gravity - dE_kinetic - dE_elastic
  double dissipated_contacts_J = 0;  // the per-step tally D_contacts
  double window_loss_J = 0;          // L_window
  double balance_error_J = 0;        // dissipated_residual - dissipated_contacts - window_loss
  double energy_in_J = 0;            // |W_drive| + |W_imposed| + |W_gravity|: the scale of the balance
  double relative_error = 0;         // balance_error / max(energy_in, dissipated_contacts)
  bool tally_available = true;
  uint64_t steps = 0;
  nlohmann::json to_json() const;
};

class EnergyAccount {
 public:
  // Takes the state at the start (call after World::init()).
  void begin(const World& w, const Tool* t);
  // Once after every World::step().
  void after_step(const World& w, const Tool* t);
  // The balance from the start to the present state.
  EnergyReport report(const World& w, const Tool* t) const;

  // The accumulators, for checkpoints (a resumed run reports the balance of the whole run); the
  // tool's meter is made by t (null: no tool).
  nlohmann::json save() const;
  void load(const nlohmann::json& j, const Tool* t);

 private:
  void note_freeze_zone(const World& w);

  EnergyState start_;
  double dissipated_ = 0, window_loss_ = 0;
  double last_power_ = 0;
  std::shared_ptr<ToolWorkMeter> work_;  // the tool's (a base meter when there is none)
  uint64_t steps_ = 0, last_builds_ = 0;
  bool tally_ = true;
  // active grains near the window's edges and their kinetic energy, from the last step: those a
  // list rebuild may freeze
  std::vector<uint32_t> edge_grains_;
  std::vector<double> edge_ke_;
};

}  // namespace ss
