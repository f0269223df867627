// The paper's figure types from a sweep's points.csv, drawn by PLplot (docs/sweeps.md):
//   pressure: lambda/l and a/l against P, one series per slider length l   (paper Fig. 5b)
//   push:     a against the push point dx, one series per dy                (paper Fig. 4)
//   angle:    lambda/l and a/l against the spatula angle alpha, one per P  (paper Fig. 6)
//   scraping: where the scraped grains end (heap, under) and the drag and lift over the heap's
//             weight against alpha, from fixed-mode runs, one per l        (paper Sec. III.C)
//   force_profile: from runs, not a sweep: the mean normal force on each disk along the spatula
//             and the plate, one series per slider mode                    (paper Fig. 7)
// Error bars are the standard deviation over seeds (scraping: the standard error); filled symbols mark points whose runs are
// mostly unstable (ripples), open symbols mostly stable ones.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "physics/io/printable.h"
#include "render/image.h"

class plstream;

namespace ss::app {

// Bad input (no such file, a missing column, an unknown kind): exit 2.
struct FigureError : std::runtime_error {
  // one line whatever the file held: control bytes quoted from it show as \xNN
  explicit FigureError(const std::string& what) : std::runtime_error(printable(what)) {}
};

struct FigureOptions {
  std::string input;          // a sweep folder (its points.csv), points.csv or results.csv (its points.csv);
                              // force_profile: a run folder or its slider_force_profile.csv
  std::vector<std::string> more_inputs;  // force_profile: further runs
  std::string kind;           // pressure | push | angle | scraping | force_profile ("" = the sweep's [sweep] figure)
  std::string out;            // FILE.png | .pdf | .svg ("" = <folder>/figure_<kind>.png)
  std::string device = "auto";  // PLplot device; auto: pngcairo/pdfcairo when installed, else mem (PNG), pdf, svg
  std::string title;          // "" = a title naming the paper's figure and the sweep
  int width = 1200, height = 900;  // pixels (PNG); vector formats keep the aspect ratio
};

// Writes the figure (atomically) and returns the path written. Throws FigureError for bad input
// and std::runtime_error when the file cannot be written.
std::string make_figure(const FigureOptions& opt);

// PLplot's output devices available here (plgDevs).
std::vector<std::string> plplot_devices();

// A width x height RGB(A) image drawn by PLplot's mem device at 3x, its lines thickened by one
// pixel and 3x3 blocks averaged: antialiased lines and Hershey text about one output pixel wide
// (the mem device alone draws aliased 1-pixel lines). `setup` runs after the device is chosen and
// before plinit (palette, options); `draw` after plinit. Used by `figure` and the teaching layout.
Image plplot_mem_image(int width, int height, const std::function<void(plstream&)>& setup,
                       const std::function<void(plstream&)>& draw);

}  // namespace ss::app
