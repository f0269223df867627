// `sandslider bench engine`: our engine against LAMMPS gran/hooke/history on the same settled bed,
// same physics, same dt, single thread, in the same run (docs/performance.md; the table of docs/design.md).
//
// Per bed size N:
//   1. a settled bed of about N mobile grains from the engine's own bed code (prepare_bed, cached),
//      settled with the benchmark's contact law (k_T = 2/7 k_N, gamma_n = gn / t0, gamma_t =
//      gamma_n / 2, mu = 0.8);
//   2. the side walls (planes in our world, absent from in.bench) replaced by fixed grains in both
//      codes: one disk of the grain's radius behind every grain touching a wall, placed so that the
//      overlap and the normal are exactly the plane's, and a closed column of filler disks that
//      touch nothing at the start — so that both codes integrate the very same system;
//   3. every velocity and tangential history zeroed (LAMMPS read_data starts with none);
//   4. trajectory check: T steps in both from that state, max |dr| / d over the mobile grains;
//   5. timing: R reps, interleaved (ours, LAMMPS, ours, ...); a rep is, in both codes, W warm-up
//      steps from that state then S timed steps (ours in a fresh world, LAMMPS in a fresh process,
//      its own "Loop time" of the S steps); best rep of each code;
//      throughput = mobile grains * S / seconds. With --threads N > 1 our reps run N threads,
//      and a 1-thread rep of ours comes before each, for the speed-up.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "physics/experiment/bed.h"
#include "physics/engine/grains.h"
#include "physics/scene/scene.h"
#include "bench/lammps_io.h"

namespace ss::bench {

struct EngineBenchOptions {
  std::vector<size_t> grains = {2000, 20000};  // run in ascending order (the largest last)
  uint64_t steps = 5000;                       // timed steps per rep
  uint64_t warmup = 1000;                      // untimed steps first
  int reps = 3;
  uint64_t trajectory_steps = 1000;  // 0 = no trajectory check
  bool sensitivity = true;           // also LAMMPS vs LAMMPS with x moved by 1 ulp
  double thickness_mm = 8.4;         // bed thickness h0 (the bed length follows from N)
  bool lammps = true;
  std::string lmp = "lmp";   // LAMMPS executable (name on PATH or a path)
  std::string lammps_input;  // "" = <source>/bench/lammps/in.bench
  std::string out_dir = "out/bench";
  std::string cache_dir;  // bed cache; "" = the default cache
  bool rebuild_bed = false;
  double dt_lj = 0.15708;  // dt / t0 (t_c / 20 of a diameter-d pair)
  double gn_lj = 0.6094;   // LAMMPS gamma_n in lj units (e = 0.5 for a d-d pair)
  double lammps_g = 0.0;   // LAMMPS g in lj units; 0 = exactly our 9.81 m/s^2
  int threads = 1;         // our engine's threads (run.threads); > 1 also times 1-thread reps
};

struct EngineBenchCase {
  size_t grains_requested = 0;
  size_t mobile = 0, floor = 0, wall_grains = 0, contacts = 0, mobile_without_contact = 0;
  size_t list_pairs = 0;  // pairs in the neighbour list (within contact + skin)
  double bed_length_mm = 0, thickness_mm = 0, packing_fraction = 0;
  bool bed_from_cache = false;
  std::string bed_file;
  double dt_s = 0, t0_s = 0, gamma_n_per_s = 0, gravity_lj = 0;
  uint64_t steps = 0, warmup = 0;
  int reps = 0;
  std::vector<double> ours_seconds;       // per rep
  double ours_best_s = 0, ours_gsps = 0;  // best rep; grain-steps per second
  bool lammps_ran = false;
  std::string lammps_note;  // why not, or what went wrong
  std::vector<double> lammps_seconds;
  double lammps_best_s = 0, lammps_gsps = 0;
  double ratio = 0;  // ours / LAMMPS (nan without LAMMPS)
  // --threads N > 1: our N-thread reps above, and 1-thread reps of the same segment in between
  int threads = 1;
  std::vector<double> ours_1thread_seconds;
  double ours_1thread_gsps = 0, thread_speedup = 0;  // nan with one thread
  // the same from CPU time (ours: process CPU time; LAMMPS: loop time x its "% CPU use"), less
  // sensitive to other processes on a shared machine
  std::vector<double> ours_cpu_seconds, lammps_cpu_seconds;
  double ours_cpu_gsps = 0, lammps_cpu_gsps = 0, cpu_ratio = 0;
  // trajectory check
  uint64_t trajectory_steps = 0;
  bool trajectory_checked = false;
  double max_dev_d = 0;           // max |r_ours - r_lammps| / d over mobile grains
  int64_t max_dev_id = 0;         // LAMMPS atom id (grain index + 1) of that grain
  double max_dev_v = 0;           // max |v_ours - v_lammps| in lj units (d / t0)
  double max_dev_w = 0;           // max |w_ours - w_lammps| in lj units (1 / t0)
  double max_dev_lj_units_d = 0;  // the same, our engine run in lj units from the data file
  double lammps_1ulp_d = 0;       // LAMMPS vs LAMMPS, every mobile x moved by 1 ulp
  double max_disp_d = 0;          // largest displacement of a grain in those steps, in d
  double max_speed_lj = 0;        // largest speed at the end, in d / t0
  std::string data_file, lammps_log, lammps_dump, ours_dump;
  nlohmann::json to_json() const;
};

using LogFn = std::function<void(const std::string&)>;

// Runs the whole benchmark (writes DIR/lammps/N<N>/...). Throws std::runtime_error on a failure
// of our side; a missing or failing LAMMPS is reported in the cases (ratio = nan), not thrown.
std::vector<EngineBenchCase> run_engine_bench(const EngineBenchOptions& opt, const LogFn& log,
                                              const ProgressFn& progress);

// The scene of the benchmark bed for N grains (defaults + benchmark contact law + bed length).
Scene bench_scene(size_t grains, double thickness_mm, double gn_lj);
// Replaces the side walls of a bed of length L by fixed grains (see above); returns how many.
size_t add_wall_grains(GrainState& g, const Scene& s);
// Zeroes velocities, forces, time and step.
void zero_motion(GrainState& g);

std::string default_lammps_input();

// One LAMMPS process: `lmp -in INPUT -screen none -nocite -log LOG -var k v ...` run in `dir`, one
// thread, its stdout and stderr in dir/lmp.out. ok = exit status 0; error says what went wrong
// (with the log's last ERROR line); loops = the log's "Loop time" lines.
struct LammpsResult {
  bool ok = false;
  std::string error;
  std::vector<LoopTime> loops;
};
LammpsResult run_lammps(const std::string& lmp, const std::string& input, const std::string& dir,
                        const std::vector<std::pair<std::string, std::string>>& vars, const std::string& log_path);
// Full path of an executable (a name is searched on PATH); "" if not found.
std::string find_executable(const std::string& name);
// nproc and the CPU model of /proc/cpuinfo.
nlohmann::json machine_info();

}  // namespace ss::bench
