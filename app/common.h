// Shared pieces of the subcommands: progress on stderr, atomic text output, error exits.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "physics/experiment/bed.h"

namespace ss::app {

// Exit codes: 0 ok, 1 usage (CLI11), 2 bad input (scene, files), 3 simulation stopped (blow-up,
// not settled, the slider through the bed), 4 output could not be written, 5 internal error (out
// of memory, or an exception no command expected: main reports it), 130 interrupted (Ctrl-C or
// SIGTERM; what can be continued was written).
enum Exit { kOk = 0, kUsage = 1, kBadInput = 2, kSimulation = 3, kOutput = 4, kInternal = 5, kInterrupted = 130 };

// From the first call on, SIGINT and SIGTERM raise the returned flag instead of ending the
// process: the work stops at its next step boundary and writes what can be continued.
const std::atomic<bool>* catch_stop_signals();
// A test hook: the value of the environment variable `name` as a step number (0 when unset).
uint64_t env_step(const char* name);

// Prints "label: 42% | status | 1.2e7 grain-steps/s | ETA 0:12" at most once a second on stderr,
// only when the work lasts longer than two seconds (short jobs stay quiet).
class Progress {
 public:
  explicit Progress(std::string label, bool quiet = false);
  void update(double fraction, const std::string& status);
  void done(const std::string& status);
  ProgressFn fn() {
    return [this](double f, const std::string& s) { update(f, s); };
  }

 private:
  std::string label_;
  bool quiet_, printed_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

// Writes text to path atomically (path.tmp, fsync, rename). Throws std::runtime_error naming the
// path and the system's reason (e.g. "No space left on device").
void write_text_atomic(const std::string& path, const std::string& text);
// Creates the output folder (and parents); a clear error if it is a file.
void make_out_dir(const std::string& dir);

// A scene's or sweep's name as one folder name under out/: every byte but letters, digits and
// "-_.+ " becomes '_', and a name of dots only ("", ".", "..") gets a leading '_', so that a name
// such as "../escaped" or "a/b" never reaches outside out/ ("a/b" -> "a_b").
std::string path_safe_name(const std::string& name);

[[noreturn]] void fail(Exit code, const std::string& message);

// A duration as m:ss or h:mm:ss ("?" when unknown or negative).
std::string hms(double seconds);
// A number for a message: %.6g (what a person reads, not every digit).
std::string fmt_value(double v);

}  // namespace ss::app
