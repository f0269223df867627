// The interactive inspection shell (`sandslider shell`, docs/shell.md): one session holds a scene
// being simulated (an Experiment, built lazily at the first command that needs the bed) or a
// recording being browsed, a view (layers, camera, image size) and at most one video being
// recorded. Commands are lines of words; Shell::execute runs one and prints its output, or exactly
// one line "error: ..." (with a suggestion where there is one), to the stream it was given.
// The readline loop and the script runner live in app/cmd_shell.cpp.
#pragma once

#include <atomic>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

namespace ss::app {

struct ShellOptions {
  std::string out_dir;    // relative paths of the files the shell writes (and of `checkpoint load`)
  std::string cache_dir;  // bed cache ("" = $SANDSLIDER_CACHE or ~/.cache/sandslider)
  bool quiet = false;     // no progress lines on stderr
};

enum class ShellStatus { ok, error, quit };

class Shell {
 public:
  Shell(std::ostream& out, ShellOptions opt);
  ~Shell();
  Shell(const Shell&) = delete;
  Shell& operator=(const Shell&) = delete;

  // Runs one command line (comments after '#' and blank lines are no-ops). On failure prints one
  // line "error: ..." and returns ShellStatus::error; last_exit_code() then says which kind
  // (app/common.h: 1 usage, 2 bad input, 3 simulation, 4 output).
  ShellStatus execute(const std::string& line);
  int last_exit_code() const;
  // Finishes a video still being recorded (at quit or at the end of a script).
  void close();

  // Raised (e.g. by SIGINT) to stop a long step / run / record at the next step boundary.
  void set_stop_flag(std::atomic<bool>* flag);

  // For completion: the command names, and the words that may follow `first` (layer names
  // after "layers on|off", sub-commands after camera / record / checkpoint / save).
  static std::vector<std::string> command_names();
  static std::vector<std::string> words_after(const std::string& command, size_t word_index);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ss::app
