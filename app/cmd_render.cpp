// sandslider render RECORDING [--frames a:b:step] [--layers ...] [--camera ...] [--size WxH]
//                   [--gl osmesa|egl] [--fps N] [--crf Q] [--layout scene|teaching] --out DIR|FILE.mp4|FILE.png
// Re-renders frames of a recording (physics/io/recording.h) with any layers and camera, without
// simulating again: PNG frames into a folder, one MP4, or one PNG. docs/teaching.md.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <fstream>

#include "app/commands.h"
#include "app/common.h"
#include "app/render_options.h"
#include "app/replay.h"
#include "app/teaching.h"
#include "physics/analysis/coarse_grain.h"
#include "render/frame_averages.h"
#include "render/layer.h"
#include "render/renderer.h"
#include "render/video.h"

namespace fs = std::filesystem;

namespace ss::app {

namespace {

struct RenderArgs {
  std::string recording, frames, layers, camera, size, gl = "osmesa", out, layout = "scene", traces = "auto";
  std::string flow_box, flow_cell_mm, streamline_spacing_mm;
  bool flow_background = false;
  double fps = 0;
  // picture options ("" = the scene's [output] value)
  std::string force_scale_N_per_px, force_threshold_N, speed_max_mm_s, colour_map;
  int crf = 20;
  std::string preset = "medium";
  bool quiet = false;
};

enum class OutKind { folder, video, png };

std::string lower_ext(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

// The traces of the teaching layout: the run's signals.csv beside the recording when there is one
// (auto) and asked for (signals); else computed from every readable frame of the recording.
Traces teaching_traces(const RecordingReader& rec, const Scene& scene, const std::string& mode, bool quiet) {
  const fs::path dir = fs::path(rec.path()).parent_path();
  const fs::path signals = (dir.empty() ? fs::path(".") : dir) / "signals.csv";
  if (mode != "auto" && mode != "signals" && mode != "frames")
    fail(kUsage, "--traces " + mode + ": one of auto, signals, frames");
  // summary.json's y0_mm: the resting altitude the run measured (NaN when not there)
  double summary_y0 = std::nan("");
  if (std::ifstream sj((dir.empty() ? fs::path(".") : dir) / "summary.json"); sj) {
    try {
      const auto j = nlohmann::json::parse(sj);
      if (j.contains("y0_mm") && j["y0_mm"].is_number()) summary_y0 = j["y0_mm"].get<double>() * 1e-3;
    } catch (const nlohmann::json::exception&) {
    }
  }
  if (mode == "signals" || (mode == "auto" && fs::exists(signals))) {
    if (!fs::exists(signals))
      fail(kBadInput, "--traces signals: no " + signals.string() + " beside the recording (the run writes it there)");
    try {
      Traces t = traces_from_signals_csv(signals.string());
      // a signals.csv of another run would draw wrong traces: it must cover the recording's x
      const double x_last = rec.info(rec.frames() - 1).travel_x_m * 1e3;
      if (t.rows.empty() || (std::isfinite(x_last) && t.rows.back().x_mm + 1.0 < x_last)) {
        if (mode == "signals")
          fail(kBadInput, signals.string() + ": ends at x = " + std::to_string(t.rows.empty() ? 0.0 : t.rows.back().x_mm) +
                              " mm, before the recording's last frame (x = " + std::to_string(x_last) + " mm)");
        std::cerr << "sandslider render: " << signals.string()
                  << " does not cover the recording (another run's?): traces from the frames instead" << std::endl;
      } else {
        t.y0_m = summary_y0;
        return t;
      }
    } catch (const std::runtime_error& e) {
      fail(kBadInput, e.what());
    }
  }
  // from the frames: y0 is the resting altitude, i.e. summary.json's y0_mm, or the slider's y in
  // the frame at x = 0 (the run records one there)
  double y0 = summary_y0;
  std::string y0_from = std::isnan(y0) ? "" : "summary.json y0_mm";
  Traces t;
  t.source = rec.path() + " (frames)";
  Progress prog("render: traces", quiet);
  for (size_t k = 0; k < rec.frames(); ++k) {
    FrameSnapshot f;
    try {
      f = rec.read(k);
    } catch (const RecordingError&) {
      continue;  // reported when the frame itself is rendered
    }
    const double x = rec.info(k).travel_x_m;
    if (std::isnan(y0)) {
      y0 = f.tool_y_m;
      y0_from = std::fabs(x) < 1e-9 ? "frame at x = 0" : "";
      if (y0_from.empty())
        std::cerr << "sandslider render: warning: the recording has no frame at x = 0 and no summary.json is beside "
                     "it: y - y0 and h - h0 are measured from the first frame's altitude"
                  << std::endl;
    }
    t.rows.push_back(trace_row_from_frame(f, x, y0, scene.slider.length_m));
    prog.update(double(k + 1) / double(rec.frames()), "frame " + std::to_string(k));
  }
  t.y0_m = y0;
  return t;
}

void run_render(const RenderArgs& a) {
  if (a.out.empty()) fail(kUsage, "render: --out DIR|FILE.mp4|FILE.png is required");
  auto rec_ptr = open_recording(a.recording, "render");
  const RecordingReader& rec = *rec_ptr;
  const Scene scene = recording_scene(rec, "render");

  // options
  FrameRange range;
  FrameSelection sel;
  RenderOptions opt = scene_render_options(scene);
  FlowFieldParams flow_params;
  int W = scene.output.width_px, H = scene.output.height_px;
  const bool teaching = a.layout == "teaching";
  if (a.layout != "scene" && a.layout != "teaching") fail(kUsage, "--layout " + a.layout + ": one of scene, teaching");
  // a value mistake on the command line exits 1 (kUsage); a recording without frames is bad input
  try {
    if (!a.frames.empty()) range = parse_frame_range(a.frames);
    sel = select_frames(rec, range);
  } catch (const std::invalid_argument& e) {
    fail(rec.frames() == 0 ? kBadInput : kUsage, e.what());
  }
  try {
    if (!a.layers.empty()) opt.layers = parse_layers(a.layers);
    if (!a.size.empty()) parse_size(a.size, W, H);
    else if (teaching) H = 2 * ((H * 4 / 3 + 1) / 2);  // room for the traces under the scene's own frame
    opt.backend = parse_gl(a.gl);
    if (a.flow_background) opt.flow_background = true;
    if (!a.streamline_spacing_mm.empty())
      opt.streamlines.d_sep_m = parse_positive_mm(a.streamline_spacing_mm, "--streamline-spacing-mm", 100);
    flow_params = frame_flow_params(scene);
    if (!a.flow_box.empty()) parse_flow_box(a.flow_box, "--flow-box", flow_params);
    if (!a.flow_cell_mm.empty())
      flow_params.cell_m = flow_params.kernel_width_m = parse_positive_mm(a.flow_cell_mm, "--flow-cell-mm", 100);
    if (opt.layers.count("streamlines")) {
      try {
        FlowField check(flow_params);  // a grid too large is refused here, naming the options
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("--flow-box " + (a.flow_box.empty() ? std::string("(default)") : a.flow_box) +
                                    ", --flow-cell-mm " + (a.flow_cell_mm.empty() ? std::string("(default)") : a.flow_cell_mm) +
                                    ": " + e.what());
      }
    }
  } catch (const std::invalid_argument& e) {
    fail(kUsage, e.what());
  }
  // a layer that only recolours another (heap, speed without grains) draws nothing: say so
  for (const auto& w : layer_warnings(opt.layers)) std::cerr << "sandslider render: warning: " << w << std::endl;
  const std::string ext = lower_ext(a.out);
  OutKind kind = OutKind::folder;
  if (ext == ".mp4") kind = OutKind::video;
  else if (ext == ".png") kind = OutKind::png;
  else if (!ext.empty() && !fs::is_directory(a.out))
    fail(kUsage, "--out " + a.out + ": render writes a folder of PNG frames, FILE.mp4 or FILE.png (not " + ext + ")");
  if (kind == OutKind::png && sel.frames.size() + sel.missing != 1)
    fail(kUsage, "--out " + a.out + ": one PNG takes one frame, --frames " + (a.frames.empty() ? std::string("(all)") : a.frames) +
                        " gives " + std::to_string(sel.frames.size() + sel.missing) + "; give a folder or FILE.mp4");
  if (kind == OutKind::video) {
    if (W % 2 || H % 2) {
      if (!a.size.empty())
        fail(kUsage, "--size " + a.size + ": an H.264 video (yuv420p) needs an even width and height");
      W += W % 2;
      H += H % 2;
    }
  }
  const double fps = a.fps > 0 ? a.fps : scene.output.fps;
  if (!(fps > 0) || fps > 240) fail(kUsage, "--fps " + std::to_string(a.fps) + ": between 0 and 240 frames per second");
  if (a.crf < 0 || a.crf > 51) fail(kUsage, "--crf " + std::to_string(a.crf) + ": between 0 (lossless) and 51");
  const int scene_h = teaching ? teaching_scene_height(H) : H;
  if (teaching && (H - scene_h < 120 || W < 200))
    fail(kUsage, "--layout teaching: the frame " + std::to_string(W) + "x" + std::to_string(H) +
                        " leaves too little room for the traces (give --size of at least 400x300)");
  opt.width = W;
  opt.height = scene_h;
  try {
    if (!a.force_scale_N_per_px.empty())
      opt.force_scale_N_per_px = parse_nonnegative(a.force_scale_N_per_px, "--force-scale-N-per-px");
    if (!a.force_threshold_N.empty()) opt.force_threshold_N = parse_nonnegative(a.force_threshold_N, "--force-threshold-N");
    if (!a.speed_max_mm_s.empty()) opt.speed_max_m_s = 1e-3 * parse_nonnegative(a.speed_max_mm_s, "--speed-max-mm-s");
    if (!a.colour_map.empty()) opt.colour_map = parse_colour_map(a.colour_map);
    if (!a.camera.empty()) opt.camera = parse_camera(a.camera, W, scene_h);
    opt.validate();
  } catch (const std::invalid_argument& e) {
    fail(kUsage, e.what());
  }
  // the recording holds the grains within 0.6 view widths of the slider (app/run_output.cpp): a
  // wider view shows the bed ending where the recording stops
  const double recorded_half_m = 0.6 * scene.output.view_width_m;
  bool warned_window = false;

  // teaching traces, over the whole recording
  Traces traces;
  double x_min_mm = 0, x_max_mm = 1;
  if (teaching) {
    traces = teaching_traces(rec, scene, a.traces, a.quiet);
    x_min_mm = std::min(0.0, traces.rows.empty() ? 0.0 : traces.rows.front().x_mm);
    x_max_mm = traces.rows.empty() ? 1.0 : traces.rows.back().x_mm;
    const double xl = rec.info(rec.frames() - 1).travel_x_m * 1e3;
    if (std::isfinite(xl)) x_max_mm = std::max(x_max_mm, xl);
    if (!a.quiet) std::cerr << "sandslider render: traces from " << traces.source << std::endl;
  }

  // outputs
  std::vector<std::string> names;
  std::string naming;
  std::unique_ptr<VideoWriter> video;
  try {
    if (kind == OutKind::folder) {
      make_out_dir(a.out);
      names = frame_file_names(rec, scene, sel.frames, &naming);
    }
    if (kind == OutKind::video && !sel.frames.empty()) {
      VideoOptions vo;
      vo.crf = a.crf;
      vo.preset = a.preset;
      video = std::make_unique<VideoWriter>(a.out, W, H, fps, vo);
    }
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }

  // time averages (streamlines, slider_forces) over every frame from the first one rendered
  FrameAverages avg(opt.layers, flow_params);
  const bool averages = avg.needed();
  size_t next_avg = sel.frames.empty() ? 0 : sel.frames.front();

  Renderer renderer;
  FirstFrameChoices first;  // a fitted camera and the automatic force scale: the first frame's for all
  Image image;
  // PNG frames into a folder: written on a thread of their own while the next frame renders
  // (atomic files; a failed write stops the command at the next frame with its message)
  std::unique_ptr<AsyncPngWriter> png_writer;
  if (kind == OutKind::folder) png_writer = std::make_unique<AsyncPngWriter>();
  auto stop = [&](Exit code, const std::string& message) {
    if (png_writer) try {
        png_writer->finish();  // no half-written file left behind by exit
      } catch (const std::exception&) {
      }
    if (video) video->abort();  // exit runs no destructor: no temporary video left behind
    fail(code, message);
  };
  Progress prog("render", a.quiet);
  std::vector<std::string> lost;
  size_t done = 0;
  const auto t0 = std::chrono::steady_clock::now();
  // Ctrl-C or SIGTERM: stop at the next frame; a video is written whole or not at all (its
  // temporary file is removed), PNG frames written so far stay complete
  const std::atomic<bool>* interrupted = catch_stop_signals();
  // SANDSLIDER_RENDER_STOP_AT_FRAME=k raises SIGINT before the k-th frame (1-based), as Ctrl-C would (tests)
  const uint64_t stop_at = env_step("SANDSLIDER_RENDER_STOP_AT_FRAME");
  for (size_t i = 0; i < sel.frames.size(); ++i) {
    if (stop_at && i + 1 == stop_at) std::raise(SIGINT);
    if (interrupted->load()) {
      stop(kInterrupted, "render: interrupted (Ctrl-C or SIGTERM) after " + std::to_string(done) + " of " +
                             std::to_string(sel.frames.size()) + " frames; " +
                             (kind == OutKind::video ? "no " + a.out + " written (a video is written whole or not at all)"
                              : done > 0              ? "the frames rendered so far are complete in " + a.out
                                                      : std::string("nothing written")));
    }
    const size_t k = sel.frames[i];
    FrameSnapshot f;
    try {
      if (averages)
        for (; next_avg < k; ++next_avg) avg.add(rec.read(next_avg));
      f = rec.read(k);
      if (averages && next_avg == k) {
        avg.add(f);
        ++next_avg;
      }
    } catch (const RecordingError& e) {
      lost.push_back(e.what());
      if (averages) next_avg = k + 1;
      continue;
    }
    const double x_m = rec.info(k).travel_x_m;
    first.before(f, opt);
    FrameLayout layout;
    try {
      renderer.render_into(image, f, opt, avg.flow(), avg.tool_forces(), &layout);
    } catch (const BackendUnavailable& e) {
      stop(kOutput, "--gl " + a.gl + ": " + e.what());
    } catch (const std::exception& e) {
      stop(kOutput, std::string("render: ") + e.what());
    }
    first.after(layout, opt);
    if (!warned_window && f.has_tool &&
        (layout.view_x0_m < f.tool_x_m - recorded_half_m - 1e-9 ||
         layout.view_x0_m + layout.view_width_m > f.tool_x_m + recorded_half_m + 1e-9)) {
      warned_window = true;
      std::cerr << "sandslider render: warning: frame " << k << ": the view (x from " << fmt_value(layout.view_x0_m * 1e3)
                << " to " << fmt_value((layout.view_x0_m + layout.view_width_m) * 1e3)
                << " mm) is wider than the recorded window (the slider +- " << fmt_value(recorded_half_m * 1e3)
                << " mm, 0.6 x the scene's output.view_width_mm): the bed ends in the picture where the recording "
                   "stops"
                << std::endl;
    }
    Image composed;
    Image* out_img = &image;
    if (teaching) {
      try {
        // the present values are the frame's own, so the plot's S_h is the heap legend's
        const TraceRow now = trace_row_from_frame(f, x_m, traces.y0_m, scene.slider.length_m);
        composed = stack_images(image, teaching_plot(traces, x_m * 1e3, x_min_mm, x_max_mm, W, H - scene_h, &now));
      } catch (const std::exception& e) {
        stop(kOutput, e.what());
      }
      out_img = &composed;
    }
    Image& img = *out_img;  // keeps the renderer's text (view_mm, force_scale_N_per_px, ...)
    img.set_text("scene", scene.name);
    img.set_text("time_s", std::to_string(f.time_s));
    img.set_text("x_mm", std::to_string(x_m * 1e3));
    img.set_text("version", SANDSLIDER_VERSION);
    img.set_text("recording", rec.path());
    img.set_text("frame", std::to_string(k));
    std::string layers;
    for (const auto& l : opt.layers) layers += (layers.empty() ? "" : ",") + l;
    img.set_text("layers", layers);
    if (teaching) img.set_text("layout", "teaching; traces from " + traces.source);
    try {
      if (kind == OutKind::video)
        video->add(img);
      else if (png_writer)
        png_writer->submit((fs::path(a.out) / names[i]).string(), img);
      else
        write_png(a.out, img);
    } catch (const std::exception& e) {
      stop(kOutput, e.what());
    }
    ++done;
    prog.update(double(i + 1) / double(sel.frames.size()),
                "frame " + std::to_string(k) + " (" + std::to_string(i + 1) + " of " + std::to_string(sel.frames.size()) + ")");
  }
  if (png_writer) {
    try {
      png_writer->finish();
    } catch (const std::exception& e) {
      fail(kOutput, e.what());
    }
  }
  if (video) {
    try {
      if (done > 0) video->finish();
      else video->abort();
    } catch (const std::exception& e) {
      fail(kOutput, e.what());
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (done > 0) {
    std::printf("render: %zu frame%s (%s) of %s into %s%s; %.1f s, %.0f ms per frame\n", done, done == 1 ? "" : "s",
                a.frames.empty() ? "all" : a.frames.c_str(), rec.path().c_str(), a.out.c_str(),
                kind == OutKind::folder ? (", named by " + naming).c_str() : "", wall, 1e3 * wall / double(done));
    std::fflush(stdout);
  }
  if (!lost.empty() || sel.missing > 0) {
    std::string msg = rec.path() + ": " + std::to_string(lost.size() + sel.missing) + " of the frames asked for (" +
                      (a.frames.empty() ? std::string("all") : "--frames " + a.frames) + ") could not be rendered";
    for (const auto& l : lost) msg += "; " + l;
    if (sel.missing > 0) msg += "; " + std::to_string(sel.missing) + (sel.missing == 1 ? " is" : " are") + " past the damage: " + rec.damage();
    msg += "; " + std::to_string(done) + " rendered" + (done > 0 ? " into " + a.out : std::string());
    fail(kBadInput, msg);
  }
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* c = app.add_subcommand(
      "render", "Re-render frames of a recording (any layers, camera, size) into PNG frames, one MP4 or one PNG");
  c->add_option("recording", args->recording, "a recording (recording.ssrec, written by run)")->required();
  c->add_option("--out,-o", args->out, "a folder (PNG frames named like the run's), FILE.mp4 or FILE.png (one frame)")->required();
  c->add_option("--frames", args->frames, "N, a:b or a:b:step: frames a, a+step, ... before b (default: all)");
  c->add_option("--layers", args->layers,
                "comma-separated: " + layer_list_text(",") + " (default: the scene's)");
  c->add_option("--camera", args->camera,
                "follow:WIDTH_mm[,DX_mm[,DY_mm]] (DY raises the bottom edge), fit[:DX_mm[,DY_mm]] (the bed and slider "
                "fill the height) or fixed:X0,X1,Y0,Y1_mm (default: the scene's output.view_* keys)");
  c->add_option("--force-scale-N-per-px", args->force_scale_N_per_px,
                "force chains: the force drawn 1 px wide (default: the scene's output.force_scale_N_per_px; 0 = "
                "chosen on the first frame with chains, then kept for every frame)");
  c->add_option("--force-threshold-N", args->force_threshold_N, "force chains: contacts below this force are not drawn");
  c->add_option("--speed-max-mm-s", args->speed_max_mm_s,
                "speed layer: the speed at the top of the colour map (0 = the drive speed)");
  c->add_option("--colour-map", args->colour_map, "speed layer: viridis or grey (default: the scene's output.colour_map)");
  c->add_option("--size", args->size, "WIDTHxHEIGHT of the whole frame (default: the scene's; teaching: 4/3 as tall)");
  c->add_option("--gl", args->gl, "OpenGL backend: osmesa (default) or egl");
  c->add_option("--fps", args->fps, "video frames per second (default: the scene's output.fps)");
  c->add_option("--crf", args->crf, "video quality, libx264 CRF 0..51 (lower is better; default 20)");
  c->add_option("--preset", args->preset, "libx264 preset, ultrafast .. veryslow (default medium)");
  c->add_option("--layout", args->layout, "scene (default) or teaching: the scene above the y-y0, theta, h-h0, S_h traces");
  c->add_option("--traces", args->traces,
                "teaching traces from: auto (signals.csv beside the recording if there, else the frames), signals, frames");
  c->add_flag("--flow-direction-background", args->flow_background,
              "streamlines: paint the local flow direction under black lines (the paper's Fig. 8; default: the scene's "
              "output.flow_background)");
  c->add_option("--streamline-spacing-mm", args->streamline_spacing_mm,
                "streamlines: distance between neighbouring lines in mm (default: the scene's output.streamline_spacing_mm, "
                "0 = 2 grain diameters)");
  c->add_option("--flow-box", args->flow_box,
                "streamlines: the flow grid X0,X1,Y0,Y1 in mm, x from the slider's plate middle, y above the bed's base "
                "(default: 1.1 view widths, up to twice the bed plus the spatula's height)");
  c->add_option("--flow-cell-mm", args->flow_cell_mm, "streamlines: the flow grid's cell and kernel width in mm (default: half a grain)");
  c->add_flag("--quiet,-q", args->quiet, "no progress on stderr");
  c->callback([args] { run_render(*args); });
}

}  // namespace ss::app
