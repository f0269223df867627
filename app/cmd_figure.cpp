// sandslider figure RESULTS_DIR|points.csv --kind pressure|push|angle|scraping [--out FILE.png|.pdf|.svg]
// sandslider figure RUN_DIR... --kind force_profile
// The paper's figure types (Fig. 5b, 4, 6, and its scraping test of Sec. III.C) from a sweep's
// points.csv, with error bars over seeds; its Fig. 7 from runs' slider_force_profile.csv.
#include <cstdio>
#include <iostream>

#include "app/commands.h"
#include "app/common.h"
#include "app/figure.h"

namespace ss::app {

void add_figure_command(CLI::App& app) {
  auto opt = std::make_shared<FigureOptions>();
  auto size = std::make_shared<std::string>();
  auto list = std::make_shared<bool>(false);
  CLI::App* c = app.add_subcommand(
      "figure",
      "Plot a sweep as the paper's figures: pressure (Fig. 5b), push (Fig. 4), angle (Fig. 6), scraping (Sec. "
      "III.C); or runs' force profiles: force_profile (Fig. 7)");
  auto inputs = std::make_shared<std::vector<std::string>>();
  c->add_option("results", *inputs,
                "sweep output folder, or its points.csv; force_profile: one or more run folders (or their "
                "slider_force_profile.csv)");
  c->add_option("--kind,-k", opt->kind,
                "pressure | push | angle | scraping | force_profile (default: the sweep file's [sweep] figure)");
  c->add_option("--out,-o", opt->out, "FILE.png, FILE.pdf or FILE.svg (default: <folder>/figure_<kind>.png)");
  c->add_option("--device", opt->device,
                "PLplot device: auto (pngcairo/pdfcairo when installed, else mem for PNG and pdf), mem, pngcairo, "
                "pdf, pdfcairo, svg, svgcairo");
  c->add_option("--size", *size, "WIDTHxHEIGHT in pixels (default 1200x900; PDF/SVG: 0.6 pt per pixel)");
  c->add_option("--title", opt->title, "title (default: the paper's figure and the sweep name)");
  c->add_flag("--devices", *list, "list PLplot's output devices available here and exit");
  c->callback([opt, size, list, inputs] {
    if (!inputs->empty()) {
      opt->input = inputs->front();
      opt->more_inputs.assign(inputs->begin() + 1, inputs->end());
    }
    if (*list) {
      for (const auto& d : plplot_devices()) std::cout << d << "\n";
      return;
    }
    if (opt->input.empty()) fail(kBadInput, "figure: give a sweep folder or its points.csv");
    if (!size->empty()) {
      int w = 0, h = 0;
      char x = 0;
      if (std::sscanf(size->c_str(), "%d%c%d", &w, &x, &h) != 3 || (x != 'x' && x != 'X'))
        fail(kBadInput, "--size " + *size + ": expected WIDTHxHEIGHT, e.g. 1200x900");
      opt->width = w;
      opt->height = h;
    }
    try {
      const std::string path = make_figure(*opt);
      std::cout << "figure: " << path << std::endl;
    } catch (const FigureError& e) {
      fail(kBadInput, e.what());
    } catch (const std::exception& e) {
      fail(kOutput, e.what());
    }
  });
}

}  // namespace ss::app
