// sandslider run SCENE.toml [--out DIR] [--set section.key=value ...]
// Drags the slider over the bed and writes DIR/signals.csv, DIR/topography.csv, DIR/summary.json.
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "app/commands.h"
#include "app/common.h"
#include "app/run_output.h"
#include "physics/experiment/experiment.h"
#include "physics/io/state_io.h"
#include "render/context.h"

namespace ss::app {

namespace {
struct RunArgs {
  std::string scene, out, cache, resume, gl;
  std::vector<std::string> set;
  bool quiet = false, overwrite = false;
};

std::atomic<bool> g_stop{false};
void on_run_signal(int) { g_stop.store(true); }

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void run_run(RunArgs a) {
  // --gl: checked before anything runs (the backend itself is only opened at the first frame)
  if (!a.gl.empty()) {
    try {
      (void)parse_backend(a.gl);
    } catch (const std::invalid_argument& e) {
      fail(kBadInput, std::string("run: --gl ") + a.gl + ": " + e.what());
    }
  }
  // --resume DIR: the scene and overrides come from the checkpoint
  nlohmann::json resume_header;
  const std::string checkpoint = (a.resume.empty() ? std::string() : a.resume + "/checkpoint.state");
  if (!a.resume.empty()) {
    try {
      resume_header = read_state_header(checkpoint);
    } catch (const StateFileError& e) {
      fail(kBadInput, std::string(e.what()) + "; the run cannot be resumed from it (run its scene again)");
    }
    if (resume_header.value("kind", std::string()) != "checkpoint")
      fail(kBadInput, checkpoint + ": not a run checkpoint (kind \"" + resume_header.value("kind", std::string()) +
                          "\"); --resume continues a run stopped by Ctrl-C or SIGTERM");
    if (!a.scene.empty() || !a.set.empty())
      fail(kUsage, "--resume takes the scene and its --set overrides from " + checkpoint + "; give neither");
    a.scene = resume_header.value("scene_file", std::string());
    a.set = resume_header.value("overrides", std::vector<std::string>());
    if (a.out.empty()) a.out = a.resume;
  }
  if (a.scene.empty()) fail(kUsage, "run: a scene file is required (or --resume DIR)");
  Scene scene;
  try {
    scene = load_scene(a.scene, a.set);
  } catch (const SceneError& e) {
    fail(kBadInput, e.what());
  }
  // a run that cannot move makes no step: refused before the bed is settled (Experiment::run
  // refuses it too)
  if (!(scene.drive.speed_m_s > 0) || !(scene.run.distance_m > 0)) {
    const bool still = !(scene.drive.speed_m_s > 0);
    fail(kBadInput, SceneError(scene.path, still ? "drive.speed_mm_s" : "run.distance_mm", "0",
                               "the drive would make no time step (run.distance_mm / drive.speed_mm_s = 0): a run must move")
                        .what());
  }
  if (!a.gl.empty()) scene.output.gl = a.gl;  // not a --set: a resumed run may switch backends
  const std::string scene_text = file_text(a.scene);
  if (!a.resume.empty() && resume_header.value("scene_text", std::string()) != scene_text)
    fail(kBadInput, a.scene + ": the scene file changed since the checkpoint " + checkpoint +
                        " was written; a resumed run must use the same scene");
  const std::string out = a.out.empty() ? "out/" + path_safe_name(scene.name) : a.out;
  try {
    make_out_dir(out);
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  // an output folder belongs to one run: an interrupted run's checkpoint is not overwritten unasked
  if (a.resume.empty()) claim_check(out, a.overwrite);
  std::unique_ptr<Experiment> ex;
  Progress bed_progress("bed", a.quiet);
  // Ctrl-C / SIGTERM from here on: settling the bed stops and keeps a partial state, the slider's
  // rest phase ends, and the drive stops at its first step (a checkpoint at x = 0)
  g_stop.store(false);
  std::signal(SIGINT, on_run_signal);
  std::signal(SIGTERM, on_run_signal);
  try {
    if (!a.resume.empty()) {
      ex = Experiment::resume(scene, checkpoint);
      std::cerr << "sandslider run: resuming " << scene.name << " from " << checkpoint << " at x = "
                << ex->travel_m() * 1e3 << " mm" << std::endl;
    } else {
      ex = std::make_unique<Experiment>(scene);
      std::cerr << "sandslider run: scene " << scene.path << ": l = " << scene.slider.length_m * 1e3
                << " mm, m = " << scene.slider.mass_kg * 1e3 << " g, P = " << scene.pressure_Pa() << " Pa, alpha = "
                << scene.slider.front_angle_deg << " deg, push (" << scene.slider.push_dx_m * 1e3 << ", "
                << scene.slider.push_dy_m * 1e3 << ") mm, v = " << scene.drive.speed_m_s * 1e3 << " mm/s, track "
                << scene.run.distance_m * 1e3 << " mm; dt = " << ex->world().dt() << " s = " << scene.run.dt_over_tc
                << " t_c (t_c = " << ex->world().tc_min() << " s)" << std::endl;
      BedOptions bo;
      bo.cache_dir = a.cache;
      bo.stop = &g_stop;
      // SANDSLIDER_BED_STOP_AT_STEP=k stops settling at step k exactly as Ctrl-C would (tests)
      bo.stop_at_step = env_step("SANDSLIDER_BED_STOP_AT_STEP");
      ex->prepare(bo, bed_progress.fn());
      if (ex->bed().from_cache)
        std::cerr << "sandslider run: bed from the cache " << ex->bed().file << std::endl;
      if (!ex->bed().partial_refused.empty())
        std::cerr << "sandslider run: the partial state of an interrupted settling could not be used ("
                  << ex->bed().partial_refused << "); settled the bed from the start" << std::endl;
      if (!ex->bed().continued_from.empty())
        std::cerr << "sandslider run: continued the interrupted settling kept in " << ex->bed().continued_from << std::endl;
    }
  } catch (const BedInterrupted& e) {
    std::cerr << "sandslider run: " << e.what() << "; the run itself has not started: rerun the same command (not --resume)"
              << std::endl;
    std::exit(e.partial_file.empty() ? kOutput : kInterrupted);
  } catch (const SceneError& e) {
    fail(kBadInput, e.what());
  } catch (const StateWriteError& e) {
    fail(kOutput, e.what());
  } catch (const StateFileError& e) {
    fail(kBadInput, e.what());
  } catch (const SimulationError& e) {
    fail(kSimulation, e.what());
  }
  // a new run: what an earlier run left in the folder goes (the bed is ready, the run starts)
  if (a.resume.empty()) {
    try {
      if (const int n = claim_clear(out); n > 0)
        std::cerr << "sandslider run: removed the " << n << " output file(s) of an earlier run in " << out
                  << " (a folder holds one run's outputs)" << std::endl;
    } catch (const std::exception& e) {
      fail(kOutput, e.what());
    }
  }
  std::unique_ptr<FrameWriter> frames;
  try {
    frames = std::make_unique<FrameWriter>(scene, out, scene_text, a.set, !a.resume.empty());
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  // the results' room, kept from the pictures for the whole run (a full disk warns, not stops)
  ResultsReserve reserve;
  if (const std::string why = reserve.take(out, results_bytes_bound(scene)); !why.empty())
    std::cerr << "sandslider run: warning: " << why << ": should the disk fill during the run, the results may not fit"
              << std::endl;
  if (frames->every_m() > 0)
    ex->set_frame_callback(frames->every_m(),
                           [&frames](const World& w, const Tool& s, double x, double due) { frames->frame(w, s, x, due); });
  Progress progress("run", a.quiet);
  ExperimentResult res;
  ex->set_stop_flag(&g_stop);
  // SANDSLIDER_STOP_AT_STEP=k interrupts the drive at step k exactly as Ctrl-C would (tests)
  if (const char* k = std::getenv("SANDSLIDER_STOP_AT_STEP"); k && *k && a.resume.empty())
    ex->set_stop_at_step(std::strtoull(k, nullptr, 10));
  try {
    res = ex->run(progress.fn());
    if (ex->interrupted()) {
      // stopped at a step boundary: keep a checkpoint and the signals so far (in the room kept
      // for the results), then the frames
      reserve.release();
      try {
        ex->save_checkpoint(out + "/checkpoint.state",
                            {{"scene_file", std::filesystem::absolute(a.scene).string()}, {"overrides", a.set}, {"scene_text", scene_text}});
        write_signals_csv(out + "/signals.csv", res.signals);
      } catch (const std::exception& e) {
        frames->flush();
        fail(kOutput, std::string("interrupted, and the checkpoint could not be written: ") + e.what());
      }
      frames->flush();  // the frames so far on disk (they are written on a thread)
      if (!frames->failure().empty())
        fail(kOutput, "interrupted at x = " + std::to_string(ex->travel_m() * 1e3) + " mm; checkpoint in " + out +
                          "/checkpoint.state and signals so far in " + out + "/signals.csv are written (continue with: "
                          "sandslider run --resume " + out + "), but the pictures stopped: " + frames->failure());
      std::cerr << "sandslider run: interrupted at x = " << ex->travel_m() * 1e3 << " mm; checkpoint in " << out
                << "/checkpoint.state, signals so far in " << out << "/signals.csv; continue with: sandslider run --resume "
                << out << std::endl;
      std::exit(130);
    }
  } catch (const SceneError& e) {
    fail(kBadInput, e.what());
  } catch (const SimulationError& e) {
    // keep what was measured: the signals so far and the last good state
    frames->flush();  // the frames so far on disk
    if (!frames->failure().empty()) std::cerr << "sandslider: the pictures had stopped: " << frames->failure() << std::endl;
    try {
      if (ex->world().restore_last_good())
        save_state(ex->world(), out + "/last_good.state", {{"kind", "last_good"}, {"error", e.what()}});
    } catch (const std::exception& w) {
      std::cerr << "sandslider: could not write the last good state: " << w.what() << std::endl;
    }
    fail(kSimulation, e.what());
  } catch (const std::exception& e) {
    // a frame, the recording or the video could not be written (disk full, ...): the files
    // already complete stay as they are (each is written atomically, a recording keeps its
    // complete frames); there is no summary.json
    frames->flush();  // a frame still being written is completed (or removed) before the exit
    fail(kOutput, std::string("output failed during the run at x = ") + std::to_string(ex->travel_m() * 1e3) +
                      " mm: " + e.what());
  }
  // what the simulation computed goes first, and a failure of the pictures cannot take it: the
  // room kept for it is given back now
  frames->flush();
  reserve.release();
  try {
    write_signals_csv(out + "/signals.csv", res.signals);
    write_topography_csv(out + "/topography.csv", res.topography, res.floor);
    if (scene.output.force_profile) write_text_atomic(out + "/slider_force_profile.csv", force_profile_csv(res.force_profile));
    write_text_atomic(out + "/summary.json", res.summary.dump(2) + "\n");
  } catch (const std::exception& e) {
    // the finished run, kept as a checkpoint at its end when there is room: --resume writes its results
    frames->flush();
    std::string kept = "nothing of the finished run could be kept";
    try {
      ex->save_checkpoint(out + "/checkpoint.state",
                          {{"scene_file", std::filesystem::absolute(a.scene).string()}, {"overrides", a.set}, {"scene_text", scene_text}});
      kept = "the finished run is kept in " + out + "/checkpoint.state: free the space and run sandslider run --resume " +
             out + " to write its results";
    } catch (const std::exception&) {
    }
    fail(kOutput, std::string(e.what()) + "; " + kept);
  }
  {
    // the run is complete: its checkpoint (a resumed run's) goes
    std::error_code ec;
    if (!a.resume.empty()) std::filesystem::remove(checkpoint, ec);
  }
  const std::string results = "signals.csv, topography.csv and summary.json are written in " + out + " (the run is complete)";
  try {
    frames->finish();
  } catch (const std::exception& e) {
    fail(kOutput, "the video could not be written: " + std::string(e.what()) + "; " + results + ", with its " +
                      std::to_string(frames->count()) + " PNG frame(s)");
  }
  if (!frames->failure().empty())
    fail(kOutput, "the pictures stopped: " + frames->failure() + "; the run went on to its end: " + results +
                      ", with the frames and recording written before");
  progress.done("done");
  const auto& j = res.summary;
  auto f = [&](const char* k, double scale = 1.0) {
    return j[k].is_null() ? std::string("n/a") : std::to_string(j[k].get<double>() * scale);
  };
  std::printf(
      "%s: lambda = %s mm (lambda/l = %s), a = %s mm (a/l = %s), periodicity %.2f, P = %.1f Pa -> %s\n"
      "  %s\n  wall %.1f s, %.3g grain-steps/s, %.0f active grains; outputs in %s/\n",
      scene.name.c_str(), f("wavelength_mm").c_str(), f("lambda_over_l").c_str(), f("amplitude_mm").c_str(),
      f("a_over_l").c_str(), j["periodicity"].get<double>(), j["pressure_Pa"].get<double>(),
      j["stable"].get<bool>() ? "stable" : "UNSTABLE (ripples)", j["reason"].get<std::string>().c_str(),
      j["wall_seconds"].get<double>(), j["grain_steps_per_second"].get<double>(),
      j["active_grains_mean"].get<double>(), out.c_str());
  if (j.contains("energy")) {
    const auto& e = j["energy"];
    auto num = [&](const char* k) { return e[k].is_null() ? std::nan("") : e[k].get<double>(); };
    std::printf(
        "  max overlap %.3g d; energy: drive work %.4g J + imposed-height work %.4g J + gravity work %.4g J = kinetic "
        "%.4g J + elastic %.4g J + dissipated %.4g J (contacts %.4g J, window %.3g J); balance error %.3g J = %.2g of "
        "the energy in\n",
        j["max_overlap_over_d"].get<double>(), num("drive_work_J"), num("imposed_work_J"), num("gravity_work_J"),
        num("delta_kinetic_J"),
        num("delta_elastic_J"), num("dissipated_residual_J"), num("dissipated_contacts_J"), num("window_loss_J"),
        num("balance_error_J"), num("relative_error"));
  }
}
}  // namespace

void add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* c = app.add_subcommand("run", "Drag the slider over the bed; write signals.csv, topography.csv, summary.json");
  c->add_option("scene", args->scene, "scene file (TOML)");
  c->add_option("--resume", args->resume,
                "continue an interrupted run from DIR/checkpoint.state (Ctrl-C or SIGTERM writes it)");
  c->add_option("--out,-o", args->out, "output folder (default: out/<scene name>)");
  c->add_option("--set", args->set, "override a scene key: section.key=value (repeatable)");
  c->add_option("--cache", args->cache, "bed cache folder (default: $SANDSLIDER_CACHE or ~/.cache/sandslider)");
  c->add_option("--gl", args->gl, "OpenGL backend of the frames: osmesa or egl (default: the scene's output.gl, osmesa)");
  c->add_flag("--quiet,-q", args->quiet, "no progress on stderr");
  c->add_flag("--overwrite", args->overwrite,
              "start a new run in a folder holding an interrupted run's checkpoint (its outputs are removed)");
  c->callback([args] { run_run(*args); });
}

}  // namespace ss::app
