// Draws a FrameSnapshot into an RGBA image: the camera here, the layers (grains, slider, force
// chains, heap / speed colouring, streamlines, time-averaged forces on the slider, a grid, a text
// overlay) in render/layers/, one file each; the GL batching in renderer.cpp. See
// docs/rendering.md.
#pragma once

#include <cmath>
#include <memory>
#include <set>
#include <string>

#include "physics/analysis/coarse_grain.h"
#include "physics/snapshot/snapshot.h"
#include "physics/analysis/streamlines.h"
#include "render/context.h"
#include "render/image.h"

namespace ss {

struct Camera {
  // fit: follow_slider with the width and bottom of fitted_camera() on each frame (a video keeps
  // the first frame's: see app/render_options.h, FirstFrameChoices)
  enum class Mode { follow_slider, fixed, fit };
  Mode mode = Mode::follow_slider;
  double width_m = 0.06;       // width of the view (both modes); height = width * h / w
  // fixed: lower-left corner of the view
  double x0_m = 0.0, y0_m = 0.0;
  // follow_slider: the view is centred on slider x + follow_dx_m (on the grains' mean x when the
  // snapshot has no slider); its bottom edge is at follow_y0_m, or when that is NaN half a mean
  // diameter below the lowest grain.
  double follow_dx_m = 0.0;
  double follow_y0_m = std::nan("");
  double follow_dy_m = 0.0;    // follow_slider: the bottom edge this much higher (either way)

  static Camera follow(double width_m, double dx_m = 0.0) {
    Camera c;
    c.width_m = width_m;
    c.follow_dx_m = dx_m;
    return c;
  }
  static Camera fixed(double x0_m, double y0_m, double width_m) {
    Camera c;
    c.mode = Mode::fixed;
    c.x0_m = x0_m; c.y0_m = y0_m; c.width_m = width_m;
    return c;
  }
};

// The camera `asked` (a fit camera: its follow_dx_m and follow_dy_m are kept) made a follow camera
// fitted, on this frame, to the bed and the slider:
// the bottom edge half a grain below the lowest grain, the top three grains above the highest point
// of the slider and of the grains within a slider length of it, and the width from the image's
// aspect ratio, but at least 1.2 slider lengths (the whole slider in view), the box centred
// vertically when that width leaves room. Kept for a whole video, it does not jitter with the
// slider's motion.
Camera fitted_camera(const FrameSnapshot& s, const Camera& asked, int width_px, int height_px);

// The layer names, sorted (the layers and their order: render/layer.h, layer_table()). heap and
// speed both recolour the grains; with both, heap grains are red and the others are coloured by
// speed.
const std::set<std::string>& layer_names();

struct RenderOptions {
  std::set<std::string> layers = {"grains", "slider", "forces", "overlay"};
  int width = 1280, height = 720;  // pixels (keep them even for video)
  Camera camera;
  Backend backend = Backend::osmesa;

  // grains
  bool grain_outlines = true;        // a 1 px darker rim on grains wider than 6 px
  // forces: a chain is drawn for contacts with fn >= force_threshold_N, as a segment between the
  // centres whose width in pixels is fn / force_scale_N_per_px (0 = auto: the 95th percentile
  // of the drawn forces gets a width of 0.35 mean grain diameters). Widths below 1 px are drawn
  // 1 px wide with proportionally less ink, so the ink across a chain is still fn / scale.
  double force_threshold_N = 0.0;
  double force_scale_N_per_px = 0.0;
  // slider_forces: arrow length in metres per newton of time-averaged force (0 = auto: the
  // largest arrow is 4 mean grain diameters long).
  double slider_force_scale_m_per_N = 0.0;
  // speed: colour map and the speed at its top (0 = the drive speed, or the largest grain speed
  // when the drive speed is 0). Speeds are lab-frame |v|.
  std::string colour_map = "viridis";
  double speed_max_m_s = 0.0;
  // streamlines: evenly spaced lines of the FlowField, coloured by direction with the cyclic
  // map; with flow_background the direction field itself is painted under black lines (the
  // paper's Fig. 8 style).
  std::string cyclic_colour_map = "oklch_cyclic";
  StreamlineParams streamlines;      // d_sep 0 = 2 mean grain diameters
  bool flow_background = false;
  double streamline_width_px = 2.0;
  // overlay
  int font_px = 0;                   // 0 = height / 45, at least 11
  std::string font_path;             // "" = DejaVuSans
  Rgba background = {255, 255, 255, 255};

  RenderOptions() { streamlines.d_sep_m = 0.0; }
  // Throws std::invalid_argument naming the bad value (unknown layer or colour map, bad size...).
  void validate() const;
};

// Where the overlay put things, in image pixels (x right, y down, [x0, x1) x [y0, y1)).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};
struct FrameLayout {
  double px_per_m = 0;           // scale of the world view
  double view_x0_m = 0, view_y0_m = 0, view_width_m = 0, view_height_m = 0;  // lower-left, size
  PixelRect info_text;           // time, x, P
  PixelRect legend;              // the legend box
  PixelRect colour_bar;          // speed colour bar (speed layer)
  double colour_bar_max_mm_s = 0;
  PixelRect direction_bar;       // cyclic direction bar (streamlines layer)
  PixelRect scale_bar;           // the black bar itself
  double scale_bar_mm = 0;
  double force_scale_N_per_px = 0;   // the scale actually used for chains
  double slider_force_scale_m_per_N = 0;
  size_t chains_drawn = 0, heap_grains = 0, streamlines_drawn = 0;
};

struct RenderTimings {
  double build_ms = 0;    // CPU: instance arrays, streamlines, layout
  double draw_ms = 0;     // GL draw calls until glFinish
  double readback_ms = 0; // glReadPixels + row flip
};

// The pixel position of a world point in the image of `layout` (y down, pixel centres at .5).
inline void world_to_pixel(const FrameLayout& l, int height_px, double x_m, double y_m, double& px, double& py) {
  px = (x_m - l.view_x0_m) * l.px_per_m;
  py = height_px - (y_m - l.view_y0_m) * l.px_per_m;
}

// A renderer owns one offscreen context (recreated when the backend or size changes), its
// shaders, buffers and glyph atlas. Not thread-safe; one per thread.
class Renderer {
 public:
  Renderer();
  ~Renderer();
  Image render(const FrameSnapshot& s, const RenderOptions& opt, const FlowField* flow = nullptr,
               const SliderForceProfile* avg = nullptr, FrameLayout* layout = nullptr,
               RenderTimings* timings = nullptr);
  // The same into an image whose memory is reused from frame to frame: the form for loops that
  // write many frames (a fresh 1920x1080 image costs ~28 ms of page faults here).
  void render_into(Image& out, const FrameSnapshot& s, const RenderOptions& opt, const FlowField* flow = nullptr,
                   const SliderForceProfile* avg = nullptr, FrameLayout* layout = nullptr,
                   RenderTimings* timings = nullptr);
  OffscreenContext* context();  // the current context (null before the first render)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Renders with a per-thread Renderer (so consecutive frames reuse the context). Image text
// chunks: scene, time_s, x_mm (slider x, or the view centre), version, layers.
Image render_frame(const FrameSnapshot& s, const RenderOptions& opt, const FlowField* streamlines = nullptr,
                   const SliderForceProfile* avg = nullptr);

}  // namespace ss
