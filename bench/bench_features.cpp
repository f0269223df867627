#include "bench/bench_features.h"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "physics/tools/slider.h"
#include "physics/engine/world.h"

namespace ss::bench {

namespace {

double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string fmt(double v, int prec = 4) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

void finish_best(TimedCase& c) {
  c.best_wall_s = *std::min_element(c.wall_s.begin(), c.wall_s.end());
  c.best_cpu_s = *std::min_element(c.cpu_s.begin(), c.cpu_s.end());
  const double gs = c.grains * static_cast<double>(c.steps);
  c.grain_steps_per_second = c.best_wall_s > 0 ? gs / c.best_wall_s : 0.0;
  c.cpu_grain_steps_per_second = c.best_cpu_s > 0 ? gs / c.best_cpu_s : 0.0;
}

void relate(TimedCase& c, const TimedCase& ref) {
  c.ratio = ref.best_wall_s > 0 ? c.best_wall_s / ref.best_wall_s : 0.0;
  c.cpu_ratio = ref.best_cpu_s > 0 ? c.best_cpu_s / ref.best_cpu_s : 0.0;
  if (c.outputs > 0) {
    c.extra_ms_per_output = 1e3 * (c.best_wall_s - ref.best_wall_s) / c.outputs;
    c.extra_cpu_ms_per_output = 1e3 * (c.best_cpu_s - ref.best_cpu_s) / c.outputs;
  }
}

// The grains of the source world's active window (mobile) and the floor grains under them, in a
// world of their own: no slider, no window, side walls just outside the piece.
std::unique_ptr<World> cut_out(const World& src) {
  Scene s = src.scene();
  s.slider.enabled = false;
  s.window.enabled = false;
  auto w = std::make_unique<World>(s);
  const GrainState& g = src.grains;
  const ActiveRegion& reg = src.region;
  const double margin = 2.0 * src.r_max();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  double alo = std::numeric_limits<double>::infinity(), ahi = -alo;
  for (size_t i = 0; i < g.size(); ++i)
    if (g.active[i]) {
      alo = std::min(alo, g.x[i]);
      ahi = std::max(ahi, g.x[i]);
    }
  // the active grains within 2 d of the piece's ends are held fixed: they stand in for the
  // frozen grains beyond the window, so that the piece stays at rest as the bed did
  const double edge = 2.0 * s.grains.diameter_m;
  for (size_t i = 0; i < g.size(); ++i) {
    const bool take = g.fixed[i] ? (reg.all() || (g.x[i] >= reg.xlo - margin && g.x[i] <= reg.xhi + margin))
                                 : g.active[i] != 0;
    if (!take) continue;
    const bool hold = g.fixed[i] || g.x[i] < alo + edge || g.x[i] > ahi - edge;
    w->grains.add(g.x[i], g.y[i], g.r[i], src.areal_density(), hold);
    lo = std::min(lo, g.x[i] - g.r[i]);
    hi = std::max(hi, g.x[i] + g.r[i]);
  }
  w->wall_xlo = lo - 1e-9;
  w->wall_xhi = hi + 1e-9;
  w->region = ActiveRegion{};
  w->init();
  return w;
}

size_t mobile_count(const GrainState& g) {
  size_t n = 0;
  for (size_t i = 0; i < g.size(); ++i) n += g.fixed[i] ? 0 : 1;
  return n;
}

}  // namespace

std::string default_feature_scene() {
  return R"(
[scene]
name = "bench_features"
[bed]
length_mm = 100
thickness_mm = 4.0
seed = 1
[contact]
kn_N_per_m = 1000
[slider]
length_mm = 12
mass_g = 0.0153
[run]
distance_mm = 4
)";
}

nlohmann::json TimedCase::to_json() const {
  return {{"name", name},
          {"set", set},
          {"wall_s", wall_s},
          {"cpu_s", cpu_s},
          {"best_wall_s", best_wall_s},
          {"best_cpu_s", best_cpu_s},
          {"steps", steps},
          {"grains", grains},
          {"grain_steps_per_second", grain_steps_per_second},
          {"cpu_grain_steps_per_second", cpu_grain_steps_per_second},
          {"outputs", outputs},
          {"ratio", ratio},
          {"cpu_ratio", cpu_ratio},
          {"extra_ms_per_output", extra_ms_per_output},
          {"extra_cpu_ms_per_output", extra_cpu_ms_per_output},
          {"hook_wall_s", hook_wall_s},
          {"hook_cpu_s", hook_cpu_s},
          {"hook_ms_per_output", hook_ms_per_output},
          {"hook_cpu_ms_per_output", hook_cpu_ms_per_output},
          {"hook_ratio", hook_ratio}};
}

nlohmann::json BedLengthCase::to_json() const {
  return {{"bed_length_mm", bed_length_mm},   {"bed_grains", bed_grains},     {"bed_from_cache", bed_from_cache},
          {"prepare_wall_s", prepare_wall_s}, {"drive_wall_s", drive_wall_s}, {"drive_cpu_s", drive_cpu_s},
          {"track_mm", track_mm},             {"wall_s_per_mm", wall_s_per_mm}, {"cpu_s_per_mm", cpu_s_per_mm},
          {"active_grains_mean", active_grains_mean}, {"steps", steps}};
}

nlohmann::json FeatureBenchResult::to_json() const {
  nlohmann::json j;
  j["scene"] = scene;
  j["active_grains_mean"] = active_grains_mean;
  j["engine"] = nlohmann::json::array();
  for (const auto& c : engine) j["engine"].push_back(c.to_json());
  j["outputs"] = nlohmann::json::array();
  for (const auto& c : outputs) j["outputs"].push_back(c.to_json());
  j["bed_lengths"] = nlohmann::json::array();
  for (const auto& c : bed_lengths) j["bed_lengths"].push_back(c.to_json());
  j["bed_length_ratio"] = bed_length_ratio;
  j["bed_length_cpu_ratio"] = bed_length_cpu_ratio;
  j["bed_length_grain_step_ratio"] = bed_length_grain_step_ratio;
  return j;
}

FeatureBenchResult run_feature_bench(const FeatureBenchOptions& opt, const OutputFactory& outputs, const LogFn& log,
                                     const ProgressFn& progress) {
  namespace fs = std::filesystem;
  fs::create_directories(opt.out_dir);
  const std::string text = [&] {
    if (opt.scene_path.empty()) return default_feature_scene();
    return std::string();
  }();
  // no output unless a case asks for it; the energy account off (it is an output too)
  std::vector<std::string> base = opt.set;
  for (const char* k : {"output.frames_every_mm=0", "output.recording_every_mm=0", "output.video=false",
                        "run.energy_balance=false"})
    base.push_back(k);
  base.push_back("run.distance_mm=" + fmt(opt.distance_mm, 17));
  auto scene_with = [&](const std::vector<std::string>& extra) {
    std::vector<std::string> all = base;
    all.insert(all.end(), extra.begin(), extra.end());
    return opt.scene_path.empty() ? parse_scene(text, "bench_features", all) : load_scene(opt.scene_path, all);
  };
  BedOptions bo;
  bo.cache_dir = opt.cache_dir;
  FeatureBenchResult out;
  const Scene s0 = scene_with({});
  out.scene = opt.scene_path.empty() ? std::string("built-in bench_features") : opt.scene_path;

  if (opt.engine || opt.outputs) {
    // one prepared state that every case continues
    const std::string prepared = opt.out_dir + "/prepared.state";
    uint64_t steps = 0;
    {
      Experiment ex(s0);
      log("preparing " + s0.name + " (bed from the cache or settled, slider at rest)");
      ex.prepare(bo, progress);
      ex.save_checkpoint(prepared, {{"kind_of", "bench features"}});
      // the drive loop's step count (Experiment::begin_drive_loop)
      steps = static_cast<uint64_t>(std::ceil(s0.run.distance_m / s0.drive.speed_m_s / ex.world().dt()));
    }
    const std::string ev = fmt(opt.every_mm, 17);
    struct Spec {
      const char* name;
      std::vector<std::string> set;
    };
    std::vector<Spec> specs = {
        {"none", {}},
        {"frames", {"output.frames_every_mm=" + ev, "output.layers=grains,slider,overlay"}},
        {"streamlines", {"output.frames_every_mm=" + ev, "output.layers=grains,slider,streamlines,overlay"}},
        {"contact_forces", {"output.frames_every_mm=" + ev, "output.layers=grains,slider,forces,slider_forces,overlay"}},
        {"recording", {"output.recording_every_mm=" + ev}},
        // not an output: the same grains with rolling resistance (contact.rolling_friction, which
        // the pair loop handles only when asked), what the option costs the step
        {"rolling_friction", {"contact.rolling_friction=0.1"}},
    };
    if (!opt.outputs) specs.resize(1);
    std::vector<TimedCase> cases(specs.size());
    std::vector<double> hook_wall(specs.size(), 0.0), hook_cpu(specs.size(), 0.0);
    TimedCase world_case, bare_case;
    world_case.name = "world_step";
    bare_case.name = "bare_world";
    for (size_t c = 0; c < specs.size(); ++c) {
      cases[c].name = specs[c].name;
      cases[c].set = specs[c].set;
    }
    // All cases advance side by side, `chunk` steps at a time (none, frames, ..., world, bare,
    // none, ...), so that a change of the machine's load hits them alike.
    const uint64_t chunk = 4000;
    for (int rep = 0; rep < opt.reps; ++rep) {
      struct Live {
        Scene scene;
        std::unique_ptr<Experiment> ex;
        OutputHooks hooks;
        double wall = 0, cpu = 0;
        int outputs = 0;
        double hw = 0, hc = 0;  // time inside the output callback
        ExperimentResult res;
        bool done = false;
      };
      std::vector<Live> live(specs.size());
      for (size_t c = 0; c < specs.size(); ++c) {
        Live& L = live[c];
        L.scene = scene_with(specs[c].set);
        L.ex = Experiment::resume(L.scene, prepared);
        if (c > 0) L.hooks = outputs(L.scene, opt.out_dir + "/" + specs[c].name);
        if (L.hooks.every_m > 0) {
          Live* lp = &L;
          L.ex->set_frame_callback(L.hooks.every_m, [lp](const World& w, const Tool& sl, double x, double due) {
            const double w0 = wall_now(), c0 = cpu_now();
            lp->hooks.frame(w, sl, x, due);
            lp->hw += wall_now() - w0;
            lp->hc += cpu_now() - c0;
            ++lp->outputs;
          });
        }
      }
      const Scene sw = scene_with({});
      std::unique_ptr<Experiment> wex;
      std::unique_ptr<World> bare;
      double w_wall = 0, w_cpu = 0, b_wall = 0, b_cpu = 0, active = 0;
      uint64_t samples = 0;
      if (opt.engine) {
        wex = Experiment::resume(sw, prepared);
        auto ex = Experiment::resume(sw, prepared);
        bare = cut_out(ex->world());
      }
      for (uint64_t done = 0; done < steps; done += chunk) {
        const uint64_t n = std::min(chunk, steps - done);
        for (size_t c = 0; c < live.size(); ++c) {
          Live& L = live[c];
          if (L.done) continue;
          L.ex->set_stop_at_step(done + n);
          const double w0 = wall_now(), c0 = cpu_now();
          L.res = L.ex->run(nullptr);
          L.wall += wall_now() - w0;
          L.cpu += cpu_now() - c0;
          L.done = !L.ex->interrupted();
        }
        if (opt.engine) {
          World& w = wex->world();
          double w0 = wall_now(), c0 = cpu_now();
          for (uint64_t k = 0; k < n; ++k) {
            w.step();
            if (k % 64 == 0) {
              active += static_cast<double>(w.grains.active_list.size());
              ++samples;
            }
          }
          w_wall += wall_now() - w0;
          w_cpu += cpu_now() - c0;
          w0 = wall_now();
          c0 = cpu_now();
          bare->run(n);
          b_wall += wall_now() - w0;
          b_cpu += cpu_now() - c0;
        }
      }
      for (size_t c = 0; c < live.size(); ++c) {
        Live& L = live[c];
        // the last call ran the remaining steps and the wake analysis
        if (!L.done) {
          L.ex->set_stop_at_step(UINT64_MAX);
          const double w0 = wall_now(), c0 = cpu_now();
          L.res = L.ex->run(nullptr);
          L.wall += wall_now() - w0;
          L.cpu += cpu_now() - c0;
        }
        if (L.hooks.finish) L.hooks.finish();
        TimedCase& tc = cases[c];
        tc.wall_s.push_back(L.wall);
        tc.cpu_s.push_back(L.cpu);
        tc.steps = L.res.summary["steps"].get<uint64_t>();
        tc.grains = L.res.summary["active_grains_mean"].get<double>();
        tc.outputs = L.outputs;
        hook_wall[c] = rep == 0 ? L.hw : std::min(hook_wall[c], L.hw);
        hook_cpu[c] = rep == 0 ? L.hc : std::min(hook_cpu[c], L.hc);
        log("rep " + std::to_string(rep + 1) + " " + tc.name + ": " + fmt(L.wall) + " s wall, " + fmt(L.cpu) +
            " s CPU, " + std::to_string(tc.outputs) + " outputs taking " + fmt(L.hw) + " s wall, " + fmt(L.hc) +
            " s CPU");
      }
      if (opt.engine) {
        world_case.wall_s.push_back(w_wall);
        world_case.cpu_s.push_back(w_cpu);
        world_case.steps = steps;
        world_case.grains = samples ? active / static_cast<double>(samples) : 0.0;
        bare_case.wall_s.push_back(b_wall);
        bare_case.cpu_s.push_back(b_cpu);
        bare_case.steps = steps;
        bare_case.grains = static_cast<double>(mobile_count(bare->grains));
        log("rep " + std::to_string(rep + 1) + " world_step: " + fmt(w_wall) + " s wall, " + fmt(w_cpu) +
            " s CPU; bare_world (" + fmt(bare_case.grains) + " mobile grains): " + fmt(b_wall) + " s wall, " +
            fmt(b_cpu) + " s CPU");
      }
    }
    for (auto& c : cases) finish_best(c);
    out.active_grains_mean = cases[0].grains;
    if (opt.engine) {
      finish_best(world_case);
      finish_best(bare_case);
      TimedCase run_case = cases[0];
      run_case.name = "run";
      // throughput ratios: the run's grain-steps/s over the others'
      for (TimedCase* c : {&run_case, &world_case, &bare_case}) {
        c->ratio = run_case.grain_steps_per_second / c->grain_steps_per_second;
        c->cpu_ratio = run_case.cpu_grain_steps_per_second / c->cpu_grain_steps_per_second;
      }
      out.engine = {run_case, world_case, bare_case};
    }
    if (opt.outputs) {
      for (size_t c = 0; c < cases.size(); ++c) {
        relate(cases[c], cases[0]);
        // the time inside the output callback, measured in the same run
        cases[c].hook_wall_s = hook_wall[c];
        cases[c].hook_cpu_s = hook_cpu[c];
        cases[c].hook_ratio = (cases[0].best_wall_s + hook_wall[c]) / cases[0].best_wall_s;
        if (cases[c].outputs > 0) {
          cases[c].hook_ms_per_output = 1e3 * hook_wall[c] / cases[c].outputs;
          cases[c].hook_cpu_ms_per_output = 1e3 * hook_cpu[c] / cases[c].outputs;
        }
      }
      out.outputs = cases;
    }
    fs::remove(prepared);
  }

  // The same track on each bed, prepared once each (the bed from the cache, or settled first),
  // then driven side by side in chunks from checkpoints of the prepared states, `reps` times.
  if (!opt.bed_lengths_mm.empty()) {
    const size_t nb = opt.bed_lengths_mm.size();
    std::vector<Scene> scenes;
    std::vector<std::string> states;
    std::vector<uint64_t> bsteps;
    out.bed_lengths.resize(nb);
    for (size_t b = 0; b < nb; ++b) {
      const double L = opt.bed_lengths_mm[b];
      std::vector<std::string> set = opt.bed_set;
      set.push_back("bed.length_mm=" + fmt(L, 17));
      set.push_back("run.distance_mm=" + fmt(opt.bed_track_mm, 17));
      scenes.push_back(scene_with(set));
      BedLengthCase& bc = out.bed_lengths[b];
      bc.bed_length_mm = L;
      Experiment ex(scenes.back());
      log("bed length " + fmt(L) + " mm: preparing (a bed not in the cache is settled first)");
      const double t0 = wall_now();
      ex.prepare(bo, progress);
      bc.prepare_wall_s = wall_now() - t0;
      bc.bed_grains = ex.bed().grains;
      bc.bed_from_cache = ex.bed().from_cache;
      states.push_back(opt.out_dir + "/prepared_bed_" + std::to_string(b) + ".state");
      ex.save_checkpoint(states.back(), {{"kind_of", "bench features, bed length"}});
      bsteps.push_back(static_cast<uint64_t>(
          std::ceil(scenes.back().run.distance_m / scenes.back().drive.speed_m_s / ex.world().dt())));
    }
    const uint64_t chunk = 4000;
    std::vector<double> best_wall(nb, std::numeric_limits<double>::infinity()), best_cpu = best_wall;
    for (int rep = 0; rep < opt.reps; ++rep) {
      std::vector<std::unique_ptr<Experiment>> ex(nb);
      std::vector<double> wall(nb, 0.0), cpu(nb, 0.0);
      std::vector<ExperimentResult> res(nb);
      std::vector<bool> finished(nb, false);
      for (size_t b = 0; b < nb; ++b) ex[b] = Experiment::resume(scenes[b], states[b]);
      const uint64_t most = *std::max_element(bsteps.begin(), bsteps.end());
      for (uint64_t done = 0; done < most + chunk; done += chunk) {
        for (size_t b = 0; b < nb; ++b) {
          if (finished[b]) continue;
          ex[b]->set_stop_at_step(done + chunk);
          const double w0 = wall_now(), c0 = cpu_now();
          res[b] = ex[b]->run(nullptr);
          wall[b] += wall_now() - w0;
          cpu[b] += cpu_now() - c0;
          finished[b] = !ex[b]->interrupted();
        }
      }
      for (size_t b = 0; b < nb; ++b) {
        BedLengthCase& bc = out.bed_lengths[b];
        best_wall[b] = std::min(best_wall[b], wall[b]);
        best_cpu[b] = std::min(best_cpu[b], cpu[b]);
        bc.drive_wall_s = best_wall[b];
        bc.drive_cpu_s = best_cpu[b];
        bc.track_mm = res[b].summary["distance_mm"].get<double>();
        bc.wall_s_per_mm = bc.drive_wall_s / bc.track_mm;
        bc.cpu_s_per_mm = bc.drive_cpu_s / bc.track_mm;
        bc.active_grains_mean = res[b].summary["active_grains_mean"].get<double>();
        bc.steps = res[b].summary["steps"].get<uint64_t>();
        log("rep " + std::to_string(rep + 1) + " bed length " + fmt(bc.bed_length_mm) + " mm: " + fmt(wall[b]) +
            " s wall, " + fmt(cpu[b]) + " s CPU over " + fmt(bc.track_mm) + " mm");
      }
    }
    for (const auto& f : states) fs::remove(f);
  }
  if (out.bed_lengths.size() >= 2) {
    auto lo = std::min_element(out.bed_lengths.begin(), out.bed_lengths.end(),
                               [](const auto& a, const auto& b) { return a.bed_length_mm < b.bed_length_mm; });
    auto hi = std::max_element(out.bed_lengths.begin(), out.bed_lengths.end(),
                               [](const auto& a, const auto& b) { return a.bed_length_mm < b.bed_length_mm; });
    out.bed_length_ratio = hi->wall_s_per_mm / lo->wall_s_per_mm;
    out.bed_length_cpu_ratio = hi->cpu_s_per_mm / lo->cpu_s_per_mm;
    auto per_grain_step = [](const BedLengthCase& c) {
      return c.drive_cpu_s / (static_cast<double>(c.steps) * c.active_grains_mean);
    };
    if (lo->steps > 0 && lo->active_grains_mean > 0 && hi->steps > 0 && hi->active_grains_mean > 0)
      out.bed_length_grain_step_ratio = per_grain_step(*hi) / per_grain_step(*lo);
  }
  return out;
}

}  // namespace ss::bench
