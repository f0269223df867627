// The shell's view: rendering the current frame, frame / next / previous, layers, camera, save,
// and the video being recorded.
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

RenderOptions Shell::Impl::render_options() const {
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

FrameLayout Shell::Impl::render_current() {
  const FrameSnapshot& f = frame();
  const RenderOptions o = render_options();
  const std::string key = frame_key();
  if (key != averaged_key) {
    // the averages start at the first frame shown after a reset (reset_averages)
    if (averaged_key.empty()) averages.reset(layers, frame_flow_params(scene, follow_w));
    averages.add(f);
    averaged_key = key;
  }
  FrameLayout layout;
  renderer.render_into(image, f, o, averages.flow(), averages.tool_forces(), &layout);
  image.set_text("scene", scene.name);
  image.set_text("time_s", std::to_string(f.time_s));
  const double x = travel_m();
  if (std::isfinite(x)) image.set_text("x_mm", std::to_string(x / kMm));
  image.set_text("version", SANDSLIDER_VERSION);
  image.set_text("layers", join(layers));
  image.set_text("source", source);
  return layout;
}

void Shell::Impl::add_video_frame() {
  if (!video) return;
  const std::string key = frame_key();
  if (key == video_last_key) return;
  render_current();
  video->add(image);
  video_last_key = key;
}

void Shell::Impl::finish_video() {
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

void Shell::Impl::open_video(const std::string& file) {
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

void Shell::Impl::show_frame(size_t k) {
  frame_k = k;
  snap.reset();
  say(frame_line());
  if (video) add_video_frame();
}

void Shell::Impl::scene_frame_note(const std::string& cmd) {
  say(frame_line());
  if (cmd != "frame") say("(a scene has one frame, its current state: step N or run to X advance it)");
}

void Shell::Impl::cmd_frame(const Words& a) {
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

void Shell::Impl::cmd_next(const Words& a, int dir) {
  const char* name = dir > 0 ? "next" : "previous";
  if (a.w.size() != 1) usage(std::string(name) + ": takes no argument (frame N goes to frame N)");
  need_loaded();
  if (kind == Kind::scene) return scene_frame_note(name);
  if (dir > 0 && frame_k + 1 >= rec->frames()) bad(fmt("next: frame %zu is the last one", frame_k));
  if (dir < 0 && frame_k == 0) bad("previous: frame 0 is the first one");
  show_frame(dir > 0 ? frame_k + 1 : frame_k - 1);
}

void Shell::Impl::cmd_layers(const Words& a) {
  need_loaded();
  const std::vector<std::string>& names = layer_list();
  if (a.w.size() == 1) {
    std::set<std::string> off;
    for (const auto& n : names)
      if (!layers.count(n)) off.insert(n);
    say("layers on: " + join(layers) + "; off: " + join(off));
    return;
  }
  const std::string& mode = a.w[1];
  if ((mode != "on" && mode != "off") || a.w.size() < 3)
    usage("layers: usage: layers [on|off NAME...] (layers: " + layer_list_text(" ") + ")");
  for (size_t i = 2; i < a.w.size(); ++i)
    if (!layer_names().count(a.w[i])) {
      const std::string c = closest(a.w[i], names);
      bad("layers: unknown layer '" + a.w[i] + "'" + (c.empty() ? "" : " (did you mean " + c + "?)") +
          "; layers: " + layer_list_text(" "));
    }
  for (size_t i = 2; i < a.w.size(); ++i) {
    if (mode == "on") layers.insert(a.w[i]);
    else layers.erase(a.w[i]);
    if (const LayerInfo* l = find_layer(a.w[i]); l && l->averages) reset_averages();
  }
  say("layers on: " + join(layers));
  for (const auto& w : layer_warnings(layers)) say("warning: " + w);
}

std::string Shell::Impl::camera_text() const {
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

void Shell::Impl::cmd_camera(const Words& a) {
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

void Shell::Impl::cmd_save(const Words& a) {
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

void Shell::Impl::cmd_record(const Words& a) {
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

}  // namespace ss::app
