// The paper's figure types from a sweep's points.csv, drawn by PLplot (docs/sweeps.md):
//   pressure: lambda/l and a/l against P, one series per slider length l   (paper Fig. 5b)
//   push:     a against the push point dx, one series per dy                (paper Fig. 4)
//   angle:    lambda/l and a/l against the spatula angle alpha, one per P  (paper Fig. 6)
// Error bars are the standard deviation over seeds; filled symbols mark points whose runs are
// mostly unstable (ripples), open symbols mostly stable ones.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace ss::app {

// Bad input (no such file, a missing column, an unknown kind): exit 2.
struct FigureError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct FigureOptions {
  std::string input;          // a sweep folder (its points.csv), points.csv or results.csv (its points.csv)
  std::string kind;           // pressure | push | angle ("" = the sweep's [sweep] figure)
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

}  // namespace ss::app
