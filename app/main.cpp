// sandslider: the command-line front end. Subcommands live in app/cmd_*.cpp.
#include <iostream>

#include "app/commands.h"
#include "app/common.h"
#include "app/usage.h"
#include "physics/isa.h"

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
  ss::app::add_analyze_command(app);
  ss::app::add_sweep_command(app);
  ss::app::add_collect_command(app);
  ss::app::add_figure_command(app);
  ss::app::add_shell_command(app);
  ss::app::add_render_command(app);
  ss::app::add_export_command(app);
  ss::app::add_serve_command(app);
  if (argc == 1) {
    std::cerr << "sandslider: error: " << ss::app::no_command_message(app) << std::endl;
    return ss::app::kUsage;
  }
  if (argc > 1 && argv[1][0] != '-') {
    if (const std::string m = ss::app::unknown_command_message(app, argv[1]); !m.empty()) {
      std::cerr << "sandslider: error: " << m << std::endl;
      return ss::app::kUsage;
    }
  }
  if (const std::string m = ss::isa_environment_error(); !m.empty()) {
    std::cerr << "sandslider: error: " << m << std::endl;
    return ss::app::kUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every command-line mistake exits 1 (kUsage), whatever CLI11's
    // code, as one line in the form of every other error
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "sandslider: error: " << e.what() << " (--help lists the options)" << std::endl;
    return ss::app::kUsage;
  }
  return 0;
}
