// sandslider: the command-line front end. Subcommands live in app/cmd_*.cpp.
#include <iostream>

#include "app/commands.h"
#include "app/common.h"

int main(int argc, char** argv) {
  CLI::App app{"sandslider " SANDSLIDER_VERSION
               " - a rigid slider dragged over a 2D bed of grains (DEM), its ripples measured and rendered.\n"
               "Scenes are TOML files (assets/scenes/); every key is listed by `sandslider keys`."};
  app.set_version_flag("--version", std::string("sandslider ") + SANDSLIDER_VERSION);
  app.require_subcommand(1);
  ss::app::add_bed_command(app);
  ss::app::add_bench_command(app);
  ss::app::add_keys_command(app);
  ss::app::add_run_command(app);
  ss::app::add_sweep_command(app);
  ss::app::add_collect_command(app);
  ss::app::add_figure_command(app);
  ss::app::add_shell_command(app);
  ss::app::add_render_command(app);
  ss::app::add_export_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return 0;
}
