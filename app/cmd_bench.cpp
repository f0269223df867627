// sandslider bench engine [--grains N ...] [--steps S] [--no-lammps] [--out DIR]
// Our engine against LAMMPS gran/hooke/history on the same settled bed (bench/bench_engine.h).
// Figures per N on stdout, progress on stderr, DIR/bench_engine.json; the last stdout line is
//   grain_steps_per_second=G lammps_grain_steps_per_second=L ratio=R
// for the largest N.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "app/commands.h"
#include "app/common.h"
#include "bench/bench_engine.h"
#include "physics/state_io.h"
#include "physics/world.h"

namespace ss::app {

namespace {

struct BenchEngineArgs {
  bench::EngineBenchOptions opt;
  bool no_lammps = false, quiet = false;
};

std::string g3(double v) {
  if (!std::isfinite(v)) return "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

void run_bench_engine(BenchEngineArgs& a) {
  bench::EngineBenchOptions& opt = a.opt;
  opt.lammps = !a.no_lammps;
  if (opt.grains.empty()) fail(kUsage, "bench engine: --grains needs at least one bed size");
  for (size_t n : opt.grains)
    if (n < 10) fail(kUsage, "bench engine: --grains " + std::to_string(n) + " is too small (at least 10)");
  if (opt.reps < 1) fail(kUsage, "bench engine: --reps must be at least 1");
  if (opt.steps < 1) fail(kUsage, "bench engine: --steps must be at least 1");
  if (!(opt.thickness_mm > 0)) fail(kUsage, "bench engine: --thickness-mm must be > 0");
  try {
    make_out_dir(opt.out_dir);
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  const nlohmann::json machine = bench::machine_info();
  if (!a.quiet)
    std::cerr << "sandslider bench engine: " << machine.value("cpu_model", std::string("?")) << ", "
              << machine.value("nproc", 0) << " cores; one thread; steps " << opt.steps << " x " << opt.reps
              << " reps after " << opt.warmup << " warm-up steps" << std::endl;
  Progress progress("bed", a.quiet);
  const bench::LogFn log = [&](const std::string& s) {
    if (!a.quiet) std::cerr << "bench engine: " << s << std::endl;
  };
  std::vector<bench::EngineBenchCase> cases;
  try {
    cases = bench::run_engine_bench(opt, log, progress.fn());
  } catch (const SimulationError& e) {
    fail(kSimulation, e.what());
  } catch (const SceneError& e) {
    fail(kBadInput, e.what());
  } catch (const StateFileError& e) {
    fail(kBadInput, e.what());
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }

  nlohmann::json j;
  j["machine"] = machine;
  j["options"] = {{"grains", opt.grains},
                  {"steps", opt.steps},
                  {"warmup_steps", opt.warmup},
                  {"reps", opt.reps},
                  {"trajectory_steps", opt.trajectory_steps},
                  {"thickness_mm", opt.thickness_mm},
                  {"lammps", opt.lammps},
                  {"lmp", opt.lmp},
                  {"lammps_input", opt.lammps_input.empty() ? bench::default_lammps_input() : opt.lammps_input},
                  {"dt_lj", opt.dt_lj},
                  {"gn_lj", opt.gn_lj}};
  j["cases"] = nlohmann::json::array();
  for (const auto& c : cases) j["cases"].push_back(c.to_json());

  std::printf("%7s %6s %4s %9s %10s %9s %11s %6s %9s %10s %10s %10s\n", "grains", "steps", "reps", "ours_s",
              "ours_gs/s", "lammps_s", "lammps_gs/s", "ratio", "cpu_ratio", "max_dr/d", "lj_run_dr/d", "1ulp_dr/d");
  for (const auto& c : cases)
    std::printf("%7zu %6llu %4d %9.4f %10.4g %9s %11s %6s %9s %10s %10s %10s\n", c.mobile,
                static_cast<unsigned long long>(c.steps), c.reps, c.ours_best_s, c.ours_gsps,
                g3(c.lammps_best_s).c_str(), g3(c.lammps_gsps).c_str(), g3(c.ratio).c_str(), g3(c.cpu_ratio).c_str(),
                c.trajectory_checked ? g3(c.max_dev_d).c_str() : "n/a",
                c.trajectory_checked ? g3(c.max_dev_lj_units_d).c_str() : "n/a",
                c.trajectory_checked ? g3(c.lammps_1ulp_d).c_str() : "n/a");
  std::printf(
      "(max_dr/d: ours vs LAMMPS after %llu steps from the same bed; lj_run_dr/d: ours run in LAMMPS's lj "
      "units from the data file's numbers; 1ulp_dr/d: LAMMPS vs LAMMPS with every x moved by 1 ulp)\n",
      static_cast<unsigned long long>(opt.trajectory_steps));
  for (const auto& c : cases)
    if (!c.lammps_note.empty()) std::printf("note (N=%zu): %s\n", c.grains_requested, c.lammps_note.c_str());
  const auto& last = cases.back();
  j["grain_steps_per_second"] = last.ours_gsps;
  j["lammps_grain_steps_per_second"] = std::isfinite(last.lammps_gsps) ? nlohmann::json(last.lammps_gsps) : nullptr;
  j["ratio"] = std::isfinite(last.ratio) ? nlohmann::json(last.ratio) : nullptr;
  j["target_ratio"] = 2.0;
  const std::string json_path = opt.out_dir + "/bench_engine.json";
  try {
    write_text_atomic(json_path, j.dump(2) + "\n");
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  if (!a.quiet) std::cerr << "bench engine: wrote " << json_path << std::endl;
  std::printf("grain_steps_per_second=%.4g lammps_grain_steps_per_second=%s ratio=%s\n", last.ours_gsps,
              g3(last.lammps_gsps).c_str(), g3(last.ratio).c_str());
  std::fflush(stdout);
}

}  // namespace

void add_bench_command(CLI::App& app) {
  CLI::App* b = app.add_subcommand("bench", "Benchmarks (engine: our DEM against LAMMPS on the same bed)");
  b->require_subcommand(1);
  auto a = std::make_shared<BenchEngineArgs>();
  CLI::App* c = b->add_subcommand(
      "engine",
      "Time our engine and LAMMPS gran/hooke/history on the same settled bed (same physics, dt, one thread) and "
      "compare their trajectories; last stdout line: grain_steps_per_second=G lammps_grain_steps_per_second=L "
      "ratio=R (largest N)");
  c->add_option("--grains,-n", a->opt.grains, "bed sizes in mobile grains (several allowed; largest reported last)")
      ->capture_default_str();
  c->add_option("--steps,-s", a->opt.steps, "timed steps per rep")->capture_default_str();
  c->add_option("--warmup", a->opt.warmup, "untimed steps before the reps")->capture_default_str();
  c->add_option("--reps", a->opt.reps, "timed reps (best one counts)")->capture_default_str();
  c->add_option("--trajectory-steps", a->opt.trajectory_steps,
                "steps of the trajectory check against LAMMPS (0 = none)")
      ->capture_default_str();
  c->add_flag("!--no-sensitivity", a->opt.sensitivity, "skip the LAMMPS-vs-LAMMPS 1-ulp round-off run");
  c->add_option("--thickness-mm", a->opt.thickness_mm, "bed thickness h0 [mm]; the length follows from N")
      ->capture_default_str();
  c->add_flag("--no-lammps", a->no_lammps, "do not run LAMMPS (ratio = nan)");
  c->add_option("--lmp", a->opt.lmp, "LAMMPS executable")->capture_default_str();
  c->add_option("--lammps-input", a->opt.lammps_input, "LAMMPS input (default: shared/bench/lammps/in.bench)");
  c->add_option("--lammps-g", a->opt.lammps_g,
                "gravity passed to LAMMPS in lj units (default: exactly our 9.81 m/s^2; README: 2.4462e-6)");
  c->add_option("--out,-o", a->opt.out_dir, "output folder (bench_engine.json, lammps/N*/)")->capture_default_str();
  c->add_option("--cache", a->opt.cache_dir, "bed cache folder (default: $SANDSLIDER_CACHE or ~/.cache/sandslider)");
  c->add_flag("--rebuild", a->opt.rebuild_bed, "settle the beds again, ignoring the cache");
  c->add_flag("--quiet,-q", a->quiet, "no progress on stderr");
  c->callback([a] { run_bench_engine(*a); });
}

}  // namespace ss::app
