// Parameter sweeps: a sweep file (TOML) names a base scene, fixed overrides, a grid and/or a list
// of points, and seeds; every (point, seed) is one `sandslider run` in its own process. This file
// holds the model (parsing, expansion into runs, the manifest), the results tables (results.csv,
// points.csv, shared by `sweep` and `collect`), the Slurm script and the local/task runner.
// The format is documented in docs/sweeps.md.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "physics/io/printable.h"

namespace ss::app {

// A bad sweep file or manifest: one line naming the file (exit 2).
struct SweepError : std::runtime_error {
  // one line whatever the file held: control bytes quoted from it show as \xNN
  explicit SweepError(const std::string& what) : std::runtime_error(printable(what)) {}
};

// One (point, seed): one `sandslider run`.
struct SweepRun {
  size_t point = 0;                  // index into Sweep::points
  long seed = 1;                     // bed.seed
  std::string id;                    // "p<8 hex of scene name + overrides>_s<seed>": stable across edits of the grid
  std::vector<std::string> overrides;  // --set items: fixed, then the point's, then bed.seed=<seed>
  // The scene as this run would load it (NaN when it does not load): the columns the figures use.
  double length_mm, mass_g, front_angle_deg, push_dx_mm, push_dy_mm, pressure_Pa;
  std::string load_error;            // the scene's own message when it does not load ("" = loads)
  std::string bed_file;              // the cached bed this run uses ("" when unknown)
};

struct SweepPoint {
  std::vector<std::pair<std::string, std::string>> values;  // scene key -> TOML value text, sorted by key
};

struct SlurmOptions {
  std::string time = "24:00:00", partition, account, mem = "2G", job_name;
  int cpus_per_task = 1;
  int max_parallel = 0;                // 0 = no % throttle in --array
  std::vector<std::string> sbatch;     // extra "#SBATCH" options, e.g. "--qos=long"
  std::vector<std::string> setup;      // shell lines before the run, e.g. "module load gcc"
};

struct Sweep {
  std::string file;                    // absolute path of the sweep file
  std::string name;                    // [sweep] name or the file stem
  std::string scene;                   // absolute path of the base scene
  std::string scene_digest;            // 16 hex of the scene file's bytes (a changed scene is refused on resume)
  std::string figure;                  // optional hint: pressure | push | angle | scraping
  std::vector<std::pair<std::string, std::string>> fixed;  // [set]: key -> TOML value text
  std::vector<std::string> keys;       // parameter columns: every key a point or the grid sets, sorted
  std::vector<SweepPoint> points;
  std::vector<long> seeds;
  SlurmOptions slurm;
  std::vector<SweepRun> runs;          // points x seeds, seeds innermost
  std::string binary;                  // the sandslider that runs them (absolute)
  std::string cache;                   // --cache passed to every run ("" = the default cache)

  // The value text of `key` at point p ("" when the point leaves it to the scene).
  std::string param(size_t p, const std::string& key) const;
};

// Reads and expands a sweep file. `cache` is the --cache given to the runs (used to find their
// beds). Throws SweepError with one line naming the file, the key and the value.
Sweep load_sweep(const std::string& path, const std::string& cache = "");

// manifest.json: what `collect` and the Slurm tasks read.
nlohmann::json manifest_json(const Sweep& s);
Sweep sweep_from_manifest(const nlohmann::json& j, const std::string& origin);
Sweep read_manifest(const std::string& dir);  // DIR/manifest.json; throws SweepError

// The state of one run on disk.
enum class RunStatus { Pending, Ok, Failed };
struct RunRecord {
  RunStatus status = RunStatus::Pending;
  nlohmann::json summary;              // summary.json when Ok
  int exit_code = 0;                   // when Failed (negative: killed by signal -N)
  std::string error;                   // when Failed: the last line of the run's stderr
};
std::string run_dir(const std::string& out, const SweepRun& r);
RunRecord read_run(const std::string& out, const SweepRun& r);

struct Tally {
  size_t ok = 0, failed = 0, pending = 0;
};
// Writes DIR/results.csv and DIR/points.csv (atomically) from the runs' folders. Throws
// std::runtime_error when a file cannot be written.
Tally write_tables(const Sweep& s, const std::string& out);

// DIR/sweep.slurm: a job array, one task per run.
std::string slurm_script(const Sweep& s, const std::string& out);
// DIR/beds.slurm: a job array that settles each distinct bed of the sweep once (`sandslider bed`),
// to submit before sweep.slurm so that no run task waits for a bed. "" when no run needs a bed
// that is not yet in the cache.
std::string slurm_beds_script(const Sweep& s, const std::string& out);
// How many runs do not load (bad values): they will fail. `first` gets the first message.
size_t runs_that_do_not_load(const Sweep& s, std::string& first);

struct RunnerOptions {
  int jobs = 1;
  bool retry = true;                   // rerun runs that failed before
  bool quiet = false;
};
// Runs what is missing, `jobs` processes at a time, rewriting the tables after every run.
// Returns the exit code (0 all ok, 3 some failed, 130 interrupted, 4 output).
int run_local(const Sweep& s, const std::string& out, const RunnerOptions& opt);
// Runs run number `task` of the manifest (one Slurm array task). Returns the run's exit code.
int run_task(const Sweep& s, const std::string& out, size_t task, const RunnerOptions& opt);

// CSV helpers shared with `figure`.
std::string csv_field(const std::string& v);
std::vector<std::string> csv_split(const std::string& line);
std::string fmt_double(double v);     // shortest round-trip; "" for NaN/inf

}  // namespace ss::app
