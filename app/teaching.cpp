#include "app/teaching.h"

#include <plplot.h>
#include <plstream.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "app/figure.h"
#include "app/sweep.h"

namespace ss::app {

Traces traces_from_signals_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open (" + std::strerror(errno) + ")");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ": empty file (no header)");
  const std::vector<std::string> head = csv_split(line);
  auto col = [&](const char* name) {
    for (size_t i = 0; i < head.size(); ++i)
      if (head[i] == name) return i;
    throw std::runtime_error(path + ": no column " + name + " (is it a run's signals.csv?)");
  };
  const size_t cx = col("x_mm"), cy = col("y_minus_y0_mm"), ct = col("theta_deg"), ch = col("h_rear_minus_h0_mm"),
               cs = col("heap_grains");
  const size_t need = std::max({cx, cy, ct, ch, cs});
  Traces t;
  t.source = path;
  size_t lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    const std::vector<std::string> f = csv_split(line);
    if (f.size() <= need) throw std::runtime_error(path + ":" + std::to_string(lineno) + ": too few columns");
    auto num = [&](size_t c) {
      char* end = nullptr;
      const double v = std::strtod(f[c].c_str(), &end);
      if (f[c].empty() || !end || *end != '\0')
        throw std::runtime_error(path + ":" + std::to_string(lineno) + ": '" + f[c] + "' is not a number (column " +
                                 head[c] + ")");
      return v;
    };
    t.rows.push_back({num(cx), num(cy), num(ct), num(ch), num(cs)});
  }
  std::stable_sort(t.rows.begin(), t.rows.end(), [](const TraceRow& a, const TraceRow& b) { return a.x_mm < b.x_mm; });
  return t;
}

TraceRow trace_row_from_frame(const FrameSnapshot& f, double x_m, double y0_m, double slider_length_m) {
  TraceRow r;
  r.x_mm = x_m * 1e3;
  if (f.has_tool) {
    const double dy = f.tool_y_m - y0_m;
    r.y_mm = dy * 1e3;
    r.theta_deg = f.tool_theta_rad * 180.0 / M_PI;
    r.h_mm = (dy - 0.5 * slider_length_m * std::sin(f.tool_theta_rad)) * 1e3;
  }
  r.heap = f.heap_grains();
  return r;
}

int teaching_scene_height(int frame_height) {
  int h = 2 * static_cast<int>(std::lround(0.55 * frame_height / 2.0));
  return std::clamp(h, 2, std::max(2, frame_height - 2));
}

Image stack_images(const Image& top, const Image& bottom) {
  if (top.width != bottom.width)
    throw std::invalid_argument("stack_images: widths differ (" + std::to_string(top.width) + " and " +
                                std::to_string(bottom.width) + ")");
  Image out(top.width, top.height + bottom.height);
  std::copy(top.rgba.begin(), top.rgba.end(), out.rgba.begin());
  std::copy(bottom.rgba.begin(), bottom.rgba.end(), out.rgba.begin() + static_cast<std::ptrdiff_t>(top.rgba.size()));
  out.text = top.text;
  return out;
}

namespace {

// colours of cmap0: 0 background, 1 black, 2 grid, 3.. the four traces
constexpr int kTraceColours[4][3] = {{118, 42, 131}, {31, 119, 180}, {214, 39, 40}, {44, 140, 44}};

struct Range {
  double lo, hi;
};

Range padded_range(const std::vector<double>& v, bool from_zero) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double x : v)
    if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
  if (!std::isfinite(lo)) return {-1, 1};
  if (from_zero) lo = std::min(lo, 0.0);
  if (hi - lo < 1e-9) return {lo - 1, hi + 1};
  const double pad = 0.08 * (hi - lo);
  return {from_zero && lo >= 0 ? lo : lo - pad, hi + pad};
}

}  // namespace

Image teaching_plot(const Traces& t, double x_now_mm, double x_min_mm, double x_max_mm, int width, int height,
                    const TraceRow* now) {
  if (width < 200 || height < 120)
    throw std::invalid_argument("teaching layout: the plot needs at least 200 x 120 pixels, got " + std::to_string(width) +
                                " x " + std::to_string(height) + " (give a larger --size)");
  if (!(x_max_mm > x_min_mm)) x_max_mm = x_min_mm + 1.0;
  std::vector<double> cols[5];
  for (const auto& r : t.rows) {
    cols[0].push_back(r.x_mm);
    cols[1].push_back(r.y_mm);
    cols[2].push_back(r.theta_deg);
    cols[3].push_back(r.h_mm);
    cols[4].push_back(r.heap);
  }
  // the rows drawn: x <= x_now (a hair of tolerance: a frame's x and a signal row's agree to round-off)
  size_t n_now = 0;
  while (n_now < t.rows.size() && t.rows[n_now].x_mm <= x_now_mm + 1e-9) ++n_now;
  Range ranges[4];
  for (int p = 0; p < 4; ++p) ranges[p] = padded_range(cols[p + 1], p == 3);
  // y and h - h0 on one scale, so that the two are compared at a glance (paper Eq. 1)
  const Range yh{std::min(ranges[0].lo, ranges[2].lo), std::max(ranges[0].hi, ranges[2].hi)};
  ranges[0] = ranges[2] = yh;

  auto setup = [](plstream& pls) {
    pls.scmap0n(3 + 4);
    pls.scol0(0, 255, 255, 255);
    pls.scol0(1, 0, 0, 0);
    pls.scol0(2, 222, 222, 222);
    for (int k = 0; k < 4; ++k) pls.scol0(3 + k, kTraceColours[k][0], kTraceColours[k][1], kTraceColours[k][2]);
  };
  // labels inside each panel (top left), the present value at its top right
  const char* names[4] = {"y - y#d0#u (mm): slider altitude", "#gh (deg): pitch, nose up > 0",
                          "h - h#d0#u (mm): rear corner = the wake (Eq. 1)", "S#dh#u (grains): the heap"};
  auto draw = [&](plstream& pls) {
    pls.adv(0);
    // PLplot scales its characters with the page (3x here): aim at text about 11-14 px tall
    const double text_px = std::clamp(0.034 * height, 10.0, 14.0);
    const double ch = text_px / (0.0309 * 0.5 * (width + height));
    pls.schr(0, ch);
    pls.smaj(0, 0.5);  // short ticks: the panels are low
    pls.smin(0, 0.5);
    const double left = 52.0 / width, right = 1.0 - 12.0 / width;
    const double top = 1.0 - 6.0 / height, bottom = (3.6 * text_px + 2.0) / height;
    const double gap = 5.0 / height;
    const double ph = (top - bottom - 3 * gap) / 4.0;
    for (int p = 0; p < 4; ++p) {
      const double vt = top - p * (ph + gap);
      pls.vpor(left, right, vt - ph, vt);
      // two or three labelled ticks per panel: a 1, 2 or 5 x 10^k interval for PLplot's box
      const double span = ranges[p].hi - ranges[p].lo, raw = span / 2.2;
      const double mag = std::pow(10.0, std::floor(std::log10(raw)));
      const double step = raw / mag < 1.5 ? mag : raw / mag < 3.5 ? 2 * mag : raw / mag < 7.5 ? 5 * mag : 10 * mag;
      pls.wind(x_min_mm, x_max_mm, ranges[p].lo, ranges[p].hi + 0.45 * span);  // room for the label line
      pls.col0(2);
      pls.width(1.0);
      pls.box("g", 0, 0, "g", step, 0);
      pls.col0(1);
      pls.box(p == 3 ? "bcnst" : "bcst", 0, 0, "bcnstv", step, 2);
      pls.col0(3 + p);
      pls.mtex("t", -1.25, 0.012, 0.0, names[p]);
      if (p == 3) {
        pls.col0(1);
        pls.mtex("b", 3.0, 0.5, 0.5, "slider travel x (mm)");
      }
      if (p == 2) {
        // h - h0 = 0: the undisturbed bed
        pls.col0(1);
        pls.lsty(2);
        PLFLT zx[2] = {x_min_mm, x_max_mm}, zy[2] = {0, 0};
        pls.line(2, zx, zy);
        pls.lsty(1);
      }
      if (n_now == 0) continue;
      std::vector<PLFLT> x(cols[0].begin(), cols[0].begin() + static_cast<std::ptrdiff_t>(n_now));
      std::vector<PLFLT> y(cols[p + 1].begin(), cols[p + 1].begin() + static_cast<std::ptrdiff_t>(n_now));
      pls.col0(3 + p);
      pls.width(2.0);
      if (n_now > 1) pls.line(static_cast<PLINT>(n_now), x.data(), y.data());
      PLFLT lx = x.back(), ly = y.back();
      if (now) {
        const double v[4] = {now->y_mm, now->theta_deg, now->h_mm, now->heap};
        if (std::isfinite(v[p])) lx = now->x_mm, ly = v[p];
      }
      pls.schr(0, 1.5 * ch);
      pls.string(1, &lx, &ly, "#(850)");  // a dot at the present value
      pls.schr(0, ch);
      char buf[64];
      if (p == 3)
        std::snprintf(buf, sizeof buf, "%.0f", ly);
      else
        std::snprintf(buf, sizeof buf, "%+.2f", ly);
      pls.mtex("t", -1.25, 0.992, 1.0, buf);
    }
  };
  Image img = plplot_mem_image(width, height, setup, draw);
  return img;
}

}  // namespace ss::app
