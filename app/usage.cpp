#include "app/usage.h"

#include <algorithm>
#include <vector>

namespace ss::app {

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    prev.swap(cur);
  }
  return prev[b.size()];
}

namespace {
std::vector<std::string> command_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* c : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(c->get_name());
  return names;
}

std::string command_list(const std::vector<std::string>& names) {
  std::string msg = "the commands are";
  for (size_t i = 0; i < names.size(); ++i) msg += (i ? ", " : " ") + names[i];
  return msg + " (sandslider --help)";
}
}  // namespace

std::string unknown_command_message(const CLI::App& app, const std::string& word) {
  const std::vector<std::string> names = command_names(app);
  if (names.empty() || std::find(names.begin(), names.end(), word) != names.end()) return {};
  std::string best;
  size_t best_d = 3;  // at most two edits away
  for (const auto& n : names)
    if (size_t d = edit_distance(word, n); d < best_d) best = n, best_d = d;
  std::string msg = "unknown command \"" + word + "\"";
  if (!best.empty()) msg += " (did you mean " + best + "?)";
  return msg + "; " + command_list(names);
}

std::string no_command_message(const CLI::App& app) { return "no command given; " + command_list(command_names(app)); }

}  // namespace ss::app
