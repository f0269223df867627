#include "app/figure.h"

#include <plplot.h>
#include <plstream.h>
#include <plstrm.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/common.h"
#include "app/sweep.h"
#include "render/image.h"

namespace fs = std::filesystem;

namespace ss::app {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Table {
  std::string path;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  }
  double num(size_t row, int c) const {
    if (c < 0 || static_cast<size_t>(c) >= rows[row].size()) return kNaN;
    const std::string& s = rows[row][static_cast<size_t>(c)];
    if (s.empty()) return kNaN;
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    return end && *end == '\0' ? v : kNaN;
  }
};

Table read_table(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FigureError(path + ": cannot open (" + std::strerror(errno) + ")");
  Table t;
  t.path = path;
  std::string line;
  if (!std::getline(in, line)) throw FigureError(path + ": empty file (no header)");
  t.header = csv_split(line);
  while (std::getline(in, line))
    if (!line.empty()) t.rows.push_back(csv_split(line));
  return t;
}

// PLplot text: '#' starts an escape sequence.
std::string pl_escape(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '#' ? std::string("##") : std::string(1, c);
  return out;
}

std::string fmt_g(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

struct Pt {
  double x, y, sd;
  bool unstable;
};
struct Series {
  double key = kNaN;
  std::string label;
  std::vector<Pt> pts[3];
  int role = 0;  // 0: the panels' mean_col, 1: their mean_col2 (a second quantity of the same group)
};
struct Panel {
  std::string ylabel, mean_col, sd_col;
  std::string xlabel = {};  // this panel's own x axis ("" = the spec's, on the last panel only)
  // a second quantity drawn beside the first in this panel, and the names of the two in its legend
  std::string mean_col2 = {}, sd_col2 = {};
  std::string name = {}, name2 = {};
};
struct Spec {
  std::string xcol, gcol, xlabel, title;
  std::string group_prefix, group_unit;  // label "prefix = value unit"
  std::vector<Panel> panels;
  bool stability_legend = true;  // filled: ripples, open: stable (points of a sweep)
  std::string n_col = {};        // set: error bars are standard errors, sd / sqrt(this column)
  std::string needs = {};        // set: a sweep whose first panel has no point is refused, saying this
  bool legend_each_panel = false;  // each panel its own legend, with its quantities' names
};

Spec spec_for(const std::string& kind) {
  Spec s;
  if (kind == "pressure") {
    s.xcol = "pressure_Pa";
    s.gcol = "slider_length_mm";
    s.xlabel = "confining pressure P = m g / (l d) (Pa)";
    s.title = "#gl/l and a/l against P, by slider length (paper Fig. 5b)";
    s.group_prefix = "l = ";
    s.group_unit = " mm";
    s.panels = {{"#gl / l", "lambda_over_l_mean", "lambda_over_l_std"}, {"a / l", "a_over_l_mean", "a_over_l_std"}};
  } else if (kind == "push") {
    s.xcol = "push_dx_mm";
    s.gcol = "push_dy_mm";
    s.xlabel = "push point #gd#dx#u (mm)";
    s.title = "amplitude a against the push point #gd#dx#u, by #gd#dy#u (paper Fig. 4)";
    s.group_prefix = "#gd#dy#u = ";
    s.group_unit = " mm";
    s.panels = {{"a (mm)", "amplitude_mm_mean", "amplitude_mm_std"}};
  } else if (kind == "angle") {
    s.xcol = "front_angle_deg";
    s.gcol = "pressure_Pa";
    s.xlabel = "spatula angle #ga (deg)";
    s.title = "#gl/l and a/l against the spatula angle #ga, by P (paper Fig. 6)";
    s.group_prefix = "P = ";
    s.group_unit = " Pa";
    s.panels = {{"#gl / l", "lambda_over_l_mean", "lambda_over_l_std"}, {"a / l", "a_over_l_mean", "a_over_l_std"}};
  } else if (kind == "scraping") {
    s.xcol = "front_angle_deg";
    s.gcol = "slider_length_mm";
    s.xlabel = "spatula angle #ga (deg)";
    s.title = "scraping at #gh = 0 (paper Sec. III.C)";
    s.group_prefix = "l = ";
    s.group_unit = " mm";
    Panel share{"area share", "scraping_efficiency_mean", "scraping_efficiency_std"};
    share.mean_col2 = "scraping_under_share_mean";
    share.sd_col2 = "scraping_under_share_std";
    share.name = "heap (efficiency)";
    share.name2 = "under";
    Panel drag{"drag / W#dheap#u", "scraping_drag_over_heap_weight_mean", "scraping_drag_over_heap_weight_std"};
    drag.mean_col2 = "scraping_spatula_drag_over_heap_weight_mean";
    drag.sd_col2 = "scraping_spatula_drag_over_heap_weight_std";
    drag.name = "whole slider";
    drag.name2 = "spatula + corner";
    Panel lift{"lift / W#dheap#u", "scraping_lift_over_heap_weight_mean", "scraping_lift_over_heap_weight_std"};
    lift.mean_col2 = "scraping_spatula_lift_over_heap_weight_mean";
    lift.sd_col2 = "scraping_spatula_lift_over_heap_weight_std";
    lift.name = drag.name;
    lift.name2 = drag.name2;
    s.panels = {share, drag, lift};
    s.stability_legend = false;
    s.n_col = "n_scraping";
    s.needs = "the scraping figure needs runs in slider.mode = \"fixed\" (assets/sweeps/scraping.toml)";
    s.legend_each_panel = true;
  } else if (kind == "force_profile") {
    s.title = "mean normal force on the slider's disks (paper Fig. 7)";
    s.panels = {{"spatula: N (#gmN)", "", "", "along the spatula, from the front corner to its end (mm)"},
                {"plate: N (#gmN)", "", "", "along the plate, from the front corner to the rear (mm)"}};
    s.stability_legend = false;
  } else {
    throw FigureError("--kind " + kind +
                      ": one of pressure (Fig. 5b), push (Fig. 4), angle (Fig. 6), scraping (Sec. III.C), "
                      "force_profile (Fig. 7)");
  }
  return s;
}

// force_profile: one series per group of runs (the runs' slider.mode, or the folder when there is
// no summary.json), each point the mean over the group's runs of a disk's mean normal force, its
// error bar their standard deviation (the spread over beds); the front-corner disk is a series of
// its own, drawn at s = 0 of the spatula's panel.
struct ProfileRun {
  std::string label;
  Table table;
};
std::vector<Series> profile_series(const std::vector<ProfileRun>& runs) {
  struct Acc {
    double s = 0, sum = 0, sum2 = 0;
    int n = 0;
  };
  std::vector<std::string> groups;
  std::map<std::string, std::map<std::pair<int, int>, Acc>> acc;  // group -> (panel, index) -> values
  std::map<std::string, Acc> corner;
  for (const auto& r : runs) {
    const Table& t = r.table;
    const int pc = t.col("part"), ic = t.col("index"), sc = t.col("s_mm"), nc = t.col("mean_normal_N");
    for (const auto& [name, c] : {std::pair{std::string("part"), pc}, {"index", ic}, {"s_mm", sc}, {"mean_normal_N", nc}})
      if (c < 0) throw FigureError(t.path + ": no column " + name + " (is it a run's slider_force_profile.csv?)");
    if (std::find(groups.begin(), groups.end(), r.label) == groups.end()) groups.push_back(r.label);
    for (size_t k = 0; k < t.rows.size(); ++k) {
      if (static_cast<size_t>(pc) >= t.rows[k].size()) continue;
      const std::string& part = t.rows[k][static_cast<size_t>(pc)];
      const double v = t.num(k, nc) * 1e6, s = t.num(k, sc);
      if (!std::isfinite(v) || !std::isfinite(s)) continue;
      Acc* a = nullptr;
      if (part == "corner") a = &corner[r.label];
      else if (part == "spatula" || part == "plate")
        a = &acc[r.label][{part == "spatula" ? 0 : 1, static_cast<int>(t.num(k, ic))}];
      if (!a) continue;
      a->s += s;
      a->sum += v;
      a->sum2 += v * v;
      ++a->n;
    }
  }
  auto point = [](const Acc& a) {
    const double m = a.sum / a.n;
    const double sd = a.n > 1 ? std::sqrt(std::max(0.0, (a.sum2 - a.n * m * m) / (a.n - 1))) : 0.0;
    return Pt{a.s / a.n, m, sd, true};
  };
  std::vector<Series> out;
  for (const auto& g : groups) {
    Series sr;
    sr.key = static_cast<double>(out.size());
    int nruns = 0;
    for (const auto& r : runs) nruns += r.label == g ? 1 : 0;
    sr.label = g + " (" + std::to_string(nruns) + ")";
    for (const auto& [key, a] : acc[g]) sr.pts[key.first].push_back(point(a));
    out.push_back(sr);
  }
  for (const auto& g : groups) {
    if (!corner.count(g)) continue;
    Series sr;
    sr.key = static_cast<double>(out.size());
    sr.label = "corner, " + g;
    sr.pts[0].push_back(point(corner[g]));  // only above: beside the plate's forces it would flatten them
    out.push_back(sr);
  }
  for (auto& s : out)
    for (auto& v : s.pts) std::sort(v.begin(), v.end(), [](const Pt& a, const Pt& b) { return a.x < b.x; });
  return out;
}

std::vector<Series> build_series(const Table& t, const Spec& spec) {
  const int xc = t.col(spec.xcol), gc = t.col(spec.gcol), okc = t.col("n_ok"), uc = t.col("fraction_unstable");
  for (const auto& [name, c] : {std::pair{spec.xcol, xc}, {spec.gcol, gc}, {std::string("n_ok"), okc}})
    if (c < 0) throw FigureError(t.path + ": no column " + name + " (is it a sweep's points.csv?)");
  // per role (the panels' first and second quantity), each panel's mean and sd columns
  std::vector<int> mc[2], sc[2];
  bool second = false;
  for (const auto& p : spec.panels) {
    mc[0].push_back(t.col(p.mean_col));
    sc[0].push_back(t.col(p.sd_col));
    if (mc[0].back() < 0) throw FigureError(t.path + ": no column " + p.mean_col);
    mc[1].push_back(p.mean_col2.empty() ? -1 : t.col(p.mean_col2));
    sc[1].push_back(p.sd_col2.empty() ? -1 : t.col(p.sd_col2));
    if (!p.mean_col2.empty() && mc[1].back() < 0) throw FigureError(t.path + ": no column " + p.mean_col2);
    second = second || !p.mean_col2.empty();
  }
  const int nc = spec.n_col.empty() ? -1 : t.col(spec.n_col);
  if (!spec.n_col.empty() && nc < 0) throw FigureError(t.path + ": no column " + spec.n_col);
  std::vector<Series> out;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const double x = t.num(r, xc), g = t.num(r, gc), nok = t.num(r, okc);
    if (!std::isfinite(x) || !(nok > 0)) continue;
    // standard errors: the sd over the n seeds that have the value, over sqrt(n)
    const double n = nc >= 0 ? t.num(r, nc) : kNaN;
    const double err_scale = nc < 0 ? 1.0 : (n >= 2 ? 1.0 / std::sqrt(n) : 0.0);
    for (int role = 0; role < (second ? 2 : 1); ++role) {
      Series* s = nullptr;
      for (auto& e : out)
        if (e.role == role &&
            ((std::isnan(g) && std::isnan(e.key)) || std::fabs(e.key - g) <= 1e-6 * std::max(1.0, std::fabs(g))))
          s = &e;
      if (!s) {
        out.emplace_back();
        s = &out.back();
        s->key = g;
        s->role = role;
        s->label = std::isnan(g) ? std::string("all") : spec.group_prefix + fmt_g(g) + spec.group_unit;
      }
      const bool unstable = t.num(r, uc) >= 0.5;
      for (size_t p = 0; p < spec.panels.size(); ++p) {
        if (mc[role][p] < 0) continue;
        const double y = t.num(r, mc[role][p]), sd = t.num(r, sc[role][p]) * err_scale;
        if (std::isfinite(y)) s->pts[p].push_back({x, y, std::isfinite(sd) ? sd : 0.0, unstable});
      }
    }
  }
  // a sweep that never varied the x column would draw every point on one vertical line: refuse,
  // naming the kind whose x column the sweep did vary
  auto distinct = [&](int c) {
    std::vector<double> v;
    for (size_t r = 0; r < t.rows.size(); ++r)
      if (const double x = t.num(r, c); std::isfinite(x) && t.num(r, okc) > 0) v.push_back(x);
    std::sort(v.begin(), v.end());
    return static_cast<size_t>(std::unique(v.begin(), v.end()) - v.begin());
  };
  if (t.rows.size() > 1 && distinct(xc) < 2) {
    std::string hint;
    for (const char* k : {"pressure", "push", "angle"})
      if (const int c = t.col(spec_for(k).xcol); c >= 0 && c != xc && distinct(c) >= 2)
        hint = "; it varies " + spec_for(k).xcol + ": --kind " + k;
    throw FigureError(t.path + ": every point has the same " + spec.xcol + " (" + fmt_g(t.num(0, xc)) +
                      "), so a --kind figure against it would be one vertical line" + hint);
  }
  std::sort(out.begin(), out.end(),
            [](const Series& a, const Series& b) { return a.key != b.key ? a.key < b.key : a.role < b.role; });
  for (auto& s : out)
    for (auto& v : s.pts) std::sort(v.begin(), v.end(), [](const Pt& a, const Pt& b) { return a.x < b.x; });
  return out;
}

// colours of cmap0: 0 background, 1 black, 2 grid, 3.. series
constexpr int kSeriesColors[][3] = {{31, 119, 180}, {214, 39, 40},  {44, 160, 44},  {148, 103, 189},
                                    {255, 127, 14}, {140, 86, 75},  {23, 190, 207}, {188, 189, 34}};
constexpr int kNColors = 8;
// Hershey glyphs: open and filled circle, square, triangle, star
constexpr const char* kOpen[] = {"#(840)", "#(841)", "#(842)", "#(844)"};
constexpr const char* kFilled[] = {"#(850)", "#(851)", "#(852)", "#(856)"};
// The filled Hershey glyphs are drawn about half as large as the open ones; the unicode glyphs of
// the cairo devices only the filled circle is.
double g_filled_scale[4] = {1.9, 1.9, 1.9, 1.9};

void draw(plstream& pls, const Spec& spec, const std::vector<Series>& series, const std::string& title,
          const std::string& subtitle, bool logx) {
  pls.adv(0);
  pls.schr(0, 0.9);
  pls.syax(5, 0);  // a/l as 0.035, not 3.5 with a (x10^-2) that collides with the panel above
  const size_t np = spec.panels.size();
  // x range shared by the panels, or each panel's own when it has its own axis
  auto x_range = [&](int only, double& x0, double& x1) {
    x0 = std::numeric_limits<double>::infinity(), x1 = -x0;
    for (const auto& s : series)
      for (size_t p = 0; p < np; ++p) {
        if (only >= 0 && static_cast<int>(p) != only) continue;
        for (const auto& pt : s.pts[p]) {
          const double x = logx ? std::log10(pt.x) : pt.x;
          x0 = std::min(x0, x);
          x1 = std::max(x1, x);
        }
      }
    if (!(x1 > x0)) {
      const double c = std::isfinite(x0) ? x0 : 0.0;
      x0 = c - (logx ? 0.3 : std::max(1.0, std::fabs(c) * 0.2));
      x1 = c + (logx ? 0.3 : std::max(1.0, std::fabs(c) * 0.2));
    } else {
      const double pad = 0.06 * (x1 - x0);
      x0 -= pad;
      x1 += pad;
    }
  };
  bool own_x = false;
  for (const auto& p : spec.panels) own_x = own_x || !p.xlabel.empty();
  const double left = 0.11, right = own_x ? 0.64 : (spec.legend_each_panel ? 0.68 : 0.70), top = 0.87,
               bottom = 0.12, gap = own_x ? 0.13 : 0.08;
  // legends name the group only when there are several
  bool several_groups = false;
  for (const auto& sr : series) several_groups = several_groups || sr.key != series.front().key;
  const double h = (top - bottom - gap * double(np - 1)) / double(np);
  for (size_t p = 0; p < np; ++p) {
    double y1 = 0;
    for (const auto& s : series)
      for (const auto& pt : s.pts[p]) y1 = std::max(y1, pt.y + pt.sd);
    y1 = y1 > 0 ? y1 * 1.1 : 1.0;
    const double vt = top - double(p) * (h + gap);
    double x0, x1;
    x_range(spec.panels[p].xlabel.empty() ? -1 : static_cast<int>(p), x0, x1);
    pls.vpor(left, right, vt - h, vt);
    pls.wind(x0, x1, 0.0, y1);
    const std::string xo = logx ? "l" : "";
    pls.col0(2);
    pls.box(("g" + xo).c_str(), 0, 0, "g", 0, 0);
    pls.col0(1);
    pls.width(1.5);
    pls.box(("bcnst" + xo).c_str(), 0, 0, "bcnstv", 0, 0);
    pls.mtex("l", 5.6, 0.5, 0.5, spec.panels[p].ylabel.c_str());
    if (!spec.panels[p].xlabel.empty()) pls.mtex("b", 3.0, 0.5, 0.5, spec.panels[p].xlabel.c_str());
    else if (p + 1 == np) pls.mtex("b", 3.3, 0.5, 0.5, spec.xlabel.c_str());
    if (p == 0) {
      pls.schr(0, 0.9);
      pls.mtex("t", 3.4, 0.5, 0.5, title.c_str());
      pls.schr(0, 0.75);
      pls.mtex("t", 1.9, 0.5, 0.5, subtitle.c_str());
      pls.schr(0, 0.9);
    }
    bool empty = true;
    for (const auto& sr : series) empty = empty && sr.pts[p].empty();
    if (empty) {
      pls.col0(1);
      const bool lam = spec.panels[p].mean_col.rfind("lambda", 0) == 0;
      pls.schr(0, 0.7);
      pls.mtex("t", -3.0, 0.5, 0.5, lam ? "no wavelength: no wake was periodic" : "no finished run has this value");
      pls.schr(0, 0.9);
    }
    for (size_t k = 0; k < series.size(); ++k) {
      const auto& v = series[k].pts[p];
      if (v.empty()) continue;
      std::vector<PLFLT> x, y, lo, hi;
      for (const auto& pt : v) {
        x.push_back(logx ? std::log10(pt.x) : pt.x);
        y.push_back(pt.y);
        lo.push_back(std::max(0.0, pt.y - pt.sd));
        hi.push_back(pt.y + pt.sd);
      }
      const int n = static_cast<int>(x.size());
      pls.col0(3 + static_cast<int>(k % kNColors));
      pls.width(2.0);
      pls.line(n, x.data(), y.data());
      pls.width(1.5);
      pls.smin(0, 2.0);  // error bar caps
      pls.erry(n, x.data(), lo.data(), hi.data());
      for (size_t i = 0; i < v.size(); ++i) {
        const int shape = static_cast<int>(k % 4);
        pls.schr(0, v[i].unstable ? 1.3 * g_filled_scale[shape] : 1.3);
        pls.string(1, &x[i], &y[i], v[i].unstable ? kFilled[shape] : kOpen[shape]);
      }
      pls.schr(0, 0.9);
    }
    if (p == 0 || spec.legend_each_panel) {
      // legend: one entry per series (each panel's own, named by its quantities, when the panels
      // draw different ones), then what filled and open mean
      const Panel& pn = spec.panels[p];
      std::vector<size_t> shown;
      for (size_t k = 0; k < series.size(); ++k)
        if (!spec.legend_each_panel || series[k].role == 0 || !pn.mean_col2.empty()) shown.push_back(k);
      const int extra = spec.stability_legend ? 2 : 0;
      const int ns = static_cast<int>(shown.size()) + extra;
      std::vector<PLINT> opts, tcol, lcol, lsty, scol, snum;
      std::vector<PLFLT> lwid, sscale;
      std::vector<std::string> texts, syms;
      for (size_t k : shown) {
        opts.push_back(PL_LEGEND_LINE | PL_LEGEND_SYMBOL);
        const std::string& name = series[k].role == 0 ? pn.name : pn.name2;
        if (!spec.legend_each_panel || name.empty()) texts.push_back(series[k].label);
        else texts.push_back(several_groups ? series[k].label + ": " + name : name);
        syms.push_back(kFilled[k % 4]);
        tcol.push_back(1);
        lcol.push_back(3 + static_cast<int>(k % kNColors));
        scol.push_back(3 + static_cast<int>(k % kNColors));
        sscale.push_back(g_filled_scale[k % 4]);
      }
      if (spec.stability_legend) {
        opts.push_back(PL_LEGEND_SYMBOL);
        texts.push_back("filled: ripples");
        syms.push_back(kFilled[0]);
        sscale.push_back(g_filled_scale[0]);
        opts.push_back(PL_LEGEND_SYMBOL);
        texts.push_back("open: stable");
        syms.push_back(kOpen[0]);
        sscale.push_back(1.0);
      }
      for (int i = 0; i < extra; ++i) {
        tcol.push_back(1);
        lcol.push_back(1);
        scol.push_back(1);
      }
      for (int i = 0; i < ns; ++i) {
        lsty.push_back(1);
        lwid.push_back(2.0);
        snum.push_back(1);
      }
      std::vector<const char*> tp, sp;
      for (auto& t : texts) tp.push_back(t.c_str());
      for (auto& t : syms) sp.push_back(t.c_str());
      PLFLT lw = 0, lh = 0;
      pls.width(1.0);
      // one legend for the figure: at the page's top right; one per panel: right of its panel
      const PLINT where = spec.legend_each_panel
                              ? PL_POSITION_RIGHT | PL_POSITION_TOP | PL_POSITION_OUTSIDE | PL_POSITION_VIEWPORT
                              : PL_POSITION_RIGHT | PL_POSITION_TOP | PL_POSITION_INSIDE | PL_POSITION_SUBPAGE;
      pls.legend(&lw, &lh, PL_LEGEND_BOUNDING_BOX, where, spec.legend_each_panel ? 0.02 : 0.015,
                 spec.legend_each_panel ? 0.0 : 0.13, 0.05,
                 0, 1, 1, 0, 0, ns, opts.data(), 0.8, 0.8, 2.0, 0.0, tcol.data(), tp.data(), nullptr, nullptr,
                 nullptr, nullptr, lcol.data(), lsty.data(), lwid.data(), scol.data(), sscale.data(), snum.data(),
                 sp.data());
    }
  }
}

int on_plplot_exit(const char* msg) {
  std::cerr << "sandslider: error: PLplot: " << (msg ? msg : "") << std::endl;
  std::exit(kOutput);
  return 1;
}

// Text and symbols in PLplot's own Hershey strokes on every device, so that a figure looks the
// same in PNG, PDF and SVG and every glyph exists (the PDF driver's base fonts lack the open
// symbols; unicode drivers size the symbol glyphs unevenly).
void hershey_everywhere() {
  PLStream* st = nullptr;
  plgpls(&st);
  if (st) {
    st->dev_text = 0;
    st->dev_hrshsym = 1;
  }
}

void set_palette(plstream& pls) {
  pls.scmap0n(3 + kNColors);
  pls.scol0(0, 255, 255, 255);
  pls.scol0(1, 0, 0, 0);
  pls.scol0(2, 225, 225, 225);
  for (int k = 0; k < kNColors; ++k) pls.scol0(3 + k, kSeriesColors[k][0], kSeriesColors[k][1], kSeriesColors[k][2]);
}

}  // namespace

std::vector<std::string> plplot_devices() {
  const char** menu = nullptr;
  const char** names = nullptr;
  int n = 64;
  std::vector<const char*> m(static_cast<size_t>(n)), d(static_cast<size_t>(n));
  menu = m.data();
  names = d.data();
  plgDevs(&menu, &names, &n);
  std::vector<std::string> out;
  for (int i = 0; i < n; ++i)
    if (names[i]) out.emplace_back(names[i]);
  return out;
}

Image plplot_mem_image(int width, int height, const std::function<void(plstream&)>& setup,
                       const std::function<void(plstream&)>& draw_fn) {
  // PLplot's memory device rasterises 1-pixel lines and Hershey text: draw 3x larger, thicken
  // by one pixel, average 3x3 blocks: antialiased lines about 1 output pixel wide.
  constexpr int S = 3;
  const int W = width * S, H = height * S;
  std::vector<unsigned char> buf(static_cast<size_t>(W) * H * 3, 255);
  {
    plstream pls;
    pls.sexit(on_plplot_exit);
    pls.sdev("mem");
    pls.smem(W, H, buf.data());
    if (setup) setup(pls);
    pls.init();
    draw_fn(pls);
  }
  std::vector<unsigned char> thick(buf.size());
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      int best = 766;
      const unsigned char* bp = nullptr;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int yy = y + dy, xx = x + dx;
          if (yy < 0 || xx < 0 || yy >= H || xx >= W) continue;
          const unsigned char* p = &buf[(static_cast<size_t>(yy) * W + xx) * 3];
          const int v = p[0] + p[1] + p[2];
          if (v < best) best = v, bp = p;
        }
      std::memcpy(&thick[(static_cast<size_t>(y) * W + x) * 3], bp, 3);
    }
  Image img(width, height, Rgba{255, 255, 255, 255});
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      int sum[3] = {0, 0, 0};
      for (int j = 0; j < S; ++j)
        for (int i = 0; i < S; ++i) {
          const unsigned char* p = &thick[(static_cast<size_t>(y * S + j) * W + (x * S + i)) * 3];
          for (int c = 0; c < 3; ++c) sum[c] += p[c];
        }
      img.set(x, y,
              Rgba{static_cast<uint8_t>((sum[0] + S * S / 2) / (S * S)), static_cast<uint8_t>((sum[1] + S * S / 2) / (S * S)),
                   static_cast<uint8_t>((sum[2] + S * S / 2) / (S * S)), 255});
    }
  return img;
}

// The runs of a force profile: each input a run folder or its slider_force_profile.csv, labelled
// by the run's slider.mode (summary.json beside it), or by its folder without one.
static std::vector<ProfileRun> read_profile_runs(const std::vector<std::string>& inputs) {
  std::vector<ProfileRun> runs;
  for (const auto& name : inputs) {
    fs::path f = name;
    if (fs::is_directory(f)) f /= "slider_force_profile.csv";
    if (!fs::exists(f))
      throw FigureError(f.string() + ": no such file (give run folders made with output.force_profile = true, or their "
                        "slider_force_profile.csv)");
    ProfileRun r;
    r.table = read_table(f.string());
    const fs::path dir = f.parent_path().empty() ? fs::path(".") : f.parent_path();
    r.label = fs::weakly_canonical(fs::absolute(dir)).filename().string();
    std::ifstream sj(dir / "summary.json");
    if (sj) {
      try {
        const auto j = nlohmann::json::parse(sj);
        r.label = j.value("slider_mode", r.label);
      } catch (const nlohmann::json::exception&) {
      }
    }
    runs.push_back(std::move(r));
  }
  return runs;
}

static void read_sweep_series(fs::path& in, fs::path& folder, std::string& kind,
                              std::string& sweep_name, Spec& spec, std::vector<Series>& series, bool& logx);
static std::string write_figure(const FigureOptions& opt, const fs::path& in, const fs::path& folder,
                                const std::string& kind, const Spec& spec, const std::vector<Series>& series,
                                bool logx, const std::string& subtitle);

std::string make_figure(const FigureOptions& opt) {
  fs::path in = opt.input;
  fs::path folder;
  std::string kind = opt.kind, subtitle;
  Spec spec;
  std::vector<Series> series;
  bool logx = false;
  if (kind == "force_profile") {
    std::vector<std::string> inputs = {opt.input};
    inputs.insert(inputs.end(), opt.more_inputs.begin(), opt.more_inputs.end());
    const std::vector<ProfileRun> runs = read_profile_runs(inputs);
    spec = spec_for(kind);
    series = profile_series(runs);
    if (series.empty()) throw FigureError(runs.front().table.path + ": no spatula or plate disk in the profile");
    folder = fs::is_directory(in) ? in : (in.parent_path().empty() ? fs::path(".") : in.parent_path());
    in = runs.front().table.path;
    subtitle = std::to_string(runs.size()) + (runs.size() == 1 ? " run" : " runs") +
               " (a series' in brackets); error bars: their standard deviation";
  } else {
    if (!opt.more_inputs.empty())
      throw FigureError(opt.more_inputs.front() + ": --kind " + (kind.empty() ? std::string("of a sweep") : kind) +
                        " reads one sweep folder (several inputs are for --kind force_profile)");
    std::string sweep_name;
    read_sweep_series(in, folder, kind, sweep_name, spec, series, logx);
    subtitle = "sweep " + pl_escape(sweep_name) + "; error bars: standard " +
               (spec.n_col.empty() ? "deviation" : "error") + " over seeds";
  }
  return write_figure(opt, in, folder, kind, spec, series, logx, subtitle);
}

// A sweep's points.csv as the series of its figure.
static void read_sweep_series(fs::path& in, fs::path& folder, std::string& kind,
                       std::string& sweep_name, Spec& spec, std::vector<Series>& series, bool& logx) {
  if (fs::is_directory(in)) {
    folder = in;
    in = in / "points.csv";
  } else {
    folder = in.parent_path().empty() ? fs::path(".") : in.parent_path();
    if (in.filename() == "results.csv") in = folder / "points.csv";
  }
  if (!fs::exists(in))
    throw FigureError(in.string() + ": no such file (give a sweep folder or its points.csv)");
  sweep_name = fs::weakly_canonical(fs::absolute(folder)).filename().string();
  {
    std::ifstream mf(folder / "manifest.json");
    if (mf) {
      try {
        const auto j = nlohmann::json::parse(mf);
        sweep_name = j.value("name", sweep_name);
        if (kind.empty()) kind = j.value("figure", std::string());
      } catch (const nlohmann::json::exception&) {
      }
    }
  }
  if (kind.empty())
    throw FigureError("--kind is needed (pressure, push, angle or scraping): the sweep names no [sweep] figure");
  if (kind == "force_profile")
    throw FigureError(in.string() + ": --kind force_profile reads run folders, not a sweep's points.csv");
  spec = spec_for(kind);
  const Table table = read_table(in.string());
  series = build_series(table, spec);
  if (series.empty())
    throw FigureError(in.string() + ": no point has a finished run yet (n_ok = 0 everywhere)");
  if (!spec.needs.empty()) {
    bool any = false;
    for (const auto& sr : series) any = any || !sr.pts[0].empty();
    if (!any) throw FigureError(in.string() + ": no point has a " + spec.panels[0].mean_col + ": " + spec.needs);
  }
  logx = false;
  if (kind == "pressure") {
    double lo = std::numeric_limits<double>::infinity(), hi = 0;
    for (const auto& s : series)
      for (const auto& v : s.pts)
        for (const auto& p : v) lo = std::min(lo, p.x), hi = std::max(hi, p.x);
    logx = lo > 0 && hi / lo >= 8;
  }
}

// The figure's file, on the device its extension and --device choose.
static std::string write_figure(const FigureOptions& opt, const fs::path& in, const fs::path& folder, const std::string& kind,
                         const Spec& spec, const std::vector<Series>& series, bool logx, const std::string& subtitle) {

  // the file and the device
  const std::string out = opt.out.empty() ? (folder / ("figure_" + kind + ".png")).string() : opt.out;
  std::string ext = fs::path(out).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext != ".png" && ext != ".pdf" && ext != ".svg")
    throw FigureError(out + ": the figure is written as .png, .pdf or .svg");
  const std::vector<std::string> devs = plplot_devices();
  auto have = [&](const std::string& d) { return std::find(devs.begin(), devs.end(), d) != devs.end(); };
  std::string dev = opt.device;
  if (dev == "auto") {
    if (ext == ".png") dev = have("pngcairo") ? "pngcairo" : "mem";
    if (ext == ".pdf") dev = have("pdfcairo") ? "pdfcairo" : "pdf";
    if (ext == ".svg") dev = "svg";
  }
  for (double& f : g_filled_scale) f = 1.9;
  const std::map<std::string, std::string> dev_ext = {{"pngcairo", ".png"}, {"mem", ".png"}, {"pdfcairo", ".pdf"},
                                                      {"pdf", ".pdf"},      {"svg", ".svg"}, {"svgcairo", ".svg"}};
  if (!dev_ext.count(dev) || dev_ext.at(dev) != ext)
    throw FigureError("--device " + dev + " cannot write " + ext + " (png: pngcairo or mem; pdf: pdfcairo or pdf; svg: svg or svgcairo)");
  if (!have(dev)) {
    std::string list;
    for (const auto& d : devs) list += (list.empty() ? "" : ", ") + d;
    throw FigureError("--device " + dev + ": not available in this PLplot (available: " + list +
                      "; Debian's plplot-driver-cairo adds pngcairo, pdfcairo, svgcairo)");
  }
  if (opt.width < 200 || opt.height < 150 || opt.width > 8000 || opt.height > 8000)
    throw FigureError("--size " + std::to_string(opt.width) + "x" + std::to_string(opt.height) +
                      ": between 200x150 and 8000x8000 pixels");
  const fs::path parent = fs::path(out).parent_path();
  if (!parent.empty() && !fs::is_directory(parent))
    throw std::runtime_error(out + ": cannot write the figure: no folder " + parent.string());
  const std::string tmp = out + ".tmp" + ext;
  {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw std::runtime_error(out + ": cannot write the figure: " + std::strerror(errno));
    std::fclose(f);
  }
  const std::string title = opt.title.empty() ? spec.title : pl_escape(opt.title);

  if (dev == "mem") {
    Image img = plplot_mem_image(
        opt.width, opt.height, [](plstream& pls) { set_palette(pls); },
        [&](plstream& pls) { draw(pls, spec, series, title, subtitle, logx); });
    img.set_text("Software", std::string("sandslider ") + SANDSLIDER_VERSION + " figure (PLplot)");
    img.set_text("Title", title);
    img.set_text("Source", fs::absolute(in).lexically_normal().string());
    std::remove(tmp.c_str());
    PngWriteOptions po;  // a figure is written once: zlib's smallest
    po.frame_deflate = false;
    po.zlib_level = 9;
    try {
      write_png(out, img, po);
    } catch (const ImageIoError& e) {
      throw std::runtime_error(e.what());
    }
    return out;
  }

  {
    plstream pls;
    pls.sexit(on_plplot_exit);
    pls.sdev(dev.c_str());
    pls.sfnam(tmp.c_str());
    // vector pages: 0.6 pt per requested pixel (1200x900 -> 720x540 pt); cairo PNG in pixels
    const bool raster = dev == "pngcairo";
    const double scale = raster ? 1.0 : 0.6;
    pls.spage(0, 0, static_cast<PLINT>(opt.width * scale), static_cast<PLINT>(opt.height * scale), 0, 0);
    set_palette(pls);
    // Hershey text and symbols (as on the mem device): the pdf driver has an option for it,
    // PLplot's svg driver takes it from the stream; the cairo devices keep their own fonts.
    if (dev == "pdf") pls.setopt("drvopt", "text=0,hrshsym=1");
    const bool unicode = dev.find("cairo") != std::string::npos;
    for (int k = 1; k < 4; ++k) g_filled_scale[k] = unicode ? 1.0 : 1.9;
    pls.init();
    if (dev == "svg") hershey_everywhere();
    draw(pls, spec, series, title, subtitle, logx);
  }
  if (!fs::exists(tmp) || fs::file_size(tmp) == 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error(out + ": PLplot's " + dev + " device wrote nothing");
  }
  if (std::rename(tmp.c_str(), out.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    throw std::runtime_error(out + ": cannot write the figure: " + std::strerror(err));
  }
  return out;
}

}  // namespace ss::app
