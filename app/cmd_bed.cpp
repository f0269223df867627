// sandslider bed SCENE.toml [--out DIR] [--set section.key=value ...]
// Deposits and settles the scene's bed (or loads it from the cache) and writes DIR/bed.json and a
// copy of the bed file DIR/bed.state.
#include <filesystem>
#include <iostream>

#include "app/commands.h"
#include "app/common.h"
#include "physics/experiment/bed.h"
#include "physics/scene/scene.h"
#include "physics/io/state_io.h"
#include "physics/engine/world.h"

namespace ss::app {

namespace {
struct BedArgs {
  std::string scene, out, cache;
  std::vector<std::string> set;
  bool rebuild = false, quiet = false;
};

void run_bed(const BedArgs& a) {
  Scene scene;
  try {
    scene = load_scene(a.scene, a.set);
  } catch (const SceneError& e) {
    fail(kBadInput, e.what());
  }
  const std::string out = a.out.empty() ? "out/" + path_safe_name(scene.name) : a.out;
  try {
    make_out_dir(out);
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  World world(scene);
  std::cerr << "sandslider bed: scene " << scene.path << ", bed " << scene.bed.length_m * 1e3 << " mm x "
            << scene.bed.thickness_m * 1e3 << " mm, seed " << scene.bed.seed << "; dt = " << world.dt() << " s = "
            << scene.run.dt_over_tc << " t_c (t_c = " << world.tc_min() << " s, smallest pair)" << std::endl;
  Progress progress("bed", a.quiet);
  BedInfo info;
  try {
    BedOptions opt;
    opt.cache_dir = a.cache;
    opt.rebuild = a.rebuild;
    opt.stop = catch_stop_signals();
    // SANDSLIDER_BED_STOP_AT_STEP=k stops settling at step k exactly as Ctrl-C would (tests)
    opt.stop_at_step = env_step("SANDSLIDER_BED_STOP_AT_STEP");
    info = prepare_bed(world, opt, progress.fn());
  } catch (const BedInterrupted& e) {
    std::cerr << "sandslider bed: " << e.what() << " (rerun: sandslider bed " << a.scene
              << (a.set.empty() ? "" : " --set ...") << "; --rebuild starts over)" << std::endl;
    std::exit(e.partial_file.empty() ? kOutput : kInterrupted);
  } catch (const SimulationError& e) {
    const std::string last = out + "/last_good.state";
    if (world.restore_last_good()) {
      try {
        save_state(world, last, {{"kind", "last_good"}, {"scene", scene.name}, {"error", e.what()}});
        std::cerr << "sandslider: the last good state is in " << last << std::endl;
      } catch (const std::exception& w) {
        std::cerr << "sandslider: could not write the last good state: " << w.what() << std::endl;
      }
    }
    fail(kSimulation, e.what());
  } catch (const StateWriteError& e) {
    fail(kOutput, e.what());
  } catch (const StateFileError& e) {
    fail(kBadInput, e.what());
  }
  if (!info.partial_refused.empty())
    std::cerr << "sandslider bed: the partial state of an interrupted settling could not be used (" << info.partial_refused
              << "); settled from the start" << std::endl;
  if (!info.continued_from.empty())
    std::cerr << "sandslider bed: continued the interrupted settling kept in " << info.continued_from << std::endl;
  if (info.from_cache)
    std::cerr << "sandslider bed: loaded the cached bed " << info.file << " (hash " << info.hash << ")" << std::endl;
  else
    progress.done("settled in " + std::to_string(info.settle_time_s) + " s of simulated time, " +
                  std::to_string(info.steps) + " steps; cached as " + info.file);
  try {
    namespace fs = std::filesystem;
    const std::string copy = out + "/bed.state";
    try {
      fs::copy_file(info.file, copy + ".tmp", fs::copy_options::overwrite_existing);
      fs::rename(copy + ".tmp", copy);
    } catch (const fs::filesystem_error& e) {
      std::error_code ec;
      fs::remove(copy + ".tmp", ec);  // never a half-copied bed
      throw std::runtime_error(copy + ": cannot copy the bed there: " + e.code().message());
    }
    nlohmann::json j = info.to_json();
    j["scene"] = scene.name;
    j["scene_file"] = scene.path;
    j["seed"] = scene.bed.seed;
    j["bed_copy"] = copy;
    write_text_atomic(out + "/bed.json", j.dump(2) + "\n");
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  std::printf("grains %zu (+%zu floor), h0 = %.3f mm, packing fraction %.3f, %s -> %s/bed.json\n", info.grains,
              info.floor_grains, info.thickness_m * 1e3, info.packing_fraction,
              info.from_cache ? "from cache" : "settled", out.c_str());
}
}  // namespace

void add_bed_command(CLI::App& app) {
  auto args = std::make_shared<BedArgs>();
  CLI::App* c = app.add_subcommand("bed", "Deposit and settle a bed of grains (cached by a hash of its parameters)");
  c->add_option("scene", args->scene, "scene file (TOML)")->required();
  c->add_option("--out,-o", args->out, "output folder (default: out/<scene name>)");
  c->add_option("--set", args->set, "override a scene key: section.key=value (repeatable)");
  c->add_option("--cache", args->cache, "bed cache folder (default: $SANDSLIDER_CACHE or ~/.cache/sandslider)");
  c->add_flag("--rebuild", args->rebuild, "ignore the cache and settle again");
  c->add_flag("--quiet,-q", args->quiet, "no progress on stderr");
  c->callback([args] { run_bed(*args); });
}

}  // namespace ss::app
