// Command-line mistakes that CLI11 reports poorly.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace ss::app {

// "" when `word` names a subcommand of `app`; else one line naming it, the nearest command
// ("did you mean run?") and the list of commands.
std::string unknown_command_message(const CLI::App& app, const std::string& word);

}  // namespace ss::app
