// `sandslider bench slider-lammps SCENE`: the same slider on the same bed in our engine and in
// LAMMPS (docs/slider_vs_lammps.md).
//
//   1. Ours, as `sandslider run` does it: the scene's bed (the cache), the slider placed on it and
//      rested (run.rest_time_s, then until at rest). That state is the hand-off.
//   2. The hand-off goes to both codes as the same system: the side walls replaced by fixed grains
//      (add_wall_grains, as the engine bench does), every contact history zeroed (LAMMPS's
//      read_data starts with none), velocities kept, the whole bed integrated (no active window:
//      LAMMPS integrates every mobile grain). Ours continues in a fresh World; LAMMPS gets a data
//      file, a rigid-body file and an input written here.
//   3. LAMMPS side: grains as in the engine bench (gran/hooke/history, nve/sphere disc, freeze);
//      the slider's disks as atoms of one `fix rigid` body (bodystyle group) in 2D (enforce2d),
//      its mass, centre of mass, inertia, velocity and angular momentum imposed by `infile` (ours,
//      from physics/tools/slider.cpp); gravity on every atom with the masses placed so that the total is
//      m g at our centre of mass; the drive a `fix addforce` on a massless-ish point atom of the
//      body at the push point, k (x0 + v t - x_push): force and torque r x F both follow; kicks
//      (kick.*) a `fix addforce` on a point atom at the spatula tip. Slider-grain pairs use
//      slider.friction (pair_style hybrid with two gran/hooke/history instances when it differs).
//   4. Both drive over the same steps; a row every `every` steps: travel x, y - y0, theta, pull
//      force, spatula contact (a front disk touching a grain), heap count S_h; after check_steps
//      steps every grain and the slider pose are compared.
//
// The damping: gran/hooke/history has one gamma_n (eta_n = gamma_n m_eff); our default sets eta_n
// from e_n per pair (eta_n ~ sqrt(m_eff)), which no single gamma_n reproduces on a polydisperse
// bed. Unless the scene sets contact.gamma_n_per_s, both codes run after the hand-off with the
// gamma_n that gives e_n for a pair of two mean grains (the bed and the rest phase are the
// scene's own). keep_restitution keeps ours as it is (then the codes differ by that).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/bench_engine.h"
#include "physics/experiment/bed.h"
#include "physics/scene/scene.h"

namespace ss::bench {

struct SliderLammpsOptions {
  double distance_mm = 2.0;     // drive distance (virtual point's travel)
  uint64_t every_steps = 0;     // one row per this many steps; 0 = every run.signal_every_m of drive
  uint64_t check_steps = 100;   // compare every grain and the slider pose after this many steps (0 = no)
  double from_mm = 0.0;         // the means of the table over travel >= this
  bool lammps = true;           // false: ours only (writes the LAMMPS files, does not run them)
  bool keep_restitution = false;
  std::string lmp = "lmp";
  std::string out_dir;  // "" = out/slider_lammps_<scene name> (the command)
  BedOptions bed;
};

struct SliderRow {
  uint64_t step = 0;
  double t_s = 0, x_m = 0, y_minus_y0_m = 0, theta_rad = 0, pull_N = 0;
  int spatula = 0;  // a front disk touches a grain
  int heap = 0;     // grains faster than run.heap_speed_fraction v
};

struct SliderPose {
  double x = 0, y = 0, theta = 0;  // plate middle [m], pitch [rad]
};

struct SliderLammpsResult {
  std::vector<SliderRow> ours, lammps;
  bool lammps_ran = false;
  std::string lammps_note;
  double lammps_seconds = 0, ours_seconds = 0;
  uint64_t steps = 0, every = 0;
  double dt_s = 0, mass_kg = 0, inertia_kg_m2 = 0, com_bx_m = 0, y0_m = 0;
  double lammps_inertia_atoms_kg_m2 = 0;  // what fix rigid would compute from our atoms (not used: infile)
  double gamma_n_per_s = 0;               // the damping of the comparison (0 = ours from e_n)
  size_t mobile = 0, fixed = 0, wall_grains = 0, slider_atoms = 0;
  // after check_steps steps
  bool checked = false;
  uint64_t check_steps = 0;
  double check_max_dr_d = 0, check_max_dv_lj = 0, check_max_dw_lj = 0;
  int64_t check_max_id = 0;
  SliderPose check_ours, check_lammps;
  nlohmann::json table, to_json_extra;
  nlohmann::json to_json() const;
};

SliderLammpsResult run_slider_lammps(const Scene& scene, const SliderLammpsOptions& opt, const LogFn& log,
                                     const ProgressFn& progress);

// The comparison table (means over travel >= from_m): rows theta_deg, y_mm, spatula_fraction,
// drag_over_mg, heap; each {ours, lammps, diff}.
nlohmann::json slider_table(const std::vector<SliderRow>& ours, const std::vector<SliderRow>& lammps, double from_m,
                            double mg_N);

void write_slider_csv(const std::string& path, const std::vector<SliderRow>& rows);

}  // namespace ss::bench
