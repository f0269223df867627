// sandslider flow RECORDING [--frames a:b:step] [--box X0,X1,Y0,Y1] [--cell-mm C] [--kernel-mm W]
//                 [--out DIR] [--min-rings N] [-q]
// The grains' velocity in the slider's frame, coarse-grained and averaged over frames of a
// recording (physics/analysis/coarse_grain.h), its vorticity and the vortices in it
// (physics/analysis/vortex.h): the field as CSV and VTK ImageData, the vortices printed and as CSV.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "app/commands.h"
#include "app/common.h"
#include "app/render_options.h"
#include "app/replay.h"
#include "physics/analysis/coarse_grain.h"
#include "physics/analysis/vortex.h"
#include "physics/io/export.h"

namespace fs = std::filesystem;

namespace ss::app {

namespace {

struct FlowArgs {
  std::string recording, frames, box, cell_mm, kernel_mm, out;
  int min_rings = 1;
  bool quiet = false;
};

std::string mm(double m, int prec = 2) {
  char b[40];
  std::snprintf(b, sizeof b, "%.*f", prec, m * 1e3);
  return b;
}

std::string vortices_csv(const VortexSearch& s) {
  std::ostringstream o;
  o << "x_mm,y_mm,circulation_m2_s,swirl_1_s,spiral_1_s,vorticity_1_s,closed_rings,radius_mm,area_mm2,sense,accepted\n";
  auto row = [&](const Vortex& v, bool ok) {
    o.precision(9);
    o << v.x_m * 1e3 << ',' << v.y_m * 1e3 << ',' << v.circulation_m2_s << ',' << v.swirl_s << ',' << v.spiral_s << ','
      << v.vorticity_s << ',' << v.closed_rings << ',' << v.radius_m * 1e3 << ',' << v.area_m2 * 1e6 << ','
      << (v.counter_clockwise() ? "ccw" : "cw") << ',' << (ok ? 1 : 0) << '\n';
  };
  for (const auto& v : s.vortices) row(v, true);
  for (const auto& v : s.rejected) row(v, false);
  return o.str();
}

void run_flow(const FlowArgs& a) {
  auto rec_ptr = open_recording(a.recording, "flow");
  const RecordingReader& rec = *rec_ptr;
  const Scene scene = recording_scene(rec, "flow");
  FrameRange range;
  FrameSelection sel;
  FlowFieldParams fp = frame_flow_params(scene);
  try {
    if (!a.frames.empty()) range = parse_frame_range(a.frames);
    sel = select_frames(rec, range);
    if (!a.box.empty()) parse_flow_box(a.box, "--box", fp);
    if (!a.cell_mm.empty()) fp.cell_m = parse_positive_mm(a.cell_mm, "--cell-mm", 100);
    fp.kernel_width_m = a.kernel_mm.empty() ? fp.cell_m : parse_positive_mm(a.kernel_mm, "--kernel-mm", 100);
  } catch (const std::invalid_argument& e) {
    fail(rec.frames() == 0 ? kBadInput : kUsage, e.what());
  }
  if (a.min_rings < 0) fail(kUsage, "--min-rings " + std::to_string(a.min_rings) + ": a whole number >= 0");
  if (sel.frames.empty()) fail(kBadInput, rec.path() + ": none of the frames asked for can be read: " + rec.damage());
  if (sel.missing > 0)
    std::cerr << "sandslider flow: warning: " << sel.missing << " of the frames asked for are past the damage: " << rec.damage()
              << std::endl;
  const std::string out = a.out.empty() ? (fs::path(rec.path()).parent_path() / "flow").string() : a.out;
  try {
    make_out_dir(out);
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }

  // the grid's top follows the grains: the highest grain over the frames, plus one kernel width
  std::vector<FrameSnapshot> frames;
  std::vector<std::string> lost;
  Progress prog("flow", a.quiet);
  double top = -INFINITY;
  for (size_t i = 0; i < sel.frames.size(); ++i) {
    try {
      frames.push_back(rec.read(sel.frames[i]));
    } catch (const RecordingError& e) {
      lost.push_back(e.what());
      continue;
    }
    if (a.box.empty()) top = std::max(top, grains_top_in_flow_box(frames.back(), fp));
    prog.update(0.5 * double(i + 1) / double(sel.frames.size()), "reading frame " + std::to_string(sel.frames[i]));
  }
  if (frames.empty()) fail(kBadInput, rec.path() + ": no frame asked for could be read: " + lost.front());
  if (a.box.empty() && std::isfinite(top)) fp.y_max_m = std::max(fp.y_min_m + fp.cell_m, top + fp.kernel_width_m);
  std::unique_ptr<FlowField> flow;
  try {
    flow = std::make_unique<FlowField>(fp);
  } catch (const std::invalid_argument& e) {
    fail(kUsage, std::string("flow: --box ") + (a.box.empty() ? "(default)" : a.box) + ", --cell-mm " +
                     (a.cell_mm.empty() ? "(default)" : a.cell_mm) + ": " + e.what());
  }
  for (size_t i = 0; i < frames.size(); ++i) {
    flow->accumulate(frames[i]);
    prog.update(0.5 + 0.4 * double(i + 1) / double(frames.size()), "averaging");
  }
  frames.clear();
  const GridField g = flow->velocity_grid();
  const std::vector<double> w = vorticity(g);
  VortexParams vp;
  vp.min_closed_rings = a.min_rings;
  prog.update(0.9, "looking for vortices");
  const VortexSearch vs = find_vortices(g, vp);
  size_t valid = 0;
  for (auto v : g.valid) valid += v;

  const std::string csv = (fs::path(out) / "flow.csv").string(), vti = (fs::path(out) / "flow.vti").string(),
                    vcsv = (fs::path(out) / "vortices.csv").string();
  try {
    std::ostringstream a1, a2;
    write_flow_csv(a1, *flow, w);
    write_flow_vti(a2, *flow, w);
    write_text_atomic(csv, a1.str());
    write_text_atomic(vti, a2.str());
    write_text_atomic(vcsv, vortices_csv(vs));
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  std::printf("flow: %zu frames (%s) of %s averaged in the slider frame\n", sel.frames.size() - lost.size(),
              a.frames.empty() ? "all" : a.frames.c_str(), rec.path().c_str());
  std::printf("flow: grid %d x %d nodes, cell %s mm, kernel %s mm, box x %s..%s mm, y %s..%s mm%s; %zu nodes hold grains\n",
              flow->nx(), flow->ny(), mm(fp.cell_m, 3).c_str(), mm(fp.kernel_width_m, 3).c_str(), mm(fp.x_min_m).c_str(),
              mm(fp.x_max_m).c_str(), mm(fp.y_min_m).c_str(), mm(fp.y_max_m).c_str(),
              a.box.empty() ? " (top: the highest grain + one kernel width)" : "", valid);
  std::printf("flow: wrote %s, %s, %s\n", csv.c_str(), vti.c_str(), vcsv.c_str());
  std::printf("flow: %d stagnation points, %zu of complex type; %zu vortices (a closed streamline on at least %d ring%s)\n",
              vs.stagnation_points, vs.vortices.size() + vs.rejected.size(), vs.vortices.size(), a.min_rings,
              a.min_rings == 1 ? "" : "s");
  auto line = [](const Vortex& v, const char* tag) {
    std::printf("%s x = %8.3f mm  y = %7.3f mm  circulation = %+.3e m^2/s  swirl = %.3g 1/s  spiral = %+.3g 1/s  "
                "closed rings = %d (radius %.3f mm, area %.3f mm^2)  %s\n",
                tag, v.x_m * 1e3, v.y_m * 1e3, v.circulation_m2_s, v.swirl_s, v.spiral_s, v.closed_rings,
                v.radius_m * 1e3, v.area_m2 * 1e6, v.counter_clockwise() ? "counter-clockwise" : "clockwise");
  };
  for (const auto& v : vs.vortices) line(v, "vortex ");
  for (size_t k = 0; k < vs.rejected.size() && k < 5; ++k)
    line(vs.rejected[k], vs.rejected[k].closed_rings >= a.min_rings ? "  same cell as a larger vortex:" : "  spiral point, not closed:");
  if (vs.rejected.size() > 5) std::printf("  ... and %zu more spiral points in %s\n", vs.rejected.size() - 5, vcsv.c_str());
  std::fflush(stdout);
  if (!lost.empty()) {
    std::string msg = rec.path() + ": " + std::to_string(lost.size()) + " of the frames asked for could not be read";
    for (const auto& l : lost) msg += "; " + l;
    fail(kBadInput, msg + "; the field averages the others");
  }
}

}  // namespace

void add_flow_command(CLI::App& app) {
  auto args = std::make_shared<FlowArgs>();
  CLI::App* c = app.add_subcommand(
      "flow", "The flow in the slider's frame averaged over frames of a recording: field (CSV, VTK .vti) and vortices");
  c->add_option("recording", args->recording, "a recording (recording.ssrec, written by run)")->required();
  c->add_option("--frames", args->frames, "N, a:b or a:b:step: the frames averaged (default: all); choose them after the heap stops growing");
  c->add_option("--box", args->box,
                "X0,X1,Y0,Y1 in mm: the grid, x from the slider's plate middle, y above the bed's base "
                "(default: 1.1 view widths, from y = 0 to the highest grain)");
  c->add_option("--cell-mm", args->cell_mm, "node spacing in mm (default: half a grain diameter)");
  c->add_option("--kernel-mm", args->kernel_mm, "width w of the Gaussian kernel in mm (default: the cell)");
  c->add_option("--out,-o", args->out, "folder for flow.csv, flow.vti and vortices.csv (default: flow/ beside the recording)");
  c->add_option("--min-rings", args->min_rings,
                "a vortex needs a closed streamline on at least this many rings, one cell apart (default 1)");
  c->add_flag("--quiet,-q", args->quiet, "no progress on stderr");
  c->callback([args] { run_flow(*args); });
}

}  // namespace ss::app
