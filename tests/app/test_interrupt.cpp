// Ctrl-C / SIGTERM while a bed settles (`bed`, and `run` settling its bed): the settling stops
// at a step boundary, keeps a partial state that is never taken for a settled bed, exits 130
// saying what happened, and the same command continues to the bed an uninterrupted settling
// gives, byte for byte. The sweep's side is in test_sweep.cpp, the drive's in test_resume.cpp.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.h"

namespace fs = std::filesystem;

namespace {

using cli_test::slurp;

fs::path tmpdir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / "sandslider-interrupt" / std::to_string(getpid()) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

struct Proc {
  pid_t pid = -1;
  fs::path log;
};

// Starts the binary in `dir` with stdout + stderr to dir/<log>.
Proc start(const fs::path& dir, const std::vector<std::string>& args, const std::string& log,
           const std::map<std::string, std::string>& env = {}) {
  Proc p;
  p.log = dir / log;
  p.pid = fork();
  if (p.pid == 0) {
    const int fd = ::open(p.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    if (chdir(dir.c_str()) != 0) _exit(126);
    for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
    std::vector<std::string> a = {SANDSLIDER_BINARY};
    a.insert(a.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& s : a) argv.push_back(s.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return p;
}

int wait_exit(const Proc& p) {
  int st = 0;
  waitpid(p.pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

int run(const fs::path& dir, const std::vector<std::string>& args, std::string& out,
        const std::map<std::string, std::string>& env = {}) {
  const Proc p = start(dir, args, "log.txt", env);
  const int code = wait_exit(p);
  out = slurp(p.log);
  return code;
}

// The bytes of a state file after its header (the header holds wall-clock times).
std::string sections(const fs::path& p) {
  const std::string b = slurp(p);
  if (b.size() < 24) return {};
  uint32_t h;
  std::memcpy(&h, b.data() + 20, 4);
  return b.substr(24 + h);
}

nlohmann::json header(const fs::path& p) {
  const std::string b = slurp(p);
  uint32_t h;
  std::memcpy(&h, b.data() + 20, 4);
  return nlohmann::json::parse(b.substr(24, h));
}

std::vector<fs::path> files(const fs::path& dir) {
  std::vector<fs::path> v;
  if (fs::exists(dir))
    for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path().filename());
  std::sort(v.begin(), v.end());
  return v;
}

// a 14 mm bed of ~70 grains and a 2 mm slider: settles in about 20000 steps
const char* kSmall =
    "[bed]\nlength_mm = 14\nthickness_mm = 1\n[contact]\nkn_N_per_m = 100\n"
    "[slider]\nlength_mm = 2\nmass_g = 0.002\n[run]\ndistance_mm = 1\nrest_time_s = 0.002\n"
    "[window]\nahead_mm = 1.5\nbehind_mm = 1.5\n";

TEST(Interrupt, BedStoppedWhileSettlingKeepsAPartialStateAndContinuesToTheSameBed) {
  const fs::path d = tmpdir("bed");
  std::ofstream(d / "small.toml") << kSmall;
  std::string out;
  // the reference: never interrupted
  ASSERT_EQ(run(d, {"bed", "small.toml", "--cache", "ref", "--out", "ref_out", "-q"}, out), 0) << out;
  ASSERT_EQ(files(d / "ref").size(), 1u);
  const fs::path ref = d / "ref" / files(d / "ref")[0];

  // stopped at settling step 1500, exactly as Ctrl-C would
  const int code = run(d, {"bed", "small.toml", "--cache", "c", "--out", "o", "-q"}, out, {{"SANDSLIDER_BED_STOP_AT_STEP", "1500"}});
  EXPECT_EQ(code, 130) << out;
  EXPECT_NE(out.find("interrupted while settling the bed"), std::string::npos) << out;
  EXPECT_NE(out.find("there is no settled bed yet"), std::string::npos) << out;
  EXPECT_NE(out.find("rerunning continues settling"), std::string::npos) << out;
  // no settled bed anywhere: only the partial state, named and marked as such
  const auto left = files(d / "c");
  ASSERT_EQ(left.size(), 1u);
  const fs::path partial = d / "c" / left[0];
  EXPECT_NE(partial.string().find(".partial.state"), std::string::npos) << partial;
  {
    std::string name = partial.filename().string();
    name.replace(name.find(".partial.state"), 14, ".state");
    EXPECT_EQ(name, ref.filename().string());  // the same bed (hash), another name
  }
  EXPECT_EQ(header(partial)["kind"], "bed_partial");
  EXPECT_EQ(header(partial)["settle"]["steps"], 1500);
  EXPECT_FALSE(fs::exists(d / "o" / "bed.json"));
  EXPECT_FALSE(fs::exists(d / "o" / "bed.state"));

  // the same command continues, and gives the very bed of the uninterrupted settling
  ASSERT_EQ(run(d, {"bed", "small.toml", "--cache", "c", "--out", "o", "-q"}, out), 0) << out;
  EXPECT_NE(out.find("continued the interrupted settling"), std::string::npos) << out;
  const fs::path bed = d / "c" / ref.filename();
  ASSERT_TRUE(fs::exists(bed));
  EXPECT_FALSE(fs::exists(partial));
  EXPECT_EQ(header(bed)["kind"], "bed");
  EXPECT_EQ(header(bed)["bed"]["steps"], header(ref)["bed"]["steps"]);
  EXPECT_TRUE(sections(bed) == sections(ref)) << "the continued bed differs from the uninterrupted one";
  EXPECT_TRUE(fs::exists(d / "o" / "bed.json"));
}

TEST(Interrupt, BedStoppedTwiceAndRebuildStartsOver) {
  const fs::path d = tmpdir("twice");
  std::ofstream(d / "small.toml") << kSmall;
  std::string out;
  ASSERT_EQ(run(d, {"bed", "small.toml", "--cache", "c", "-q"}, out, {{"SANDSLIDER_BED_STOP_AT_STEP", "1000"}}), 130) << out;
  // continued, and stopped again further on
  ASSERT_EQ(run(d, {"bed", "small.toml", "--cache", "c", "-q"}, out, {{"SANDSLIDER_BED_STOP_AT_STEP", "2500"}}), 130) << out;
  const fs::path partial = d / "c" / files(d / "c")[0];
  EXPECT_EQ(header(partial)["settle"]["steps"], 2500);
  // --rebuild: from the deposit again (stopped at 700: the partial state now holds 700 steps)
  ASSERT_EQ(run(d, {"bed", "small.toml", "--cache", "c", "--rebuild", "-q"}, out, {{"SANDSLIDER_BED_STOP_AT_STEP", "700"}}), 130) << out;
  EXPECT_EQ(header(partial)["settle"]["steps"], 700);
  // a damaged partial state is reported and settling starts over
  {
    std::string b = slurp(partial);
    b[b.size() - 30] ^= 1;
    std::ofstream(partial, std::ios::binary) << b;
  }
  ASSERT_EQ(run(d, {"bed", "small.toml", "--cache", "c", "-q"}, out), 0) << out;
  EXPECT_NE(out.find("could not be used"), std::string::npos) << out;
  EXPECT_NE(out.find("checksum mismatch"), std::string::npos) << out;
  EXPECT_EQ(files(d / "c").size(), 1u);
}

TEST(Interrupt, RunStoppedWhileSettlingItsBedSaysSoAndTheSameCommandContinues) {
  const fs::path d = tmpdir("run");
  std::ofstream(d / "small.toml") << kSmall;
  std::string out;
  const int code = run(d, {"run", "small.toml", "--cache", "c", "--out", "o", "-q"}, out, {{"SANDSLIDER_BED_STOP_AT_STEP", "800"}});
  EXPECT_EQ(code, 130) << out;
  EXPECT_NE(out.find("interrupted while settling the bed"), std::string::npos) << out;
  EXPECT_NE(out.find("rerun the same command (not --resume)"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(d / "o" / "checkpoint.state"));
  EXPECT_FALSE(fs::exists(d / "o" / "summary.json"));
  ASSERT_EQ(run(d, {"run", "small.toml", "--cache", "c", "--out", "o", "-q"}, out), 0) << out;
  EXPECT_NE(out.find("continued the interrupted settling"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(d / "o" / "summary.json"));
}

// A real SIGTERM, sent while `bed` settles a bed of ~800 grains (a few seconds of work).
TEST(Interrupt, SigtermDuringBedExits130WithAPartialState) {
  const fs::path d = tmpdir("sigterm");
  std::ofstream(d / "b.toml") << "[bed]\nlength_mm = 40\nthickness_mm = 4\n";
  const Proc p = start(d, {"bed", "b.toml", "--cache", "c", "--out", "o"}, "log.txt");
  // the line printed just before settling starts
  const auto t0 = std::chrono::steady_clock::now();
  while (slurp(p.log).find("sandslider bed: scene") == std::string::npos &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  kill(p.pid, SIGTERM);
  const int code = wait_exit(p);
  if (code == 0) GTEST_SKIP() << "the bed settled before the signal (machine too fast for this timing)";
  EXPECT_EQ(code, 130) << slurp(p.log);
  EXPECT_NE(slurp(p.log).find("partial state is kept in"), std::string::npos) << slurp(p.log);
  const auto left = files(d / "c");
  ASSERT_EQ(left.size(), 1u);
  EXPECT_NE(left[0].string().find(".partial.state"), std::string::npos);
}

}  // namespace
