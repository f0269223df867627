// sandslider bench features [SCENE] [--set k=v ...] [--distance-mm D] [--every-mm E] [--reps R]
//                           [--bed-lengths-mm 1000,3000 --bed-track-mm 20 --bed-set k=v ...]
// A run pays only for what its scene asks (bench/bench_features.h): the run without outputs
// against the bare engine on the same grains, each output alone against the run without, and
// optionally the same track on beds of different lengths. Figures on stdout, progress on stderr,
// DIR/bench_features.json; the last stdout line is
//   run_over_bare=R frames_ratio=F streamlines_ratio=S contact_forces_ratio=C recording_ratio=Q rolling_friction_ratio=W [bed_length_ratio=B bed_length_cpu_ratio=B' bed_length_grain_step_ratio=G]
// (the output ratios: (run without outputs + the time inside the output callbacks) / run without)
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "app/bench_guard.h"
#include "app/commands.h"
#include "app/common.h"
#include "app/run_output.h"
#include "bench/bench_engine.h"
#include "bench/bench_features.h"
#include "physics/io/state_io.h"

namespace ss::app {

namespace {

struct BenchFeaturesArgs {
  bench::FeatureBenchOptions opt;
  std::string scene;
  bool quiet = false, no_outputs = false, no_engine = false;
};

void run_bench_features(BenchFeaturesArgs& a) {
  bench::FeatureBenchOptions& opt = a.opt;
  opt.scene_path = a.scene;
  opt.outputs = !a.no_outputs;
  opt.engine = !a.no_engine;
  if (opt.reps < 1) fail(kUsage, "bench features: --reps must be at least 1");
  if (!(opt.distance_mm > 0)) fail(kUsage, "bench features: --distance-mm must be > 0");
  if (!(opt.every_mm > 0)) fail(kUsage, "bench features: --every-mm must be > 0");
  if (!(opt.bed_track_mm > 0)) fail(kUsage, "bench features: --bed-track-mm must be > 0");
  for (double L : opt.bed_lengths_mm)
    if (!(L > 0)) fail(kUsage, "bench features: --bed-lengths-mm " + std::to_string(L) + " is not a length");
  try {
    make_out_dir(opt.out_dir);
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  const nlohmann::json machine = bench::machine_info();
  if (!a.quiet)
    std::cerr << "sandslider bench features: " << machine.value("cpu_model", std::string("?")) << ", "
              << machine.value("nproc", 0) << " cores; " << opt.reps << " interleaved reps, best counts" << std::endl;
  // the outputs exactly as `sandslider run` writes them
  const bench::OutputFactory factory = [](const Scene& s, const std::string& dir) {
    make_out_dir(dir);
    auto fw = std::make_shared<FrameWriter>(s, dir, std::string(), std::vector<std::string>{}, false);
    auto calls = std::make_shared<int>(0);
    bench::OutputHooks h;
    h.every_m = fw->every_m();
    h.frame = [fw, calls](const World& w, const Tool& sl, double x, double due) {
      fw->frame(w, sl, x, due);
      ++*calls;
    };
    h.finish = [fw] { fw->finish(); };
    h.count = [calls] { return *calls; };
    return h;
  };
  Progress progress("bed", a.quiet);
  const bench::LogFn log = bench_log("features", a.quiet);
  const bench::FeatureBenchResult r =
      bench_guarded([&] { return bench::run_feature_bench(opt, factory, log, progress.fn()); });
  nlohmann::json j = r.to_json();
  j["machine"] = machine;
  j["options"] = {{"scene", opt.scene_path},       {"set", opt.set},
                  {"distance_mm", opt.distance_mm}, {"every_mm", opt.every_mm},
                  {"reps", opt.reps},               {"bed_lengths_mm", opt.bed_lengths_mm},
                  {"bed_track_mm", opt.bed_track_mm}, {"bed_set", opt.bed_set}};
  try {
    write_text_atomic(opt.out_dir + "/bench_features.json", j.dump(2) + "\n");
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }

  std::string last;
  auto add = [&](const std::string& k, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s%s=%.4g", last.empty() ? "" : " ", k.c_str(), v);
    last += buf;
  };
  if (!r.engine.empty()) {
    std::printf("engine: %.0f active grains on average, %llu steps\n", r.active_grains_mean,
                static_cast<unsigned long long>(r.engine[0].steps));
    std::printf("%-12s %8s %10s %12s %12s %10s %10s\n", "case", "grains", "best_s", "gs/s", "cpu_gs/s",
                "run/this", "cpu_run/this");
    for (const auto& c : r.engine)
      std::printf("%-12s %8.0f %10.4f %12.4g %12.4g %10.3f %10.3f\n", c.name.c_str(), c.grains, c.best_wall_s,
                  c.grain_steps_per_second, c.cpu_grain_steps_per_second, c.ratio, c.cpu_ratio);
    std::printf("(run/this: the run's grain-steps/s over this case's; 1 = the run costs what the engine costs)\n");
    add("run_over_bare", r.engine[2].ratio);
  }
  if (!r.outputs.empty()) {
    std::printf("outputs: one every %g mm over %g mm\n", opt.every_mm, opt.distance_mm);
    std::printf("%-15s %7s %9s %9s %7s %7s %11s %11s %11s %10s\n", "case", "outputs", "best_s", "cpu_s", "ratio",
                "cpu_rat", "diff_ms/out", "cb_ms/out", "cb_cpu_ms", "cb_ratio");
    for (const auto& c : r.outputs)
      std::printf("%-15s %7d %9.4f %9.4f %7.3f %7.3f %11.2f %11.2f %11.2f %10.4f\n", c.name.c_str(), c.outputs,
                  c.best_wall_s, c.best_cpu_s, c.ratio, c.cpu_ratio, c.extra_ms_per_output, c.hook_ms_per_output,
                  c.hook_cpu_ms_per_output, c.hook_ratio);
    std::printf(
        "(ratio: best time / the run without outputs; diff_ms/out: their difference per output; cb_*: the time "
        "inside the output callback per output, and (run without + callbacks) / run without)\n");
    // an output's cost is its callbacks' time (the least noisy measure); a case without outputs
    // (rolling_friction, a physics option) has only its own run time against the run without
    for (size_t k = 1; k < r.outputs.size(); ++k)
      add(r.outputs[k].name + "_ratio", r.outputs[k].outputs > 0 ? r.outputs[k].hook_ratio : r.outputs[k].cpu_ratio);
  }
  if (!r.bed_lengths.empty()) {
    std::printf("bed length: the same %g mm track\n", opt.bed_track_mm);
    std::printf("%10s %10s %8s %12s %10s %10s %10s\n", "bed_mm", "grains", "cached", "prepare_s", "wall_s/mm",
                "cpu_s/mm", "active");
    for (const auto& b : r.bed_lengths)
      std::printf("%10.0f %10zu %8s %12.2f %10.4f %10.4f %10.0f\n", b.bed_length_mm, b.bed_grains,
                  b.bed_from_cache ? "yes" : "no", b.prepare_wall_s, b.wall_s_per_mm, b.cpu_s_per_mm,
                  b.active_grains_mean);
    if (r.bed_lengths.size() >= 2) {
      std::printf("(longest / shortest bed, time per mm: %.4g wall, %.4g CPU; CPU per grain-step: %.4g)\n",
                  r.bed_length_ratio, r.bed_length_cpu_ratio, r.bed_length_grain_step_ratio);
      add("bed_length_ratio", r.bed_length_ratio);
      add("bed_length_cpu_ratio", r.bed_length_cpu_ratio);
      add("bed_length_grain_step_ratio", r.bed_length_grain_step_ratio);
    }
  }
  if (!a.quiet) std::cerr << "bench features: wrote " << opt.out_dir << "/bench_features.json" << std::endl;
  std::printf("%s\n", last.c_str());
  std::fflush(stdout);
}

}  // namespace

void add_bench_features_command(CLI::App* bench) {
  auto a = std::make_shared<BenchFeaturesArgs>();
  CLI::App* c = bench->add_subcommand(
      "features",
      "A run pays only for what its scene asks: the run without outputs against the bare engine, each output "
      "(frames, streamlines, contact forces, recording) and rolling resistance alone against the run without, "
      "and optionally the same track on beds of different lengths");
  c->add_option("scene", a->scene, "scene file (default: a built-in 100 mm x 4 mm bed, l = 12 mm, k_N = 1e3 N/m)");
  c->add_option("--set", a->opt.set, "override a scene key: section.key=value (repeatable)");
  c->add_option("--distance-mm", a->opt.distance_mm, "track of each timed run [mm]")->capture_default_str();
  c->add_option("--every-mm", a->opt.every_mm, "one frame (or recorded frame) per this much travel [mm]")
      ->capture_default_str();
  c->add_option("--reps", a->opt.reps, "interleaved repetitions (best one counts)")->capture_default_str();
  c->add_flag("--no-outputs", a->no_outputs, "skip the output cases");
  c->add_flag("--no-engine", a->no_engine, "skip the run-against-engine cases");
  c->add_option("--bed-lengths-mm", a->opt.bed_lengths_mm, "also time the same track on beds of these lengths [mm]")
      ->delimiter(',');
  c->add_option("--bed-track-mm", a->opt.bed_track_mm, "track of the bed-length runs [mm]")->capture_default_str();
  c->add_option("--bed-set", a->opt.bed_set, "overrides of the bed-length runs only (repeatable)");
  c->add_option("--out,-o", a->opt.out_dir, "output folder (bench_features.json, frames)")->capture_default_str();
  c->add_option("--cache", a->opt.cache_dir, "bed cache folder (default: $SANDSLIDER_CACHE or ~/.cache/sandslider)");
  c->add_flag("--quiet,-q", a->quiet, "no progress on stderr");
  c->callback([a] { run_bench_features(*a); });
}

}  // namespace ss::app
