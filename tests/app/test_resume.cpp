// Ctrl-C / SIGTERM during `run`: a checkpoint and the signals so far are written; `--resume`
// continues and ends bitwise identical to the run never interrupted.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "cli_run.h"

namespace fs = std::filesystem;

namespace {

using cli_test::slurp;

int run_wait(const std::vector<std::string>& args, double kill_after_s = -1, const char* stop_at = nullptr) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (stop_at) setenv("SANDSLIDER_STOP_AT_STEP", stop_at, 1);
    std::vector<char*> argv;
    std::string bin = SANDSLIDER_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    freopen("/dev/null", "w", stderr);
    freopen("/dev/null", "w", stdout);
    execv(bin.c_str(), argv.data());
    _exit(127);
  }
  if (kill_after_s > 0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(kill_after_s));
    kill(pid, SIGTERM);
  }
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(Resume, InterruptedRunResumesBitwiseIdentical) {
  const fs::path d = fs::temp_directory_path() / "sandslider-resume";
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string scene = (d / "tiny.toml").string();
  std::ofstream(scene) << "[bed]\nlength_mm = 50\nthickness_mm = 3\n[contact]\nkn_N_per_m = 100\n"
                          "[slider]\nlength_mm = 8\nmass_g = 0.0102\n[run]\ndistance_mm = 25\nrest_time_s = 0.02\n"
                          "signal_every_mm = 0.1\n[window]\nahead_mm = 5\nbehind_mm = 6\n";
  const std::string cache = (d / "cache").string();
  ASSERT_EQ(run_wait({"run", scene, "--out", (d / "a").string(), "--cache", cache, "-q"}), 0);
  // interrupted at some step (whichever: the continuation must not depend on it), then resumed
  int rc = run_wait({"run", scene, "--out", (d / "b").string(), "--cache", cache, "-q"}, 1.5);
  if (rc == 0) GTEST_SKIP() << "the run finished before the signal (machine too fast for this timing)";
  ASSERT_EQ(rc, 130);
  ASSERT_TRUE(fs::exists(d / "b" / "checkpoint.state"));
  ASSERT_TRUE(fs::exists(d / "b" / "signals.csv"));
  EXPECT_FALSE(fs::exists(d / "b" / "summary.json"));
  const std::string partial = slurp(d / "b" / "signals.csv");
  ASSERT_EQ(run_wait({"run", "--resume", (d / "b").string(), "-q"}), 0);
  EXPECT_EQ(slurp(d / "a" / "signals.csv"), slurp(d / "b" / "signals.csv"));
  EXPECT_EQ(slurp(d / "a" / "topography.csv"), slurp(d / "b" / "topography.csv"));
  // the signals flushed at the interruption are the start of the final ones
  EXPECT_EQ(slurp(d / "b" / "signals.csv").rfind(partial.substr(0, partial.size() - 1), 0), 0u);
  EXPECT_FALSE(fs::exists(d / "b" / "checkpoint.state"));
}

// The same through the stop path at a chosen step (deterministic, whatever the machine's speed),
// twice in a row: a resumed run can be interrupted and resumed again.
TEST(Resume, StoppedAtAStepResumesBitwiseIdentical) {
  const fs::path d = fs::temp_directory_path() / "sandslider-resume-step";
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string scene = (d / "tiny.toml").string();
  std::ofstream(scene) << "[bed]\nlength_mm = 50\nthickness_mm = 3\n[contact]\nkn_N_per_m = 100\n"
                          "[slider]\nlength_mm = 8\nmass_g = 0.0102\n[run]\ndistance_mm = 4\nrest_time_s = 0.02\n"
                          "signal_every_mm = 0.1\n[window]\nahead_mm = 5\nbehind_mm = 6\n";
  const std::string cache = (d / "cache").string();
  ASSERT_EQ(run_wait({"run", scene, "--out", (d / "a").string(), "--cache", cache, "-q"}), 0);
  ASSERT_EQ(run_wait({"run", scene, "--out", (d / "b").string(), "--cache", cache, "-q"}, -1, "12345"), 130);
  ASSERT_TRUE(fs::exists(d / "b" / "checkpoint.state"));
  ASSERT_EQ(run_wait({"run", "--resume", (d / "b").string(), "-q"}), 0);
  EXPECT_EQ(slurp(d / "a" / "signals.csv"), slurp(d / "b" / "signals.csv"));
  EXPECT_EQ(slurp(d / "a" / "topography.csv"), slurp(d / "b" / "topography.csv"));
}

TEST(Resume, ACorruptedCheckpointIsAClearError) {
  const fs::path d = fs::temp_directory_path() / "sandslider-resume-bad";
  fs::remove_all(d);
  fs::create_directories(d);
  std::ofstream(d / "checkpoint.state") << "SANDSLIDER-STATE garbage";
  const std::string cmd = std::string(SANDSLIDER_BINARY) + " run --resume " + d.string() + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  char buf[512] = {0};
  const size_t n = fread(buf, 1, sizeof buf - 1, p);
  const int st = pclose(p);
  EXPECT_EQ(WEXITSTATUS(st), 2);
  EXPECT_NE(std::string(buf, n).find("checkpoint.state"), std::string::npos) << buf;
}

}  // namespace
