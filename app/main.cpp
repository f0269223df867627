// sandslider: the command-line front end. Subcommands live in app/cmd_*.cpp.
#include <csignal>
#include <iostream>
#include <new>

#include "app/commands.h"
#include "app/common.h"
#include "app/usage.h"
#include "physics/engine/isa.h"
#include "physics/io/printable.h"
#include "physics/scene/scene.h"

int main(int argc, char** argv) {
  // a write past a file-size limit (ulimit -f) fails with EFBIG and is reported like any other
  // failed write, instead of SIGXFSZ killing the process with a core dump and no message
  std::signal(SIGXFSZ, SIG_IGN);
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
  ss::app::add_flow_command(app);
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
    std::cerr << "sandslider: error: " << ss::printable(e.what()) << " (--help lists the options)" << std::endl;
    return ss::app::kUsage;
  } catch (const ss::SceneError& e) {
    // a scene mistake found where no command expected one: still bad input
    std::cerr << "sandslider: error: " << ss::printable(e.what()) << std::endl;
    return ss::app::kBadInput;
  } catch (const std::bad_alloc&) {
    // no exception leaves main without a message and a documented exit code
    std::cerr << "sandslider: error: out of memory: the work needs more memory than this machine can give"
              << std::endl;
    return ss::app::kInternal;
  } catch (const std::exception& e) {
    std::cerr << "sandslider: error: internal error (please report it): " << ss::printable(e.what()) << std::endl;
    return ss::app::kInternal;
  } catch (...) {
    std::cerr << "sandslider: error: internal error (please report it): an unknown exception" << std::endl;
    return ss::app::kInternal;
  }
  return 0;
}
