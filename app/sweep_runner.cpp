// The two ways a sweep runs: run_local (what is missing, `jobs` processes at a time, the tables
// rewritten after every run, Ctrl-C stops and keeps checkpoints) and run_task (one Slurm array task).
#include "app/sweep.h"

#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <sstream>

#include "app/common.h"
#include "app/sweep_detail.h"

namespace fs = std::filesystem;

namespace ss::app {

using namespace sweep_detail;

namespace {

struct Child {
  size_t run = 0;
  pid_t pid = -1;
  Clock::time_point start;
  int bed_lock = -1;
  bool killed = false;  // we stopped it: it is pending again, not failed
  Clock::time_point term_sent;
};

std::string describe(const RunRecord& rec) {
  if (rec.status == RunStatus::Ok) {
    const auto& j = rec.summary;
    std::string t = "ok";
    char buf[160];
    const double lam = num_or_nan(j, "lambda_over_l"), al = num_or_nan(j, "a_over_l");
    std::snprintf(buf, sizeof buf, " (lambda/l %s, a/l %s, %s)", std::isfinite(lam) ? fmt_double(std::round(lam * 1000) / 1000).c_str() : "-",
                  std::isfinite(al) ? fmt_double(std::round(al * 1e5) / 1e5).c_str() : "-",
                  j.value("stable", true) ? "stable" : "ripples");
    return t + buf;
  }
  if (rec.status == RunStatus::Failed)
    return "FAILED (" + (rec.exit_code < 0 ? "signal " + std::to_string(-rec.exit_code) : "exit " + std::to_string(rec.exit_code)) +
           "): " + rec.error;
  return "interrupted";
}

// What a sweep in `out` still has to run: the runs without a result (and, with retry, the failed
// ones), and how many were done or failed before.
struct Backlog {
  std::vector<size_t> todo;
  size_t done_before = 0, failed_before = 0;
};
Backlog backlog_of(const Sweep& s, const std::string& out, bool retry) {
  Backlog b;
  for (size_t i = 0; i < s.runs.size(); ++i) {
    const RunRecord rec = read_run(out, s.runs[i]);
    if (rec.status == RunStatus::Ok) {
      ++b.done_before;
    } else if (rec.status == RunStatus::Failed && !retry) {
      ++b.failed_before;
    } else {
      if (rec.status == RunStatus::Failed) ++b.failed_before;
      b.todo.push_back(i);
    }
  }
  return b;
}

// SIGTERM to each running run's process group (it stops at a step boundary and keeps a
// checkpoint), SIGKILL to one that has not exited 30 s later.
void stop_children(std::vector<Child>& running) {
  for (auto& c : running) {
    if (!c.killed) {
      c.killed = true;
      c.term_sent = Clock::now();
      ::kill(-c.pid, SIGTERM);
    } else if (seconds_since(c.term_sent) > 30) {
      ::kill(-c.pid, SIGKILL);
    }
  }
}

// The closing lines of a local sweep: the tally, the tables, and the failed runs (20 at most).
void say_summary(const Sweep& s, const std::string& out, const Tally& t, double elapsed_s,
                 const std::vector<std::string>& failures, const std::function<void(const std::string&)>& say) {
  std::ostringstream o;
  o << "sweep " << s.name << ": " << t.ok << " ok, " << t.failed << " failed, " << t.pending << " not run (elapsed "
    << hms(elapsed_s) << "); " << out << "/results.csv, " << out << "/points.csv";
  say(o.str());
  if (!failures.empty()) {
    say("sweep: failed runs (their error.txt and stderr.txt are in " + out + "/runs/<id>/):");
    for (size_t k = 0; k < failures.size() && k < 20; ++k) say("  " + failures[k]);
    if (failures.size() > 20) say("  ... and " + std::to_string(failures.size() - 20) + " more (results.csv)");
  } else if (t.failed) {
    say("sweep: " + std::to_string(t.failed) + " runs failed before and were not run again (--no-retry); see results.csv");
  }
}

}  // namespace

int run_local(const Sweep& s, const std::string& out, const RunnerOptions& opt) {
  const int jobs = std::max(1, opt.jobs);
  SignalGuard guard;  // from here on Ctrl-C stops the sweep cleanly
  make_out_dir(out + "/runs");
  const int dir_lock = lock_file(out + "/.sweep.lock", LOCK_EX | LOCK_NB);
  if (dir_lock < 0)
    throw SweepError(out + ": another sweep (or Slurm task) is using this folder; wait for it or use another --out");
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{dir_lock};

  write_text_atomic(out + "/manifest.json", manifest_json(s).dump(1) + "\n");
  const Backlog backlog = backlog_of(s, out, opt.retry);
  const std::vector<size_t>& todo = backlog.todo;
  const size_t done_before = backlog.done_before, failed_before = backlog.failed_before;
  write_tables(s, out);
  auto say = [&](const std::string& line) {
    if (!opt.quiet) std::cerr << line << std::endl;
  };
  {
    std::ostringstream o;
    o << "sweep " << s.name << ": " << s.runs.size() << " runs (" << s.points.size() << " points x " << s.seeds.size()
      << " seeds): " << done_before << " done";
    if (failed_before) o << ", " << failed_before << " failed before" << (opt.retry ? " (run again)" : " (kept: --no-retry)");
    o << ", " << todo.size() << " to run, " << jobs << " at a time; outputs in " << out << "/";
    say(o.str());
  }

  {
    std::string first;
    if (const size_t bad = runs_that_do_not_load(s, first))
      say("sweep: warning: " + std::to_string(bad) + " runs do not load and will fail, e.g. " + first);
  }
  const Clock::time_point t0 = Clock::now();
  Clock::time_point last_beat = t0;
  std::vector<Child> running;
  std::vector<bool> started(s.runs.size(), false);
  size_t finished = 0, ok_now = 0, failed_now = 0;
  double ok_seconds = 0, all_seconds = 0;
  bool stop_launching = false, kill_children = false, announced_stop = false;
  int seen_interrupts = 0;
  std::vector<std::string> failures;

  auto eta = [&]() -> std::string {
    const size_t ended = ok_now + failed_now;
    if (!ended) return "?";
    const double mean = ok_now ? ok_seconds / double(ok_now) : all_seconds / double(ended);
    double work = 0;
    for (const auto& c : running) work += std::max(mean - seconds_since(c.start), 0.1 * mean);
    size_t waiting = 0;
    for (size_t i : todo)
      if (!started[i]) ++waiting;
    work += double(waiting) * mean;
    return hms(work / double(jobs));
  };

  // A run may start when its bed is cached, or when no one else is building it (flock on the
  // cache's bed-<hash>.lock, also against other sweeps and Slurm tasks).
  auto try_bed = [&](const SweepRun& r, int& lock) -> bool {
    lock = -1;
    if (r.bed_file.empty() || fs::exists(r.bed_file)) return true;
    for (const auto& c : running)
      if (s.runs[c.run].bed_file == r.bed_file) return false;
    std::error_code ec;
    fs::create_directories(fs::path(r.bed_file).parent_path(), ec);
    if (ec) return true;  // cannot lock: run anyway
    lock = lock_file(r.bed_file + ".lock", LOCK_EX | LOCK_NB);
    if (lock < 0) return false;
    if (fs::exists(r.bed_file)) unlock(lock);
    return true;
  };

  int code = kOk;
  try {
    while (true) {
      // signals
      // Ctrl-C or SIGTERM: no new runs, and the running ones are stopped with SIGTERM: each stops
      // at a step boundary and writes its checkpoint (or, while settling its bed, the partial bed),
      // which the next sweep continues. SIGKILL only for a run that has not exited 30 s later.
      if (g_interrupts > seen_interrupts || g_terminate) {
        seen_interrupts = g_interrupts;
        stop_launching = kill_children = true;
      }
      if (kill_children && !announced_stop) {
        announced_stop = true;
        say(std::string("sweep: interrupted: no new runs") +
            (running.empty() ? std::string()
                             : "; stopping the " + std::to_string(running.size()) +
                                   " running (each keeps a checkpoint; the same command continues them)"));
      }
      if (kill_children) stop_children(running);

      // launch
      if (!stop_launching) {
        for (size_t k = 0; k < todo.size() && static_cast<int>(running.size()) < jobs; ++k) {
          const size_t i = todo[k];
          if (started[i]) continue;
          int lock = -1;
          if (!try_bed(s.runs[i], lock)) continue;
          Child c;
          c.run = i;
          c.start = Clock::now();
          c.bed_lock = lock;
          double resumed_at = -1;
          std::string refused;
          c.pid = spawn_run(s, out, s.runs[i], &resumed_at, &refused);
          started[i] = true;
          running.push_back(c);
          if (resumed_at >= 0)
            say("sweep: " + s.runs[i].id + ": continuing the stopped run from its checkpoint at x = " +
                fmt_double(std::round(resumed_at * 100) / 100) + " mm");
          else if (!refused.empty())
            say("sweep: " + s.runs[i].id + ": its checkpoint was not used (" + refused + "); the run starts over");
        }
      }
      if (running.empty()) {
        bool left = false;
        for (size_t i : todo) left = left || !started[i];
        if (!left || stop_launching) break;
      }

      sleep_ms(100);

      // reap
      for (size_t k = 0; k < running.size();) {
        Child& c = running[k];
        if (c.bed_lock >= 0 && fs::exists(s.runs[c.run].bed_file)) unlock(c.bed_lock);
        int status = 0;
        const pid_t w = ::waitpid(c.pid, &status, WNOHANG);
        if (w == 0 || (w < 0 && errno == EINTR)) {
          ++k;
          continue;
        }
        unlock(c.bed_lock);
        const SweepRun& r = s.runs[c.run];
        const double secs = seconds_since(c.start);
        // a run that exited 130 was interrupted (by us, or by a signal sent to it): it kept its
        // checkpoint and is pending, not failed
        const bool killed = c.killed || (w > 0 && WIFEXITED(status) && WEXITSTATUS(status) == kInterrupted);
        const bool ok = w > 0 && record_end(out, r, status, killed);
        if (killed) {
          // pending again
        } else {
          ++finished;
          all_seconds += secs;
          if (ok) {
            ++ok_now;
            ok_seconds += secs;
          } else {
            ++failed_now;
          }
        }
        running.erase(running.begin() + static_cast<long>(k));
        write_tables(s, out);
        const RunRecord rec = read_run(out, r);
        if (!killed && rec.status == RunStatus::Failed) failures.push_back(r.id + ": " + describe(rec));
        std::ostringstream o;
        const std::string stopped =
            fs::exists(run_dir(out, r) + "/checkpoint.state") ? "stopped (checkpoint kept: continued next time)"
                                                              : "stopped (started over next time)";
        o << "[" << (killed ? std::string("-") : std::to_string(finished)) << "/" << todo.size() << "] " << r.id << " "
          << (killed ? stopped : describe(rec)) << " in " << hms(secs) << " | " << running.size()
          << " running | elapsed " << hms(seconds_since(t0)) << " | ETA " << (stop_launching ? std::string("-") : eta());
        say(o.str());
      }

      // heartbeat
      if (!opt.quiet && seconds_since(last_beat) >= 60 && !running.empty()) {
        last_beat = Clock::now();
        std::ostringstream o;
        o << "sweep: " << finished << "/" << todo.size() << " finished, running";
        for (const auto& c : running) o << " " << s.runs[c.run].id << " (" << hms(seconds_since(c.start)) << ")";
        o << " | elapsed " << hms(seconds_since(t0)) << " | ETA " << eta();
        say(o.str());
      }
    }
  } catch (const std::exception& e) {
    for (auto& c : running) ::kill(-c.pid, SIGTERM);
    for (auto& c : running) ::waitpid(c.pid, nullptr, 0);
    throw;
  }

  const Tally t = write_tables(s, out);
  say_summary(s, out, t, seconds_since(t0), failures, say);
  if (stop_launching) code = kInterrupted;
  else if (t.failed) code = kSimulation;
  return code;
}

int run_task(const Sweep& s, const std::string& out, size_t task, const RunnerOptions& opt) {
  if (task >= s.runs.size())
    throw SweepError("--task " + std::to_string(task) + ": the sweep has runs 0 to " +
                     std::to_string(s.runs.size() ? s.runs.size() - 1 : 0));
  const SweepRun& r = s.runs[task];
  auto say = [&](const std::string& line) {
    if (!opt.quiet) std::cerr << line << std::endl;
  };
  make_out_dir(out + "/runs");
  const int dir_lock = lock_file(out + "/.sweep.lock", LOCK_SH | LOCK_NB);
  if (dir_lock < 0) throw SweepError(out + ": a local sweep is using this folder");
  struct Closer {
    int fd;
    ~Closer() {
      if (fd >= 0) ::close(fd);
    }
  } closer{dir_lock};
  make_out_dir(run_dir(out, r));
  Closer run_lock{lock_file(run_dir(out, r) + "/.lock", LOCK_EX | LOCK_NB)};
  if (run_lock.fd < 0) throw SweepError("task " + std::to_string(task) + " (" + r.id + ") is already running");

  const RunRecord before = read_run(out, r);
  if (before.status == RunStatus::Ok) {
    say("sweep " + s.name + ": task " + std::to_string(task) + " (" + r.id + ") is already done");
    return kOk;
  }
  if (before.status == RunStatus::Failed && !opt.retry) {
    say("sweep " + s.name + ": task " + std::to_string(task) + " (" + r.id + ") failed before (--no-retry): " +
        before.error);
    return before.exit_code > 0 ? before.exit_code : kSimulation;
  }
  SignalGuard guard;
  // one task builds a bed at a time; the others wait until it is in the cache
  int bed_lock = -1;
  if (!r.bed_file.empty() && !fs::exists(r.bed_file)) {
    std::error_code ec;
    fs::create_directories(fs::path(r.bed_file).parent_path(), ec);
    bool told = false;
    while (!ec && !fs::exists(r.bed_file)) {
      bed_lock = lock_file(r.bed_file + ".lock", LOCK_EX | LOCK_NB);
      if (bed_lock >= 0) break;
      if (!told) say("sweep: waiting for another task to build the bed " + r.bed_file);
      told = true;
      if (g_interrupts || g_terminate) return kInterrupted;
      sleep_ms(1000);
    }
    if (bed_lock >= 0 && fs::exists(r.bed_file)) unlock(bed_lock);
  }
  say("sweep " + s.name + ": task " + std::to_string(task) + ": run " + r.id + " (point " + std::to_string(r.point) +
      ", seed " + std::to_string(r.seed) + ") -> " + run_dir(out, r));
  const Clock::time_point t0 = Clock::now();
  const pid_t pid = spawn_run(s, out, r);
  bool killed = false;
  int status = 0;
  while (true) {
    if (bed_lock >= 0 && fs::exists(r.bed_file)) unlock(bed_lock);
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) break;
    if ((g_interrupts || g_terminate) && !killed) {
      killed = true;
      ::kill(-pid, SIGTERM);
    }
    sleep_ms(200);
  }
  unlock(bed_lock);
  if (WIFEXITED(status) && WEXITSTATUS(status) == kInterrupted) killed = true;  // it kept its checkpoint
  const bool ok = record_end(out, r, status, killed);
  const RunRecord rec = read_run(out, r);
  say("sweep " + s.name + ": task " + std::to_string(task) + " (" + r.id + ") " +
      (killed ? std::string("stopped") : describe(rec)) + " in " + hms(seconds_since(t0)));
  if (killed) return kInterrupted;
  return ok ? kOk : exit_code_of(status);
}

}  // namespace ss::app
