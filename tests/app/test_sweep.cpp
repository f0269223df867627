// sandslider sweep / collect end to end on tiny scenes (8 mm slider, 50 mm bed, k_N = 100, 4 mm
// of track, 2 jobs): rows and aggregates, resume after a kill, failed runs, the Slurm job array
// and collect over separate task processes.
#include <fcntl.h>
#include <gtest/gtest.h>

#include "app/sweep.h"
#include "cli_run.h"
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace fs = std::filesystem;

namespace {

using cli_test::Result;
using cli_test::sh;

// Starts the sandslider with these arguments (no shell), output to `log`; returns its pid.
pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> a = {SANDSLIDER_BINARY};
  a.insert(a.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  EXPECT_EQ(rc, 0);
  return pid;
}

int wait_exit(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

using cli_test::slurp;

// ctest runs every test in its own process, two at a time: each process has its own folder
// (scene, sweep files, bed cache, outputs), so that none removes or rewrites another's files.
fs::path root() {
  static const fs::path r = [] {
    const fs::path p = fs::temp_directory_path() / "sandslider-sweep-tests" / std::to_string(getpid());
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return r;
}

fs::path tmpdir(const std::string& name) {
  const fs::path p = root() / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string cache() { return (root() / "cache").string(); }

// The tiny scene of test_cli.cpp with 4 mm of track.
fs::path tiny_scene() {
  static const fs::path p = [] {
    const fs::path f = root() / "tiny.toml";
    std::ofstream(f) << "[bed]\nlength_mm = 50\nthickness_mm = 3\n[contact]\nkn_N_per_m = 100\n"
                        "[slider]\nlength_mm = 8\nmass_g = 0.0102\n[run]\ndistance_mm = 4\nrest_time_s = 0.02\n"
                        "[window]\nahead_mm = 5\nbehind_mm = 6\n";
    return f;
  }();
  return p;
}

// A sweep file next to the tiny scene.
fs::path sweep_file(const std::string& name, const std::string& body) {
  tiny_scene();
  const fs::path f = root() / (name + ".toml");
  std::ofstream(f) << "[sweep]\nname = \"" << name << "\"\nscene = \"tiny.toml\"\n" << body;
  return f;
}

// 2 masses x 2 seeds
const char* kSmall = "seeds = [1, 2]\nfigure = \"pressure\"\n[grid]\n\"slider.mass_g\" = [0.0102, 0.02]\n";

using Row = std::map<std::string, std::string>;

std::vector<Row> read_csv(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::vector<Row> rows;
  if (!std::getline(in, line)) return rows;
  const auto header = ss::app::csv_split(line);
  while (std::getline(in, line)) {
    const auto f = ss::app::csv_split(line);
    EXPECT_EQ(f.size(), header.size()) << line;
    Row r;
    for (size_t i = 0; i < header.size() && i < f.size(); ++i) r[header[i]] = f[i];
    rows.push_back(r);
  }
  return rows;
}

std::vector<Row> without_wall(std::vector<Row> rows) {
  for (auto& r : rows) r.erase("wall_seconds");
  return rows;
}

double num(const std::string& s) { return s.empty() ? NAN : std::stod(s); }

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// The local sweep of kSmall, made once and shared by the tests that compare with it.
const fs::path& local_small() {
  static const fs::path out = [] {
    const fs::path d = tmpdir("local");
    const Result r = sh("sweep " + sweep_file("small", kSmall).string() + " --jobs 2 --out " + d.string() +
                        " --cache " + cache());
    EXPECT_EQ(r.code, 0) << r.out;
    return d;
  }();
  return out;
}

bool any_process_mentions(const std::string& text) {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmd = slurp(e.path() / "cmdline");
    for (char& c : cmd)
      if (c == '\0') c = ' ';
    if (cmd.find(text) != std::string::npos && cmd.find(" run ") != std::string::npos) return true;
  }
  return false;
}

TEST(Sweep, RowsAndAggregatesAreCorrect) {
  const fs::path& d = local_small();
  const auto rows = read_csv(d / "results.csv");
  ASSERT_EQ(rows.size(), 4u);
  const std::string header = slurp(d / "results.csv").substr(0, slurp(d / "results.csv").find('\n'));
  EXPECT_EQ(header,
            "id,point,slider.mass_g,seed,wavelength_mm,amplitude_mm,lambda_over_l,a_over_l,pressure_Pa,mean_theta_deg,"
            "periodicity,stable,growth_per_cycle,growth_err,kick_lambda_over_l,scraping_efficiency,scraping_under_share,"
            "scraping_drag_over_heap_weight,scraping_lift_over_heap_weight,wall_seconds,status,error");
  const char* masses[] = {"0.0102", "0.0102", "0.02", "0.02"};
  const char* seeds[] = {"1", "2", "1", "2"};
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    EXPECT_EQ(r.at("status"), "ok") << r.at("error");
    EXPECT_EQ(r.at("slider.mass_g"), masses[i]);
    EXPECT_EQ(r.at("seed"), seeds[i]);
    EXPECT_EQ(r.at("point"), std::to_string(i / 2));
    EXPECT_NEAR(num(r.at("pressure_Pa")), std::stod(masses[i]) * 1e-3 * 9.81 / (8e-3 * 0.5e-3), 1e-9);
    EXPECT_GT(num(r.at("wall_seconds")), 0.0);
    EXPECT_TRUE(r.at("stable") == "true" || r.at("stable") == "false");
    // the row is the run's summary.json
    const auto j = read_json(d / "runs" / r.at("id") / "summary.json");
    EXPECT_DOUBLE_EQ(num(r.at("mean_theta_deg")), j["mean_theta_deg"].get<double>());
    // the kick response's headline (here the start of the drive's: no kick in this sweep)
    ASSERT_TRUE(j.contains("kick"));
    EXPECT_EQ(j["kick"]["from"], "start");
    if (j["kick"]["growth_per_cycle"].is_number()) {
      EXPECT_DOUBLE_EQ(num(r.at("growth_per_cycle")), j["kick"]["growth_per_cycle"].get<double>());
    } else {
      EXPECT_EQ(r.at("growth_per_cycle"), "");
    }
    EXPECT_EQ(j["seed"].get<int>(), std::stoi(seeds[i]));
    EXPECT_NEAR(j["slider_mass_g"].get<double>(), std::stod(masses[i]), 1e-12);
  }
  EXPECT_NE(rows[0].at("id"), rows[1].at("id"));
  EXPECT_NE(rows[0].at("mean_theta_deg"), rows[1].at("mean_theta_deg"));  // two seeds, two beds
  const auto pts = read_csv(d / "points.csv");
  ASSERT_EQ(pts.size(), 2u);
  for (size_t p = 0; p < 2; ++p) {
    const Row& pt = pts[p];
    EXPECT_EQ(pt.at("n_seeds"), "2");
    EXPECT_EQ(pt.at("n_ok"), "2");
    EXPECT_EQ(pt.at("n_failed"), "0");
    EXPECT_EQ(pt.at("slider_length_mm"), "8");
    EXPECT_EQ(pt.at("slider.mass_g"), masses[2 * p]);
    const double t1 = num(rows[2 * p].at("mean_theta_deg")), t2 = num(rows[2 * p + 1].at("mean_theta_deg"));
    EXPECT_NEAR(num(pt.at("mean_theta_deg_mean")), 0.5 * (t1 + t2), 1e-12);
    const double p1 = num(rows[2 * p].at("periodicity")), p2 = num(rows[2 * p + 1].at("periodicity"));
    EXPECT_NEAR(num(pt.at("periodicity_mean")), 0.5 * (p1 + p2), 1e-12);
    EXPECT_NEAR(num(pt.at("periodicity_std")), std::fabs(p1 - p2) / std::sqrt(2.0), 1e-12);
    int unstable = (rows[2 * p].at("stable") == "false") + (rows[2 * p + 1].at("stable") == "false");
    EXPECT_NEAR(num(pt.at("fraction_unstable")), unstable / 2.0, 1e-12);
    int n_growth = 0;
    double g_sum = 0;
    for (size_t i : {2 * p, 2 * p + 1})
      if (!rows[i].at("growth_per_cycle").empty()) {
        ++n_growth;
        g_sum += num(rows[i].at("growth_per_cycle"));
      }
    EXPECT_EQ(pt.at("n_growth"), std::to_string(n_growth));
    if (n_growth) {
      EXPECT_NEAR(num(pt.at("growth_per_cycle_mean")), g_sum / n_growth, 1e-9);
    }
  }
  const auto m = read_json(d / "manifest.json");
  EXPECT_EQ(m["runs"].size(), 4u);
  // a second invocation runs nothing
  const auto before = fs::last_write_time(d / "runs" / rows[0].at("id") / "summary.json");
  const Result again =
      sh("sweep " + sweep_file("small", kSmall).string() + " --jobs 2 --out " + d.string() + " --cache " + cache());
  EXPECT_EQ(again.code, 0) << again.out;
  EXPECT_NE(again.out.find("4 done"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("0 to run"), std::string::npos) << again.out;
  EXPECT_EQ(fs::last_write_time(d / "runs" / rows[0].at("id") / "summary.json"), before);
  // and the figure of a real sweep folder is written (its kind from [sweep] figure)
  const Result fig = sh("figure " + d.string());
  EXPECT_EQ(fig.code, 0) << fig.out;
  EXPECT_GT(fs::file_size(d / "figure_pressure.png"), 1000u);
  // the scraping figure (against alpha, which this sweep does not vary) is refused
  const Result scr = sh("figure " + d.string() + " --kind scraping");
  EXPECT_EQ(scr.code, 2) << scr.out;
  EXPECT_NE(scr.out.find("--kind pressure"), std::string::npos) << scr.out;
  EXPECT_FALSE(fs::exists(d / "figure_scraping.png"));
}

TEST(Sweep, KilledHalfwayAndRestartedRunsOnlyWhatWasMissing) {
  const fs::path& reference = local_small();  // the uninterrupted sweep (its beds cached first)
  const fs::path d = tmpdir("killed");
  const std::string file = sweep_file("small", kSmall).string();
  const pid_t pid = spawn({"sweep", file, "--jobs", "2", "--out", d.string(), "--cache", cache()}, (d.parent_path() / "killed.log").string());
  // kill the sweep (SIGKILL: no chance to clean up) as soon as a first run has finished
  std::vector<fs::path> done;
  const auto t0 = std::chrono::steady_clock::now();
  while (done.empty() && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (fs::exists(d / "runs"))
      for (const auto& e : fs::directory_iterator(d / "runs"))
        if (fs::exists(e.path() / "summary.json")) done.push_back(e.path() / "summary.json");
  }
  ASSERT_FALSE(done.empty()) << slurp(d.parent_path() / "killed.log");
  kill(pid, SIGKILL);
  wait_exit(pid);
  // its running children die with it (they must not go on writing into the folder)
  for (int i = 0; i < 100 && any_process_mentions(d.string()); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(any_process_mentions(d.string()));
  std::map<fs::path, fs::file_time_type> finished;
  for (const auto& e : fs::directory_iterator(d / "runs"))
    if (fs::exists(e.path() / "summary.json")) finished[e.path()] = fs::last_write_time(e.path() / "summary.json");
  ASSERT_GE(finished.size(), 1u);
  ASSERT_LT(finished.size(), 4u);

  const Result r = sh("sweep " + file + " --jobs 2 --out " + d.string() + " --cache " + cache());
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string expect = std::to_string(finished.size()) + " done, " + std::to_string(4 - finished.size()) + " to run";
  EXPECT_NE(r.out.find(expect), std::string::npos) << r.out;
  for (const auto& [dir, t] : finished) EXPECT_EQ(fs::last_write_time(dir / "summary.json"), t) << dir;
  // the same results as the uninterrupted sweep (the simulation is deterministic)
  EXPECT_EQ(without_wall(read_csv(d / "results.csv")), without_wall(read_csv(reference / "results.csv")));
  EXPECT_EQ(slurp(d / "points.csv"), slurp(reference / "points.csv"));
}

// Ctrl-C: no new runs, the running ones are stopped at once and keep a checkpoint; the finished
// rows stay; the same command continues the stopped runs (run --resume) to the results of the
// sweep never interrupted.
TEST(Sweep, CtrlCStopsTheRunningRunsAndTheSameCommandContinuesThem) {
  const fs::path& reference = local_small();  // the uninterrupted sweep (its beds cached first)
  const fs::path d = tmpdir("interrupted");
  const std::string file = sweep_file("small", kSmall).string();
  const std::string log = (d.parent_path() / "interrupted.log").string();
  const pid_t pid = spawn({"sweep", file, "--jobs", "2", "--out", d.string(), "--cache", cache()}, log);
  // Interrupt a run in the middle of its drive (from "bed from the cache" in its stderr.txt to its
  // summary.json; only then does it keep a checkpoint). The drive of this sweep's runs is short
  // (0.4 s here, longer in a sanitizer build or on a loaded machine), so its length is measured on
  // the sweep's first run, here and now, not taken from the reference sweep, which may have settled
  // its beds or met another load; then the first run to start its drive after that one's end is
  // interrupted a quarter of that length into it.
  auto in_drive = [&] {
    std::set<std::string> ids;
    if (fs::exists(d / "runs"))
      for (const auto& e : fs::directory_iterator(d / "runs"))
        if (slurp(e.path() / "stderr.txt").find("bed from the cache") != std::string::npos &&
            !fs::exists(e.path() / "summary.json"))
          ids.insert(e.path().filename().string());
    return ids;
  };
  auto wait_until = [](const std::function<bool()>& ok) {
    const auto t = std::chrono::steady_clock::now();
    while (!ok() && std::chrono::steady_clock::now() - t < std::chrono::seconds(60))
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return std::chrono::steady_clock::now();
  };
  std::string first;
  const auto t_bed = wait_until([&] {
    const auto ids = in_drive();
    if (!ids.empty()) first = *ids.begin();
    return !ids.empty();
  });
  const auto t_done = wait_until([&] { return fs::exists(d / "runs" / first / "summary.json"); });
  const std::set<std::string> before = in_drive();
  wait_until([&] {
    for (const auto& id : in_drive())
      if (!before.count(id)) return true;
    return false;
  });
  std::this_thread::sleep_for((t_done - t_bed) / 4);
  const auto t_int = std::chrono::steady_clock::now();
  kill(pid, SIGINT);
  EXPECT_EQ(wait_exit(pid), 130) << slurp(log);
  // stopped, not waited for (a run of this sweep takes several seconds)
  EXPECT_LT(std::chrono::steady_clock::now() - t_int, std::chrono::seconds(20));
  EXPECT_NE(slurp(log).find("interrupted: no new runs"), std::string::npos) << slurp(log);
  EXPECT_FALSE(any_process_mentions(d.string()));
  const auto rows = read_csv(d / "results.csv");
  ASSERT_EQ(rows.size(), 4u);
  int checkpoints = 0;
  for (const auto& r : rows) {
    EXPECT_TRUE(r.at("status") == "ok" || r.at("status") == "pending") << r.at("status") << " " << r.at("error");
    EXPECT_EQ(fs::exists(d / "runs" / r.at("id") / "summary.json"), r.at("status") == "ok");
    checkpoints += fs::exists(d / "runs" / r.at("id") / "checkpoint.state");
  }
  EXPECT_GE(checkpoints, 1) << slurp(log);
  if (checkpoints) {
    EXPECT_NE(slurp(log).find("checkpoint kept"), std::string::npos) << slurp(log);
  }
  // the same command: the stopped runs continue from their checkpoints
  const Result again = sh("sweep " + file + " --jobs 2 --out " + d.string() + " --cache " + cache());
  ASSERT_EQ(again.code, 0) << again.out;
  if (checkpoints) {
    EXPECT_NE(again.out.find("continuing the stopped run from its checkpoint"), std::string::npos) << again.out;
  }
  for (const auto& r : read_csv(d / "results.csv")) {
    EXPECT_EQ(r.at("status"), "ok") << r.at("error");
    EXPECT_FALSE(fs::exists(d / "runs" / r.at("id") / "checkpoint.state"));
  }
  // the same results as the uninterrupted sweep (a resumed run is bitwise the run never stopped)
  EXPECT_EQ(without_wall(read_csv(d / "results.csv")), without_wall(read_csv(reference / "results.csv")));
  EXPECT_EQ(slurp(d / "points.csv"), slurp(reference / "points.csv"));
}

TEST(Sweep, HelpForSweepCollectFigure) {
  for (const char* c : {"sweep", "collect", "figure"}) {
    const Result r = sh(std::string(c) + " --help");
    EXPECT_EQ(r.code, 0) << c;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << r.out;
  }
}

TEST(Sweep, AFailingRunIsRecordedWithItsErrorAndTheOthersFinish) {
  const fs::path d = tmpdir("failing");
  const std::string file =
      sweep_file("failing",
                 "seeds = [1]\n"
                 "[[points]]\n\"slider.mass_g\" = 0.0102\n"
                 "[[points]]\n\"slider.mass_g\" = -1\n"                       // refused at load: exit 2
                 "[[points]]\n\"run.max_overlap_fraction\" = 1e-9\n"          // a blow-up: exit 3
                 "[[points]]\n\"run.dt_over_tc\" = 0.3\n")                    // above t_c/5: refused, exit 2
          .string();
  const std::string args = "sweep " + file + " --jobs 2 --out " + d.string() + " --cache " + cache();
  const Result r = sh(args);
  EXPECT_EQ(r.code, 3) << r.out;  // some runs failed
  EXPECT_NE(r.out.find("1 ok, 3 failed"), std::string::npos) << r.out;
  const auto rows = read_csv(d / "results.csv");
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].at("status"), "ok");
  EXPECT_TRUE(fs::exists(d / "runs" / rows[0].at("id") / "summary.json"));
  struct Expect {
    std::string code, text;
  };
  const Expect ex[] = {{"exit_code=2", "mass_g"}, {"exit_code=3", "blow-up"}, {"exit_code=2", "dt_over_tc"}};
  std::map<std::string, fs::file_time_type> err_times;
  for (int i = 0; i < 3; ++i) {
    const Row& row = rows[static_cast<size_t>(i + 1)];
    EXPECT_EQ(row.at("status"), "failed");
    EXPECT_NE(row.at("error").find(ex[i].text), std::string::npos) << row.at("error");
    const fs::path err = d / "runs" / row.at("id") / "error.txt";
    const std::string e = slurp(err);
    EXPECT_EQ(e.rfind(ex[i].code + "\n", 0), 0u) << e;
    EXPECT_NE(e.find(ex[i].text), std::string::npos) << e;
    EXPECT_FALSE(fs::exists(d / "runs" / row.at("id") / "summary.json"));
    EXPECT_NE(r.out.find(row.at("id")), std::string::npos) << "failed run not reported: " << r.out;
    err_times[row.at("id")] = fs::last_write_time(err);
  }
  const auto pts = read_csv(d / "points.csv");
  EXPECT_EQ(pts[1].at("n_failed"), "1");
  EXPECT_EQ(pts[1].at("n_ok"), "0");
  // --no-retry: nothing runs, the failures are still reported
  const auto ok_time = fs::last_write_time(d / "runs" / rows[0].at("id") / "summary.json");
  const Result keep = sh(args + " --no-retry");
  EXPECT_EQ(keep.code, 3) << keep.out;
  EXPECT_NE(keep.out.find("0 to run"), std::string::npos) << keep.out;
  for (const auto& [id, t] : err_times) EXPECT_EQ(fs::last_write_time(d / "runs" / id / "error.txt"), t);
  // without it the failed runs (only they) run again
  const Result retry = sh(args);
  EXPECT_EQ(retry.code, 3) << retry.out;
  EXPECT_NE(retry.out.find("1 done, 3 failed before (run again), 3 to run"), std::string::npos) << retry.out;
  EXPECT_EQ(fs::last_write_time(d / "runs" / rows[0].at("id") / "summary.json"), ok_time);
}

TEST(Sweep, SlurmScriptDeclaresOneTaskPerRunAndTaskKRunsRunK) {
  const fs::path d = tmpdir("slurm");
  const std::string file = sweep_file("twelve",
                                      "seeds = [3]\n[grid]\n\"slider.mass_g\" = [0.0102, 0.015, 0.02]\n"
                                      "\"slider.front_angle_deg\" = [30, 45, 60, 90]\n[slurm]\ntime = \"01:00:00\"\n"
                                      "partition = \"short\"\nsetup = [\"module load gcc\"]\n")
                               .string();
  const Result r = sh("sweep " + file + " --out " + d.string() + " --slurm --cache " + cache());
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string script = slurp(d / "sweep.slurm");
  const std::string bin = fs::canonical(SANDSLIDER_BINARY).string();
  EXPECT_EQ(script.rfind("#!/bin/bash\n", 0), 0u);
  EXPECT_NE(script.find("#SBATCH --array=0-11\n"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --time=01:00:00\n"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --partition=short\n"), std::string::npos) << script;
  EXPECT_NE(script.find("\nmodule load gcc\n"), std::string::npos) << script;
  const std::string cmd = "exec " + bin + " sweep " + fs::absolute(file).lexically_normal().string() + " --out " + d.string() +
                          " --task \"$SLURM_ARRAY_TASK_ID\" --cache " + cache() + "\n";
  EXPECT_NE(script.find(cmd), std::string::npos) << script << "\nexpected: " << cmd;
  EXPECT_NE(fs::status(d / "sweep.slurm").permissions() & fs::perms::owner_exec, fs::perms::none);
  // the #SBATCH lines come before the first command
  EXPECT_LT(script.rfind("#SBATCH"), script.find("set -euo pipefail"));
  // the one bed (seed 3) not yet in the cache gets its own job array, to submit first
  const std::string beds = slurp(d / "beds.slurm");
  EXPECT_NE(beds.find("#SBATCH --array=0-0\n"), std::string::npos) << beds;
  EXPECT_NE(beds.find(bin + " bed "), std::string::npos) << beds;
  EXPECT_NE(beds.find("--set bed.seed=3"), std::string::npos) << beds;
  const auto m = read_json(d / "manifest.json");
  ASSERT_EQ(m["runs"].size(), 12u);
  // the grid: keys sorted (front_angle_deg, mass_g), the last varying fastest
  EXPECT_EQ(m["runs"][5]["overrides"], nlohmann::json({"slider.front_angle_deg=45", "slider.mass_g=0.02", "bed.seed=3"}));
  EXPECT_EQ(read_csv(d / "results.csv").size(), 12u);

  // task 5 runs exactly run 5
  const Result t = sh("sweep " + file + " --out " + d.string() + " --task 5 --cache " + cache() + " -q");
  ASSERT_EQ(t.code, 0) << t.out;
  const std::string id = m["runs"][5]["id"];
  const auto s = read_json(d / "runs" / id / "summary.json");
  EXPECT_NEAR(s["slider_mass_g"].get<double>(), 0.02, 1e-12);
  EXPECT_EQ(s["seed"].get<int>(), 3);
  EXPECT_NE(slurp(d / "runs" / id / "command.txt").find("--set slider.front_angle_deg=45"), std::string::npos);
  int with_summary = 0;
  for (const auto& e : fs::directory_iterator(d / "runs")) with_summary += fs::exists(e.path() / "summary.json");
  EXPECT_EQ(with_summary, 1);
  // the task wrote no tables (the tasks run at once); collect does
  EXPECT_EQ(read_csv(d / "results.csv")[5].at("status"), "pending");
  const Result c = sh("collect " + d.string());
  EXPECT_EQ(c.code, 0) << c.out;
  EXPECT_NE(c.out.find("1 ok, 0 failed, 11 not run yet"), std::string::npos) << c.out;
  EXPECT_EQ(read_csv(d / "results.csv")[5].at("status"), "ok");
  // a task that does not exist, and a sweep that changed since --slurm
  const Result bad = sh("sweep " + file + " --out " + d.string() + " --task 12");
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find("--task 12"), std::string::npos) << bad.out;
  const std::string changed = sweep_file("twelve", "seeds = [3, 4]\n[grid]\n\"slider.mass_g\" = [0.0102]\n").string();
  const Result stale = sh("sweep " + changed + " --out " + d.string() + " --task 0");
  EXPECT_EQ(stale.code, 2) << stale.out;
  EXPECT_NE(stale.out.find("changed"), std::string::npos) << stale.out;
}

TEST(Sweep, CollectOverSeparateTaskProcessesEqualsALocalSweep) {
  const fs::path d = tmpdir("tasks");
  const std::string file = sweep_file("small", kSmall).string();
  ASSERT_EQ(sh("sweep " + file + " --out " + d.string() + " --slurm --cache " + cache()).code, 0);
  // four array tasks, two at a time, each its own process
  for (int k = 0; k < 4; k += 2) {
    const pid_t a = spawn({"sweep", file, "--out", d.string(), "--task", std::to_string(k), "--cache", cache()},
                          (d / ("task" + std::to_string(k) + ".log")).string());
    const pid_t b = spawn({"sweep", file, "--out", d.string(), "--task", std::to_string(k + 1), "--cache", cache()},
                          (d / ("task" + std::to_string(k + 1) + ".log")).string());
    EXPECT_EQ(wait_exit(a), 0) << slurp(d / ("task" + std::to_string(k) + ".log"));
    EXPECT_EQ(wait_exit(b), 0) << slurp(d / ("task" + std::to_string(k + 1) + ".log"));
  }
  const Result c = sh("collect " + d.string());
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_NE(c.out.find("4 ok, 0 failed, 0 not run yet"), std::string::npos) << c.out;
  const auto collected = read_csv(d / "results.csv");
  ASSERT_EQ(collected.size(), 4u);
  EXPECT_EQ(without_wall(collected), without_wall(read_csv(local_small() / "results.csv")));
  EXPECT_EQ(slurp(d / "points.csv"), slurp(local_small() / "points.csv"));
  // a local sweep over the same folder has nothing left to do and writes the same tables
  const std::string res = slurp(d / "results.csv"), pts = slurp(d / "points.csv");
  const Result l = sh("sweep " + file + " --out " + d.string() + " --cache " + cache());
  EXPECT_EQ(l.code, 0) << l.out;
  EXPECT_NE(l.out.find("0 to run"), std::string::npos) << l.out;
  EXPECT_EQ(slurp(d / "results.csv"), res);
  EXPECT_EQ(slurp(d / "points.csv"), pts);
}

// Aggregates over seeds, exactly, from summaries written by hand (no simulation).
TEST(Sweep, PointsAggregateMeanAndSpreadOverSeeds) {
  const fs::path d = tmpdir("aggregate");
  const std::string file =
      sweep_file("aggregate", "seeds = [1, 2, 3]\n[[points]]\n\"slider.mass_g\" = 0.01\n[[points]]\n\"slider.mass_g\" = 0.02\n")
          .string();
  ASSERT_EQ(sh("sweep " + file + " --out " + d.string() + " --slurm --cache " + cache()).code, 0);
  const auto m = read_json(d / "manifest.json");
  ASSERT_EQ(m["runs"].size(), 6u);
  auto put = [&](int run, const nlohmann::json& j) {
    const fs::path rd = d / "runs" / m["runs"][run]["id"].get<std::string>();
    fs::create_directories(rd);
    std::ofstream(rd / "summary.json") << j.dump();
  };
  auto summary = [](nlohmann::json lam, double a, bool stable, double per) {
    return nlohmann::json{{"wavelength_mm", lam.is_null() ? lam : nlohmann::json(lam.get<double>() * 8)},
                          {"amplitude_mm", a * 8},
                          {"lambda_over_l", lam},
                          {"a_over_l", a},
                          {"pressure_Pa", 12.0},
                          {"mean_theta_deg", 1.0},
                          {"periodicity", per},
                          {"stable", stable},
                          {"wall_seconds", 2.0}};
  };
  // the scraping test's values (fixed runs): two seeds with an efficiency, one with none (null)
  auto scraping = [](nlohmann::json j, nlohmann::json eff, double under, double drag, double lift) {
    j["scraping_efficiency"] = eff;
    j["scraping_under_share"] = under;
    j["scraping_drag_over_heap_weight"] = drag;
    j["scraping_lift_over_heap_weight"] = lift;
    j["scraping_spatula_drag_over_heap_weight"] = 0.5 * drag;
    j["scraping_spatula_lift_over_heap_weight"] = 0.5 * lift;
    return j;
  };
  put(0, scraping(summary(5.0, 0.01, false, 0.5), 0.6, 0.3, 0.8, 0.4));
  put(1, scraping(summary(6.0, 0.02, false, 0.6), 0.8, 0.1, 1.0, 0.6));
  put(2, scraping(summary(nullptr, 0.03, true, 0.1), nullptr, 0.2, 0.9, 0.5));  // no wavelength: left out of the lambda mean
  put(3, summary(4.0, 0.05, false, 0.4));
  {
    const fs::path rd = d / "runs" / m["runs"][4]["id"].get<std::string>();
    fs::create_directories(rd);
    std::ofstream(rd / "error.txt") << "exit_code=3\nsandslider: error: blow-up at step 7\n";
  }
  const Result c = sh("collect " + d.string());
  EXPECT_EQ(c.code, 3) << c.out;  // a run failed
  EXPECT_NE(c.out.find("4 ok, 1 failed, 1 not run yet"), std::string::npos) << c.out;
  const auto pts = read_csv(d / "points.csv");
  ASSERT_EQ(pts.size(), 2u);
  const Row& a = pts[0];
  EXPECT_EQ(a.at("n_ok"), "3");
  EXPECT_EQ(a.at("n_lambda"), "2");
  EXPECT_NEAR(num(a.at("lambda_over_l_mean")), 5.5, 1e-12);
  EXPECT_NEAR(num(a.at("lambda_over_l_std")), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(num(a.at("a_over_l_mean")), 0.02, 1e-12);
  EXPECT_NEAR(num(a.at("a_over_l_std")), 0.01, 1e-12);
  EXPECT_NEAR(num(a.at("amplitude_mm_mean")), 0.16, 1e-12);
  EXPECT_NEAR(num(a.at("periodicity_mean")), 0.4, 1e-12);
  EXPECT_NEAR(num(a.at("fraction_unstable")), 2.0 / 3.0, 1e-12);
  EXPECT_EQ(a.at("n_scraping"), "2");  // the seeds with an efficiency
  EXPECT_NEAR(num(a.at("scraping_efficiency_mean")), 0.7, 1e-12);
  EXPECT_NEAR(num(a.at("scraping_efficiency_std")), std::sqrt(0.02), 1e-12);
  EXPECT_NEAR(num(a.at("scraping_under_share_mean")), 0.2, 1e-12);
  EXPECT_NEAR(num(a.at("scraping_under_share_std")), 0.1, 1e-12);
  EXPECT_NEAR(num(a.at("scraping_drag_over_heap_weight_mean")), 0.9, 1e-12);
  EXPECT_NEAR(num(a.at("scraping_lift_over_heap_weight_mean")), 0.5, 1e-12);
  EXPECT_NEAR(num(a.at("scraping_spatula_drag_over_heap_weight_mean")), 0.45, 1e-12);
  EXPECT_NEAR(num(a.at("scraping_spatula_lift_over_heap_weight_std")), 0.05, 1e-12);
  const Row& b = pts[1];
  EXPECT_EQ(b.at("n_scraping"), "0");  // not a fixed run: no scraping values
  EXPECT_EQ(b.at("scraping_efficiency_mean"), "");
  EXPECT_EQ(b.at("n_ok"), "1");
  EXPECT_EQ(b.at("n_failed"), "1");
  EXPECT_EQ(b.at("n_pending"), "1");
  EXPECT_NEAR(num(b.at("a_over_l_mean")), 0.05, 1e-12);
  EXPECT_EQ(b.at("a_over_l_std"), "");  // one seed: no spread
  EXPECT_NEAR(num(b.at("pressure_Pa")), 0.02e-3 * 9.81 / (8e-3 * 0.5e-3), 1e-9);
  const auto rows = read_csv(d / "results.csv");
  EXPECT_EQ(rows[2].at("lambda_over_l"), "");
  EXPECT_EQ(rows[0].at("scraping_efficiency"), "0.6");
  EXPECT_EQ(rows[1].at("scraping_lift_over_heap_weight"), "0.6");
  EXPECT_EQ(rows[2].at("scraping_efficiency"), "");
  EXPECT_EQ(rows[3].at("scraping_under_share"), "");
  EXPECT_EQ(rows[4].at("status"), "failed");
  EXPECT_EQ(rows[4].at("error"), "exit 3: sandslider: error: blow-up at step 7");
  EXPECT_EQ(rows[5].at("status"), "pending");
}

TEST(Sweep, BadSweepFilesGetOneLineAndExit2) {
  struct Case {
    std::string body, expect;
  };
  const Case cases[] = {
      {"[grid]\n\"slider.mas_g\" = [1]\n", "did you mean slider.mass_g"},
      {"[grid]\n\"bed.seed\" = [1, 2]\n", "seeds"},
      {"[grid]\n\"slider.mass_g\" = 0.1\n", "non-empty array"},
      {"seeds = [1, 1]\n", "twice"},
      {"[set]\n\"slider.mass_g\" = 0.1\n[grid]\n\"slider.mass_g\" = [0.1]\n", "both in [set] and in [grid]"},
      {"[gird]\n", "unknown table [gird]"},
      {"[[points]]\n\"slider.mass_g\" = 0.1\n[[points]]\n\"slider.mass_g\" = 0.1\n", "same as an earlier point"},
  };
  const fs::path d = tmpdir("bad");
  for (const auto& c : cases) {
    const fs::path f = sweep_file("bad", c.body);
    const Result r = sh("sweep " + f.string() + " --out " + d.string() + " --slurm");
    EXPECT_EQ(r.code, 2) << c.body << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("bad.toml"), std::string::npos) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  }
  std::ofstream(root() / "noscene.toml") << "[sweep]\nscene = \"nope.toml\"\n";
  const Result r = sh("sweep " + (root() / "noscene.toml").string() + " --out " + d.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("nope.toml"), std::string::npos) << r.out;
  const Result c = sh("collect " + (root() / "nowhere").string());
  EXPECT_EQ(c.code, 2) << c.out;
  EXPECT_NE(c.out.find("manifest.json"), std::string::npos) << c.out;
}

// The CSV helpers of app/sweep.h, in-process: a field csv_field quotes is read back whole by
// csv_split (what read_csv above and `figure` rely on).
TEST(Sweep, CsvFieldsRoundTrip) {
  const std::vector<std::string> fields = {"plain", "with,comma", "with \"quotes\"", "", "signal 9: killed, \"x\""};
  std::string line;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i) line += ',';
    line += ss::app::csv_field(fields[i]);
  }
  EXPECT_EQ(ss::app::csv_split(line), fields);
  EXPECT_EQ(ss::app::csv_field("a\nb"), "\"a b\"");
  EXPECT_EQ(ss::app::fmt_double(0.1), "0.1");
  EXPECT_EQ(ss::app::fmt_double(std::nan("")), "");
}

}  // namespace
