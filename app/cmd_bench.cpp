// sandslider bench engine [--grains N ...] [--steps S] [--no-lammps] [--out DIR]
// Our engine against LAMMPS gran/hooke/history on the same settled bed (bench/bench_engine.h).
// Figures per N on stdout, progress on stderr, DIR/bench_engine.json; the last stdout line is
//   grain_steps_per_second=G lammps_grain_steps_per_second=L ratio=R
// for the largest N.
//
// sandslider bench slider-lammps SCENE [--set k=v ...] [--distance-mm X] [--every-steps N]
//                   [--check-steps N] [--from-mm X] [--no-lammps] [--lmp LMP] [--out DIR]
// The same slider on the same bed in our engine and in LAMMPS (bench/slider_lammps.h,
// docs/slider_vs_lammps.md): DIR/ours.csv, DIR/lammps.csv, DIR/slider_lammps.json, DIR/lammps/.
//
// sandslider bench render [--grains N] [--size WxH] [--frames F] [--gl osmesa|egl] [--no-run]
// The renderer's frame time (bench/bench_render.h), PNG included, and what rendering costs a
// run: the same short run without and with frames (run_cost below). Last stdout line:
//   ms_per_frame=M cpu_ms_per_frame=C serial_ms_per_frame=S load_average=A target_ms=100
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <unistd.h>

#include "app/bench_guard.h"
#include "app/commands.h"
#include "app/common.h"
#include "app/run_output.h"
#include "bench/bench_engine.h"
#include "bench/bench_render.h"
#include "bench/slider_lammps.h"
#include "physics/experiment/experiment.h"
#include "physics/io/state_io.h"
#include "physics/engine/world.h"
#include "render/context.h"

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
  if (opt.threads < 1) fail(kUsage, "bench engine: --threads " + std::to_string(opt.threads) + ": must be at least 1");
  try {
    make_out_dir(opt.out_dir);
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  const nlohmann::json machine = bench::machine_info();
  if (!a.quiet)
    std::cerr << "sandslider bench engine: " << machine.value("cpu_model", std::string("?")) << ", "
              << machine.value("nproc", 0) << " cores; "
              << (opt.threads > 1 ? std::to_string(opt.threads) + " threads (and 1-thread reps)" : std::string("one thread"))
              << "; steps " << opt.steps << " x " << opt.reps
              << " reps after " << opt.warmup << " warm-up steps" << std::endl;
  Progress progress("bed", a.quiet);
  const bench::LogFn log = bench_log("engine", a.quiet);
  const std::vector<bench::EngineBenchCase> cases =
      bench_guarded([&] { return bench::run_engine_bench(opt, log, progress.fn()); });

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
                  {"gn_lj", opt.gn_lj},
                  {"threads", opt.threads}};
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
  if (last.threads > 1)
    std::printf("threads=%d grain_steps_per_second_1thread=%.4g thread_speedup=%s (the ratio below is %d threads "
                "of ours against one of LAMMPS)\n",
                last.threads, last.ours_1thread_gsps, g3(last.thread_speedup).c_str(), last.threads);
  std::printf("grain_steps_per_second=%.4g lammps_grain_steps_per_second=%s ratio=%s\n", last.ours_gsps,
              g3(last.lammps_gsps).c_str(), g3(last.ratio).c_str());
  std::fflush(stdout);
}

struct BenchRenderArgs {
  int grains = 20000, frames = 8;
  std::string size = "1920x1080", gl = "osmesa", cache;
  bool no_run = false;
  double run_mm = 6.0;
};

// The scene of the run-cost measurement: a short bed and track (seconds of simulation), frames
// of 1280x720 with grains, slider, forces, heap and overlay when asked.
const char* kRunCostScene =
    "[scene]\nname = \"bench_render_run\"\n"
    "[bed]\nlength_mm = 50\nthickness_mm = 3\n[contact]\nkn_N_per_m = 100\n"
    "[slider]\nlength_mm = 8\nmass_g = 0.0102\n[run]\nrest_time_s = 0.02\n"
    "[window]\nahead_mm = 5\nbehind_mm = 6\n"
    "[output]\nwidth_px = 1280\nheight_px = 720\nview_width_mm = 20\n"
    "layers = [\"grains\", \"slider\", \"forces\", \"heap\", \"overlay\"]\n";

double cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + t.tv_nsec * 1e-9;
}

// One run of the run-cost scene over `mm` of track with a frame every `frames_every_mm` (0 = no
// frame): wall and CPU seconds of the drive (the bed comes from the cache and is not timed),
// frames written, and the offscreen contexts created by this process so far.
struct RunCost {
  double wall_s = 0, cpu_s = 0;
  int frames = 0;
  long contexts = 0;
  uint64_t steps = 0;
};
RunCost run_cost(double mm, double frames_every_mm, const std::string& gl, const std::string& cache,
                 const std::string& out_dir) {
  std::vector<std::string> set = {"run.distance_mm=" + std::to_string(mm),
                                  "output.frames_every_mm=" + std::to_string(frames_every_mm), "output.gl=" + gl};
  const Scene scene = parse_scene(kRunCostScene, "bench render (built-in run scene)", set);
  Experiment ex(scene);
  BedOptions bo;
  bo.cache_dir = cache;
  ex.prepare(bo, {});
  FrameWriter frames(scene, out_dir, kRunCostScene, set, false);
  if (frames.every_m() > 0)
    ex.set_frame_callback(frames.every_m(),
                          [&frames](const World& w, const Tool& s, double x, double due) { frames.frame(w, s, x, due); });
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpu_seconds();
  const ExperimentResult r = ex.run({});
  frames.finish();
  RunCost c;
  c.cpu_s = cpu_seconds() - c0;
  c.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  c.frames = frames.count();
  c.contexts = OffscreenContext::contexts_created();
  c.steps = r.summary.value("steps", uint64_t{0});
  return c;
}

void run_bench_render(const BenchRenderArgs& a) {
  int w = 0, h = 0;
  Backend backend = Backend::osmesa;
  char tail = 0;
  if (std::sscanf(a.size.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 1 || h < 1 || w > 16384 || h > 16384)
    fail(kBadInput, "bench render: --size " + a.size + ": expected WIDTHxHEIGHT in pixels, e.g. 1920x1080");
  try {
    backend = parse_backend(a.gl);
  } catch (const std::invalid_argument& e) {
    fail(kBadInput, "bench render: --gl " + a.gl + ": " + e.what());
  }
  if (a.grains < 1 || a.frames < 1) fail(kUsage, "bench render: --grains and --frames must be at least 1");
  if (!a.no_run) {
    // What rendering costs a run. The no-frame run goes first, so that "contexts created" is
    // read before anything in this process has rendered: FrameWriter builds no renderer and the
    // experiment calls no frame callback when the scene asks for no frame.
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("sandslider_bench_run_" + std::to_string(::getpid()));
    RunCost none, with;
    try {
      std::printf("run cost: the built-in short scene over %.3g mm, without frames and with one frame per mm (1280x720)\n",
                  a.run_mm);
      std::fflush(stdout);
      none = run_cost(a.run_mm, 0.0, a.gl, a.cache, (dir / "none").string());
      with = run_cost(a.run_mm, 1.0, a.gl, a.cache, (dir / "frames").string());
    } catch (const SimulationError& e) {
      fail(kSimulation, e.what());
    } catch (const std::exception& e) {
      fail(kOutput, std::string("bench render: ") + e.what());
    }
    std::error_code ec;
    fs::remove_all(dir, ec);
    std::printf("run without frames: %llu steps, wall %.3f s, cpu %.3f s, frames 0, offscreen contexts created %ld\n",
                static_cast<unsigned long long>(none.steps), none.wall_s, none.cpu_s, none.contexts);
    std::printf("run with frames:    %llu steps, wall %.3f s, cpu %.3f s, frames %d, offscreen contexts created %ld\n",
                static_cast<unsigned long long>(with.steps), with.wall_s, with.cpu_s, with.frames, with.contexts);
    if (with.frames > 0)
      std::printf("rendering cost in the run: %.1f ms wall, %.1f ms cpu per frame (difference of the two runs / frames)\n",
                  1e3 * (with.wall_s - none.wall_s) / with.frames, 1e3 * (with.cpu_s - none.cpu_s) / with.frames);
    std::printf("no_frame_run_contexts=%ld\n", none.contexts);
    std::fflush(stdout);
  }
  const int rc = bench_render(a.grains, w, h, a.frames, std::cout, backend);
  std::cout.flush();
  if (rc != 0) std::exit(kOutput);
}

struct BenchSliderArgs {
  std::string scene, cache;
  std::vector<std::string> set;
  bench::SliderLammpsOptions opt;
  bool no_lammps = false, quiet = false;
};

void run_bench_slider(BenchSliderArgs& a) {
  Scene scene;
  try {
    scene = load_scene(a.scene, a.set);
  } catch (const SceneError& e) {
    fail(kBadInput, e.what());
  }
  if (!scene.slider.enabled) fail(kBadInput, a.scene + ": the scene has no [slider] table");
  if (!(a.opt.distance_mm > 0)) fail(kUsage, "bench slider-lammps: --distance-mm must be > 0");
  a.opt.lammps = !a.no_lammps;
  a.opt.bed.cache_dir = a.cache;
  if (a.opt.out_dir.empty()) a.opt.out_dir = "out/slider_lammps_" + scene.name;
  try {
    make_out_dir(a.opt.out_dir);
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  Progress progress("slider-lammps", a.quiet);
  const bench::LogFn log = bench_log("slider-lammps", a.quiet);
  const bench::SliderLammpsResult r =
      bench_guarded([&] { return bench::run_slider_lammps(scene, a.opt, log, progress.fn()); });
  nlohmann::json j = r.to_json();
  j["overrides"] = a.set;
  j["scene_file"] = a.scene;
  const std::string json_path = a.opt.out_dir + "/slider_lammps.json";
  try {
    write_text_atomic(json_path, j.dump(2) + "\n");
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  std::printf("scene %s: %llu steps of %.4g s (%.3g mm of drive), rows every %llu steps; slider m = %.4g kg, I = %.6g "
              "kg m^2 (imposed on LAMMPS by fix rigid infile; %llu atoms), gamma_n = %.6g /s\n",
              scene.name.c_str(), static_cast<unsigned long long>(r.steps), r.dt_s, a.opt.distance_mm,
              static_cast<unsigned long long>(r.every), r.mass_kg, r.inertia_kg_m2,
              static_cast<unsigned long long>(r.slider_atoms), r.gamma_n_per_s);
  std::printf("ours %.1f s, LAMMPS %.1f s\n", r.ours_seconds, r.lammps_seconds);
  if (!r.lammps_ran) std::printf("LAMMPS did not run: %s\n", r.lammps_note.empty() ? "--no-lammps" : r.lammps_note.c_str());
  if (r.checked) {
    const double d = scene.grains.diameter_m;
    std::printf("after %llu steps: grains max |dr| = %.3g d (atom %lld), max |dv| = %.3g d/t0; slider dx = %.3g d, dy = "
                "%.3g d, dtheta = %.3g rad (theta %.9g deg)\n",
                static_cast<unsigned long long>(r.check_steps), r.check_max_dr_d, static_cast<long long>(r.check_max_id),
                r.check_max_dv_lj, (r.check_lammps.x - r.check_ours.x) / d, (r.check_lammps.y - r.check_ours.y) / d,
                r.check_lammps.theta - r.check_ours.theta, r.check_ours.theta * 180 / M_PI);
  }
  if (r.lammps_ran) {
    // the series side by side: largest differences over the rows both have
    double dth = 0, dy = 0, dpull = 0;
    int dspat = 0, dheap = 0;
    const size_t n = std::min(r.ours.size(), r.lammps.size());
    for (size_t k = 0; k < n; ++k) {
      dth = std::max(dth, std::fabs(r.ours[k].theta_rad - r.lammps[k].theta_rad));
      dy = std::max(dy, std::fabs(r.ours[k].y_minus_y0_m - r.lammps[k].y_minus_y0_m));
      dpull = std::max(dpull, std::fabs(r.ours[k].pull_N - r.lammps[k].pull_N));
      dspat += r.ours[k].spatula != r.lammps[k].spatula;
      dheap = std::max(dheap, std::abs(r.ours[k].heap - r.lammps[k].heap));
    }
    std::printf("series (%zu rows): max |dtheta| = %.3g deg, max |dy| = %.3g mm, max |dpull| = %.3g N, spatula differs in "
                "%d rows, max |dS_h| = %d\n",
                n, dth * 180 / M_PI, dy * 1e3, dpull, dspat, dheap);
  }
  std::printf("%-18s %14s %14s %14s\n", "mean (x >= from)", "ours", "lammps", "lammps-ours");
  for (const char* k : {"theta_deg", "y_minus_y0_mm", "spatula_fraction", "drag_over_mg", "heap"}) {
    const auto& t = r.table[k];
    auto f = [](const nlohmann::json& v) {
      if (v.is_null()) return std::string("nan");
      char b[32];
      std::snprintf(b, sizeof b, "%.6g", v.get<double>());
      return std::string(b);
    };
    std::printf("%-18s %14s %14s %14s\n", k, f(t["ours"]).c_str(), f(t["lammps"]).c_str(), f(t["diff"]).c_str());
  }
  std::printf("wrote %s/ours.csv%s, %s\n", a.opt.out_dir.c_str(), r.lammps_ran ? ", lammps.csv" : "", json_path.c_str());
  std::fflush(stdout);
}

}  // namespace

void add_bench_features_command(CLI::App* bench);  // app/cmd_bench_features.cpp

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
  c->add_option("--lammps-input", a->opt.lammps_input, "LAMMPS input (default: bench/lammps/in.bench in the source tree)");
  c->add_option("--lammps-g", a->opt.lammps_g,
                "gravity passed to LAMMPS in lj units (default: exactly our 9.81 m/s^2; README: 2.4462e-6)");
  c->add_option("--out,-o", a->opt.out_dir, "output folder (bench_engine.json, lammps/N*/)")->capture_default_str();
  c->add_option("--cache", a->opt.cache_dir, "bed cache folder (default: $SANDSLIDER_CACHE or ~/.cache/sandslider)");
  c->add_flag("--rebuild", a->opt.rebuild_bed, "settle the beds again, ignoring the cache");
  c->add_option("--threads", a->opt.threads,
                "our engine's threads (run.threads); > 1 also times 1-thread reps for the speed-up")
      ->capture_default_str();
  c->add_flag("--quiet,-q", a->quiet, "no progress on stderr");
  c->callback([a] { run_bench_engine(*a); });
  add_bench_features_command(b);

  auto sa = std::make_shared<BenchSliderArgs>();
  CLI::App* sc = b->add_subcommand(
      "slider-lammps",
      "The same slider in LAMMPS (fix rigid, gran/hooke/history) and ours from the same rested state on the scene's "
      "bed, the whole bed integrated; time series and a table of means side by side (docs/slider_vs_lammps.md)");
  sc->add_option("scene", sa->scene, "scene file (TOML)")->required();
  sc->add_option("--set", sa->set, "override a scene key: section.key=value (repeatable)");
  sc->add_option("--distance-mm", sa->opt.distance_mm, "drive distance after the rest [mm]")->capture_default_str();
  sc->add_option("--every-steps", sa->opt.every_steps, "a row every N steps (0 = every run.signal_every_mm of drive)")
      ->capture_default_str();
  sc->add_option("--check-steps", sa->opt.check_steps, "compare every grain and the slider after N steps (0 = no)")
      ->capture_default_str();
  sc->add_option("--from-mm", sa->opt.from_mm, "the table's means over travel >= this [mm]")->capture_default_str();
  sc->add_flag("--keep-restitution", sa->opt.keep_restitution,
               "keep our e_n damping per pair (LAMMPS then has the gamma_n of two mean grains)");
  sc->add_flag("--no-lammps", sa->no_lammps, "write the LAMMPS files but do not run LAMMPS");
  sc->add_option("--lmp", sa->opt.lmp, "LAMMPS executable")->capture_default_str();
  sc->add_option("--out,-o", sa->opt.out_dir, "output folder (default: out/slider_lammps_<scene name>)");
  sc->add_option("--cache", sa->cache, "bed cache folder (default: $SANDSLIDER_CACHE or ~/.cache/sandslider)");
  sc->add_flag("--quiet,-q", sa->quiet, "no progress on stderr");
  sc->callback([sa] { run_bench_slider(*sa); });

  auto r = std::make_shared<BenchRenderArgs>();
  CLI::App* rc = b->add_subcommand(
      "render",
      "Frame time of the renderer on a synthetic view of N grains with force chains, PNG written each frame, and the "
      "cost of rendering to a short run (the same run without and with frames); last stdout line: ms_per_frame=M "
      "(pipelined: PNG written on a thread while the next frame renders) cpu_ms_per_frame=C serial_ms_per_frame=S "
      "load_average=A target_ms=100");
  rc->add_option("--grains,-n", r->grains, "grains in the view")->capture_default_str();
  rc->add_option("--size", r->size, "image size WIDTHxHEIGHT in pixels")->capture_default_str();
  rc->add_option("--frames,-f", r->frames, "timed frames (after one warm-up frame)")->capture_default_str();
  rc->add_option("--gl", r->gl, "OpenGL backend: osmesa or egl")->capture_default_str();
  rc->add_option("--run-mm", r->run_mm, "track length of the run-cost runs [mm]")->capture_default_str();
  rc->add_flag("--no-run", r->no_run, "skip the run-cost measurement");
  rc->add_option("--cache", r->cache, "bed cache folder (default: $SANDSLIDER_CACHE or ~/.cache/sandslider)");
  rc->callback([r] { run_bench_render(*r); });
}

}  // namespace ss::app
