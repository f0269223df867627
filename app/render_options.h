// Parsers of the render option strings shared by the commands that draw frames (`render`, and
// `run --gl`): each throws std::invalid_argument whose message names the option and the value.
#pragma once

#include <set>
#include <string>

#include "physics/analysis/coarse_grain.h"
#include "physics/scene/scene.h"
#include "render/context.h"
#include "render/renderer.h"

namespace ss::app {

// --gl osmesa|egl
Backend parse_gl(const std::string& s);

// --layers grains,forces,...: a comma-separated list of render layer names (spaces allowed);
// an unknown name is an error that lists the valid ones.
std::set<std::string> parse_layers(const std::string& s);

// --size WxH: positive integers, at most 16384 each.
void parse_size(const std::string& s, int& width, int& height);

// --camera follow:WIDTH_mm[,DX_mm[,DY_mm]] | fit[:DX_mm[,DY_mm]] | fixed:X0,X1,Y0,Y1_mm (the
// trailing "_mm" is optional).
// follow: a view WIDTH mm wide centred on the slider (+ DX mm), its bottom half a grain below the
// lowest grain (+ DY mm, either way). fit: the same, with the width and height fitted to the bed
// and the slider (render/renderer.h, fitted_camera). fixed: the box [X0, X1] x [Y0, Y1] mm,
// centred and scaled to fit an image of width_px x height_px (the image's aspect ratio decides
// which side of the box gets a margin).
Camera parse_camera(const std::string& s, int width_px, int height_px);

// The scene's [output] picture settings as render options: layers, size, backend, the camera
// (view_width_mm, view_dx_mm, view_dy_mm, view_fit), the force chains' scale and threshold, the
// speed colour map and its top. Throws std::invalid_argument for a value the renderer refuses.
RenderOptions scene_render_options(const Scene& s);

// What a series of frames (a video, a folder, a run's frames) takes from its first frame so that
// every frame is drawn alike: a fitted camera's box, and the automatic force-chain width scale.
// before() ahead of each render, after() with the frame's layout.
class FirstFrameChoices {
 public:
  void before(const FrameSnapshot& f, RenderOptions& o);
  void after(const FrameLayout& l, RenderOptions& o);

 private:
  bool camera_done_ = false, scale_done_ = false;
};
// --flow-box / flow --box X0,X1,Y0,Y1 (mm; the trailing "_mm" is optional): the flow field's grid,
// x relative to the slider's plate middle, y above the bed's base (y = 0), into fp.
void parse_flow_box(const std::string& s, const std::string& option, FlowFieldParams& fp);

// The streamlines layer's options of a scene's [output] (flow_background, streamline_spacing_mm).
void scene_flow_options(const Scene& s, RenderOptions& o);

// A length in mm given to `option`, > 0 and at most max_mm, in metres.
double parse_positive_mm(const std::string& s, const std::string& option, double max_mm = 1e3);

// A number given to `option` within [0, 1e6] (--force-scale-N-per-px, --force-threshold-N,
// --speed-max-mm-s), in the option's own unit.
double parse_nonnegative(const std::string& s, const std::string& option);

// --colour-map: one of the speed layer's sequential maps (kSpeedColourMaps).
std::string parse_colour_map(const std::string& s);

}  // namespace ss::app
