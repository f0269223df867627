#include "app/render_options.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <vector>

#include "physics/io/printable.h"
#include "physics/scene/layer_names.h"

namespace ss::app {

namespace {

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t k = s.find(sep, start);
    out.push_back(trim(s.substr(start, k == std::string::npos ? std::string::npos : k - start)));
    if (k == std::string::npos) break;
    start = k + 1;
  }
  return out;
}

bool to_double(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && std::isfinite(v);
}

}  // namespace

Backend parse_gl(const std::string& s) {
  if (s == "osmesa") return Backend::osmesa;
  if (s == "egl") return Backend::egl;
  throw std::invalid_argument("--gl " + printable(s) + ": unknown GL backend (valid: osmesa, egl)");
}

std::set<std::string> parse_layers(const std::string& s) {
  std::set<std::string> out;
  std::string known;
  for (const auto& n : layer_names()) known += (known.empty() ? "" : ", ") + n;
  for (const auto& name : split(s, ',')) {
    if (name.empty()) throw std::invalid_argument("--layers " + printable(s) + ": an empty layer name (valid: " + known + ")");
    if (!layer_names().count(name))
      throw std::invalid_argument("--layers " + printable(s) + ": unknown layer '" + printable(name) + "' (valid: " + known + ")");
    out.insert(name);
  }
  return out;
}

void parse_size(const std::string& s, int& width, int& height) {
  const size_t x = s.find_first_of("xX");
  auto num = [](const std::string& t, int& v) {
    if (t.empty() || t.size() > 6 || !std::all_of(t.begin(), t.end(), [](unsigned char c) { return std::isdigit(c); }))
      return false;
    v = std::atoi(t.c_str());
    return v >= 1 && v <= 16384;
  };
  int w = 0, h = 0;
  if (x == std::string::npos || !num(s.substr(0, x), w) || !num(s.substr(x + 1), h))
    throw std::invalid_argument("--size " + printable(s) + ": expected WIDTHxHEIGHT in pixels, e.g. 1280x720 (1 to 16384 each)");
  width = w;
  height = h;
}

namespace {

// Numbers separated by commas, in mm, with an optional trailing "_mm" or "mm"; in metres.
bool parse_mm_list(std::string rest, std::vector<double>& v, std::string* bad = nullptr) {
  rest = trim(rest);
  if (rest.size() > 3 && rest.compare(rest.size() - 3, 3, "_mm") == 0) rest.resize(rest.size() - 3);
  else if (rest.size() > 2 && rest.compare(rest.size() - 2, 2, "mm") == 0) rest.resize(rest.size() - 2);
  v.clear();
  for (const auto& t : split(rest, ',')) {
    double d = 0;
    if (!to_double(t, d)) {
      if (bad) *bad = t;
      return false;
    }
    v.push_back(d * 1e-3);
  }
  return true;
}

}  // namespace

void parse_flow_box(const std::string& s, const std::string& option, FlowFieldParams& fp) {
  const std::string usage = " (expected X0,X1,Y0,Y1 in mm: x from the slider's plate middle, y above the bed's base, e.g. -20,10,0,15)";
  std::vector<double> v;
  std::string bad;
  if (!parse_mm_list(s, v, &bad)) throw std::invalid_argument(option + " " + printable(s) + ": '" + printable(bad) + "' is not a number" + usage);
  if (v.size() != 4) throw std::invalid_argument(option + " " + printable(s) + ": four numbers" + usage);
  if (!(v[1] > v[0]) || !(v[3] > v[2])) throw std::invalid_argument(option + " " + printable(s) + ": needs X1 > X0 and Y1 > Y0" + usage);
  fp.x_min_m = v[0];
  fp.x_max_m = v[1];
  fp.y_min_m = v[2];
  fp.y_max_m = v[3];
}

void scene_flow_options(const Scene& s, RenderOptions& o) {
  o.flow_background = s.output.flow_background;
  o.streamlines.d_sep_m = s.output.streamline_spacing_m;  // 0: the layer's default, 2 diameters
}

double parse_positive_mm(const std::string& s, const std::string& option, double max_mm) {
  std::vector<double> v;
  if (!parse_mm_list(s, v) || v.size() != 1 || !(v[0] > 0) || v[0] > max_mm * 1e-3)
    throw std::invalid_argument(option + " " + printable(s) + ": a length in mm, > 0 and at most " + std::to_string(int(max_mm)));
  return v[0];
}

double parse_nonnegative(const std::string& s, const std::string& option) {
  double d = 0;
  if (!to_double(s, d) || !(d >= 0) || d > 1e6)
    throw std::invalid_argument(option + " " + printable(s) + ": expected a number within [0, 1e6]");
  return d;
}

std::string parse_colour_map(const std::string& s) {
  std::string names;
  for (const auto& n : kSpeedColourMaps) {
    if (n == s) return s;
    names += (names.empty() ? "" : ", ") + std::string(n);
  }
  throw std::invalid_argument("--colour-map " + printable(s) + ": one of " + names);
}

Camera parse_camera(const std::string& s, int width_px, int height_px) {
  const std::string usage =
      " (expected follow:WIDTH_mm[,DX_mm[,DY_mm]], fit[:DX_mm[,DY_mm]] or fixed:X0,X1,Y0,Y1_mm, e.g. follow:40, "
      "follow:40,0,-2, fit or fixed:100,160,0,12; each within +-1e6 mm)";
  auto bad = [&](const std::string& why) { return std::invalid_argument("--camera " + printable(s) + ": " + why + usage); };
  const size_t colon = s.find(':');
  const std::string mode = trim(s.substr(0, colon));
  if (colon == std::string::npos && mode != "fit") throw bad("no mode");
  std::vector<double> v;
  std::string bad_token;
  if (colon != std::string::npos && !parse_mm_list(s.substr(colon + 1), v, &bad_token))
    throw bad("'" + printable(bad_token) + "' is not a number");
  for (double d : v)
    if (std::fabs(d) > 1e3) throw bad("a value is out of range");
  if (mode == "follow") {
    if (v.size() < 1 || v.size() > 3) throw bad("follow takes WIDTH, WIDTH,DX or WIDTH,DX,DY");
    if (!(v[0] > 0)) throw bad("the width must be > 0 mm");
    Camera c = Camera::follow(v[0], v.size() > 1 ? v[1] : 0.0);
    c.follow_dy_m = v.size() > 2 ? v[2] : 0.0;
    return c;
  }
  if (mode == "fit") {
    if (v.size() > 2) throw bad("fit takes nothing, DX or DX,DY");
    Camera c = Camera::follow(0.1, v.size() > 0 ? v[0] : 0.0);
    c.mode = Camera::Mode::fit;
    c.follow_dy_m = v.size() > 1 ? v[1] : 0.0;
    return c;
  }
  if (mode == "fixed") {
    if (v.size() != 4) throw bad("fixed takes X0,X1,Y0,Y1");
    const double x0 = v[0], x1 = v[1], y0 = v[2], y1 = v[3];
    if (!(x1 > x0) || !(y1 > y0)) throw bad("needs X1 > X0 and Y1 > Y0");
    if (width_px <= 0 || height_px <= 0) throw bad("no image size");
    // the largest scale at which the box fits, the box centred in the view
    const double scale = std::min(width_px / (x1 - x0), height_px / (y1 - y0));  // px per m
    const double vw = width_px / scale, vh = height_px / scale;
    return Camera::fixed(0.5 * (x0 + x1) - 0.5 * vw, 0.5 * (y0 + y1) - 0.5 * vh, vw);
  }
  throw bad("unknown camera mode '" + printable(mode) + "'");
}

RenderOptions scene_render_options(const Scene& s) {
  RenderOptions o;
  o.layers = std::set<std::string>(s.output.layers.begin(), s.output.layers.end());
  o.width = s.output.width_px;
  o.height = s.output.height_px;
  o.camera = Camera::follow(s.output.view_width_m, s.output.view_dx_m);
  if (s.output.view_fit) o.camera.mode = Camera::Mode::fit;
  o.camera.follow_dy_m = s.output.view_dy_m;
  o.backend = parse_backend(s.output.gl);
  o.force_scale_N_per_px = s.output.force_scale_N_per_px;
  o.force_threshold_N = s.output.force_threshold_N;
  o.speed_max_m_s = s.output.speed_max_m_s;
  o.colour_map = s.output.colour_map;
  scene_flow_options(s, o);
  return o;
}

void FirstFrameChoices::before(const FrameSnapshot& f, RenderOptions& o) {
  if (camera_done_) return;
  camera_done_ = true;
  if (o.camera.mode == Camera::Mode::fit) o.camera = fitted_camera(f, o.camera, o.width, o.height);
}

void FirstFrameChoices::after(const FrameLayout& l, RenderOptions& o) {
  // the first frame with chains drawn chooses (a frame without contacts has no scale to keep)
  if (scale_done_ || l.chains_drawn == 0) return;
  scale_done_ = true;
  if (!(o.force_scale_N_per_px > 0) && l.force_scale_N_per_px > 0) o.force_scale_N_per_px = l.force_scale_N_per_px;
}

}  // namespace ss::app
