#include "app/serve.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <shared_mutex>
#include <sstream>
#include <thread>

#include "app/common.h"
#include "app/pick.h"
#include "app/render_options.h"
#include "app/replay.h"
#include "app/run_output.h"
#include "app/teaching.h"
#include "app/web_assets.h"
#include "physics/analysis/coarse_grain.h"
#include "physics/experiment/experiment.h"
#include "physics/io/recording.h"
#include "physics/scene/scene.h"
#include "render/colormap.h"
#include "render/image.h"
#include "render/frame_averages.h"
#include "render/layer.h"
#include "render/renderer.h"

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;

namespace ss::app {

namespace {

// ---- limits of what a request may ask for ------------------------------------------------------
constexpr size_t kMaxQueryValue = 200;      // characters of one query value
constexpr size_t kMaxParams = 16;
constexpr int kMaxSide = 2560;              // pixels of a rendered frame, each side
constexpr size_t kAverageFrames = 8;        // streamlines / slider_forces: averaged over the frames up to N
constexpr size_t kMaxExportFrames = 2000;
constexpr int kExportTimeoutS = 300;

struct BadRequest : std::runtime_error {
  int status;
  BadRequest(int s, const std::string& m) : std::runtime_error(m), status(s) {}
};

void send_json(httplib::Response& res, int status, const json& j) {
  res.status = status;
  res.set_content(j.dump(), "application/json");
  res.set_header("Cache-Control", "no-store");
}
void send_error(httplib::Response& res, int status, const std::string& msg) {
  send_json(res, status, json{{"error", msg}, {"status", status}});
}

// Every query parameter must be one the endpoint knows, short, and given once.
void check_params(const httplib::Request& req, const std::set<std::string>& known) {
  if (req.params.size() > kMaxParams) throw BadRequest(400, "too many query parameters");
  std::set<std::string> seen;
  for (const auto& [k, v] : req.params) {
    if (!known.count(k)) {
      std::string list;
      for (const auto& n : known) list += (list.empty() ? "" : ", ") + n;
      throw BadRequest(400, "unknown query parameter '" + k.substr(0, 40) + "' (this endpoint takes " + list + ")");
    }
    if (!seen.insert(k).second) throw BadRequest(400, "query parameter '" + k + "' given twice");
    if (v.size() > kMaxQueryValue)
      throw BadRequest(400, "query parameter '" + k + "' is longer than " + std::to_string(kMaxQueryValue) + " characters");
  }
}
bool has(const httplib::Request& req, const char* k) { return req.has_param(k); }
std::string str(const httplib::Request& req, const char* k, const std::string& def = "") {
  return req.has_param(k) ? req.get_param_value(k) : def;
}
size_t whole(const std::string& name, const std::string& v, size_t max) {
  if (v.empty() || v.size() > 12 || !std::all_of(v.begin(), v.end(), [](char c) { return c >= '0' && c <= '9'; }))
    throw BadRequest(400, name + "=" + v.substr(0, 40) + ": not a whole number");
  const unsigned long long n = std::strtoull(v.c_str(), nullptr, 10);
  if (n > max) throw BadRequest(400, name + "=" + v + ": at most " + std::to_string(max));
  return static_cast<size_t>(n);
}
double number(const std::string& name, const std::string& v, double lo, double hi) {
  char* end = nullptr;
  const double d = v.empty() ? NAN : std::strtod(v.c_str(), &end);
  if (v.empty() || end != v.c_str() + v.size() || !std::isfinite(d))
    throw BadRequest(400, name + "=" + v.substr(0, 40) + ": not a finite number");
  if (d < lo || d > hi)
    throw BadRequest(400, name + "=" + v + ": must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return d;
}

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// ---- the frames: a recording, or the one a live run is writing ---------------------------------
class Source {
 public:
  void attach(const std::string& path) {
    auto r = std::make_unique<RecordingReader>(path);
    std::unique_lock l(mu_);
    rec_ = std::move(r);
  }
  void refresh() {
    std::unique_lock l(mu_);
    if (rec_) rec_->refresh();
  }
  size_t frames() const {
    std::shared_lock l(mu_);
    return rec_ ? rec_->frames() : 0;
  }
  FrameSnapshot read(size_t k) const {
    std::shared_lock l(mu_);
    if (!rec_) throw BadRequest(404, "no frame yet (the bed is being prepared)");
    if (k >= rec_->frames())
      throw BadRequest(404, "frame " + std::to_string(k) + " does not exist (" + std::to_string(rec_->frames()) + " frames)");
    return rec_->read(k);
  }
  RecordingFrameInfo info(size_t k) const {
    std::shared_lock l(mu_);
    if (!rec_ || k >= rec_->frames()) throw BadRequest(404, "frame " + std::to_string(k) + " does not exist");
    return rec_->info(k);
  }
  json status() const {
    std::shared_lock l(mu_);
    if (!rec_) return json{{"frames", 0}, {"recording", nullptr}};
    return json{{"frames", rec_->frames()},
                {"recording", fs::path(rec_->path()).filename().string()},
                {"finished", rec_->finished()},
                {"damage", rec_->damage()}};
  }
  std::string path() const {
    std::shared_lock l(mu_);
    return rec_ ? rec_->path() : std::string();
  }

 private:
  mutable std::shared_mutex mu_;
  std::unique_ptr<RecordingReader> rec_;
};

// ---- a scene run live: the run's own outputs, paused and stepped at its frames -------------------
class LiveRun {
 public:
  LiveRun(const ServeOptions& o, Source& src, const std::atomic<bool>* stop) : src_(src), stop_(stop) {
    scene_file_ = o.input;
    set_ = o.set;
    cache_ = o.cache;
    quiet_ = o.quiet;
    paused_ = o.paused;
    try {
      scene_ = load_scene(scene_file_, set_);
      // the page renders the frames it shows: no PNG frames or video on the run's thread, and a
      // recording (its frames are what the page follows), every 0.5 mm unless the scene says
      if (scene_.output.frames_every_m > 0 || scene_.output.video) set_.insert(set_.end(), {"output.frames_every_mm=0", "output.video=false"});
      if (!(scene_.output.recording_every_m > 0)) set_.push_back("output.recording_every_mm=0.5");
      if (set_.size() != o.set.size()) scene_ = load_scene(scene_file_, set_);
    } catch (const SceneError& e) {
      fail(kBadInput, e.what());
    }
    scene_text_ = file_text(scene_file_);
    out_ = o.out.empty() ? "out/" + scene_.name : o.out;
    try {
      make_out_dir(out_);
    } catch (const std::exception& e) {
      fail(kOutput, e.what());
    }
  }
  ~LiveRun() {
    if (thread_.joinable()) thread_.join();
  }
  const Scene& scene() const { return scene_; }
  double y0_m() const { return y0_.load(); }

  void start_thread() { thread_ = std::thread([this] { body(); }); }
  void join() {
    {
      std::lock_guard l(mu_);
      cv_.notify_all();
    }
    if (thread_.joinable()) thread_.join();
  }

  // /api/run/{start,pause,step}
  json control(const std::string& what) {
    std::lock_guard l(mu_);
    if (what == "start") paused_ = false, step_pending_ = false;
    else if (what == "pause") paused_ = true;
    else if (what == "step") step_pending_ = true, paused_ = false;
    cv_.notify_all();
    return status_locked();
  }
  json status() {
    std::lock_guard l(mu_);
    return status_locked();
  }
  bool interrupted() const { return interrupted_.load(); }

 private:
  json status_locked() const {
    std::string state = state_;
    if (state == "running" && paused_) state = waiting_ ? "paused" : "pausing";
    return json{{"state", state},
                {"x_mm", x_mm_.load()},
                {"distance_mm", scene_.run.distance_m * 1e3},
                {"out", out_},
                {"message", message_}};
  }
  void set_state(const std::string& s, const std::string& msg = "") {
    std::lock_guard l(mu_);
    state_ = s;
    message_ = msg;
  }

  // Called on the run's thread after every recorded frame: the page can show it now; then wait
  // while paused (a slow or absent client never holds the run: only the buttons do).
  void gate() {
    std::unique_lock l(mu_);
    if (step_pending_) step_pending_ = false, paused_ = true;
    waiting_ = true;
    while (paused_ && !stop_->load()) cv_.wait_for(l, std::chrono::milliseconds(100));
    waiting_ = false;
  }

  void body() {
    std::unique_ptr<Experiment> ex;
    try {
      set_state("settling", "preparing the bed");
      ex = std::make_unique<Experiment>(scene_);
      BedOptions bo;
      bo.cache_dir = cache_;
      bo.stop = stop_;
      Progress bed_progress("bed", quiet_);
      ex->prepare(bo, bed_progress.fn());
      y0_ = ex->y0();
    } catch (const BedInterrupted& e) {
      set_state("interrupted", std::string(e.what()) + "; the run itself had not started");
      interrupted_ = true;
      return;
    } catch (const std::exception& e) {
      set_state("failed", e.what());
      return;
    }
    std::unique_ptr<FrameWriter> frames;
    try {
      frames = std::make_unique<FrameWriter>(scene_, out_, scene_text_, set_, false);
      src_.attach(out_ + "/recording.ssrec");
    } catch (const std::exception& e) {
      set_state("failed", e.what());
      return;
    }
    ex->set_frame_callback(frames->every_m(), [&](const World& w, const Tool& s, double x, double due) {
      frames->frame(w, s, x, due);
      x_mm_ = x * 1e3;
      src_.refresh();
      gate();
    });
    ex->set_stop_flag(stop_);
    set_state("running");
    Progress progress("run", quiet_);
    const json extra = {{"scene_file", fs::absolute(scene_file_).string()}, {"overrides", set_}, {"scene_text", scene_text_}};
    try {
      ExperimentResult res = ex->run(progress.fn());
      if (ex->interrupted()) {
        // as `run` does: the frames so far, a checkpoint and the signals so far
        frames->flush();
        ex->save_checkpoint(out_ + "/checkpoint.state", extra);
        write_signals_csv(out_ + "/signals.csv", res.signals);
        interrupted_ = true;
        set_state("interrupted", "checkpoint in " + out_ + "/checkpoint.state; continue with: sandslider run --resume " + out_);
        return;
      }
      frames->finish();
      src_.refresh();
      write_signals_csv(out_ + "/signals.csv", res.signals);
      write_topography_csv(out_ + "/topography.csv", res.topography, res.floor);
      write_text_atomic(out_ + "/summary.json", res.summary.dump(2) + "\n");
      set_state("finished", "outputs in " + out_);
    } catch (const std::exception& e) {
      try {
        frames->flush();
      } catch (const std::exception&) {
      }
      set_state("failed", e.what());
    }
  }

  Source& src_;
  const std::atomic<bool>* stop_;
  Scene scene_;
  std::string scene_file_, scene_text_, out_, cache_;
  std::vector<std::string> set_;
  bool quiet_ = false;
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool paused_ = false, step_pending_ = false, waiting_ = false;
  std::string state_ = "starting", message_;
  std::atomic<double> x_mm_{0.0}, y0_{NAN};
  std::atomic<bool> interrupted_{false};
};

// ---- one thread owns the renderer: its offscreen context is current on that thread only -------------
class RenderThread {
 public:
  RenderThread() : thread_([this] { loop(); }) {}
  ~RenderThread() {
    {
      std::lock_guard l(mu_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  // Runs fn(renderer) on the render thread and waits for it; rethrows what fn threw.
  void run(const std::function<void(Renderer&)>& fn) {
    std::packaged_task<void()> task([&] { fn(*renderer_); });
    std::future<void> done = task.get_future();
    {
      std::lock_guard l(mu_);
      queue_.push_back(std::move(task));
    }
    cv_.notify_one();
    done.get();
  }

 private:
  void loop() {
    renderer_ = std::make_unique<Renderer>();
    for (;;) {
      std::packaged_task<void()> task;
      {
        std::unique_lock l(mu_);
        cv_.wait(l, [&] { return quit_ || !queue_.empty(); });
        if (queue_.empty()) break;
        task = std::move(queue_.front());
        queue_.pop_front();
      }
      task();
    }
    renderer_.reset();
  }
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::packaged_task<void()>> queue_;
  bool quit_ = false;
  std::unique_ptr<Renderer> renderer_;
  std::thread thread_;
};

// ---- the viewer ---------------------------------------------------------------------------------
class Viewer {
 public:
  Viewer(const ServeOptions& o, const std::atomic<bool>* stop) : opt_(o), stop_(stop) {
    const std::string ext = fs::path(o.input).extension().string();
    if (ext == ".toml") {
      live_ = std::make_unique<LiveRun>(o, src_, stop);
      scene_ = live_->scene();
    } else {
      auto probe = open_recording(o.input, "serve");  // exits with a clear message when unreadable
      std::string warning;
      scene_ = recording_scene(*probe, &warning);
      if (!warning.empty()) std::cerr << "sandslider serve: warning: " << warning << std::endl;
      probe.reset();
      try {
        src_.attach(o.input);
      } catch (const RecordingError& e) {
        fail(kBadInput, e.what());
      }
      folder_ = fs::absolute(o.input).parent_path();
      // y0 as `render --layout teaching` takes it: summary.json beside the recording
      std::ifstream sj(folder_ / "summary.json");
      if (sj) try {
          const json j = json::parse(sj);
          if (j.contains("y0_mm") && j["y0_mm"].is_number()) y0_m_ = j["y0_mm"].get<double>() * 1e-3;
        } catch (const json::exception&) {
        }
    }
    default_w_ = std::min(scene_.output.width_px, 960);
    default_h_ = std::max(2, 2 * int(std::lround(0.5 * default_w_ * double(scene_.output.height_px) / scene_.output.width_px)));
  }
  void start() {
    if (live_) live_->start_thread();
  }
  void finish() {
    if (live_) live_->join();
  }
  int exit_code() const { return live_ && live_->interrupted() ? kInterrupted : kOk; }

  void routes(httplib::Server& svr) {
    auto wrap = [this](auto fn) {
      return [this, fn](const httplib::Request& req, httplib::Response& res) {
        try {
          (this->*fn)(req, res);
        } catch (const BadRequest& e) {
          send_error(res, e.status, e.what());
        } catch (const std::invalid_argument& e) {
          send_error(res, 400, e.what());
        } catch (const RecordingError& e) {
          send_error(res, 422, e.what());
        } catch (const std::exception& e) {
          send_error(res, 500, e.what());
        }
      };
    };
    svr.Get("/api/info", wrap(&Viewer::api_info));
    svr.Get(R"(/api/frame/(\d{1,9})\.png)", wrap(&Viewer::api_frame));
    svr.Get("/api/pick", wrap(&Viewer::api_pick));
    svr.Get("/api/signals", wrap(&Viewer::api_signals));
    svr.Get("/api/export.mp4", wrap(&Viewer::api_export));
    svr.Post(R"(/api/run/(start|pause|step))", wrap(&Viewer::api_run));
    svr.Get(R"(/api/run/(start|pause|step))", [](const httplib::Request&, httplib::Response& res) {
      send_error(res, 405, "use POST for /api/run/start, /api/run/pause and /api/run/step");
    });
    svr.Get(R"(/([A-Za-z0-9_.-]{0,64}))", [](const httplib::Request& req, httplib::Response& res) {
      // only the page's own files, by exact name: nothing on disk is ever served
      const std::string name = req.matches[1].str().empty() ? "index.html" : req.matches[1].str();
      for (const auto& a : web_assets())
        if (name == a.name) {
          res.set_content(reinterpret_cast<const char*>(a.data), a.size, a.mime);
          res.set_header("Cache-Control", "no-cache");
          return;
        }
      send_error(res, 404, "no such page: /" + name);
    });
  }

 private:
  // -- /api/info
  void api_info(const httplib::Request& req, httplib::Response& res) {
    check_params(req, {});
    json j = src_.status();
    j["mode"] = live_ ? "live" : "recording";
    j["scene"] = scene_.name;
    j["layers"] = layer_list();  // the render layers, in their table's order (render/layers/registry.cpp)
    json notes = json::object();
    for (const LayerInfo* l : layer_table()) notes[std::string(l->name)] = std::string(l->summary);
    j["layer_notes"] = notes;
    j["default_layers"] = scene_.output.layers;
    j["colour_maps"] = colormap_names();
    j["width_px"] = default_w_;
    j["height_px"] = default_h_;
    j["view_width_mm"] = scene_.output.view_width_m * 1e3;
    j["drive_speed_mm_s"] = scene_.drive.speed_m_s * 1e3;
    j["limits"] = {{"max_side_px", kMaxSide}, {"max_export_frames", kMaxExportFrames}};
    bool ids = false;
    if (src_.frames() > 0) {
      try {
        ids = !src_.read(0).grain_id.empty();
      } catch (const std::exception&) {
      }
    }
    j["stable_ids"] = ids;
    if (live_) j["run"] = live_->status();
    send_json(res, 200, j);
  }

  // the render options of a query (layers, camera, size, force_scale, speed_max, cmap)
  RenderOptions options(const httplib::Request& req) const {
    RenderOptions o;
    o.layers = has(req, "layers") ? parse_layers(str(req, "layers"))
                                  : std::set<std::string>(scene_.output.layers.begin(), scene_.output.layers.end());
    o.width = default_w_;
    o.height = default_h_;
    if (has(req, "size")) {
      parse_size(str(req, "size"), o.width, o.height);
      if (o.width > kMaxSide || o.height > kMaxSide)
        throw BadRequest(400, "size=" + str(req, "size") + ": at most " + std::to_string(kMaxSide) + " px a side");
    }
    o.camera = has(req, "camera") ? parse_camera(str(req, "camera"), o.width, o.height)
                                  : Camera::follow(scene_.output.view_width_m);
    const Camera& c = o.camera;
    if (!std::isfinite(c.width_m) || c.width_m < 1e-5 || c.width_m > 10.0 || !std::isfinite(c.x0_m) ||
        !std::isfinite(c.y0_m) || !std::isfinite(c.follow_dx_m) || std::fabs(c.follow_dx_m) > 10.0 || std::fabs(c.x0_m) > 100 ||
        std::fabs(c.y0_m) > 100)
      throw BadRequest(400, "camera=" + str(req, "camera") + ": the view must be 0.01 mm to 10 m wide and lie within 100 m");
    if (has(req, "force_scale")) o.force_scale_N_per_px = number("force_scale", str(req, "force_scale"), 0, 1e6);
    if (has(req, "speed_max")) o.speed_max_m_s = number("speed_max", str(req, "speed_max"), 0, 1e6) * 1e-3;
    if (has(req, "cmap")) o.colour_map = str(req, "cmap");
    o.backend = Backend::osmesa;
    o.validate();
    return o;
  }

  // -- /api/frame/N.png
  void api_frame(const httplib::Request& req, httplib::Response& res) {
    check_params(req, {"layers", "camera", "size", "force_scale", "speed_max", "cmap", "download"});
    const size_t k = whole("frame", req.matches[1].str(), 1u << 30);
    const RenderOptions o = options(req);
    const FrameSnapshot f = src_.read(k);
    const RecordingFrameInfo fi = src_.info(k);
    // the time averages over the frames up to this one (at most kAverageFrames)
    FrameAverages avg(o.layers, frame_flow_params(scene_));
    if (avg.needed())
      for (size_t q = k + 1 > kAverageFrames ? k + 1 - kAverageFrames : 0; q <= k; ++q)
        avg.add(q == k ? f : src_.read(q));
    FrameLayout layout;
    std::vector<uint8_t> png;
    render_.run([&](Renderer& renderer) {  // one offscreen context, one frame at a time
      renderer.render_into(image_, f, o, avg.flow(), avg.tool_forces(), &layout);
      image_.text.clear();
      image_.set_text("scene", scene_.name);
      image_.set_text("frame", std::to_string(k));
      image_.set_text("time_s", std::to_string(f.time_s));
      image_.set_text("x_mm", std::to_string(fi.travel_x_m * 1e3));
      image_.set_text("version", SANDSLIDER_VERSION);
      PngWriteOptions po;
      po.threads = 1;
      encode_png(image_, po, png);
    });
    const json view = {{"frame", k},
                       {"x0_mm", layout.view_x0_m * 1e3},
                       {"y0_mm", layout.view_y0_m * 1e3},
                       {"px_per_mm", layout.px_per_m * 1e-3},
                       {"width_px", o.width},
                       {"height_px", o.height},
                       {"force_scale_N_per_px", layout.force_scale_N_per_px},
                       {"x_mm", fi.travel_x_m * 1e3},
                       {"time_s", f.time_s}};
    res.set_header("X-Sandslider-View", view.dump());
    res.set_header("Access-Control-Expose-Headers", "X-Sandslider-View");
    // a recorded frame never changes: the browser may keep it
    res.set_header("Cache-Control", "private, max-age=3600");
    if (str(req, "download") == "1")
      res.set_header("Content-Disposition", "attachment; filename=\"" + scene_.name + "_frame_" + std::to_string(k) + ".png\"");
    res.set_content(reinterpret_cast<const char*>(png.data()), png.size(), "image/png");
  }

  // -- /api/pick
  void api_pick(const httplib::Request& req, httplib::Response& res) {
    check_params(req, {"frame", "x_mm", "y_mm", "id"});
    if (!has(req, "frame")) throw BadRequest(400, "pick needs frame=N and x_mm=&y_mm= or id=");
    const size_t k = whole("frame", str(req, "frame"), 1u << 30);
    const bool by_id = has(req, "id");
    if (by_id == (has(req, "x_mm") || has(req, "y_mm")))
      throw BadRequest(400, "pick takes either x_mm and y_mm or id, not both and not neither");
    if (!by_id && !(has(req, "x_mm") && has(req, "y_mm"))) throw BadRequest(400, "pick needs both x_mm and y_mm");
    const FrameSnapshot f = src_.read(k);
    Pick p;
    int64_t id = -1;
    if (by_id) {
      id = static_cast<int64_t>(whole("id", str(req, "id"), 0x7fffffff));
      p = pick_id(f, static_cast<int32_t>(id));
    } else {
      const double x = number("x_mm", str(req, "x_mm"), -1e5, 1e5) * 1e-3, y = number("y_mm", str(req, "y_mm"), -1e5, 1e5) * 1e-3;
      p = pick_at(f, x, y);
    }
    json j = {{"frame", k}, {"stable_ids", !f.grain_id.empty()}};
    auto body = [&](int b) { return b > 0 ? "grain " + std::to_string(f.id_of(size_t(b - 1))) : "slider disk " + std::to_string(-1 - b); };
    if (p.kind == Pick::Kind::none) {
      j["kind"] = "none";
      if (by_id) {
        send_json(res, 404, json{{"error", "grain " + std::to_string(id) + " is not in frame " + std::to_string(k) +
                                               " (a frame holds the grains near the slider)"},
                                 {"status", 404}, {"frame", k}, {"kind", "none"}});
        return;
      }
      if (p.nearest != 0) j["nearest"] = {{"body", body(p.nearest)}, {"distance_mm", p.nearest_m * 1e3}};
      send_json(res, 200, j);
      return;
    }
    if (p.kind == Pick::Kind::grain) {
      const size_t i = p.index;
      j["kind"] = "grain";
      j["id"] = p.id;
      j["index"] = i;
      j["fixed"] = f.fixed[i] != 0;
      j["active"] = f.active[i] != 0;
      j["d_mm"] = 2 * f.r_m[i] * 1e3;
      j["x_mm"] = f.x_m[i] * 1e3;
      j["y_mm"] = f.y_m[i] * 1e3;
      j["vx_mm_s"] = f.vx_m_s[i] * 1e3;
      j["vy_mm_s"] = f.vy_m_s[i] * 1e3;
      j["omega_rad_s"] = f.omega_rad_s[i];
      j["weight_N"] = grain_weight_N(scene_.grains.density_kg_m3, scene_.grains.diameter_m, f.r_m[i]);
    } else {
      const auto& d = f.tool_disks[p.index];
      j["kind"] = "slider_disk";
      j["index"] = p.index;
      j["d_mm"] = 2 * d.r_m * 1e3;
      j["x_mm"] = d.x_m * 1e3;
      j["y_mm"] = d.y_m * 1e3;
      j["vx_mm_s"] = f.tool_vx_m_s * 1e3;
      j["vy_mm_s"] = f.tool_vy_m_s * 1e3;
      j["omega_rad_s"] = f.tool_omega_rad_s;
      j["disk_force_N"] = {d.fx_N, d.fy_N};
    }
    json cs = json::array();
    for (const auto& c : p.contacts)
      cs.push_back({{"with", c.other >= 0 ? "grain " + std::to_string(c.other_id) : "slider disk " + std::to_string(-1 - c.other)},
                    {"with_id", c.other >= 0 ? json(c.other_id) : json(nullptr)},
                    {"fn_N", c.fn_N}, {"ft_N", c.ft_N}, {"nx", c.nx}, {"ny", c.ny}, {"fx_N", c.fx_N}, {"fy_N", c.fy_N}});
    j["contacts"] = cs;
    j["sum_N"] = {p.sum_fx_N, p.sum_fy_N};
    send_json(res, 200, j);
  }

  // -- /api/signals: one row per frame, computed from the frames (and kept)
  void api_signals(const httplib::Request& req, httplib::Response& res) {
    check_params(req, {"from"});
    const size_t from = has(req, "from") ? whole("from", str(req, "from"), 1u << 30) : 0;
    const size_t n = src_.frames();
    std::lock_guard l(trace_mu_);
    for (size_t k = rows_.size(); k < n; ++k) {
      FrameSnapshot f;
      try {
        f = src_.read(k);
      } catch (const RecordingError&) {
        break;
      }
      if (std::isnan(y0_m_)) y0_m_ = live_ && std::isfinite(live_->y0_m()) ? live_->y0_m() : f.tool_y_m;
      rows_.push_back(trace_row_from_frame(f, src_.info(k).travel_x_m, y0_m_, scene_.slider.length_m));
    }
    json j = {{"y0_mm", y0_m_ * 1e3}, {"from", from}, {"frames", rows_.size()}};
    json x = json::array(), y = json::array(), th = json::array(), h = json::array(), s = json::array();
    for (size_t k = from; k < rows_.size(); ++k) {
      x.push_back(rows_[k].x_mm);
      y.push_back(rows_[k].y_mm);
      th.push_back(rows_[k].theta_deg);
      h.push_back(rows_[k].h_mm);
      s.push_back(rows_[k].heap);
    }
    j["x_mm"] = x;
    j["y_minus_y0_mm"] = y;
    j["theta_deg"] = th;
    j["h_minus_h0_mm"] = h;
    j["heap"] = s;
    send_json(res, 200, j);
  }

  // -- /api/run/{start,pause,step}
  void api_run(const httplib::Request& req, httplib::Response& res) {
    check_params(req, {});
    if (!live_) throw BadRequest(409, "this server shows a recording: /api/run/* drives a live run (serve SCENE.toml)");
    send_json(res, 200, live_->control(req.matches[1].str()));
  }

  // -- /api/export.mp4?from=&to=: `sandslider render` of the recording into a temporary file
  void api_export(const httplib::Request& req, httplib::Response& res) {
    check_params(req, {"from", "to", "layers", "camera", "size", "fps"});
    const size_t n = src_.frames();
    if (n == 0) throw BadRequest(404, "no frame yet");
    const size_t a = has(req, "from") ? whole("from", str(req, "from"), 1u << 30) : 0;
    const size_t b = has(req, "to") ? whole("to", str(req, "to"), 1u << 30) : n - 1;  // inclusive
    if (a > b || b >= n) throw BadRequest(400, "from=" + std::to_string(a) + "&to=" + std::to_string(b) + ": frames 0 to " + std::to_string(n - 1));
    if (b - a + 1 > kMaxExportFrames) throw BadRequest(400, "at most " + std::to_string(kMaxExportFrames) + " frames in one export");
    RenderOptions o = options(req);  // checks layers, camera and size as the frames do
    o.width += o.width % 2;
    o.height += o.height % 2;
    double fps = has(req, "fps") ? number("fps", str(req, "fps"), 1, 120) : 0;
    std::unique_lock busy(export_mu_, std::try_to_lock);
    if (!busy.owns_lock()) throw BadRequest(429, "an export is already running; try again when it is done");
    char tmpl[] = "/tmp/sandslider-serve-XXXXXX";
    if (!::mkdtemp(tmpl)) throw std::runtime_error("cannot make a temporary folder for the export");
    const fs::path dir = tmpl, mp4 = dir / "export.mp4";
    std::string layers;
    for (const auto& l : o.layers) layers += (layers.empty() ? "" : ",") + l;
    std::vector<std::string> args = {"/proc/self/exe", "render", src_.path(), "--frames",
                                     std::to_string(a) + ":" + std::to_string(b + 1), "--layers", layers,
                                     "--size", std::to_string(o.width) + "x" + std::to_string(o.height), "--out", mp4.string(), "--quiet"};
    if (has(req, "camera")) args.insert(args.end(), {"--camera", str(req, "camera")});
    if (fps > 0) args.insert(args.end(), {"--fps", std::to_string(fps)});
    std::vector<char*> argv;
    for (auto& s : args) argv.push_back(s.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    const std::string log = (dir / "render.log").string();
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, "/proc/self/exe", &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
      fs::remove_all(dir);
      throw std::runtime_error("cannot start the render: " + std::string(std::strerror(rc)));
    }
    int st = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
      const pid_t w = ::waitpid(pid, &st, WNOHANG);
      if (w == pid) break;
      if (stop_->load() || std::chrono::steady_clock::now() - t0 > std::chrono::seconds(kExportTimeoutS)) {
        ::kill(pid, SIGTERM);
        ::waitpid(pid, &st, 0);
        fs::remove_all(dir);
        throw BadRequest(503, "the export was stopped (server stopping, or longer than " + std::to_string(kExportTimeoutS) + " s)");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
      std::string msg = file_text(log);
      fs::remove_all(dir);
      while (!msg.empty() && (msg.back() == '\n' || msg.back() == '\r')) msg.pop_back();
      throw std::runtime_error("render failed: " + msg.substr(0, 2000));
    }
    std::string bytes = file_text(mp4.string());
    fs::remove_all(dir);
    res.set_header("Content-Disposition", "attachment; filename=\"" + scene_.name + "_frames_" + std::to_string(a) + "-" +
                                              std::to_string(b) + ".mp4\"");
    res.set_content(std::move(bytes), "video/mp4");
  }

  ServeOptions opt_;
  const std::atomic<bool>* stop_;
  Source src_;
  std::unique_ptr<LiveRun> live_;
  Scene scene_;
  fs::path folder_;
  int default_w_ = 960, default_h_ = 540;
  RenderThread render_;
  Image image_;  // used on the render thread only
  std::mutex trace_mu_;
  std::vector<TraceRow> rows_;
  double y0_m_ = NAN;
  std::mutex export_mu_;
};

bool is_loopback(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

}  // namespace

int run_serve(const ServeOptions& o) {
  if (o.port < 0 || o.port > 65535) fail(kUsage, "--port " + std::to_string(o.port) + ": 0 (any free port) to 65535");
  if (o.threads < 1 || o.threads > 64) fail(kUsage, "--threads " + std::to_string(o.threads) + ": 1 to 64");
  const std::atomic<bool>* stop = catch_stop_signals();
  ::signal(SIGPIPE, SIG_IGN);  // a client that goes away mid-response is not our death
  Viewer viewer(o, stop);
  httplib::Server svr;
  const bool loopback = is_loopback(o.host);
  svr.new_task_queue = [n = o.threads] { return new httplib::ThreadPool(static_cast<size_t>(n)); };
  svr.set_payload_max_length(16 * 1024);
  svr.set_read_timeout(5, 0);
  svr.set_write_timeout(5, 0);
  svr.set_keep_alive_timeout(5);
  svr.set_keep_alive_max_count(1000);
  int port = o.port;
  // DNS rebinding and cross-site requests: a loopback server answers only requests addressed to
  // it by a loopback name, and run controls only from its own page (or from no page at all)
  svr.set_pre_routing_handler([&, loopback](const httplib::Request& req, httplib::Response& res) {
    if (loopback) {
      std::string host = req.get_header_value("Host");
      const size_t colon = host.rfind(':');
      if (colon != std::string::npos && host.find(']') == std::string::npos) host.resize(colon);
      else if (host.size() > 1 && host.front() == '[') host = host.substr(1, host.find(']') - 1);
      if (!host.empty() && !is_loopback(host)) {
        send_error(res, 403, "Host " + req.get_header_value("Host").substr(0, 80) + " refused: this server answers on loopback only");
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    if (req.method != "GET" && req.method != "HEAD" && req.has_header("Origin")) {
      const std::string origin = req.get_header_value("Origin");
      const std::string mine = ":" + std::to_string(port);
      if (origin.size() < mine.size() || origin.compare(origin.size() - mine.size(), mine.size(), mine) != 0 ||
          (loopback && origin.find("://127.0.0.1:") == std::string::npos && origin.find("://localhost:") == std::string::npos &&
           origin.find("://[::1]:") == std::string::npos)) {
        send_error(res, 403, "cross-origin request refused (Origin " + origin.substr(0, 80) + ")");
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  svr.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (res.body.empty()) send_error(res, res.status, res.status == 404 ? "not found" : "HTTP error " + std::to_string(res.status));
  });
  viewer.routes(svr);
  if (port == 0) port = svr.bind_to_any_port(o.host);
  else if (!svr.bind_to_port(o.host, port)) port = -1;
  if (port <= 0)
    fail(kOutput, "serve: cannot listen on " + o.host + ":" + std::to_string(o.port) +
                      " (in use, or not an address of this machine); try another --port");
  if (!loopback)
    std::cerr << "sandslider serve: warning: listening on " << o.host
              << ", not loopback: anyone who can reach this address can view the recording and drive the run" << std::endl;
  const std::string hostname = o.host.find(':') != std::string::npos ? "[" + o.host + "]" : o.host;
  std::printf("sandslider serve: http://%s:%d/ (Ctrl-C stops)\n", hostname.c_str(), port);
  std::fflush(stdout);
  viewer.start();
  std::thread listener([&] { svr.listen_after_bind(); });
  while (!stop->load()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  svr.stop();
  listener.join();
  viewer.finish();  // a live run stops at its next step and writes its checkpoint
  std::cerr << "sandslider serve: stopped" << std::endl;
  return viewer.exit_code();
}

}  // namespace ss::app
