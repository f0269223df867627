// `sandslider bench features`: a run pays only for what its scene asks ("Only what a
// scene needs"), measured in one process:
//
//   1. engine: the drive loop of a run without any output (Experiment::run), against the same
//      world stepped by World::step() alone (the experiment's own per-step work: signals, heap
//      count, flip check) and against a bare World of the same grains (those of the active window
//      cut out, the ones within 2 d of its ends held fixed in place of the frozen bed, no slider,
//      no moving window: the engine's cost for that many grains); grain-steps per second of
//      each, and the ratios.
//   2. outputs: the same short run with each output turned on alone (PNG frames, frames with
//      streamlines, frames with contact forces drawn, a recording), against the run without; the
//      extra time per output and the ratio to the run without. Every case continues the same
//      prepared state (a checkpoint), so that each integrates the very same steps. Beside them,
//      not an output, the same run with rolling resistance (contact.rolling_friction = 0.1): what
//      that option costs a step (its trajectory departs from the others' once it starts).
//   3. bed length (optional): the same track on beds of different lengths (e.g. 1 m and 3 m),
//      driven side by side in chunks as above; the drive loop's time per mm of each, and their
//      ratio (the bed's preparation, from the cache or settled, is timed apart).
//
// All cases advance side by side in chunks of a few thousand steps (A, B, C, A, B, C, ...), so
// that a change of the machine's load hits them alike; the time of each output is also measured
// around its callback. Figures are the best of `reps` repetitions, wall time and process CPU time
// (which counts the renderer's threads too and is less sensitive to other processes).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "physics/experiment/bed.h"
#include "physics/experiment/experiment.h"
#include "physics/scene/scene.h"

namespace ss::bench {

// What the app's run command attaches to an experiment for a scene's outputs (frames,
// streamlines, recording): the frame callback, its interval, and what to do at the end.
struct OutputHooks {
  double every_m = 0;          // 0 = no callback
  Experiment::FrameFn frame;   // called every every_m
  std::function<void()> finish;
  std::function<int()> count;  // outputs written so far (frames + recorded frames)
};
using OutputFactory = std::function<OutputHooks(const Scene& s, const std::string& out_dir)>;

struct FeatureBenchOptions {
  std::string scene_path;          // "" = the built-in scene (default_feature_scene())
  std::vector<std::string> set;    // overrides of the scene
  double distance_mm = 4.0;        // track of each timed run
  double every_mm = 0.5;           // output interval of the output cases
  int reps = 3;
  bool outputs = true;             // part 2
  bool engine = true;              // part 1
  std::vector<double> bed_lengths_mm;  // part 3 (empty = skipped), e.g. {1000, 3000}
  double bed_track_mm = 20.0;      // track of part 3
  std::vector<std::string> bed_set;    // overrides of part 3 (on top of `set`)
  std::string out_dir = "out/bench_features";
  std::string cache_dir;
};

struct TimedCase {
  std::string name;
  std::vector<std::string> set;     // what turns it on
  std::vector<double> wall_s, cpu_s;
  double best_wall_s = 0, best_cpu_s = 0;
  uint64_t steps = 0;
  double grains = 0;                // mobile (or mean active) grains integrated
  double grain_steps_per_second = 0;      // from the best wall time
  double cpu_grain_steps_per_second = 0;  // from the best CPU time
  int outputs = 0;                  // frames or recorded frames written per run
  double ratio = 0;                 // best wall / the reference case's best wall
  double cpu_ratio = 0;
  double extra_ms_per_output = 0;   // (best wall - reference) / outputs
  double extra_cpu_ms_per_output = 0;
  // the time spent inside the output callback (snapshot, render, PNG or recording), measured in
  // the same run: best of the reps
  double hook_wall_s = 0, hook_cpu_s = 0;
  double hook_ms_per_output = 0, hook_cpu_ms_per_output = 0;
  double hook_ratio = 0;            // (reference wall + hook wall) / reference wall
  nlohmann::json to_json() const;
};

struct BedLengthCase {
  double bed_length_mm = 0;
  size_t bed_grains = 0;
  bool bed_from_cache = false;
  double prepare_wall_s = 0;     // bed from the cache (or settled) + slider placed and at rest (once)
  double drive_wall_s = 0, drive_cpu_s = 0, track_mm = 0;
  double wall_s_per_mm = 0, cpu_s_per_mm = 0;
  double active_grains_mean = 0;
  uint64_t steps = 0;
  nlohmann::json to_json() const;
};

struct FeatureBenchResult {
  std::string scene;
  double active_grains_mean = 0;
  std::vector<TimedCase> engine;   // run, world, bare
  std::vector<TimedCase> outputs;  // none, frames, streamlines, contact_forces, recording, rolling_friction
  std::vector<BedLengthCase> bed_lengths;
  double bed_length_ratio = 0;     // wall s/mm of the longest bed / of the shortest
  double bed_length_cpu_ratio = 0; // the same from CPU time
  // CPU s per grain-step (steps x mean active grains) of the longest bed / of the shortest: the
  // two beds are different realizations, whose windows need not hold as many grains
  double bed_length_grain_step_ratio = 0;
  nlohmann::json to_json() const;
};

using LogFn = std::function<void(const std::string&)>;

// The built-in scene: the paper's contact law and time step, its shortest slider (l = 12 mm) on a
// 4 mm bed of 100 mm, the window at its defaults.
std::string default_feature_scene();

// Throws SceneError (bad scene), SimulationError (blow-up), std::runtime_error (files).
FeatureBenchResult run_feature_bench(const FeatureBenchOptions& opt, const OutputFactory& outputs,
                                     const LogFn& log, const ProgressFn& progress);

}  // namespace ss::bench
