// Inside `sweep` and `collect` (app/sweep.h is their interface): what the sweep files share with one
// another. Only app/sweep_*.cpp include this header.
//   sweep_plan.cpp      the sweep file: tables, points, runs
//   sweep_manifest.cpp  manifest.json
//   sweep_tables.cpp    the runs on disk, results.csv, points.csv, CSV and text helpers
//   sweep_slurm.cpp     sweep.slurm, beds.slurm
//   sweep_exec.cpp      processes, file locks, signals
//   sweep_runner.cpp    run_local, run_task
#pragma once

#include <signal.h>
#include <sys/types.h>

#include <chrono>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "app/sweep.h"

namespace ss::app::sweep_detail {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- sweep_tables.cpp
// A word for a shell command line: as it is when it needs no quotes, else in '...'.
std::string shell_quote(const std::string& s);
// j[key] as a number; NaN when absent or not a number.
double num_or_nan(const nlohmann::json& j, const char* key);

// ---- sweep_exec.cpp
extern volatile sig_atomic_t g_interrupts;  // SIGINT count
extern volatile sig_atomic_t g_terminate;   // SIGTERM / SIGHUP seen

// While one lives, SIGINT, SIGTERM and SIGHUP raise the counters above instead of ending the sweep.
struct SignalGuard {
  struct sigaction old_int {}, old_term {}, old_hup {};
  SignalGuard();
  ~SignalGuard();
};

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t);

// An exclusive flock on `path` (created), or -1. blocking=false: -1 at once when held elsewhere.
int lock_file(const std::string& path, int op);
void unlock(int& fd);

// Starts `sandslider run` for run r in its own process group; stdout/stderr to the run folder.
// `resumed_at_mm` gets the checkpoint's x when the run continues a stopped one (else < 0).
pid_t spawn_run(const Sweep& s, const std::string& out, const SweepRun& r, double* resumed_at_mm = nullptr,
                std::string* checkpoint_refused = nullptr);
// Records how a finished child ended. Returns true when it succeeded.
bool record_end(const std::string& out, const SweepRun& r, int status, bool killed_by_us);
int exit_code_of(int status);
void sleep_ms(int ms);

}  // namespace ss::app::sweep_detail
