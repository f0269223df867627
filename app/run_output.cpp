#include "app/run_output.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <memory>
#include <set>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "app/common.h"
#include "app/render_options.h"
#include "app/replay.h"
#include "physics/analysis/coarse_grain.h"
#include "physics/io/recording.h"
#include "physics/snapshot/snapshot_build.h"
#include "render/frame_averages.h"
#include "render/layer.h"
#include "render/renderer.h"
#include "render/video.h"

namespace ss::app {

void write_signals_csv(const std::string& path, const std::vector<SignalRow>& rows) {
  std::ostringstream os;
  os.precision(10);
  os << "x_mm,t_s,y_minus_y0_mm,theta_deg,h_rear_minus_h0_mm,rear_bottom_minus_h0_mm,heap_grains,pull_force_N,"
        "drive_x_mm,vx_mm_s,touching_bottom,touching_front,touching_rear,rear_corner_touching,active_grains,max_overlap_over_d\n";
  for (const auto& r : rows)
    os << r.x_m * 1e3 << ',' << r.t_s << ',' << r.y_minus_y0_m * 1e3 << ',' << r.theta_rad * 180.0 / M_PI << ','
       << r.h_rear_minus_h0_m * 1e3 << ',' << r.rear_bottom_minus_h0_m * 1e3 << ',' << r.heap_grains << ','
       << r.pull_force_N << ',' << r.drive_x_m * 1e3 << ',' << r.vx_m_s * 1e3 << ',' << r.touching_bottom << ','
       << r.touching_front << ',' << r.touching_rear << ',' << r.rear_corner_touching << ',' << r.active_grains << ',' << r.max_overlap_over_d << '\n';
  write_text_atomic(path, os.str());
}

void write_topography_csv(const std::string& path, const Signal& topo, const Signal& floor) {
  std::ostringstream os;
  os.precision(10);
  os << "x_mm,h_minus_h0_mm,initial_h_minus_h0_mm\n";
  for (size_t k = 0; k < topo.size(); ++k)
    os << topo.x(k) * 1e3 << ',' << topo.v[k] * 1e3 << ',' << (k < floor.size() ? floor.v[k] * 1e3 : 0.0) << '\n';
  write_text_atomic(path, os.str());
}

namespace {
// What a run writes into its folder (and the temporary files of its atomic writes).
bool run_output_name(const std::string& n) {
  static const char* const names[] = {"signals.csv", "topography.csv", "summary.json", "slider_force_profile.csv", "checkpoint.state",
                                      "last_good.state", "recording.ssrec", "video.mp4", ResultsReserve::kName};
  for (const char* k : names)
    if (n == k || n.rfind(std::string(k) + ".tmp", 0) == 0) return true;
  return n.rfind("recording.resumed.", 0) == 0 && n.size() > 6 && n.compare(n.size() - 6, 6, ".ssrec") == 0;
}
}  // namespace

namespace {
std::string g_reserve_path;  // the reserve file while it exists (removed at any exit)
void remove_reserve() {
  if (!g_reserve_path.empty()) ::unlink(g_reserve_path.c_str());
  g_reserve_path.clear();
}
}  // namespace

std::string ResultsReserve::take(const std::string& dir, uint64_t bytes) {
  release();
  const std::string path = dir + "/" + kName;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return path + ": " + std::strerror(errno);
  static bool registered = false;
  if (!registered) registered = std::atexit(remove_reserve) == 0;
  g_reserve_path = path;
  int rc = ::posix_fallocate(fd, 0, static_cast<off_t>(bytes));
  if (rc == EOPNOTSUPP || rc == EINVAL) {
    // a filesystem without fallocate: the same room, written as zeros
    static const char zeros[65536] = {};
    rc = 0;
    for (uint64_t done = 0; done < bytes && rc == 0;) {
      const size_t n = static_cast<size_t>(std::min<uint64_t>(sizeof zeros, bytes - done));
      const ssize_t w = ::write(fd, zeros, n);
      if (w < 0) rc = errno;
      else done += static_cast<uint64_t>(w);
    }
    if (rc == 0 && ::fsync(fd) != 0) rc = errno;
  }
  ::close(fd);
  if (rc == EFBIG) {
    // a limit on the size of one file (ulimit -f), not a shortage of space: each result is a file
    // of its own, smaller than the reserve, and the reserve would protect nothing
    remove_reserve();
    return "";
  }
  if (rc != 0) {
    remove_reserve();
    return "could not keep " + std::to_string((bytes + 1023) / 1024) + " KB free in " + dir + " for the results (" +
           std::strerror(rc) + ")";
  }
  return "";
}

void ResultsReserve::release() { remove_reserve(); }

uint64_t results_bytes_bound(const Scene& s) {
  const double d = s.grains.diameter_m > 0 ? s.grains.diameter_m : 0.5e-3;
  const double signal_rows = s.run.signal_every_m > 0 ? s.run.distance_m / s.run.signal_every_m + 2 : 2;
  const double topo_rows = (s.run.distance_m + s.slider.length_m) / d + 2;
  // 16 columns of at most 17 characters, 3 of topography, the summary with its kick responses
  const double bytes = signal_rows * 16 * 18 + topo_rows * 3 * 18 + 8192 + 2048.0 * s.kick.at_m.size() +
                       (s.output.force_profile ? 16384 : 0);
  return static_cast<uint64_t>(std::min(bytes, 1e12));
}

void claim_check(const std::string& dir, bool overwrite) {
  std::error_code ec;
  const std::string cp = dir + "/checkpoint.state";
  if (!overwrite && std::filesystem::exists(std::filesystem::symlink_status(cp, ec)))
    fail(kUsage, cp + ": the folder holds an interrupted run that can be continued (sandslider run --resume " + dir +
                     "); a folder belongs to one run: give another --out, or --overwrite to start over there "
                     "(the earlier run's outputs are removed)");
}

int claim_clear(const std::string& dir) {
  namespace fs = std::filesystem;
  int removed = 0;
  std::error_code ec;
  auto rm = [&](const fs::path& p) {
    if (fs::is_directory(fs::symlink_status(p, ec))) return;
    if (fs::remove(p, ec)) ++removed;
    if (ec) throw std::runtime_error(p.string() + ": cannot remove an earlier run's output: " + ec.message());
  };
  std::vector<fs::path> old;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (run_output_name(e.path().filename().string())) old.push_back(e.path());
  const fs::path frames = fs::path(dir) / "frames";
  if (fs::is_directory(fs::symlink_status(frames, ec)))
    for (const auto& e : fs::directory_iterator(frames, ec)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("frame_", 0) == 0 && (e.path().extension() == ".png" || n.find(".png.tmp") != std::string::npos))
        old.push_back(e.path());
    }
  for (const auto& p : old) rm(p);
  return removed;
}

// Frames: the renderer draws each snapshot into a reused image, written as
// DIR/frames/frame_NNNNN.png (atomically), with scene, time, x and version in PNG text chunks.
// The PNG is encoded and written by an AsyncPngWriter thread while the run goes on (the next
// steps, or the next frame), as `sandslider render` does; a failed write is thrown by the next
// frame() or by flush() / finish(), as the ImageIoError naming the file.
// Streamlines and slider force arrows are time averages over the frames so far.
// The renderer (and with it the offscreen context) is made at the first frame: a scene asking for
// recordings only builds none, and a scene asking for neither builds no Impl at all (and the
// experiment then calls no frame callback), so a run without frames pays nothing for rendering
// (`sandslider bench render` shows it: no offscreen context is created in such a run).
struct FrameWriter::Impl {
  std::unique_ptr<Renderer> renderer;
  RenderOptions opt;
  FirstFrameChoices first;  // the fitted camera and the force scale, kept for every frame
  Image image;
  FrameAverages averages;
  std::unique_ptr<RecordingWriter> recording;
  std::unique_ptr<AsyncPngWriter> png;  // made at the first frame
  double next_frame = 0, next_record = 0;
  // Waits for the frame being written, its error dropped: before an exception leaves frame(),
  // so that the exit that reports it does not cut a PNG short (PATH.tmp left behind).
  void drain() noexcept {
    if (!png) return;
    try {
      png->finish();
    } catch (...) {
    }
  }
};

FrameWriter::FrameWriter(const Scene& s, std::string out_dir, const std::string& scene_text,
                         const std::vector<std::string>& overrides, bool resumed)
    : scene_(s), out_(std::move(out_dir)) {
  if (s.output.frames_every_m <= 0 && s.output.recording_every_m <= 0) return;
  impl_ = new Impl;
  auto& o = impl_->opt;
  o = scene_render_options(s);
  o.validate();
  impl_->averages.reset(o.layers, frame_flow_params(s));
  for (const auto& w : layer_warnings(o.layers)) std::fprintf(stderr, "sandslider: warning: %s\n", w.c_str());
  if (s.output.frames_every_m > 0) make_out_dir(out_ + "/frames");
  if (s.output.recording_every_m > 0) {
    // a resumed run records into a file of its own: what the run and earlier resumes recorded
    // stays as it was written
    std::string path = out_ + "/recording.ssrec";
    if (resumed) {
      path = out_ + "/recording.resumed.ssrec";
      for (int k = 2; std::filesystem::exists(path); ++k) path = out_ + "/recording.resumed." + std::to_string(k) + ".ssrec";
    }
    recording_path_ = path;
    impl_->recording = std::make_unique<RecordingWriter>(path, s.name, scene_text,
                                                         nlohmann::json{{"overrides", overrides}});
  }
}

FrameWriter::~FrameWriter() { delete impl_; }

double FrameWriter::every_m() const {
  const double a = scene_.output.frames_every_m, b = scene_.output.recording_every_m;
  if (a > 0 && b > 0) return std::min(a, b);
  return a > 0 ? a : b;
}

void FrameWriter::failed(const std::string& what, double x_m) {
  if (!failure_.empty()) return;
  char at[64] = "";
  if (x_m >= 0) std::snprintf(at, sizeof at, " (found at x = %.4g mm)", x_m * 1e3);
  failure_ = what + at;
}

void FrameWriter::frame(const World& w, const Tool& tool, double x_m, double due_m) {
  if (!impl_ || !failure_.empty()) return;
  const double half = 0.6 * scene_.output.view_width_m;
  const double tol = 1e-9;
  const double fe = scene_.output.frames_every_m, re = scene_.output.recording_every_m;
  const bool want_frame = fe > 0 && due_m + tol >= impl_->next_frame;
  const bool want_record = re > 0 && due_m + tol >= impl_->next_record;
  if (!want_frame && !want_record) return;
  try {
    const double tx = tool.pose().x_m;
    FrameSnapshot snap = make_snapshot(w, &tool, tx - half, tx + half);
    snap.travel_m = x_m;
    if (want_record) {
      impl_->recording->append(snap, x_m);
      impl_->next_record = (std::floor(due_m / re + tol) + 1) * re;
    }
    if (!want_frame) return;
    impl_->next_frame = (std::floor(due_m / fe + tol) + 1) * fe;
    impl_->averages.add(snap);
    if (!impl_->renderer) impl_->renderer = std::make_unique<Renderer>();
    impl_->first.before(snap, impl_->opt);
    FrameLayout layout;
    impl_->renderer->render_into(impl_->image, snap, impl_->opt, impl_->averages.flow(),
                                 impl_->averages.tool_forces(), &layout);
    impl_->first.after(layout, impl_->opt);
    Image& img = impl_->image;
    img.set_text("scene", scene_.name);
    img.set_text("time_s", std::to_string(snap.time_s));
    img.set_text("x_mm", std::to_string(x_m * 1e3));
    img.set_text("version", SANDSLIDER_VERSION);
    const long index = std::lround(due_m / fe);
    char name[40];
    std::snprintf(name, sizeof name, "/frames/frame_%05ld.png", index);
    if (!impl_->png) impl_->png = std::make_unique<AsyncPngWriter>();
    // img gets back the buffer of a frame already written; an earlier frame's failed write is
    // thrown here (this frame is queued all the same)
    impl_->png->submit(out_ + name, img);
    ++count_;
  } catch (const std::exception& e) {
    impl_->drain();  // no PNG is left cut short
    failed(e.what(), x_m);
  }
}

void FrameWriter::flush() {
  if (!impl_ || !impl_->png) return;
  try {
    impl_->png->finish();
  } catch (const std::exception& e) {
    failed(e.what(), -1e-3);
  }
}

void FrameWriter::finish() {
  if (!impl_) return;
  flush();  // every PNG on disk (or its failure kept) before the video reads them
  // a recording whose frames stopped is not closed as finished: a reader sees it unfinished
  if (impl_->recording && failure_.empty()) {
    try {
      impl_->recording->close();
    } catch (const std::exception& e) {
      failed(e.what(), -1e-3);
    }
  }
  if (!failure_.empty() || !scene_.output.video || scene_.output.frames_every_m <= 0) return;
  // the video of every frame on disk, in order
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(out_ + "/frames"))
    if (e.path().extension() == ".png" && e.path().filename().string().rfind("frame_", 0) == 0)
      files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty()) return;
  VideoWriter video(out_ + "/video.mp4", scene_.output.width_px, scene_.output.height_px, scene_.output.fps);
  for (const auto& f : files) video.add(read_png(f));
  video.finish();
}

}  // namespace ss::app
