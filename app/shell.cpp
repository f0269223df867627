// The inspection shell's session: what is loaded (a scene or a recording), its current frame, and
// the dispatch of a command line (docs/shell.md has the table and examples). The commands live in
// shell_run.cpp, shell_view.cpp, shell_inspect.cpp and shell_commands.cpp.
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

std::string Shell::Impl::out_path(const std::string& p) {
  fs::path f(p);
  if (f.is_relative() && !opt.out_dir.empty()) f = fs::path(opt.out_dir) / f;
  if (f.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(f.parent_path(), ec);
    if (ec) throw ShellError(kOutput, f.parent_path().string() + ": cannot create the folder (" + ec.message() + ")");
  }
  return f.string();
}

std::string Shell::Impl::in_path(const std::string& p) const {
  fs::path f(p);
  if (f.is_relative() && !opt.out_dir.empty() && fs::exists(fs::path(opt.out_dir) / f))
    return (fs::path(opt.out_dir) / f).string();
  return p;
}

void Shell::Impl::need_loaded() const {
  if (kind == Kind::none) bad("nothing is loaded: `load SCENE.toml` or `load RECORDING.ssrec` first");
}

void Shell::Impl::need_scene(const std::string& cmd) const {
  need_loaded();
  if (kind != Kind::scene)
    bad(cmd + " needs a scene; this session shows the recording " + source +
        " (frame N, next, previous, run to X move through it)");
}

void Shell::Impl::reset_view() {
  layers = std::set<std::string>(scene.output.layers.begin(), scene.output.layers.end());
  width = scene.output.width_px;
  height = scene.output.height_px;
  fps = scene.output.fps;
  frames_every_m = scene.output.frames_every_m;
  cam_fixed = false;
  follow_w = scene.output.view_width_m;
  follow_dx = 0;
  reset_averages();
}

void Shell::Impl::reset_averages() {
  averages = FrameAverages();
  averaged_key.clear();
}

void Shell::Impl::drop_source() {
  finish_video();
  ex.reset();
  rec.reset();
  snap.reset();
  built = dead = finished = false;
  dead_reason.clear();
  drive_k = drive_steps = 0;
  summary = nlohmann::json();
  frame_k = 0;
  overrides.clear();
  kind = Kind::none;
}

uint64_t Shell::Impl::track_steps(const Scene& s, double dt) {
  const double t_end = s.drive.speed_m_s > 0 ? s.run.distance_m / s.drive.speed_m_s : 0.0;
  return static_cast<uint64_t>(std::ceil(t_end / dt));
}

void Shell::Impl::ensure_built() {
  need_scene("this command");
  if (dead) bad("the simulation stopped (" + dead_reason + "): `load` the scene again or `checkpoint load` a checkpoint");
  if (built) return;
  auto e = std::make_unique<Experiment>(scene);  // SceneError without [slider]
  BedOptions bo;
  bo.cache_dir = opt.cache_dir;
  Progress p("bed", opt.quiet);
  e->prepare(bo, p.fn());
  ex = std::move(e);
  built = true;
  drive_k = 0;
  drive_steps = track_steps(scene, ex->world().dt());
  snap.reset();
  const BedInfo& b = ex->bed();
  say(fmt("built the bed: %zu grains on %zu floor grains, h0 = %.3f mm (%s); slider at rest, y0 = %.4f mm; dt = "
          "%.4g s; the track is %llu steps",
          b.grains, b.floor_grains, b.thickness_m / kMm, b.from_cache ? ("from the cache " + b.file).c_str() : "settled now",
          ex->y0() / kMm, ex->world().dt(), static_cast<unsigned long long>(drive_steps)));
}

double Shell::Impl::travel_m() const {
  if (kind == Kind::scene) return built ? ex->travel_m() : 0.0;
  if (kind == Kind::recording && rec) {
    const double x = rec->info(frame_k).travel_x_m;
    return x;
  }
  return kNaN;
}

const FrameSnapshot& Shell::Impl::frame() {
  if (!snap) {
    if (kind == Kind::scene) {
      ensure_built();
      snap = make_snapshot(ex->world(), &ex->slider());
      snap->travel_m = ex->travel_m();
    } else if (kind == Kind::recording) {
      snap = rec->read(frame_k);
    } else {
      need_loaded();
    }
  }
  return *snap;
}

std::string Shell::Impl::frame_key() const {
  if (kind == Kind::scene) return "s" + std::to_string(built ? ex->world().grains.step : 0);
  return "f" + std::to_string(frame_k);
}

std::string Shell::Impl::frame_line() {
  const FrameSnapshot& f = frame();
  std::string head;
  if (kind == Kind::recording)
    head = fmt("frame %zu of %zu", frame_k, rec->frames());
  else
    head = "current state";
  std::string s = head + fmt(": t = %.5f s, step %llu", f.time_s, static_cast<unsigned long long>(f.step));
  const double x = travel_m();
  if (std::isfinite(x)) s += fmt(", x = %.3f mm", x / kMm);
  s += fmt("; %zu grains, %zu contacts", f.grain_count(), f.contacts.size());
  if (f.has_tool)
    s += fmt("; slider at (%.3f, %.3f) mm, theta = %.3f deg", f.tool_x_m / kMm, f.tool_y_m / kMm,
             f.tool_theta_rad * 180.0 / M_PI);
  return s;
}

std::string Shell::Impl::state_line() {
  World& w = ex->world();
  const Slider& sl = ex->slider();
  return fmt("t = %.5f s, x = %.4f mm, y - y0 = %.4f mm, theta = %.3f deg, pull = %.4g N; drive step %llu of %llu",
             w.grains.time_s, ex->travel_m() / kMm, (sl.y - ex->y0()) / kMm, sl.theta * 180.0 / M_PI,
             sl.pull_force_N, static_cast<unsigned long long>(drive_k),
             static_cast<unsigned long long>(drive_steps));
}

void Shell::Impl::cmd_load(const Words& a) {
  if (a.w.size() != 2) usage("load: usage: load SCENE.toml | RECORDING.ssrec");
  load(a.w[1]);
}

void Shell::Impl::load(const std::string& path) {
  if (!fs::exists(path)) bad(path + ": no such file");
  if (fs::is_directory(path)) {
    const fs::path r = fs::path(path) / "recording.ssrec";
    if (fs::exists(r)) return load(r.string());
    bad(path + ": is a folder (give a scene .toml or a recording .ssrec)");
  }
  char magic[16] = {};
  {
    std::ifstream in(path, std::ios::binary);
    in.read(magic, sizeof magic);
  }
  const std::string m(magic, sizeof magic);
  if (m == "SANDSLIDER-STATE")
    bad(path + ": is a state file (bed or checkpoint), not a scene or recording: `checkpoint load " + path + "`");
  if (m == std::string("SANDSLIDER-REC\r\n", 16)) {
    auto r = std::make_unique<RecordingReader>(path);
    if (r->frames() == 0)
      bad(path + ": the recording has no readable frame" + (r->damaged() ? " (" + r->damage() + ")" : std::string()));
    // the scene it was recorded with, for the view and the friction coefficients
    Scene s;
    const auto& md = r->metadata();
    const std::string text = md.value("scene_text", std::string());
    std::vector<std::string> ov;
    if (md.contains("extra") && md["extra"].contains("overrides") && md["extra"]["overrides"].is_array())
      ov = md["extra"]["overrides"].get<std::vector<std::string>>();
    std::string warn;
    try {
      if (md.value("scene_text_format", std::string("toml")) == "toml") s = parse_scene(text, path, ov);
      else warn = "the recording's scene is not TOML: default view";
    } catch (const SceneError& e) {
      warn = std::string("the recording's scene does not load here (") + one_line(e.what()) + "): default view";
    }
    drop_source();
    kind = Kind::recording;
    source = path;
    rec = std::move(r);
    scene = s;
    scene.name = md.value("scene_name", s.name);
    scene_text = text;
    scene_file = path;
    overrides = ov;
    reset_view();
    const double x0 = rec->info(0).travel_x_m, x1 = rec->info(rec->frames() - 1).travel_x_m;
    say(fmt("recording %s: scene %s, %zu frames, x = %.3f .. %.3f mm, %s", path.c_str(), scene.name.c_str(),
            rec->frames(), x0 / kMm, x1 / kMm, rec->finished() ? "finished" : "unfinished (no end marker)"));
    if (rec->damaged()) say("warning: " + one_line(rec->damage()));
    if (!warn.empty()) say("warning: " + warn);
    say(frame_line());
    return;
  }
  const std::string text = file_text(path);
  Scene s = parse_scene(text, path, {});
  drop_source();
  kind = Kind::scene;
  source = path;
  scene = s;
  scene_text = text;
  scene_file = fs::absolute(path).string();
  reset_view();
  std::string d = fmt("scene %s (%s): d = %g mm, bed %g x %g mm", scene.name.c_str(), path.c_str(),
                      scene.grains.diameter_m / kMm, scene.bed.length_m / kMm, scene.bed.thickness_m / kMm);
  if (scene.slider.enabled)
    d += fmt(", slider l = %g mm, m = %g g, P = %.1f Pa, v = %g mm/s, track %g mm", scene.slider.length_m / kMm,
             scene.slider.mass_kg * 1e3, scene.pressure_Pa(), scene.drive.speed_m_s / kMm, scene.run.distance_m / kMm);
  else
    d += " (no [slider]: set a slider.* key to add one)";
  say(d);
  say("the bed is built at the first step, run, frame, pick, forces, save, record or checkpoint save; `set` keys before");
}

ShellStatus Shell::Impl::dispatch(const Words& a) {
  const std::string c = canonical(a.w[0]);
  if (c == "load") cmd_load(a);
  else if (c == "step") cmd_step(a);
  else if (c == "run") cmd_run(a);
  else if (c == "frame") cmd_frame(a);
  else if (c == "next") cmd_next(a, +1);
  else if (c == "previous") cmd_next(a, -1);
  else if (c == "layers" || c == "layer") cmd_layers(a);
  else if (c == "camera") cmd_camera(a);
  else if (c == "pick") cmd_pick(a);
  else if (c == "forces") cmd_forces(a);
  else if (c == "save") cmd_save(a);
  else if (c == "record") cmd_record(a);
  else if (c == "set") cmd_set(a);
  else if (c == "checkpoint") cmd_checkpoint(a);
  else if (c == "info") cmd_info(a);
  else if (c == "help") cmd_help(a);
  else if (c == "quit") {
    if (a.w.size() != 1) usage("quit: takes no argument");
    return ShellStatus::quit;
  } else {
    const std::string s = closest(c, all_names());
    usage("unknown command '" + a.w[0] + "'" + (s.empty() ? "" : " (did you mean " + s + "?)") + "; `help` lists the commands");
  }
  return ShellStatus::ok;
}

// ============================================================================================

Shell::Shell(std::ostream& out, ShellOptions opt) : impl_(std::make_unique<Impl>(out, std::move(opt))) {}
Shell::~Shell() {
  try {
    close();
  } catch (...) {
  }
}

void Shell::set_stop_flag(std::atomic<bool>* flag) { impl_->stop = flag; }
int Shell::last_exit_code() const { return impl_->last_code; }

void Shell::close() {
  try {
    impl_->finish_video();
  } catch (const std::exception& e) {
    impl_->say("error: " + one_line(e.what()));
  }
  impl_->out.flush();
}

ShellStatus Shell::execute(const std::string& line) {
  Impl& m = *impl_;
  ShellStatus st = ShellStatus::ok;
  auto fail_with = [&](int code, const std::string& msg) {
    m.last_code = code;
    m.say("error: " + one_line(msg));
    st = ShellStatus::error;
  };
  try {
    const Words a = split(line);
    if (!a.w.empty()) st = m.dispatch(a);
  } catch (const ShellError& e) {
    fail_with(e.code, e.what());
  } catch (const SceneError& e) {
    fail_with(kBadInput, e.what());
  } catch (const StateFileError& e) {
    fail_with(kBadInput, e.what());
  } catch (const RecordingError& e) {
    fail_with(kBadInput, e.what());
  } catch (const SimulationError& e) {
    m.dead = true;
    if (m.dead_reason.empty()) m.dead_reason = one_line(e.what());
    fail_with(kSimulation, std::string(e.what()) + " (the scene's state is lost: `load` it again or `checkpoint load`)");
  } catch (const ImageIoError& e) {
    fail_with(kOutput, e.what());
  } catch (const VideoError& e) {
    m.video.reset();
    fail_with(kOutput, e.what());
  } catch (const ExportError& e) {
    fail_with(kOutput, e.what());
  } catch (const BackendUnavailable& e) {
    fail_with(kOutput, std::string("no OpenGL context for rendering: ") + e.what());
  } catch (const std::exception& e) {
    fail_with(kBadInput, e.what());
  }
  m.out.flush();
  return st;
}

}  // namespace ss::app
