// The processes of a sweep: each run is `sandslider run` in its own process group, started here
// (or continued from the checkpoint a stopped one left) and recorded when it ends; the flocks that
// keep two sweeps, or two builders of one bed, apart; and the signals that stop a sweep cleanly.
#include "app/sweep.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "app/common.h"
#include "app/sweep_detail.h"
#include "physics/io/state_io.h"

namespace fs = std::filesystem;

namespace ss::app {

using namespace sweep_detail;

namespace sweep_detail {

volatile sig_atomic_t g_interrupts = 0;  // SIGINT count
volatile sig_atomic_t g_terminate = 0;   // SIGTERM / SIGHUP seen

}  // namespace sweep_detail

namespace {

extern "C" void on_signal(int sig) {
  if (sig == SIGINT)
    g_interrupts = g_interrupts + 1;
  else
    g_terminate = sig;
}

std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty()) last = line;
  }
  return last;
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A run stopped by an earlier sweep (Ctrl-C, SIGTERM) left DIR/checkpoint.state: it is continued
// (`run --resume DIR`) when the checkpoint is this run's (same scene text and overrides); one that
// is not, or cannot be read, is removed and the run starts over. Returns the checkpoint's x [mm]
// when resuming, a negative value otherwise.
double resumable_checkpoint(const Sweep& s, const SweepRun& r, const std::string& dir, std::string& why_not) {
  const std::string cp = dir + "/checkpoint.state";
  if (!fs::exists(cp)) return -1;
  try {
    const nlohmann::json h = read_state_header(cp);
    if (h.value("kind", std::string()) != "checkpoint") why_not = "not a run checkpoint";
    else if (h.value("scene_text", std::string()) != file_bytes(s.scene)) why_not = "the scene file changed since";
    else if (h.value("overrides", std::vector<std::string>()) != r.overrides) why_not = "other --set overrides";
    if (why_not.empty()) {
      double x = 0;
      const auto& sig = h.at("experiment").at("signals");
      if (sig.is_array() && !sig.empty()) x = sig.back().at(0).get<double>() * 1e3;
      return x;
    }
  } catch (const std::exception& e) {
    why_not = e.what();
  }
  std::error_code ec;
  fs::remove(cp, ec);
  return -1;
}

}  // namespace

namespace sweep_detail {

SignalGuard::SignalGuard() {
  g_interrupts = 0;
  g_terminate = 0;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  sigaction(SIGHUP, &sa, &old_hup);
}

SignalGuard::~SignalGuard() {
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  sigaction(SIGHUP, &old_hup, nullptr);
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// An exclusive flock on `path` (created), or -1. blocking=false: -1 at once when held elsewhere.
int lock_file(const std::string& path, int op) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return -1;
  if (::flock(fd, op) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

void unlock(int& fd) {
  if (fd >= 0) ::close(fd);  // closing drops the flock
  fd = -1;
}

// Starts `sandslider run` for run r in its own process group; stdout/stderr to the run folder.
// `resumed_at_mm` gets the checkpoint's x when the run continues a stopped one (else < 0).
pid_t spawn_run(const Sweep& s, const std::string& out, const SweepRun& r, double* resumed_at_mm,
                std::string* checkpoint_refused) {
  const std::string dir = run_dir(out, r);
  make_out_dir(dir);
  std::remove((dir + "/error.txt").c_str());
  std::string why_not;
  const double resume_x = resumable_checkpoint(s, r, dir, why_not);
  if (resumed_at_mm) *resumed_at_mm = resume_x;
  if (checkpoint_refused) *checkpoint_refused = why_not;
  std::vector<std::string> args;
  if (resume_x >= 0) {
    args = {s.binary, "run", "--resume", dir, "-q"};
  } else {
    args = {s.binary, "run", s.scene, "--out", dir, "-q"};
    if (!s.cache.empty()) {
      args.push_back("--cache");
      args.push_back(s.cache);
    }
    for (const auto& o : r.overrides) {
      args.push_back("--set");
      args.push_back(o);
    }
  }
  std::string cmd;
  for (const auto& a : args) {
    if (!cmd.empty()) cmd += ' ';
    cmd += shell_quote(a);
  }
  write_text_atomic(dir + "/command.txt", cmd + "\n");
  nlohmann::json params = {{"id", r.id}, {"point", r.point}, {"seed", r.seed}, {"scene", s.scene},
                           {"overrides", r.overrides}};
  write_text_atomic(dir + "/params.json", params.dump(2) + "\n");

  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string out_path = dir + "/stdout.txt", err_path = dir + "/stderr.txt";
  const pid_t parent = ::getpid();
  std::cout.flush();
  std::cerr.flush();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("cannot start a run: fork: ") + std::strerror(errno));
  if (pid == 0) {
    // child: own process group (a terminal's Ctrl-C reaches the sweep only), dies with the sweep
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(128 + SIGTERM);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    const int keep = resume_x >= 0 ? O_APPEND : O_TRUNC;  // a resumed run's log follows the stopped part's
    const int fo = ::open(out_path.c_str(), O_WRONLY | O_CREAT | keep, 0644);
    const int fe = ::open(err_path.c_str(), O_WRONLY | O_CREAT | keep, 0644);
    const int fi = ::open("/dev/null", O_RDONLY);
    if (fo >= 0) ::dup2(fo, 1);
    if (fe >= 0) ::dup2(fe, 2);
    if (fi >= 0) ::dup2(fi, 0);
    ::execv(argv[0], argv.data());
    const std::string msg = "sandslider: error: cannot execute " + args[0] + ": " + std::strerror(errno) + "\n";
    if (::write(2, msg.data(), msg.size()) < 0) {
    }
    ::_exit(127);
  }
  ::setpgid(pid, pid);
  return pid;
}

// Records how a finished child ended. Returns true when it succeeded.
bool record_end(const std::string& out, const SweepRun& r, int status, bool killed_by_us) {
  const std::string dir = run_dir(out, r);
  if (killed_by_us) return false;
  const bool has_summary = fs::exists(dir + "/summary.json");
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && has_summary) return true;
  std::string head, msg = last_line(dir + "/stderr.txt");
  if (WIFEXITED(status)) {
    head = "exit_code=" + std::to_string(WEXITSTATUS(status));
    if (WEXITSTATUS(status) == 0) msg = "exited 0 without writing summary.json";
  } else if (WIFSIGNALED(status)) {
    head = "signal=" + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
    if (msg.empty() || msg.find("error") == std::string::npos)
      msg = std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  }
  if (has_summary) std::remove((dir + "/summary.json").c_str());  // a failed run has no result
  write_text_atomic(dir + "/error.txt", head + "\n" + msg + "\n");
  return false;
}

int exit_code_of(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status) ? WEXITSTATUS(status) : kSimulation;
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return kSimulation;
}

void sleep_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

}  // namespace sweep_detail

}  // namespace ss::app
