// The shell's run control: step, run to, set, checkpoint save / load.
#include "app/shell_session.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace fs = std::filesystem;

namespace ss::app {

using namespace shell_detail;

// Runs exactly n drive steps (fewer when stopped or at the end of the track).
void Shell::Impl::run_steps(uint64_t n, const ProgressFn& progress) {
  World& w = ex->world();
  const uint64_t s0 = w.grains.step;
  ex->set_stop_flag(stop);
  ex->set_stop_at_step(drive_k + n);
  snap.reset();
  ExperimentResult r;
  try {
    r = ex->run(progress);
  } catch (const SimulationError& e) {
    dead = true;
    dead_reason = one_line(e.what());
    drive_k += w.grains.step - s0;
    throw;
  }
  ex->set_stop_at_step(UINT64_MAX);
  drive_k += w.grains.step - s0;
  if (!ex->interrupted()) {
    finished = true;
    summary = r.summary;
  }
}

// Drives for at most max_steps, until the travel reaches until_x_m; while a video is recorded,
// a frame is added every frames_every_mm of travel. Returns the steps done.
uint64_t Shell::Impl::drive(uint64_t max_steps, double until_x_m, const std::string& label) {
  World& w = ex->world();
  const uint64_t s_begin = w.grains.step;
  const double x_begin = ex->travel_m();
  const double v_dt = scene.drive.speed_m_s * w.dt();
  Progress p(label, opt.quiet);
  ProgressFn pf = [&](double, const std::string& status) {
    double f = -1;
    if (std::isfinite(until_x_m) && until_x_m > x_begin) f = (ex->travel_m() - x_begin) / (until_x_m - x_begin);
    else if (max_steps != UINT64_MAX && max_steps > 0) f = double(w.grains.step - s_begin) / double(max_steps);
    p.update(std::clamp(f, -1.0, 1.0), status);
  };
  uint64_t done = 0;
  while (done < max_steps && drive_k < drive_steps && !stopped()) {
    const double x = ex->travel_m();
    if (x >= until_x_m) break;
    double target = until_x_m;
    const bool frames = video && frames_every_m > 0;
    if (frames) target = std::min(target, next_video_x);
    uint64_t chunk = std::min(max_steps - done, drive_steps - drive_k);
    if (std::isfinite(target) && v_dt > 0) {
      const double est = std::ceil((target - x) / v_dt);
      if (est < double(chunk)) chunk = static_cast<uint64_t>(std::max(1.0, est));
    }
    run_steps(chunk, pf);
    done = w.grains.step - s_begin;
    if (frames && ex->travel_m() >= next_video_x) {
      add_video_frame();
      next_video_x = (std::floor(ex->travel_m() / frames_every_m) + 1.0) * frames_every_m;
    }
  }
  return done;
}

void Shell::Impl::after_drive(uint64_t s0) {
  const uint64_t s1 = ex->world().grains.step;
  say(fmt("step %llu -> %llu (+%llu): ", static_cast<unsigned long long>(s0), static_cast<unsigned long long>(s1),
          static_cast<unsigned long long>(s1 - s0)) +
      state_line());
  if (stopped()) say("interrupted: stopped at a step boundary");
  if (finished && drive_k >= drive_steps) {
    const auto& j = summary;
    say(fmt("the track is finished (run.distance_mm = %g): ", scene.run.distance_m / kMm) +
        (j.contains("stable") && j["reason"].is_string() ? j["reason"].get<std::string>() : std::string("")));
  }
  if (video) add_video_frame();
}

void Shell::Impl::cmd_step(const Words& a) {
  if (a.w.size() != 2) usage("step: usage: step N");
  const uint64_t n = count(a.w[1], "step", "step N");
  need_scene("step");
  ensure_built();
  if (drive_k >= drive_steps)
    bad(fmt("the track is finished (run.distance_mm = %g, %llu drive steps): nothing left to step",
            scene.run.distance_m / kMm, static_cast<unsigned long long>(drive_steps)));
  const uint64_t s0 = ex->world().grains.step;
  drive(n, std::numeric_limits<double>::infinity(), "step");
  after_drive(s0);
}

void Shell::Impl::cmd_run(const Words& a) {
  if (a.w.size() != 3 || a.w[1] != "to") usage("run: usage: run to X_mm");
  const double x_m = number(a.w[2], "run to", "run to X_mm") * kMm;
  need_loaded();
  if (kind == Kind::recording) {
    size_t k = rec->frames() - 1;
    for (size_t i = 0; i < rec->frames(); ++i)
      if (rec->info(i).travel_x_m >= x_m) {
        k = i;
        break;
      }
    show_frame(k);
    if (rec->info(k).travel_x_m < x_m) say(fmt("(the recording ends at x = %.3f mm)", rec->info(k).travel_x_m / kMm));
    return;
  }
  ensure_built();
  const double x = ex->travel_m();
  if (x >= x_m) {
    say(fmt("x = %.4f mm is already at or past %.4f mm: nothing to run", x / kMm, x_m / kMm));
    return;
  }
  if (drive_k >= drive_steps)
    bad(fmt("the track is finished (run.distance_mm = %g): nothing left to run", scene.run.distance_m / kMm));
  const uint64_t s0 = ex->world().grains.step;
  drive(UINT64_MAX, x_m, "run");
  after_drive(s0);
  if (ex->travel_m() < x_m && !stopped())
    say(fmt("the slider did not reach x = %.4f mm before the end of the track", x_m / kMm));
}

void Shell::Impl::cmd_set(const Words& a) {
  need_loaded();
  if (a.w.size() == 1) {
    std::string s;
    for (const auto& o : overrides) s += (s.empty() ? "" : " ") + o;
    say("overrides: " + (s.empty() ? std::string("(none)") : s));
    return;
  }
  std::string item = a.rest;
  const auto eq = item.find('=');
  if (eq == std::string::npos) usage("set: usage: set section.key=value (e.g. set slider.mass_g=0.02)");
  const std::string key = trim(item.substr(0, eq));
  item = key + "=" + trim(item.substr(eq + 1));
  std::vector<std::string> ov = overrides;
  ov.push_back(item);
  // validated as --set: unknown keys (with a suggestion), units, ranges, cross-checks
  const Scene s = parse_scene(scene_text, scene_file.empty() ? source : scene_file, ov);
  const bool output_key = key.rfind("output.", 0) == 0;
  if (!output_key) {
    if (kind == Kind::recording)
      bad("set " + key + ": a recording's physics is what was recorded; only output.* keys (layers, width_px, "
          "height_px, view_width_mm, fps, frames_every_mm) can change");
    if (built)
      bad("set " + key + ": cannot change after the bed is built (the world was made with it): `load " + source +
          "` again and set it before the first step");
  }
  if (video && (key == "output.width_px" || key == "output.height_px"))
    bad("set " + key + ": the image size cannot change while a video is recorded (`record stop` first)");
  overrides = ov;
  const Scene old = scene;
  scene = s;
  if (kind == Kind::recording) scene.name = old.name;
  if (key == "output.layers") {
    layers = std::set<std::string>(s.output.layers.begin(), s.output.layers.end());
    reset_averages();
  }
  if (key == "output.width_px") width = s.output.width_px;
  if (key == "output.height_px") height = s.output.height_px;
  if (key == "output.view_width_mm") {
    follow_w = s.output.view_width_m;
    cam_fixed = false;
  }
  if (key == "output.fps") fps = s.output.fps;
  if (key == "output.frames_every_mm") frames_every_m = s.output.frames_every_m;
  std::string note;
  if (key == "output.video" || key == "output.recording_every_mm")
    note = " (no effect in the shell: `record` makes videos)";
  say("set " + item + note);
}

void Shell::Impl::cmd_checkpoint(const Words& a) {
  const std::string use = "checkpoint save FILE | checkpoint load FILE";
  if (a.w.size() != 3 || (a.w[1] != "save" && a.w[1] != "load")) usage("checkpoint: usage: " + use);
  if (a.w[1] == "save") {
    need_scene("checkpoint save");
    ensure_built();
    const std::string path = out_path(a.w[2]);
    try {
      ex->save_checkpoint(path, {{"scene_file", scene_file},
                                 {"overrides", overrides},
                                 {"scene_text", scene_text},
                                 {"written_by", "sandslider shell"}});
    } catch (const StateFileError& e) {
      throw ShellError(kOutput, e.what());  // a file that cannot be written is an output error
    }
    say(fmt("saved %s: step %llu, ", path.c_str(), static_cast<unsigned long long>(ex->world().grains.step)) +
        state_line());
    return;
  }
  const std::string path = in_path(a.w[2]);
  if (!fs::exists(path)) bad(path + ": no such file");
  const nlohmann::json h = read_state_header(path);
  if (h.value("kind", std::string()) != "checkpoint")
    bad(path + ": not a run checkpoint (kind \"" + h.value("kind", std::string()) + "\")");
  if (!h.contains("scene_text") || !h["scene_text"].is_string())
    bad(path + ": the checkpoint holds no scene text (written by an older sandslider)");
  const std::string text = h["scene_text"];
  const std::string file = h.value("scene_file", path);
  const std::vector<std::string> ov = h.value("overrides", std::vector<std::string>());
  const Scene s = parse_scene(text, file, ov);
  nlohmann::json header;
  auto e = Experiment::resume(s, path, &header);
  const bool same_view = kind != Kind::none && scene_text == text;
  drop_source();
  kind = Kind::scene;
  source = file;
  scene = s;
  scene_text = text;
  scene_file = file;
  overrides = ov;
  ex = std::move(e);
  built = true;
  const auto& loop = header["experiment"]["loop"];
  drive_k = loop.value("k", uint64_t(0));
  drive_steps = loop.value("started", false) ? loop.value("steps", uint64_t(0)) : track_steps(s, ex->world().dt());
  finished = loop.value("started", false) && drive_k >= drive_steps;
  if (!same_view) reset_view();
  say(fmt("loaded %s: scene %s, step %llu, ", path.c_str(), scene.name.c_str(),
          static_cast<unsigned long long>(ex->world().grains.step)) +
      state_line());
  if (slider_contacts_unknown())
    say("(this checkpoint predates saved slider contacts: they are known again after the next step, until then "
        "forces and pick show none)");
}

}  // namespace ss::app
