// sandslider sweep SWEEP.toml [--jobs N] [--out DIR] [--slurm | --task K] [--no-retry]
// sandslider collect DIR
// Runs every (point, seed) of a sweep file as its own `sandslider run` process, N at a time,
// resumably, and writes DIR/results.csv and DIR/points.csv (docs/sweeps.md).
#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "app/commands.h"
#include "app/common.h"
#include "app/sweep.h"

namespace fs = std::filesystem;

namespace ss::app {

namespace {

struct SweepArgs {
  std::string file, out, cache;
  int jobs = 1;
  long task = -1;
  bool slurm = false, no_retry = false, quiet = false;
};

std::string absolute(const std::string& p) { return fs::absolute(p).lexically_normal().string(); }

void check_against_manifest(const Sweep& s, const std::string& out, bool task_mode) {
  const std::string path = out + "/manifest.json";
  if (!fs::exists(path)) {
    if (task_mode)
      fail(kBadInput, path + ": missing; a Slurm task runs a run of a manifest: write it first with `sandslider sweep " +
                          s.file + " --out " + out + " --slurm`");
    return;
  }
  Sweep old;
  try {
    old = read_manifest(out);
  } catch (const SweepError& e) {
    fail(kBadInput, e.what());
  }
  if (old.scene == s.scene && old.scene_digest != s.scene_digest)
    fail(kBadInput, s.scene + ": the scene file changed since the runs in " + out +
                        " were made (manifest.json); use another --out, or delete " + out + "/runs to start over");
  if (task_mode) {
    bool same = old.runs.size() == s.runs.size() && old.scene == s.scene;
    for (size_t i = 0; same && i < s.runs.size(); ++i)
      same = old.runs[i].id == s.runs[i].id && old.runs[i].overrides == s.runs[i].overrides;
    if (!same)
      fail(kBadInput, s.file + ": the sweep changed since " + path +
                          " was written (other runs or scene); write it again with --slurm and resubmit");
  }
}

void run_sweep(const SweepArgs& a) {
  Sweep s;
  try {
    s = load_sweep(a.file, a.cache);
  } catch (const SweepError& e) {
    fail(kBadInput, e.what());
  }
  const std::string out = absolute(a.out.empty() ? "out/" + path_safe_name(s.name) : a.out);
  try {
    make_out_dir(out);
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  if (a.slurm && a.task >= 0) fail(kBadInput, "--slurm writes the job script; --task runs one of its tasks: not both");
  check_against_manifest(s, out, a.task >= 0);
  RunnerOptions opt;
  opt.jobs = a.jobs;
  opt.retry = !a.no_retry;
  opt.quiet = a.quiet;
  int code = kOk;
  try {
    if (a.slurm) {
      make_out_dir(out + "/slurm");
      write_text_atomic(out + "/manifest.json", manifest_json(s).dump(1) + "\n");
      const std::string script = out + "/sweep.slurm";
      write_text_atomic(script, slurm_script(s, out));
      ::chmod(script.c_str(), 0755);
      const std::string beds = slurm_beds_script(s, out);
      const std::string beds_path = out + "/beds.slurm";
      if (!beds.empty()) {
        write_text_atomic(beds_path, beds);
        ::chmod(beds_path.c_str(), 0755);
      } else {
        std::remove(beds_path.c_str());
      }
      const Tally t = write_tables(s, out);
      std::cout << "sweep " << s.name << ": " << s.runs.size() << " runs (" << s.points.size() << " points x "
                << s.seeds.size() << " seeds), " << t.ok << " already done\n"
                << "  job array: " << script << " (--array=0-" << (s.runs.empty() ? 0 : s.runs.size() - 1) << ")\n"
                << "  manifest:  " << out << "/manifest.json\n";
      if (!beds.empty())
        std::cout << "  beds:      " << beds_path << " (the beds not yet in the cache, one task each)\n"
                  << "  submit:    jid=$(sbatch --parsable " << beds_path << ") && sbatch --dependency=afterok:$jid "
                  << script << "\n";
      else
        std::cout << "  submit:    sbatch " << script << "\n";
      std::cout << "  then:      " << s.binary << " collect " << out << "   (results.csv, points.csv)\n";
      std::string first;
      if (const size_t bad = runs_that_do_not_load(s, first))
        std::cerr << "sweep: warning: " << bad << " runs do not load and will fail, e.g. " << first << std::endl;
      if (s.runs.size() > 1001)
        std::cout << "  note: more than 1001 tasks: check your cluster's MaxArraySize (scontrol show config)\n";
    } else if (a.task >= 0) {
      code = run_task(s, out, static_cast<size_t>(a.task), opt);
    } else {
      code = run_local(s, out, opt);
    }
  } catch (const SweepError& e) {
    fail(kBadInput, e.what());
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  std::cout.flush();
  if (code != kOk) std::exit(code);
}

void run_collect(const std::string& dir, bool quiet) {
  Sweep s;
  try {
    s = read_manifest(dir);
  } catch (const SweepError& e) {
    fail(kBadInput, e.what());
  }
  Tally t;
  try {
    t = write_tables(s, dir);
  } catch (const std::exception& e) {
    fail(kOutput, e.what());
  }
  std::cout << "collect " << s.name << ": " << s.runs.size() << " runs: " << t.ok << " ok, " << t.failed << " failed, "
            << t.pending << " not run yet -> " << dir << "/results.csv, " << dir << "/points.csv" << std::endl;
  if (!quiet && t.failed) {
    size_t shown = 0;
    for (const auto& r : s.runs) {
      const RunRecord rec = read_run(dir, r);
      if (rec.status != RunStatus::Failed) continue;
      if (++shown > 20) break;
      std::cerr << "  failed " << r.id << ": " << rec.error << std::endl;
    }
  }
  if (t.failed) std::exit(kSimulation);
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* c = app.add_subcommand(
      "sweep", "Run a parameter sweep (grid or points x seeds), each run its own process; results.csv, points.csv");
  c->add_option("sweep", args->file, "sweep file (TOML, docs/sweeps.md)")->required();
  // one message for a word, a fraction or a count out of range (CLI11's Range says "not in range" for "two")
  const CLI::Validator jobs_count(
      [](std::string& s) -> std::string {
        char* end = nullptr;
        const long v = std::strtol(s.c_str(), &end, 10);
        if (s.empty() || *end != '\0') return "\"" + s + "\" is not a whole number of runs (1 to 1024)";
        if (v < 1 || v > 1024) return s + " runs at a time: must be 1 to 1024";
        return {};
      },
      "INT in [1 - 1024]");
  c->add_option("--jobs,-j", args->jobs, "runs at a time (processes)")->check(jobs_count);
  c->add_option("--out,-o", args->out, "output folder (default: out/<sweep name>)");
  c->add_flag("--slurm", args->slurm, "write DIR/sweep.slurm (a job array, one task per run) and DIR/manifest.json");
  c->add_option("--task", args->task, "run only run K of DIR/manifest.json (a Slurm array task)")
      ->check(CLI::NonNegativeNumber);
  c->add_flag("--no-retry", args->no_retry, "do not run again runs that failed before");
  c->add_option("--cache", args->cache, "bed cache folder for every run (default: $SANDSLIDER_CACHE or ~/.cache/sandslider)");
  c->add_flag("--quiet,-q", args->quiet, "no progress on stderr");
  c->callback([args] { run_sweep(*args); });
}

void add_collect_command(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  CLI::App* c = app.add_subcommand("collect", "Merge the runs of a sweep folder (e.g. from Slurm tasks) into results.csv, points.csv");
  c->add_option("dir", *dir, "sweep output folder (with manifest.json)")->required();
  c->add_flag("--quiet,-q", *quiet, "do not list failed runs");
  c->callback([dir, quiet] { run_collect(*dir, *quiet); });
}

}  // namespace ss::app
