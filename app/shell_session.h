// Inside the inspection shell (app/shell.h is its interface): the session, Shell::Impl, whose
// commands live in one file per group, and the helpers those files share. Only app/shell*.cpp
// include this header.
#pragma once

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
#include <atomic>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "app/shell.h"
#include "app/common.h"
#include "app/usage.h"
#include "physics/analysis/coarse_grain.h"
#include "physics/experiment/experiment.h"
#include "physics/io/export.h"
#include "physics/io/recording.h"
#include "physics/snapshot/snapshot_build.h"
#include "physics/io/state_io.h"
#include "app/replay.h"
#include "render/frame_averages.h"
#include "render/image.h"
#include "render/layer.h"
#include "render/renderer.h"
#include "render/video.h"

namespace ss::app {

namespace shell_detail {

constexpr double kMm = 1e-3;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Every failure of a command: one line, and the exit code --strict leaves with.
struct ShellError : std::runtime_error {
  int code;
  ShellError(int c, const std::string& m) : std::runtime_error(m), code(c) {}
};
[[noreturn]] inline void usage(const std::string& m) { throw ShellError(kUsage, m); }
[[noreturn]] inline void bad(const std::string& m) { throw ShellError(kBadInput, m); }

// Defined in app/shell_commands.cpp:
std::string fmt(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string one_line(std::string s);
std::string trim(const std::string& s);
// The closest of `choices` to `typed` when it is close enough (a typo), else "".
std::string closest(const std::string& typed, const std::vector<std::string>& choices);

// The command table (help, suggestions, completion, docs/shell.md).
struct CommandDoc {
  std::string name, usage, summary;
};
const std::vector<CommandDoc>& command_docs();
const CommandDoc* find_doc(const std::string& name);
std::vector<std::string> all_names();
std::string canonical(const std::string& w);

// The words of a line.
struct Words {
  std::vector<std::string> w;
  std::string rest;  // the raw text after the first word (comment removed), trimmed
};
// Splits on blanks; "..." and '...' quote (for paths with spaces). A '#' at the start of a word
// begins a comment.
Words split(const std::string& line);
// A number, optionally followed by a unit word stuck to it ("12", "12mm").
double number(const std::string& w, const std::string& what, const std::string& use, const char* unit = "mm");
uint64_t count(const std::string& w, const std::string& what, const std::string& use);
std::string file_text(const std::string& path);
std::string join(const std::set<std::string>& s);
// nearest-rank percentile of sorted values
double percentile(const std::vector<double>& sorted, double p);

}  // namespace shell_detail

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
  FrameAverages averages;    // streamlines, slider_forces: over the frames shown since a reset
  std::string averaged_key;  // the frame last added to the averages ("" after a reset)

  // the video being recorded (record start .. stop)
  std::unique_ptr<VideoWriter> video;
  std::string video_last_key;
  double next_video_x = shell_detail::kNaN;

  Impl(std::ostream& o, ShellOptions op) : out(o), opt(std::move(op)) {}

  void say(const std::string& s) { out << s << "\n"; }
  bool stopped() const { return stop && stop->load(); }

  // ---- app/shell.cpp: paths, the loaded source and its frame, load, dispatch
  std::string out_path(const std::string& p);
  std::string in_path(const std::string& p) const;
  void need_loaded() const;
  void need_scene(const std::string& cmd) const;
  void reset_view();
  void reset_averages();
  void drop_source();
  static uint64_t track_steps(const Scene& s, double dt);
  void ensure_built();
  double travel_m() const;
  const FrameSnapshot& frame();
  std::string frame_key() const;
  std::string frame_line();
  std::string state_line();
  void cmd_load(const shell_detail::Words& a);
  void load(const std::string& path);
  ShellStatus dispatch(const shell_detail::Words& a);

  // ---- app/shell_run.cpp: run control (step, run, set, checkpoint)
  // Runs exactly n drive steps (fewer when stopped or at the end of the track).
  void run_steps(uint64_t n, const ProgressFn& progress);
  // Drives for at most max_steps, until the travel reaches until_x_m; while a video is recorded,
  // a frame is added every frames_every_mm of travel. Returns the steps done.
  uint64_t drive(uint64_t max_steps, double until_x_m, const std::string& label);
  void after_drive(uint64_t s0);
  void cmd_step(const shell_detail::Words& a);
  void cmd_run(const shell_detail::Words& a);
  void cmd_set(const shell_detail::Words& a);
  void cmd_checkpoint(const shell_detail::Words& a);

  // ---- app/shell_view.cpp: the view, rendering and video (frame, next, layers, camera, save, record)
  RenderOptions render_options() const;
  FrameLayout render_current();
  void add_video_frame();
  void finish_video();
  void open_video(const std::string& file);
  void show_frame(size_t k);
  void scene_frame_note(const std::string& cmd);
  void cmd_frame(const shell_detail::Words& a);
  void cmd_next(const shell_detail::Words& a, int dir);
  void cmd_layers(const shell_detail::Words& a);
  std::string camera_text() const;
  void cmd_camera(const shell_detail::Words& a);
  void cmd_save(const shell_detail::Words& a);
  void cmd_record(const shell_detail::Words& a);

  // ---- app/shell_inspect.cpp: inspection (pick, forces, info)
  void cmd_pick(const shell_detail::Words& a);
  void cmd_forces(const shell_detail::Words& a);
  // FNV-1a of the state, field by field (state files hold struct padding, so their bytes may
  // differ for equal states): every grain array, time and step, the neighbour list's reference
  // positions and region, every touching pair's history (sorted), the wall histories (sorted),
  // and the slider's pose, velocities, drive and forces. (The slider's own pair histories are
  // private to it; a continuation that matches shows that they came back too.)
  std::string state_hash();
  void cmd_info(const shell_detail::Words& a);

  // ---- app/shell_commands.cpp: the command table, the words of a line, help and completion
  void cmd_help(const shell_detail::Words& a);
};

}  // namespace ss::app
