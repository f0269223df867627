#include "app/replay.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <iostream>
#include <limits>
#include <stdexcept>

#include "app/common.h"
#include "physics/io/printable.h"

namespace ss::app {

namespace {
bool parse_index(const std::string& t, size_t& v) {
  if (t.empty() || t.size() > 12) return false;
  for (char c : t)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  v = static_cast<size_t>(std::strtoull(t.c_str(), nullptr, 10));
  return true;
}
}  // namespace

FrameRange parse_frame_range(const std::string& s, const std::string& option) {
  FrameRange r;
  r.text = s;
  const std::string usage = " (expected N, a:b or a:b:step: frames a, a+step, ... before b; b omitted = to the end)";
  auto bad = [&](const std::string& why) { return std::invalid_argument(option + " " + printable(s) + ": " + why + usage); };
  std::vector<std::string> parts;
  size_t start = 0;
  for (;;) {
    const size_t k = s.find(':', start);
    parts.push_back(s.substr(start, k == std::string::npos ? std::string::npos : k - start));
    if (k == std::string::npos) break;
    start = k + 1;
  }
  if (parts.size() > 3) throw bad("too many ':'");
  if (parts.size() == 1) {
    if (!parse_index(parts[0], r.first)) throw bad("'" + printable(parts[0]) + "' is not a frame index (0, 1, 2, ...)");
    r.last = r.first + 1;
    r.to_end = false;
    return r;
  }
  if (!parts[0].empty() && !parse_index(parts[0], r.first)) throw bad("'" + printable(parts[0]) + "' is not a frame index");
  if (!parts[1].empty()) {
    if (!parse_index(parts[1], r.last)) throw bad("'" + printable(parts[1]) + "' is not a frame index");
    r.to_end = false;
  }
  if (parts.size() == 3 && !parts[2].empty()) {
    if (!parse_index(parts[2], r.step) || r.step == 0) throw bad("the step must be a whole number >= 1");
  }
  if (!r.to_end && r.last <= r.first) throw bad("an empty range (b must be greater than a)");
  return r;
}

FrameSelection select_frames(const RecordingReader& rec, const FrameRange& r) {
  FrameSelection sel;
  const size_t n = rec.frames();
  if (n == 0) {
    if (rec.damaged()) {
      sel.missing = r.to_end ? (r.text.empty() ? 0 : 1) : (r.last - r.first + r.step - 1) / r.step;
      return sel;
    }
    throw std::invalid_argument(rec.path() + ": the recording has no frame");
  }
  const size_t last = r.to_end ? n : r.last;
  if (!rec.damaged() && (r.first >= n || last > n))
    throw std::invalid_argument("--frames " + printable(r.text) + ": the recording " + rec.path() + " has " + std::to_string(n) +
                                " frames (0 to " + std::to_string(n - 1) + ")");
  for (size_t k = r.first; k < last; k += r.step) {
    if (k < n)
      sel.frames.push_back(k);
    else
      ++sel.missing;
  }
  // an explicit "a:" asked for the lost frames too (at least one); no --frames asks for what is there
  if (r.to_end && rec.damaged() && !r.text.empty()) ++sel.missing;
  return sel;
}

std::unique_ptr<RecordingReader> open_recording(const std::string& path, const char* command) {
  std::unique_ptr<RecordingReader> rec;
  try {
    rec = std::make_unique<RecordingReader>(path);
  } catch (const RecordingError& e) {
    fail(kBadInput, e.what());
  }
  if (rec->damaged())
    std::cerr << "sandslider " << command << ": warning: " << rec->damage() << std::endl;
  return rec;
}

Scene recording_scene(const RecordingReader& rec, std::string* warning) {
  const auto& m = rec.metadata();
  const std::string text = m.value("scene_text", std::string());
  std::vector<std::string> overrides;
  if (m.contains("extra") && m["extra"].is_object() && m["extra"].contains("overrides")) {
    try {
      overrides = m["extra"]["overrides"].get<std::vector<std::string>>();
    } catch (const nlohmann::json::exception&) {
    }
  }
  try {
    if (m.value("scene_text_format", std::string("toml")) != "toml") throw SceneError(rec.path(), "scene_text", "", "not TOML");
    return parse_scene(text, rec.path() + " (its scene)", overrides);
  } catch (const std::exception& e) {
    if (warning) *warning = std::string("the recording's scene cannot be read (") + e.what() + "); using the default scene keys";
    Scene s;
    s.name = m.value("scene_name", std::string("recording"));
    return s;
  }
}

Scene recording_scene(const RecordingReader& rec, const char* command) {
  std::string warning;
  Scene s = recording_scene(rec, &warning);
  if (!warning.empty()) std::cerr << "sandslider " << command << ": warning: " << warning << std::endl;
  return s;
}

FlowFieldParams frame_flow_params(const Scene& s) { return frame_flow_params(s, s.output.view_width_m); }

FlowFieldParams frame_flow_params(const Scene& s, double view_width_m) {
  FlowFieldParams fp;
  fp.x_min_m = -0.55 * view_width_m;
  fp.x_max_m = 0.55 * view_width_m;
  fp.y_min_m = 0.0;
  const double spatula_m = s.slider.enabled ? s.slider.front_length_over_l * s.slider.length_m *
                                                  std::sin(s.slider.front_angle_deg * M_PI / 180.0)
                                            : 0.0;
  fp.y_max_m = s.bed.floor_diameter_ratio * s.grains.diameter_m + 2.0 * s.bed.thickness_m + spatula_m;
  fp.cell_m = 0.5 * s.grains.diameter_m;
  fp.kernel_width_m = 0.5 * s.grains.diameter_m;
  return fp;
}

double grains_top_in_flow_box(const FrameSnapshot& f, const FlowFieldParams& fp) {
  const double xs = f.has_tool ? f.tool_x_m : 0.0, ys = f.has_tool && fp.follow_y ? f.tool_y_m : 0.0;
  double top = -std::numeric_limits<double>::infinity();
  for (size_t g = 0; g < f.grain_count(); ++g) {
    const double x = f.x_m[g] - xs;
    if (x >= fp.x_min_m && x <= fp.x_max_m) top = std::max(top, f.y_m[g] + f.r_m[g] - ys);
  }
  return top;
}

std::vector<std::string> frame_file_names(const RecordingReader& rec, const Scene& s, const std::vector<size_t>& frames,
                                          std::string* how) {
  auto name = [](long k) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "frame_%05ld.png", k);
    return std::string(buf);
  };
  // the drive distance of each frame, which the run names its frames by: v (t - t0) from the
  // frame at the drive's start (travel exactly 0, the first frame of a run's recording); else
  // (a resumed run's recording) the slider's travel, which lags the drive by the spring's stretch
  const bool from_start = rec.frames() > 0 && rec.info(0).travel_x_m == 0.0 && s.drive.speed_m_s > 0;
  auto drive_x = [&](size_t k) {
    return from_start ? s.drive.speed_m_s * (rec.info(k).time_s - rec.info(0).time_s) : rec.info(k).travel_x_m;
  };
  auto try_spacing = [&](double spacing, std::vector<std::string>& out) {
    if (!(spacing > 0)) return false;
    std::set<long> seen;
    out.clear();
    for (size_t k : frames) {
      const double q = drive_x(k) / spacing;
      if (!std::isfinite(q) || std::fabs(q - std::round(q)) > 0.25) return false;
      const long i = std::lround(q);
      if (i < 0 || !seen.insert(i).second) return false;
      out.push_back(name(i));
    }
    return true;
  };
  std::vector<std::string> out;
  char buf[96];
  if (try_spacing(s.output.frames_every_m, out)) {
    std::snprintf(buf, sizeof buf, "x / output.frames_every_mm (%g mm), as the run names its frames", s.output.frames_every_m * 1e3);
  } else if (try_spacing(s.output.recording_every_m, out)) {
    std::snprintf(buf, sizeof buf, "x / output.recording_every_mm (%g mm)", s.output.recording_every_m * 1e3);
  } else {
    out.clear();
    for (size_t k : frames) out.push_back(name(static_cast<long>(k)));
    std::snprintf(buf, sizeof buf, "the recording's frame index");
  }
  if (how) *how = buf;
  return out;
}

}  // namespace ss::app
