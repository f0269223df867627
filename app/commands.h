// Each subcommand registers itself on the CLI11 app; its options and work live in app/cmd_*.cpp.
#pragma once

#include <CLI/CLI.hpp>

namespace ss::app {

void add_bed_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_keys_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_analyze_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_collect_command(CLI::App& app);
void add_figure_command(CLI::App& app);
void add_shell_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_export_command(CLI::App& app);
void add_flow_command(CLI::App& app);
void add_serve_command(CLI::App& app);

}  // namespace ss::app
