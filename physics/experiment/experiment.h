// The slider experiment of the paper, end to end: the bed (cached), the slider placed at rest
// on it, a resting phase (y0 taken at its end), the drive over run.distance, the signals
// sampled along the way, the wake's topography and the analysis (λ, a, periodicity, stable).
//
// x (signals and topography) is the distance travelled by the slider: the plate middle's
// displacement since the drive started. The topography is put on the same axis through the rear
// corner: x = x_bin - (rear corner's x at the start), so that it starts at zero at x = 0.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "physics/analysis/analysis.h"
#include "physics/experiment/bed.h"
#include "physics/analysis/energy.h"
#include "physics/analysis/force_profile.h"
#include "physics/analysis/scraping.h"
#include "physics/scene/scene.h"
#include "physics/tools/slider.h"
#include "physics/snapshot/snapshot.h"
#include "physics/engine/world.h"
#include "physics/io/number_text.h"

namespace ss {

struct SignalRow {
  double x_m, t_s, y_minus_y0_m, theta_rad, h_rear_minus_h0_m, rear_bottom_minus_h0_m;
  int heap_grains;
  double pull_force_N, drive_x_m, vx_m_s;
  int touching_bottom, touching_front, touching_rear;
  int rear_corner_touching;
  int active_grains;
  double max_overlap_over_d;
};

struct ExperimentResult {
  std::vector<SignalRow> signals;
  Signal topography;       // h - h0 of the wake on the x axis above [m]
  Signal floor;            // the untouched bed over the same range, analysed the same way
  WakeAnalysis wake;
  nlohmann::json summary;  // summary.json
  std::vector<ForceProfileRow> force_profile;  // output.force_profile: slider_force_profile.csv
};

// The free surface by Box2D ray casts (one vertical ray per bin centre): the top of the first
// grain met, NaN where none. Used for the wake and the untouched bed alike.
std::vector<double> ray_cast_surface(const World& w, double x0_m, double x1_m, double bin_m);

class Experiment {
 public:
  explicit Experiment(const Scene& s);

  // Bed (cache or settle), slider at rest on it, resting phase. Throws SceneError for a bed too
  // short for the track, SimulationError for a blow-up.
  void prepare(const BedOptions& bed_opt, const ProgressFn& progress);
  // Frame callback: called every `every_m` of the drive point's travel (0 = never), with the
  // tool, its travel x and the drive's (the exact multiple of every_m the call is for).
  using FrameFn = std::function<void(const World&, const Tool&, double x_m, double drive_x_m)>;
  void set_frame_callback(double every_m, FrameFn fn) {
    frame_every_m_ = every_m;
    on_frame_ = std::move(fn);
  }
  // The drive over the track; then the wake is measured and analysed. When the stop flag is
  // raised the loop ends at a step boundary: interrupted() is true and only the signals so far
  // are returned; save_checkpoint() then keeps everything needed to continue.
  ExperimentResult run(const ProgressFn& progress);
  void set_stop_flag(const std::atomic<bool>* flag) { stop_ = flag; }
  // Stops as the stop flag would, once the drive loop reaches step k (tests and debugging).
  void set_stop_at_step(uint64_t k) { stop_at_ = k; }
  bool interrupted() const { return interrupted_; }

  // Checkpoint: the world (grains, lists, histories, slider) and the experiment's own state,
  // so that a resumed run ends bitwise identical to one never interrupted.
  void save_checkpoint(const std::string& path, const nlohmann::json& extra) const;
  // Rebuilds the experiment of `s` from a checkpoint; returns the checkpoint's header.
  static std::unique_ptr<Experiment> resume(const Scene& s, const std::string& path, nlohmann::json* header = nullptr);

  World& world() { return *world_; }
  // The tool, as everything downstream of the step reads it (snapshots, energy, queries).
  Tool& tool() { return *slider_; }
  // The slider itself, for what is the slider experiment's own (its drive, pose and probes).
  Slider& slider() { return *slider_; }
  const BedInfo& bed() const { return bed_; }
  double y0() const { return y0_; }
  double travel_m() const;
  // The energy account (run.energy_balance = true), from the slider's placement on; null otherwise.
  const EnergyAccount* energy_account() const { return energy_.get(); }
  // The largest overlap of any step since the slider was placed (rest phase and drive) [m].
  double max_overlap_m() const { return max_overlap_m_; }

 private:
  SignalRow sample() const;
  nlohmann::json kick_summary(const ExperimentResult& res) const;  // summary.json's "kick"
  int heap_count() const;
  void begin_drive_loop();
  void advance(uint64_t steps);  // World::run, keeping the energy account
  void step_world();             // World::step, with a blow-up at the slider named as such

  // the drive loop's own state (saved in checkpoints)
  struct Loop {
    bool started = false;
    uint64_t steps = 0, k = 0, step0 = 0;
    double next_signal = 0, next_frame = 0, active_sum = 0, wall = 0;
    uint64_t active_n = 0;
    std::vector<SignalRow> signals;
  } loop_;
  const std::atomic<bool>* stop_ = nullptr;
  uint64_t stop_at_ = UINT64_MAX;
  bool interrupted_ = false;

  Scene scene_;
  std::unique_ptr<World> world_;
  Slider* slider_ = nullptr;  // owned by world_->tools
  BedInfo bed_;
  double y0_ = 0, x_start_ = 0, rear_start_ = 0, h0_surface_ = 0;
  std::vector<double> initial_surface_;  // the untouched bed (bins of d from rear_start_)
  double frame_every_m_ = 0;
  FrameFn on_frame_;
  std::unique_ptr<EnergyAccount> energy_;
  std::unique_ptr<ForceProfile> profile_;  // output.force_profile
  std::unique_ptr<ScrapingMeter> scraping_;  // slider.mode = fixed: the scraping test
  double max_overlap_m_ = 0;  // largest overlap of any step since the slider was placed
};

// The keys of summary.json that describe the wake (wavelength_mm and its error, amplitude_mm, its
// error and rms, lambda_over_l, a_over_l, periodicity, cycles, rms_over_floor, stable, reason),
// for a slider of length slider_length_m (NaN: the two ratios are null). `sandslider analyze`
// writes the same keys for any stretch of a wake.
nlohmann::json wake_summary_json(const WakeAnalysis& a, double slider_length_m);

}  // namespace ss
