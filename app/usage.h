// Command-line mistakes that CLI11 reports poorly.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace ss::app {

// Levenshtein distance (case-sensitive; insert, delete, substitute), for the "did you mean" of
// command-line words: subcommands, shell commands, sweep keys. (Scene keys use their own
// case-insensitive distance with transpositions, physics/scene/scene.cpp.)
size_t edit_distance(const std::string& a, const std::string& b);

// "" when `word` names a subcommand of `app`; else one line naming it, the nearest command
// ("did you mean run?") and the list of commands.
std::string unknown_command_message(const CLI::App& app, const std::string& word);
// `sandslider` alone: one line saying so, with the list of commands.
std::string no_command_message(const CLI::App& app);

}  // namespace ss::app
