// The inspection shell's session and commands (docs/shell.md has the table and examples).
#include "app/shell.h"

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

#include "app/common.h"
#include "app/usage.h"
#include "physics/analysis/coarse_grain.h"
#include "physics/experiment/experiment.h"
#include "physics/io/export.h"
#include "physics/io/recording.h"
#include "physics/snapshot/snapshot_build.h"
#include "physics/io/state_io.h"
#include "render/image.h"
#include "render/renderer.h"
#include "render/video.h"

namespace fs = std::filesystem;

namespace ss::app {

namespace {

constexpr double kMm = 1e-3;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Every failure of a command: one line, and the exit code --strict leaves with.
struct ShellError : std::runtime_error {
  int code;
  ShellError(int c, const std::string& m) : std::runtime_error(m), code(c) {}
};
[[noreturn]] void usage(const std::string& m) { throw ShellError(kUsage, m); }
[[noreturn]] void bad(const std::string& m) { throw ShellError(kBadInput, m); }

std::string fmt(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* f, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

// The closest of `choices` to `typed` when it is close enough (a typo), else "".
std::string closest(const std::string& typed, const std::vector<std::string>& choices) {
  std::string best;
  size_t bd = std::numeric_limits<size_t>::max();
  for (const auto& c : choices) {
    size_t d = edit_distance(typed, c);
    if (c.rfind(typed, 0) == 0 && !typed.empty()) d = std::min<size_t>(d, 1);  // a prefix
    if (d < bd) bd = d, best = c;
  }
  return bd <= std::max<size_t>(2, typed.size() / 3) ? best : std::string();
}

// ---- the command table (help, suggestions, completion, docs/shell.md) ----

struct CommandDoc {
  std::string name, usage, summary;
};

const std::vector<CommandDoc>& command_docs() {
  static const std::vector<CommandDoc> docs = {
      {"load", "load SCENE.toml | RECORDING.ssrec",
       "open a scene (its bed is built at the first command that needs it) or a recording"},
      {"step", "step N", "scene: advance the drive by N time steps"},
      {"run", "run to X_mm",
       "scene: simulate until the slider has travelled X mm; recording: go to the first frame at x >= X mm"},
      {"frame", "frame [N]", "recording: show frame N (0-based; no N: the current one); scene: the current state"},
      {"next", "next", "recording: the next frame; scene: the current state"},
      {"previous", "previous", "recording: the previous frame; scene: the current state"},
      {"layers", "layers [on|off NAME...]",
       "list the render layers, or turn some on or off (grains slider forces heap speed streamlines "
       "slider_forces overlay)"},
      {"camera", "camera [follow W_mm [DX_mm] | fixed X0 X1 Y0 Y1]",
       "a view W mm wide following the slider (DX: offset of its centre), or a fixed box in mm fitted to the image"},
      {"pick", "pick X_mm Y_mm",
       "the grain or slider disk at (x, y): id, diameter, position, velocity, its contacts and their forces"},
      {"forces", "forces",
       "the frame's contact statistics: count, mean / percentiles / max of |F_n|, sliding contacts, "
       "coordination number"},
      {"save", "save png FILE | save csv FILE", "render the frame to a PNG, or write its contacts as CSV"},
      {"record", "record video FILE.mp4 [FRAMES] | record start FILE.mp4 | record stop",
       "an MP4 of FRAMES (recording: a:b[:step] or a count from the current frame; scene: N frames "
       "every output.frames_every_mm), or of every frame shown between start and stop"},
      {"set", "set section.key=value",
       "change a scene key (validated as --set); after the bed is built only output.* keys can change"},
      {"checkpoint", "checkpoint save FILE | checkpoint load FILE",
       "save the scene's whole state, or continue from a checkpoint (bitwise, also one written by `run`)"},
      {"info", "info", "what is loaded, the state (step, time, travel, state hash), the view and the video"},
      {"help", "help [COMMAND]", "the commands, or one command's usage"},
      {"quit", "quit", "end the session (also exit, Ctrl-D)"},
  };
  return docs;
}

const CommandDoc* find_doc(const std::string& name) {
  for (const auto& d : command_docs())
    if (d.name == name) return &d;
  return nullptr;
}

std::vector<std::string> all_names() {
  std::vector<std::string> v;
  for (const auto& d : command_docs()) v.push_back(d.name);
  return v;
}

std::string canonical(const std::string& w) {
  if (w == "exit" || w == "q") return "quit";
  if (w == "prev") return "previous";
  if (w == "?") return "help";
  return w;
}

// ---- the words of a line ----

struct Words {
  std::vector<std::string> w;
  std::string rest;  // the raw text after the first word (comment removed), trimmed
};

// Splits on blanks; "..." and '...' quote (for paths with spaces). A '#' at the start of a word
// begins a comment.
Words split(const std::string& line) {
  Words out;
  std::string cur;
  bool in_word = false;
  char quote = 0;
  size_t end = line.size();
  size_t first_end = std::string::npos;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quote) {
      if (c == quote) quote = 0;
      else cur += c;
      continue;
    }
    if (c == '#' && !in_word) {
      end = i;
      break;
    }
    if (std::isspace(static_cast<unsigned char>(c))) {
      if (in_word) {
        out.w.push_back(cur);
        cur.clear();
        in_word = false;
        if (out.w.size() == 1) first_end = i;
      }
      continue;
    }
    in_word = true;
    if (c == '"' || c == '\'') quote = c;
    else cur += c;
  }
  if (quote) usage(std::string("unterminated ") + quote + " quote");
  if (in_word) {
    out.w.push_back(cur);
    if (out.w.size() == 1) first_end = end;
  }
  if (first_end != std::string::npos && first_end < end) out.rest = trim(line.substr(first_end, end - first_end));
  return out;
}

// A number, optionally followed by a unit word stuck to it ("12", "12mm", "12.5 mm" as two words is
// not accepted: one word each).
double number(const std::string& w, const std::string& what, const std::string& use, const char* unit = "mm") {
  std::string t = w;
  if (unit && t.size() > std::strlen(unit) && t.compare(t.size() - std::strlen(unit), std::string::npos, unit) == 0)
    t = t.substr(0, t.size() - std::strlen(unit));
  char* endp = nullptr;
  const double v = std::strtod(t.c_str(), &endp);
  if (t.empty() || endp != t.c_str() + t.size() || !std::isfinite(v))
    usage(what + ": '" + w + "' is not a number (usage: " + use + ")");
  return v;
}

uint64_t count(const std::string& w, const std::string& what, const std::string& use) {
  if (w.empty() || w.find_first_not_of("0123456789") != std::string::npos || w.size() > 18)
    usage(what + ": '" + w + "' is not a whole number >= 0 (usage: " + use + ")");
  return std::stoull(w);
}

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) bad(path + ": cannot read (" + std::strerror(errno) + ")");
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string join(const std::set<std::string>& s) {
  std::string r;
  for (const auto& x : s) r += (r.empty() ? "" : " ") + x;
  return r.empty() ? "(none)" : r;
}

// nearest-rank percentile of sorted values
double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return kNaN;
  size_t k = static_cast<size_t>(std::ceil(p / 100.0 * double(sorted.size())));
  k = std::clamp<size_t>(k, 1, sorted.size());
  return sorted[k - 1];
}

}  // namespace

// ============================================================================================

struct Shell::Impl {
  std::ostream& out;
  ShellOptions opt;
  std::atomic<bool>* stop = nullptr;
  int last_code = 0;

  enum class Kind { none, scene, recording } kind = Kind::none;
  std::string source;  // what was loaded (path as given)

  // the scene (also for a recording: parsed from its metadata, for the view and friction)
  Scene scene;
  std::string scene_text, scene_file;
  std::vector<std::string> overrides;
  // a scene's experiment
  std::unique_ptr<Experiment> ex;
  bool built = false, dead = false, finished = false;
  std::string dead_reason;
  uint64_t drive_k = 0, drive_steps = 0;
  nlohmann::json summary;
  // Checkpoints hold the slider's contact list; only a state saved before they did loads
  // without it (Slider::contacts_known), until the next step.
  bool slider_contacts_unknown() const { return ex && !ex->slider().contacts_known(); }
  // a recording
  std::unique_ptr<RecordingReader> rec;
  size_t frame_k = 0;

  std::optional<FrameSnapshot> snap;  // the current frame, built on demand

  // the view
  std::set<std::string> layers;
  int width = 1280, height = 720;
  double fps = 30, frames_every_m = 0;
  bool cam_fixed = false;
  double follow_w = 0.06, follow_dx = 0;
  double box[4] = {0, 0, 0, 0};  // fixed: x0 x1 y0 y1 [m]
  Renderer renderer;
  Image image;
  std::unique_ptr<FlowField> flow;
  SliderForceProfile slider_avg;
  std::string averaged_key;  // the frame last added to the averages

  // the video being recorded (record start .. stop)
  std::unique_ptr<VideoWriter> video;
  std::string video_last_key;
  double next_video_x = kNaN;

  Impl(std::ostream& o, ShellOptions op) : out(o), opt(std::move(op)) {}

  void say(const std::string& s) { out << s << "\n"; }
  bool stopped() const { return stop && stop->load(); }

  // ---------------------------------------------------------------- paths
  std::string out_path(const std::string& p) {
    fs::path f(p);
    if (f.is_relative() && !opt.out_dir.empty()) f = fs::path(opt.out_dir) / f;
    if (f.has_parent_path()) {
      std::error_code ec;
      fs::create_directories(f.parent_path(), ec);
      if (ec) throw ShellError(kOutput, f.parent_path().string() + ": cannot create the folder (" + ec.message() + ")");
    }
    return f.string();
  }
  std::string in_path(const std::string& p) const {
    fs::path f(p);
    if (f.is_relative() && !opt.out_dir.empty() && fs::exists(fs::path(opt.out_dir) / f))
      return (fs::path(opt.out_dir) / f).string();
    return p;
  }

  // ---------------------------------------------------------------- state
  void need_loaded() const {
    if (kind == Kind::none) bad("nothing is loaded: `load SCENE.toml` or `load RECORDING.ssrec` first");
  }
  void need_scene(const std::string& cmd) const {
    need_loaded();
    if (kind != Kind::scene)
      bad(cmd + " needs a scene; this session shows the recording " + source +
          " (frame N, next, previous, run to X move through it)");
  }

  void reset_view() {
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
  void reset_averages() {
    flow.reset();
    slider_avg.clear();
    averaged_key.clear();
  }

  void drop_source() {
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

  static uint64_t track_steps(const Scene& s, double dt) {
    const double t_end = s.drive.speed_m_s > 0 ? s.run.distance_m / s.drive.speed_m_s : 0.0;
    return static_cast<uint64_t>(std::ceil(t_end / dt));
  }

  void ensure_built() {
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

  double travel_m() const {
    if (kind == Kind::scene) return built ? ex->travel_m() : 0.0;
    if (kind == Kind::recording && rec) {
      const double x = rec->info(frame_k).travel_x_m;
      return x;
    }
    return kNaN;
  }

  const FrameSnapshot& frame() {
    if (!snap) {
      if (kind == Kind::scene) {
        ensure_built();
        snap = make_snapshot(ex->world(), &ex->slider());
      } else if (kind == Kind::recording) {
        snap = rec->read(frame_k);
      } else {
        need_loaded();
      }
    }
    return *snap;
  }
  std::string frame_key() const {
    if (kind == Kind::scene) return "s" + std::to_string(built ? ex->world().grains.step : 0);
    return "f" + std::to_string(frame_k);
  }

  std::string frame_line() {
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
    if (f.has_slider)
      s += fmt("; slider at (%.3f, %.3f) mm, theta = %.3f deg", f.slider_x_m / kMm, f.slider_y_m / kMm,
               f.slider_theta_rad * 180.0 / M_PI);
    return s;
  }

  std::string state_line() {
    World& w = ex->world();
    const Slider& sl = ex->slider();
    return fmt("t = %.5f s, x = %.4f mm, y - y0 = %.4f mm, theta = %.3f deg, pull = %.4g N; drive step %llu of %llu",
               w.grains.time_s, ex->travel_m() / kMm, (sl.y - ex->y0()) / kMm, sl.theta * 180.0 / M_PI,
               sl.pull_force_N, static_cast<unsigned long long>(drive_k),
               static_cast<unsigned long long>(drive_steps));
  }

  // ---------------------------------------------------------------- stepping
  // Runs exactly n drive steps (fewer when stopped or at the end of the track).
  void run_steps(uint64_t n, const ProgressFn& progress) {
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
  uint64_t drive(uint64_t max_steps, double until_x_m, const std::string& label) {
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

  void after_drive(uint64_t s0) {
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

  // ---------------------------------------------------------------- rendering
  RenderOptions render_options() const {
    RenderOptions o;
    o.layers = layers;
    o.width = width;
    o.height = height;
    if (cam_fixed) {
      const double aspect = double(height) / double(width);
      const double wv = std::max(box[1] - box[0], (box[3] - box[2]) / aspect), hv = wv * aspect;
      o.camera = Camera::fixed(0.5 * (box[0] + box[1]) - 0.5 * wv, 0.5 * (box[2] + box[3]) - 0.5 * hv, wv);
    } else {
      o.camera = Camera::follow(follow_w, follow_dx);
    }
    o.validate();
    return o;
  }

  FrameLayout render_current() {
    const FrameSnapshot& f = frame();
    const RenderOptions o = render_options();
    const std::string key = frame_key();
    if (key != averaged_key) {
      if (layers.count("streamlines")) {
        if (!flow) {
          FlowFieldParams fp;
          const Scene& s = scene;
          fp.x_min_m = -0.55 * follow_w;
          fp.x_max_m = 0.55 * follow_w;
          fp.y_min_m = 0.0;
          fp.y_max_m = s.bed.floor_diameter_ratio * s.grains.diameter_m + 2.0 * s.bed.thickness_m;
          fp.cell_m = 0.5 * s.grains.diameter_m;
          fp.kernel_width_m = 0.5 * s.grains.diameter_m;
          flow = std::make_unique<FlowField>(fp);
        }
        flow->accumulate(f);
      }
      if (layers.count("slider_forces")) slider_avg.accumulate(f);
      averaged_key = key;
    }
    FrameLayout layout;
    renderer.render_into(image, f, o, flow.get(), &slider_avg, &layout);
    image.set_text("scene", scene.name);
    image.set_text("time_s", std::to_string(f.time_s));
    const double x = travel_m();
    if (std::isfinite(x)) image.set_text("x_mm", std::to_string(x / kMm));
    image.set_text("version", SANDSLIDER_VERSION);
    image.set_text("layers", join(layers));
    image.set_text("source", source);
    return layout;
  }

  void add_video_frame() {
    if (!video) return;
    const std::string key = frame_key();
    if (key == video_last_key) return;
    render_current();
    video->add(image);
    video_last_key = key;
  }

  void finish_video() {
    if (!video) return;
    auto v = std::move(video);
    video_last_key.clear();
    if (v->frames() == 0) {
      v->abort();
      say("video " + v->path() + " dropped: no frame was recorded");
      return;
    }
    v->finish();
    say(fmt("wrote %s: %d frames, %dx%d px, %g fps (%.2f s)", v->path().c_str(), v->frames(), width, height, fps,
            v->frames() / fps));
  }

  void open_video(const std::string& file) {
    if (video) bad("a video is being recorded (" + video->path() + "): `record stop` first");
    if (width % 2 || height % 2)
      bad(fmt("the image is %dx%d px: a video needs even sizes (set output.width_px / output.height_px)", width,
              height));
    const std::string path = out_path(file);
    VideoOptions vo;
    vo.preset = "veryfast";
    video = std::make_unique<VideoWriter>(path, width, height, fps, vo);
    video_last_key.clear();
  }

  // ================================================================ commands
  void cmd_load(const Words& a) {
    if (a.w.size() != 2) usage("load: usage: load SCENE.toml | RECORDING.ssrec");
    load(a.w[1]);
  }

  void load(const std::string& path) {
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

  void cmd_step(const Words& a) {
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

  void cmd_run(const Words& a) {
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

  void show_frame(size_t k) {
    frame_k = k;
    snap.reset();
    say(frame_line());
    if (video) add_video_frame();
  }

  void scene_frame_note(const std::string& cmd) {
    say(frame_line());
    if (cmd != "frame") say("(a scene has one frame, its current state: step N or run to X advance it)");
  }

  void cmd_frame(const Words& a) {
    if (a.w.size() > 2) usage("frame: usage: frame [N]");
    need_loaded();
    if (kind == Kind::scene) {
      if (a.w.size() == 2) (void)count(a.w[1], "frame", "frame [N]");
      scene_frame_note(a.w.size() == 2 ? "frame N" : "frame");
      return;
    }
    if (a.w.size() == 1) {
      say(frame_line());
      return;
    }
    const uint64_t k = count(a.w[1], "frame", "frame [N]");
    if (k >= rec->frames()) bad(fmt("frame %llu: the recording has frames 0 .. %zu", static_cast<unsigned long long>(k), rec->frames() - 1));
    show_frame(k);
  }

  void cmd_next(const Words& a, int dir) {
    const char* name = dir > 0 ? "next" : "previous";
    if (a.w.size() != 1) usage(std::string(name) + ": takes no argument (frame N goes to frame N)");
    need_loaded();
    if (kind == Kind::scene) return scene_frame_note(name);
    if (dir > 0 && frame_k + 1 >= rec->frames()) bad(fmt("next: frame %zu is the last one", frame_k));
    if (dir < 0 && frame_k == 0) bad("previous: frame 0 is the first one");
    show_frame(dir > 0 ? frame_k + 1 : frame_k - 1);
  }

  void cmd_layers(const Words& a) {
    need_loaded();
    std::vector<std::string> names(layer_names().begin(), layer_names().end());
    if (a.w.size() == 1) {
      std::set<std::string> off;
      for (const auto& n : names)
        if (!layers.count(n)) off.insert(n);
      say("layers on: " + join(layers) + "; off: " + join(off));
      return;
    }
    const std::string& mode = a.w[1];
    if ((mode != "on" && mode != "off") || a.w.size() < 3)
      usage("layers: usage: layers [on|off NAME...] (layers: grains slider forces heap speed streamlines slider_forces overlay)");
    for (size_t i = 2; i < a.w.size(); ++i)
      if (!layer_names().count(a.w[i])) {
        const std::string c = closest(a.w[i], names);
        bad("layers: unknown layer '" + a.w[i] + "'" + (c.empty() ? "" : " (did you mean " + c + "?)") +
            "; layers: grains slider forces heap speed streamlines slider_forces overlay");
      }
    for (size_t i = 2; i < a.w.size(); ++i) {
      if (mode == "on") layers.insert(a.w[i]);
      else layers.erase(a.w[i]);
      if (a.w[i] == "streamlines" || a.w[i] == "slider_forces") reset_averages();
    }
    say("layers on: " + join(layers));
  }

  std::string camera_text() const {
    if (cam_fixed) {
      const RenderOptions o = render_options();
      const double h = o.camera.width_m * height / width;
      return fmt("camera fixed: x %.3f .. %.3f mm, y %.3f .. %.3f mm (asked x %.3f .. %.3f, y %.3f .. %.3f, fitted to %dx%d px)",
                 o.camera.x0_m / kMm, (o.camera.x0_m + o.camera.width_m) / kMm, o.camera.y0_m / kMm,
                 (o.camera.y0_m + h) / kMm, box[0] / kMm, box[1] / kMm, box[2] / kMm, box[3] / kMm, width, height);
    }
    return fmt("camera follow: %.3f mm wide, centred %+.3f mm from the slider, %dx%d px", follow_w / kMm,
               follow_dx / kMm, width, height);
  }

  void cmd_camera(const Words& a) {
    need_loaded();
    const std::string use = "camera follow W_mm [DX_mm] | camera fixed X0 X1 Y0 Y1";
    if (a.w.size() == 1) return say(camera_text());
    if (a.w[1] == "follow") {
      if (a.w.size() < 3 || a.w.size() > 4) usage("camera: usage: " + use);
      const double wv = number(a.w[2], "camera follow", use) * kMm;
      const double dx = a.w.size() == 4 ? number(a.w[3], "camera follow", use) * kMm : 0.0;
      if (!(wv > 0)) bad("camera follow: the width must be > 0 mm, got " + a.w[2]);
      cam_fixed = false;
      follow_w = wv;
      follow_dx = dx;
    } else if (a.w[1] == "fixed") {
      if (a.w.size() != 6) usage("camera: usage: " + use);
      double v[4];
      for (int i = 0; i < 4; ++i) v[i] = number(a.w[2 + i], "camera fixed", use) * kMm;
      if (!(v[1] > v[0]) || !(v[3] > v[2]))
        bad(fmt("camera fixed: needs X1 > X0 and Y1 > Y0, got x %s .. %s, y %s .. %s", a.w[2].c_str(), a.w[3].c_str(),
                a.w[4].c_str(), a.w[5].c_str()));
      cam_fixed = true;
      std::copy(v, v + 4, box);
    } else {
      const std::string c = closest(a.w[1], {"follow", "fixed"});
      usage("camera: unknown mode '" + a.w[1] + "'" + (c.empty() ? "" : " (did you mean " + c + "?)") + "; usage: " + use);
    }
    say(camera_text());
  }

  void cmd_pick(const Words& a) {
    const std::string use = "pick X_mm Y_mm";
    if (a.w.size() != 3) usage("pick: usage: " + use);
    const double px = number(a.w[1], "pick", use) * kMm, py = number(a.w[2], "pick", use) * kMm;
    need_loaded();
    const FrameSnapshot& f = frame();
    // the disk that contains the point; where two overlap, the one whose centre is closer
    int best = 0;  // 0 = none; grain i as i + 1, slider disk k as -1 - k
    double bd = std::numeric_limits<double>::infinity();
    int nearest = 0;
    double nd = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < f.grain_count(); ++i) {
      const double d = std::hypot(f.x_m[i] - px, f.y_m[i] - py);
      if (d <= f.r_m[i] && d < bd) bd = d, best = int(i) + 1;
      if (d - f.r_m[i] < nd) nd = d - f.r_m[i], nearest = int(i) + 1;
    }
    for (size_t k = 0; k < f.slider_disks.size(); ++k) {
      const auto& s = f.slider_disks[k];
      const double d = std::hypot(s.x_m - px, s.y_m - py);
      if (d <= s.r_m && d < bd) bd = d, best = -1 - int(k);
      if (d - s.r_m < nd) nd = d - s.r_m, nearest = -1 - int(k);
    }
    auto name = [](int id) { return id > 0 ? fmt("grain %d", id - 1) : fmt("slider disk %d", -1 - id); };
    if (best == 0) {
      std::string s = fmt("nothing at (%.4f, %.4f) mm", px / kMm, py / kMm);
      if (nearest != 0) s += "; the nearest is " + name(nearest) + fmt(", %.4f mm away (edge to point)", nd / kMm);
      say(s);
      return;
    }
    if (best > 0) {
      const size_t i = size_t(best - 1);
      say(fmt("grain %zu (%s%s): d = %.4f mm, centre (%.5f, %.5f) mm, v = (%.4f, %.4f) mm/s, omega = %.4g rad/s", i,
              f.fixed[i] ? "fixed floor grain" : "mobile",
              f.fixed[i] ? "" : (f.active[i] ? ", active" : ", frozen outside the window"), 2 * f.r_m[i] / kMm,
              f.x_m[i] / kMm, f.y_m[i] / kMm, f.vx_m_s[i] / kMm, f.vy_m_s[i] / kMm, f.omega_rad_s[i]));
    } else {
      const size_t k = size_t(-1 - best);
      const auto& s = f.slider_disks[k];
      say(fmt("slider disk %zu of %zu: d = %.4f mm, centre (%.5f, %.5f) mm; slider v = (%.4f, %.4f) mm/s, omega = "
              "%.4g rad/s; grains on the disk: F = (%.6e, %.6e) N",
              k, f.slider_disks.size(), 2 * s.r_m / kMm, s.x_m / kMm, s.y_m / kMm, f.slider_vx_m_s / kMm,
              f.slider_vy_m_s / kMm, f.slider_omega_rad_s, s.fx_N, s.fy_N));
    }
    // its contacts, as the force of the other body on the picked one: F = fn n + ft t, n from the
    // other to the picked one, t = n turned +90 deg (for j the snapshot's n flips, fn and ft stay)
    const int32_t me = best > 0 ? best - 1 : best;
    std::vector<std::string> rows;
    double sx = 0, sy = 0;
    for (const auto& c : f.contacts) {
      int other;
      double nx, ny;
      if (best > 0 && c.i == me) other = c.j, nx = c.nx, ny = c.ny;
      else if (c.j == me) other = c.i, nx = -c.nx, ny = -c.ny;
      else continue;
      const double fx = c.fn_N * nx - c.ft_N * ny, fy = c.fn_N * ny + c.ft_N * nx;
      sx += fx;
      sy += fy;
      const std::string on = other >= 0 ? fmt("grain %d", other) : fmt("slider disk %d", -1 - other);
      rows.push_back(fmt("    %-16s %13.6e %13.6e   (%+.4f, %+.4f)", on.c_str(), c.fn_N, c.ft_N, nx, ny));
    }
    if (kind == Kind::scene && slider_contacts_unknown() && f.has_slider)
      say("  (grain-slider contacts unknown until the next step: the checkpoint predates their saving)");
    if (rows.empty()) {
      say("  no contact");
      return;
    }
    say(fmt("  %zu contact%s (force on it from each: F = F_n n + F_t t, n from the other body to it, t = n turned +90 deg):",
            rows.size(), rows.size() == 1 ? "" : "s"));
    say(fmt("    %-16s %13s %13s   %s", "with", "F_n [N]", "F_t [N]", "n"));
    for (const auto& r : rows) say(r);
    std::string weight;
    if (best > 0) {
      // a disk of thickness d: m = rho d pi r^2 (World's g)
      const double r = f.r_m[size_t(best - 1)];
      weight = fmt("; its weight m g = %.6e N", scene.grains.density_kg_m3 * scene.grains.diameter_m * M_PI * r * r * 9.81);
    }
    say(fmt("  sum of the contact forces: (%.6e, %.6e) N", sx, sy) + weight);
  }

  void cmd_forces(const Words& a) {
    if (a.w.size() != 1) usage("forces: takes no argument");
    need_loaded();
    const FrameSnapshot& f = frame();
    std::vector<double> fn;
    size_t gg = 0, gs = 0, sliding = 0;
    double ratio_sum = 0;
    size_t ratio_n = 0;
    const double mu_g = scene.contact.friction, mu_s = scene.slider.friction;
    std::vector<int> z(f.grain_count(), 0);
    size_t imax = 0;
    for (size_t q = 0; q < f.contacts.size(); ++q) {
      const auto& c = f.contacts[q];
      fn.push_back(std::fabs(c.fn_N));
      if (fn.back() > fn[imax]) imax = q;
      const bool slider = c.j < 0;
      (slider ? gs : gg)++;
      if (c.fn_N > 0) {
        ratio_sum += std::fabs(c.ft_N) / c.fn_N;
        ++ratio_n;
        if (std::fabs(c.ft_N) >= 0.999 * (slider ? mu_s : mu_g) * c.fn_N) ++sliding;
      }
      if (c.i >= 0 && size_t(c.i) < z.size()) ++z[size_t(c.i)];
      if (c.j >= 0 && size_t(c.j) < z.size()) ++z[size_t(c.j)];
    }
    size_t act = 0, rattlers = 0, zsum = 0;
    for (size_t i = 0; i < f.grain_count(); ++i)
      if (!f.fixed[i] && f.active[i]) {
        ++act;
        zsum += size_t(z[i]);
        if (z[i] == 0) ++rattlers;
      }
    std::string head = kind == Kind::recording ? fmt("frame %zu", frame_k) : std::string("current state");
    say(head + fmt(": %zu contacts (%zu grain-grain incl. floor, %zu grain-slider) among %zu grains (%zu mobile and active)",
                   f.contacts.size(), gg, gs, f.grain_count(), act) +
        (kind == Kind::scene && slider_contacts_unknown() ? " (grain-slider contacts unknown until the next step)" : ""));
    if (fn.empty()) return;
    double mean = 0;
    for (double v : fn) mean += v;
    mean /= double(fn.size());
    std::vector<double> sorted = fn;
    std::sort(sorted.begin(), sorted.end());
    const auto& cm = f.contacts[imax];
    const std::string other = cm.j >= 0 ? fmt("grain %d", cm.j) : fmt("slider disk %d", -1 - cm.j);
    // where that contact is: c_i - (r_i - overlap / 2) n
    std::string at;
    if (cm.i >= 0 && size_t(cm.i) < f.grain_count()) {
      const size_t i = size_t(cm.i);
      double xj = 0, yj = 0, rj = 0;
      bool ok = false;
      if (cm.j >= 0 && size_t(cm.j) < f.grain_count()) {
        xj = f.x_m[size_t(cm.j)], yj = f.y_m[size_t(cm.j)], rj = f.r_m[size_t(cm.j)], ok = true;
      } else if (cm.j < 0 && size_t(-1 - cm.j) < f.slider_disks.size()) {
        const auto& dk = f.slider_disks[size_t(-1 - cm.j)];
        xj = dk.x_m, yj = dk.y_m, rj = dk.r_m, ok = true;
      }
      if (ok) {
        const double overlap = f.r_m[i] + rj - std::hypot(f.x_m[i] - xj, f.y_m[i] - yj);
        const double k = f.r_m[i] - 0.5 * overlap;
        at = fmt(", at (%.3f, %.3f) mm", (f.x_m[i] - k * cm.nx) / kMm, (f.y_m[i] - k * cm.ny) / kMm);
      }
    }
    say(fmt("|F_n| [N]: mean %.4e, median %.4e, p90 %.4e, p99 %.4e, max %.4e (grain %d - %s%s)", mean,
            percentile(sorted, 50), percentile(sorted, 90), percentile(sorted, 99), sorted.back(), cm.i, other.c_str(),
            at.c_str()));
    say(fmt("|F_t|/F_n: mean %.3f; sliding (|F_t| >= 0.999 mu F_n, mu = %g grains, %g slider): %zu (%.1f %%)",
            ratio_n ? ratio_sum / double(ratio_n) : 0.0, mu_g, mu_s, sliding,
            100.0 * double(sliding) / double(fn.size())));
    if (act)
      say(fmt("coordination number Z = %.3f (contacts per mobile active grain, floor and slider included); %zu "
              "rattlers (no contact, %.1f %%)",
              double(zsum) / double(act), rattlers, 100.0 * double(rattlers) / double(act)));
  }

  void cmd_save(const Words& a) {
    const std::string use = "save png FILE | save csv FILE";
    if (a.w.size() != 3 || (a.w[1] != "png" && a.w[1] != "csv")) usage("save: usage: " + use);
    need_loaded();
    const std::string path = out_path(a.w[2]);
    if (a.w[1] == "csv") {
      const FrameSnapshot& f = frame();
      write_contacts_csv_file(path, f);
      say(fmt("wrote %s: %zu contacts", path.c_str(), f.contacts.size()));
      return;
    }
    const FrameLayout l = render_current();
    write_png(path, image);
    say(fmt("wrote %s: %dx%d px, layers %s, %zu force chains drawn, view x %.3f .. %.3f mm", path.c_str(), image.width,
            image.height, join(layers).c_str(), l.chains_drawn, l.view_x0_m / kMm, (l.view_x0_m + l.view_width_m) / kMm));
  }

  void cmd_record(const Words& a) {
    const std::string use = "record video FILE.mp4 [FRAMES] | record start FILE.mp4 | record stop";
    if (a.w.size() == 1) {
      say(video ? fmt("recording %s: %d frames so far", video->path().c_str(), video->frames()) : "no video is being recorded");
      return;
    }
    const std::string& sub = a.w[1];
    if (sub == "stop") {
      if (a.w.size() != 2) usage("record: usage: " + use);
      if (!video) bad("record stop: no video is being recorded (record start FILE.mp4)");
      finish_video();
      return;
    }
    if (sub == "start") {
      if (a.w.size() != 3) usage("record: usage: " + use);
      need_loaded();
      if (kind == Kind::scene) ensure_built();
      open_video(a.w[2]);
      add_video_frame();
      if (kind == Kind::scene && frames_every_m > 0)
        next_video_x = (std::floor(ex->travel_m() / frames_every_m) + 1.0) * frames_every_m;
      say("recording " + video->path() + ": every frame shown until `record stop`" +
          (kind == Kind::scene ? (frames_every_m > 0 ? fmt(" (and one every %g mm of travel)", frames_every_m / kMm)
                                                     : std::string(" (one after each step / run)"))
                               : std::string()));
      return;
    }
    if (sub != "video") {
      const std::string c = closest(sub, {"video", "start", "stop"});
      usage("record: unknown '" + sub + "'" + (c.empty() ? "" : " (did you mean " + c + "?)") + "; usage: " + use);
    }
    if (a.w.size() < 3 || a.w.size() > 4) usage("record: usage: " + use);
    need_loaded();
    if (kind == Kind::recording) {
      size_t first = frame_k, last = rec->frames(), stride = 1;
      if (a.w.size() == 4) {
        const std::string& spec = a.w[3];
        if (spec.find(':') == std::string::npos) {
          const uint64_t n = count(spec, "record video", "record video FILE.mp4 [N | a:b[:step]]");
          last = std::min<uint64_t>(rec->frames(), frame_k + n);
        } else {
          std::vector<std::string> p;
          std::stringstream ss(spec);
          std::string part;
          while (std::getline(ss, part, ':')) p.push_back(part);
          if (spec.back() == ':') p.push_back("");
          if (p.size() < 2 || p.size() > 3) usage("record video: bad frame range '" + spec + "' (a:b or a:b:step)");
          const std::string u = "record video FILE.mp4 [N | a:b[:step]]";
          first = p[0].empty() ? 0 : count(p[0], "record video", u);
          last = p[1].empty() ? rec->frames() : std::min<uint64_t>(rec->frames(), count(p[1], "record video", u));
          stride = p.size() == 3 && !p[2].empty() ? count(p[2], "record video", u) : 1;
          if (stride == 0) bad("record video: the step of '" + spec + "' must be >= 1");
        }
      }
      if (first >= last) bad(fmt("record video: no frame in %zu .. %zu (the recording has frames 0 .. %zu)", first, last, rec->frames() - 1));
      open_video(a.w[2]);
      for (size_t k = first; k < last && !stopped(); k += stride) {
        frame_k = k;
        snap.reset();
        add_video_frame();
      }
      say(fmt("frames %zu .. %zu step %zu; now at frame %zu", first, last - 1, stride, frame_k));
      finish_video();
      return;
    }
    if (a.w.size() != 4) bad("record video: a scene needs the number of frames: record video FILE.mp4 N");
    const uint64_t n = count(a.w[3], "record video", "record video FILE.mp4 N");
    if (n == 0) bad("record video: N must be >= 1");
    ensure_built();
    const double every = frames_every_m > 0 ? frames_every_m : 1.0 * kMm;
    open_video(a.w[2]);
    const uint64_t s0 = ex->world().grains.step;
    const double x0 = ex->travel_m();
    add_video_frame();
    uint64_t made = 1;
    const double keep_every = frames_every_m;
    frames_every_m = 0;  // the frames are placed here, not by drive()
    try {
      for (uint64_t i = 1; i < n && drive_k < drive_steps && !stopped(); ++i) {
        drive(UINT64_MAX, x0 + double(i) * every, "record");
        add_video_frame();
        ++made;
      }
    } catch (...) {
      frames_every_m = keep_every;
      throw;
    }
    frames_every_m = keep_every;
    say(fmt("%llu frames, one every %g mm of travel%s; step %llu -> %llu: ", static_cast<unsigned long long>(made),
            every / kMm, frames_every_m > 0 ? "" : " (output.frames_every_mm = 0: 1 mm)",
            static_cast<unsigned long long>(s0), static_cast<unsigned long long>(ex->world().grains.step)) +
        state_line());
    if (made < n) say(stopped() ? "interrupted: stopped at a step boundary" : "the track ended before the last frame");
    finish_video();
  }

  void cmd_set(const Words& a) {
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

  void cmd_checkpoint(const Words& a) {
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

  // FNV-1a of the state, field by field (state files hold struct padding, so their bytes may
  // differ for equal states): every grain array, time and step, the neighbour list's reference
  // positions and region, every touching pair's history (sorted), the wall histories (sorted),
  // and the slider's pose, velocities, drive and forces. (The slider's own pair histories are
  // private to it; a continuation that matches shows that they came back too.)
  std::string state_hash() {
    const World& w = ex->world();
    const GrainState& g = w.grains;
    std::string b;
    auto put = [&b](const auto& v) { b.append(reinterpret_cast<const char*>(&v), sizeof v); };
    auto vec = [&](const auto& v) {
      put(uint64_t(v.size()));
      for (const auto& x : v) put(x);
    };
    auto hist = [&](const PairHistory& h) {
      put(h.sx), put(h.sy), put(h.eta_n), put(h.eta_t), put(h.touching);
    };
    for (const auto* v : {&g.x, &g.y, &g.vx, &g.vy, &g.w, &g.fx, &g.fy, &g.tq, &g.r, &g.m, &g.inv_m, &g.inv_I}) vec(*v);
    vec(g.fixed), vec(g.active), vec(g.active_list);
    put(g.time_s), put(g.step);
    vec(w.neighbors.x_ref), vec(w.neighbors.y_ref);
    put(w.region.xlo), put(w.region.xhi);
    auto pairs = w.neighbors.touching_pairs();
    std::sort(pairs.begin(), pairs.end(), [](const auto& p, const auto& q) { return std::tie(p.i, p.j) < std::tie(q.i, q.j); });
    put(uint64_t(pairs.size()));
    for (const auto& p : pairs) put(p.i), put(p.j), hist(p.h);
    for (const auto& side : w.wall_hist) {
      std::vector<std::pair<uint32_t, PairHistory>> v(side.begin(), side.end());
      std::sort(v.begin(), v.end(), [](const auto& p, const auto& q) { return p.first < q.first; });
      put(uint64_t(v.size()));
      for (const auto& [i, h] : v) put(i), hist(h);
    }
    const Slider& sl = ex->slider();
    for (double v : {sl.x, sl.y, sl.theta, sl.vx, sl.vy, sl.omega, sl.drive_x0, sl.drive_v, sl.drive_t, sl.pull_force_N,
                     sl.grain_fx, sl.grain_fy, sl.grain_torque})
      put(v);
    vec(sl.disk_fx), vec(sl.disk_fy);
    return fmt("%016llx", static_cast<unsigned long long>(fnv1a(b)));
  }

  void cmd_info(const Words& a) {
    if (a.w.size() != 1) usage("info: takes no argument");
    if (kind == Kind::none) return say("nothing is loaded: `load SCENE.toml` or `load RECORDING.ssrec`");
    if (kind == Kind::recording) {
      say(fmt("source:    recording %s (scene %s), %zu frames, %s", source.c_str(), scene.name.c_str(), rec->frames(),
              rec->damaged() ? "damaged after them" : (rec->finished() ? "finished" : "unfinished")));
      say("frame:     " + frame_line());
    } else {
      say("source:    scene " + source + " (" + scene.name + ")");
      if (scene.slider.enabled)
        say(fmt("scene:     d = %g mm, l = %g mm, m = %g g, P = %.1f Pa, v = %g mm/s, track %g mm",
                scene.grains.diameter_m / kMm, scene.slider.length_m / kMm, scene.slider.mass_kg * 1e3,
                scene.pressure_Pa(), scene.drive.speed_m_s / kMm, scene.run.distance_m / kMm));
      if (!built) {
        say(dead ? "state:     the simulation stopped (" + dead_reason + ")"
                 : "state:     the bed is not built yet (at the first step, run, frame, pick, forces, save, record or "
                   "checkpoint save)");
      } else {
        const BedInfo& b = ex->bed();
        say(fmt("bed:       %zu grains on %zu floor grains, h0 = %.3f mm%s", b.grains, b.floor_grains, b.thickness_m / kMm,
                b.file.empty() ? "" : (", " + b.file).c_str()));
        say(fmt("state:     step %llu, ", static_cast<unsigned long long>(ex->world().grains.step)) + state_line() +
            (finished ? " (track finished)" : ""));
        say("hash:      " + state_hash() + " (FNV-1a of the whole state: equal hashes, bitwise equal states)");
      }
    }
    std::string ov;
    for (const auto& o : overrides) ov += (ov.empty() ? "" : " ") + o;
    say("overrides: " + (ov.empty() ? std::string("(none)") : ov));
    say("layers:    " + join(layers));
    say("view:      " + camera_text());
    say(video ? fmt("video:     recording %s, %d frames, %g fps", video->path().c_str(), video->frames(), fps)
              : fmt("video:     none (record at %g fps)", fps));
  }

  void cmd_help(const Words& a) {
    if (a.w.size() > 2) usage("help: usage: help [COMMAND]");
    if (a.w.size() == 2) {
      const std::string c = canonical(a.w[1]);
      const CommandDoc* d = find_doc(c);
      if (!d) {
        const std::string s = closest(c, all_names());
        bad("help: no command '" + a.w[1] + "'" + (s.empty() ? "" : " (did you mean " + s + "?)") + "; `help` lists them");
      }
      say(d->usage);
      say("  " + d->summary);
      return;
    }
    size_t wmax = 0;
    for (const auto& d : command_docs()) wmax = std::max(wmax, d.usage.size());
    wmax = std::min<size_t>(wmax, 44);
    for (const auto& d : command_docs()) {
      if (d.usage.size() > wmax) {
        say("  " + d.usage);
        say("  " + std::string(wmax, ' ') + "  " + d.summary);
      } else {
        say("  " + d.usage + std::string(wmax - d.usage.size(), ' ') + "  " + d.summary);
      }
    }
    say("Lengths in mm, forces in N. Files written go under --out; `#` starts a comment.");
  }

  ShellStatus dispatch(const Words& a) {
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
};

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

std::vector<std::string> Shell::command_names() {
  std::vector<std::string> v = all_names();
  v.push_back("exit");
  return v;
}

std::vector<std::string> Shell::words_after(const std::string& command, size_t idx) {
  const std::string c = canonical(command);
  if (c == "layers" || c == "layer") {
    if (idx == 1) return {"on", "off"};
    return std::vector<std::string>(layer_names().begin(), layer_names().end());
  }
  if (idx == 1) {
    if (c == "camera") return {"follow", "fixed"};
    if (c == "record") return {"video", "start", "stop"};
    if (c == "checkpoint") return {"save", "load"};
    if (c == "save") return {"png", "csv"};
    if (c == "run") return {"to"};
    if (c == "help") return all_names();
    if (c == "set") {
      std::vector<std::string> keys;
      for (const auto& k : scene_key_docs()) keys.push_back(k.key + "=");
      return keys;
    }
  }
  return {};
}

}  // namespace ss::app
