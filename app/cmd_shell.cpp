// sandslider shell [SCENE.toml|RECORDING.ssrec] [--script FILE] [--out DIR] [--strict]
// An interactive command line (GNU readline: line editing, completion, history in
// ~/.sandslider_history) over app/shell.h, or the same commands from a file (--script, or piped
// on stdin), each echoed with its output so that the session's transcript can be kept.
#include <readline/history.h>
#include <readline/readline.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>

#include "app/commands.h"
#include "app/common.h"
#include "app/shell.h"

namespace ss::app {

namespace {

struct ShellArgs {
  std::string source, script, out, cache;
  bool strict = false, quiet = false;
};

constexpr const char* kPrompt = "ss> ";

std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_at_prompt = 0;

void on_sigint(int) {
  g_stop.store(true);
  if (g_at_prompt) {
    // Ctrl-C at the prompt drops the line being typed, as in a shell
    (void)!::write(STDOUT_FILENO, "\n", 1);
    rl_on_new_line();
    rl_replace_line("", 0);
    rl_redisplay();
  }
}

std::string quoted(const std::string& p) {
  return p.find_first_of(" \t#'") == std::string::npos ? p : "\"" + p + "\"";
}

// ---- completion: command names, then each command's own words; files otherwise ----
std::vector<std::string> g_candidates;
char* candidate(const char* text, int state) {
  static size_t i;
  if (state == 0) i = 0;
  const size_t n = std::strlen(text);
  while (i < g_candidates.size()) {
    const std::string& c = g_candidates[i++];
    if (c.compare(0, n, text) == 0) return ::strdup(c.c_str());
  }
  return nullptr;
}
char** complete(const char* text, int start, int) {
  std::vector<std::string> words;
  {
    std::string w;
    for (int k = 0; k < start; ++k) {
      const char c = rl_line_buffer[k];
      if (c == ' ' || c == '\t') {
        if (!w.empty()) words.push_back(w), w.clear();
      } else {
        w += c;
      }
    }
    if (!w.empty()) words.push_back(w);
  }
  g_candidates = words.empty() ? Shell::command_names() : Shell::words_after(words[0], words.size());
  if (g_candidates.empty()) return nullptr;  // readline's file name completion
  rl_attempted_completion_over = 1;
  if (!words.empty() && words[0] == "set") rl_completion_append_character = '\0';
  return rl_completion_matches(text, candidate);
}

std::string history_file() {
  const char* home = std::getenv("HOME");
  return home && *home ? std::string(home) + "/.sandslider_history" : std::string();
}

int interactive(Shell& sh) {
  rl_readline_name = "sandslider";
  rl_attempted_completion_function = complete;
  using_history();
  const std::string hist = history_file();
  if (!hist.empty()) {
    read_history(hist.c_str());
    if (FILE* f = std::fopen(hist.c_str(), "a")) std::fclose(f);  // append_history needs the file
  }
  std::cout << "sandslider shell " SANDSLIDER_VERSION ": `help` lists the commands, Ctrl-D or `quit` ends." << std::endl;
  for (;;) {
    g_stop.store(false);
    g_at_prompt = 1;
    char* raw = readline(kPrompt);
    g_at_prompt = 0;
    if (!raw) {
      std::cout << std::endl;
      break;
    }
    const std::string line(raw);
    std::free(raw);
    if (line.find_first_not_of(" \t") != std::string::npos) {
      HIST_ENTRY* last = history_length > 0 ? history_get(history_base + history_length - 1) : nullptr;
      if (!last || line != last->line) {
        add_history(line.c_str());
        if (!hist.empty()) append_history(1, hist.c_str());
      }
    }
    g_stop.store(false);
    if (sh.execute(line) == ShellStatus::quit) break;
  }
  if (!hist.empty()) history_truncate_file(hist.c_str(), 2000);
  sh.close();
  return 0;
}

// Runs the lines of `in`, each echoed after the prompt with its output. Comment lines are echoed
// as they are. Returns the exit code.
int scripted(Shell& sh, std::istream& in, const std::string& name, bool strict) {
  std::string line;
  int lineno = 0, errors = 0;
  std::string failed;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t a = line.find_first_not_of(" \t");
    if (a == std::string::npos) {
      std::cout << "\n";
      continue;
    }
    if (line[a] == '#') {
      std::cout << line << "\n";
      continue;
    }
    std::cout << kPrompt << line << std::endl;
    g_stop.store(false);
    const ShellStatus st = sh.execute(line);
    if (st == ShellStatus::quit) break;
    if (st == ShellStatus::error) {
      ++errors;
      failed += (failed.empty() ? "" : ", ") + std::to_string(lineno);
      if (strict) {
        sh.close();
        std::cerr << "sandslider shell: " << name << ":" << lineno << ": stopped at the first error (--strict)"
                  << std::endl;
        return sh.last_exit_code();
      }
    }
    if (g_stop.load()) {
      // Ctrl-C during a script: the command was stopped at a step boundary; the script ends
      sh.close();
      std::cerr << "sandslider shell: " << name << ":" << lineno << ": interrupted" << std::endl;
      return 130;
    }
  }
  sh.close();
  if (errors)
    std::cerr << "sandslider shell: " << name << ": " << errors << " command" << (errors > 1 ? "s" : "")
              << " failed (line" << (errors > 1 ? "s " : " ") << failed << ")" << std::endl;
  return 0;
}

int run_shell(const ShellArgs& a) {
  ShellOptions o;
  o.out_dir = a.out;
  o.cache_dir = a.cache;
  o.quiet = a.quiet;
  if (!a.out.empty()) {
    try {
      make_out_dir(a.out);
    } catch (const std::exception& e) {
      fail(kOutput, e.what());
    }
  }
  std::ifstream script;
  if (!a.script.empty()) {
    script.open(a.script);
    if (!script) fail(kBadInput, a.script + ": cannot read the script (" + std::strerror(errno) + ")");
  }
  Shell sh(std::cout, o);
  sh.set_stop_flag(&g_stop);
  struct sigaction sa {};
  sa.sa_handler = on_sigint;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  const bool scripted_mode = !a.script.empty() || !::isatty(STDIN_FILENO);
  if (!a.source.empty()) {
    const std::string cmd = "load " + quoted(a.source);
    if (scripted_mode) std::cout << kPrompt << cmd << std::endl;
    if (sh.execute(cmd) == ShellStatus::error && a.strict) {
      std::cerr << "sandslider shell: " << a.source << ": could not be loaded (--strict)" << std::endl;
      return sh.last_exit_code();
    }
  }
  if (!a.script.empty()) return scripted(sh, script, a.script, a.strict);
  if (!::isatty(STDIN_FILENO)) return scripted(sh, std::cin, "<stdin>", a.strict);
  return interactive(sh);
}

}  // namespace

void add_shell_command(CLI::App& app) {
  auto args = std::make_shared<ShellArgs>();
  CLI::App* c = app.add_subcommand(
      "shell", "Inspect a scene or a recording interactively (readline), or run the same commands from a script");
  c->add_option("source", args->source, "a scene (.toml) or a recording (.ssrec) to load first");
  c->add_option("--script", args->script,
                "run the commands of FILE (one a line, # comments), each echoed with its output");
  c->add_option("--out,-o", args->out, "folder for the files the shell writes (default: the current folder)");
  c->add_flag("--strict", args->strict, "stop at the first failed command, with its exit code (2 bad input, ...)");
  c->add_option("--cache", args->cache, "bed cache folder (default: $SANDSLIDER_CACHE or ~/.cache/sandslider)");
  c->add_flag("--quiet,-q", args->quiet, "no progress lines on stderr");
  c->callback([args] { std::exit(run_shell(*args)); });
}

}  // namespace ss::app
