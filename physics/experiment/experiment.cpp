#include "physics/experiment/experiment.h"

#include <atomic>
#include <chrono>
#include <limits>
#include <cmath>
#include <sstream>

#include "physics/analysis/response.h"
#include "physics/analysis/rigid_world.h"
#include "physics/io/state_io.h"
#include "physics/analysis/surface.h"

namespace ss {

namespace {
double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// A duration as a number of time steps, checked before it becomes an integer: more than
// kMaxSteps (years of computing; past 2^64 the conversion is undefined) is a scene mistake,
// named by its key and value (file units).
constexpr double kMaxSteps = 1e12;
uint64_t step_count(const Scene& s, double t_s, double dt, const char* key, double value, const std::string& what) {
  const double n = std::ceil(t_s / dt);
  if (!(n <= kMaxSteps)) {
    std::ostringstream v, os;
    v.precision(10);
    v << value;
    os.precision(3);
    os << what << " would take " << n << " time steps of " << dt << " s, more than " << kMaxSteps
       << " (years of computing)";
    throw SceneError(s.path, key, v.str(), os.str());
  }
  return static_cast<uint64_t>(n);
}
// Physical sanity before any verdict: a slider whose lowest disk is below the centres of the
// floor's fixed grains has gone through the bed (the contacts could not hold its weight), and
// nothing it measures is the paper's. Heights from the floor grains' tops, as in the outputs.
void check_above_floor(const Scene& s, const Slider& sl, double travel_m, const World& w) {
  const double floor_top = s.bed.floor_diameter_ratio * s.grains.diameter_m, limit = 0.5 * floor_top;
  double lowest = 1e300;
  for (const auto& dk : sl.disks()) {
    double x, y;
    sl.body_to_world(dk.bx, dk.by, x, y);
    lowest = std::min(lowest, y - dk.r);
  }
  if (lowest >= limit) return;
  std::ostringstream os;
  os.precision(4);
  os << "the slider went through the bed at x = " << travel_m * 1e3 << " mm (step " << w.grains.step
     << "): its lowest point is " << (floor_top - lowest) * 1e3
     << " mm below the top of the floor grains; the contacts cannot hold its weight: lower slider.mass_g, raise "
        "contact.kn_N_per_m, or lower run.max_overlap_fraction";
  throw SimulationError(os.str());
}
double drive_time_s(const Scene& s) { return s.drive.speed_m_s > 0 ? s.run.distance_m / s.drive.speed_m_s : 0.0; }
double rest_time_s(const Scene& s) {
  double t = s.run.rest_time_s;
  if (s.slider.mode == SliderMode::Fixed) t += s.slider.fixed_depth_m / Slider::kFixedLoweringSpeed;
  return t;
}
}  // namespace

std::vector<double> ray_cast_surface(const World& w, double x0_m, double x1_m, double bin_m) {
  // Box2D scene query: a vertical ray per bin centre, from above the highest grain down to y = 0.
  RigidWorld rw(w.scene().grains.diameter_m);
  rw.sync(w, nullptr, x0_m - 2.0 * w.r_max(), x1_m + 2.0 * w.r_max());
  double ytop = 0.0;
  const GrainState& g = w.grains;
  for (size_t i = 0; i < g.size(); ++i)
    if (g.x[i] >= x0_m - w.r_max() && g.x[i] <= x1_m + w.r_max()) ytop = std::max(ytop, g.y[i] + g.r[i]);
  ytop += w.scene().grains.diameter_m;
  const size_t nb = static_cast<size_t>(std::max(0.0, std::floor((x1_m - x0_m) / bin_m)));
  std::vector<double> out(nb, std::numeric_limits<double>::quiet_NaN());
  for (size_t k = 0; k < nb; ++k) {
    const auto h = rw.ray_down(x0_m + (k + 0.5) * bin_m, ytop, 0.0);
    if (h.hit) out[k] = h.y_m;
  }
  return out;
}

Experiment::Experiment(const Scene& s) : scene_(s) {
  if (!s.slider.enabled)
    throw SceneError(s.path, "", "", "the scene has no [slider] table: sandslider run needs one");
  world_ = std::make_unique<World>(s);
}

double Experiment::travel_m() const { return slider_->x - x_start_; }

void Experiment::prepare(const BedOptions& bed_opt, const ProgressFn& progress) {
  const Scene& s = scene_;
  const double d = s.grains.diameter_m;
  // the slider and the track are checked before the bed is settled (which may take minutes)
  auto slider = std::make_unique<Slider>(s, s.contact);
  slider_ = slider.get();
  // extents of the slider in x about its plate middle
  double bx_min = 1e300, bx_max = -1e300;
  for (const auto& dk : slider_->disks()) {
    bx_min = std::min(bx_min, dk.bx - dk.r);
    bx_max = std::max(bx_max, dk.bx + dk.r);
  }
  x_start_ = s.slider.start_x_m > 0 ? s.slider.start_x_m : 10.0 * d - bx_min;
  const double need = x_start_ + s.run.distance_m + bx_max + (s.window.enabled ? s.window.ahead_m : 0.0) + 2.0 * d;
  if (need > s.bed.length_m) {
    std::ostringstream os;
    os.precision(4);
    os << "the bed is too short for the track: start " << x_start_ * 1e3 << " mm + distance " << s.run.distance_m * 1e3
       << " mm + slider front " << bx_max * 1e3 << " mm + window ahead "
       << (s.window.enabled ? s.window.ahead_m * 1e3 : 0.0) << " mm needs bed.length_mm >= " << need * 1e3
       << " (or a shorter run.distance_mm)";
    std::ostringstream v;
    v.precision(10);
    v << s.bed.length_m * 1e3;
    throw SceneError(s.path, "bed.length_mm", v.str(), os.str());
  }
  // the run's step counts, checked before the bed is settled
  step_count(s, rest_time_s(s), world_->dt(), "run.rest_time_s", s.run.rest_time_s, "the slider's rest");
  step_count(s, drive_time_s(s), world_->dt(), "drive.speed_mm_s", s.drive.speed_m_s * 1e3, "the drive");
  bed_ = prepare_bed(*world_, bed_opt, progress);
  h0_surface_ = bed_.surface_y_m;
  slider_->place_on_bed(*world_, x_start_);
  world_->tools.push_back(std::move(slider));
  // the window around the slider; grains outside it stay as they settled
  if (s.window.enabled)
    world_->region = ActiveRegion{slider_->rear_x() - s.window.behind_m, slider_->front_x() + s.window.ahead_m};
  else
    world_->region = ActiveRegion{};
  world_->init();
  max_overlap_m_ = world_->last_stats.max_overlap_m;
  if (s.run.energy_balance) {
    energy_ = std::make_unique<EnergyAccount>();
    energy_->begin(*world_, slider_);
  }
  if (s.output.force_profile) profile_ = std::make_unique<ForceProfile>(*slider_, s);
  // rest under its own weight, no drive
  // At least rest_time_s, then until the slider is at rest (every point slower than 0.1 mm/s),
  // at most ten times as long: y0 is the altitude of a slider resting on the bed.
  // (mode fixed: plus the time to lower the slider to its depth)
  const uint64_t rest_steps = step_count(s, rest_time_s(s), world_->dt(), "run.rest_time_s", s.run.rest_time_s, "the slider's rest");
  advance(rest_steps);
  const double v_rest = 1e-4, half_l = 0.5 * s.slider.length_m;
  for (uint64_t extra = 0; extra < 9 * rest_steps; extra += 1000) {
    if (std::hypot(slider_->vx, slider_->vy) + std::fabs(slider_->omega) * half_l < v_rest) break;
    advance(1000);
  }
  y0_ = slider_->y;
  double rx, ry;
  slider_->body_to_world(-0.5 * s.slider.length_m, 0.0, rx, ry);
  rear_start_ = rx;
  x_start_ = slider_->x;
  // the untouched surface over the track, for the floor reference of the analysis
  initial_surface_ = ray_cast_surface(*world_, rear_start_, rear_start_ + s.run.distance_m, d);
  slider_->start_drive(s.drive.speed_m_s);
}

void Experiment::step_world() {
  try {
    world_->step();
  } catch (const SimulationError& e) {
    // The world names grains; when the deepest overlap is a slider disk's, say so and what to
    // change (the slider has no grain index of its own).
    const Slider::MaxOverlap& mo = slider_->max_overlap;
    const double d = scene_.grains.diameter_m, lim = scene_.run.max_overlap_fraction * d;
    const bool fixed = scene_.slider.mode == SliderMode::Fixed;
    std::ostringstream im;
    im << "the slider's height is imposed (slider.mode = fixed, slider.fixed_depth_mm = "
       << scene_.slider.fixed_depth_m * 1e3
       << "): grains pressed between it and the floor cannot give way; lower slider.fixed_depth_mm or use "
          "slider.mode = free";
    const std::string imposed = im.str();
    if (mo.overlap_m <= lim || mo.overlap_m < world_->last_stats.max_overlap_m) {
      // a grain-grain pair: with an imposed slider, that is what loads it
      if (fixed && world_->last_stats.max_overlap_m > lim) throw SimulationError(std::string(e.what()) + "; " + imposed);
      throw;
    }
    const GrainState& g = world_->grains;
    const uint32_t i = mo.grain;
    static const char* parts[] = {"bottom plate", "spatula", "rear plate", "lid"};
    std::ostringstream os;
    os << "blow-up at step " << g.step << " (t = " << g.time_s << " s): grain " << i << " and slider disk " << mo.disk
       << " (" << parts[slider_->disks()[mo.disk].part] << ") overlap by " << mo.overlap_m / d
       << " d (limit run.max_overlap_fraction = " << scene_.run.max_overlap_fraction << "); grain " << i << " at ("
       << g.x[i] * 1e3 << ", " << g.y[i] * 1e3 << ") mm moving at (" << g.vx[i] * 1e3 << ", " << g.vy[i] * 1e3
       << ") mm/s; ";
    if (fixed)
      os << imposed;
    else
      os << "the slider presses the grain harder than contact.kn_N_per_m = " << scene_.contact.kn_N_per_m
         << " holds; lower slider.mass_g or drive.speed_mm_s, raise contact.kn_N_per_m, or reduce run.dt_over_tc";
    throw SimulationError(os.str());
  }
}

void Experiment::advance(uint64_t steps) {
  for (uint64_t k = 0; k < steps; ++k) {
    step_world();
    max_overlap_m_ = std::max(max_overlap_m_, world_->last_stats.max_overlap_m);
    if (energy_) energy_->after_step(*world_, slider_);
  }
}

int Experiment::heap_count() const {
  const GrainState& g = world_->grains;
  const double vth = scene_.run.heap_speed_fraction * scene_.drive.speed_m_s;
  const double v2 = vth * vth;
  int n = 0;
  for (uint32_t i : g.active_list)
    if (g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] > v2) ++n;
  return n;
}

SignalRow Experiment::sample() const {
  const Slider& sl = *slider_;
  const double l = scene_.slider.length_m;
  SignalRow r;
  r.x_m = travel_m();
  r.t_s = sl.drive_t;
  r.y_minus_y0_m = sl.y - y0_;
  r.theta_rad = sl.theta;
  r.h_rear_minus_h0_m = (sl.y - y0_) - 0.5 * l * std::sin(sl.theta);
  double rx, ry;
  sl.body_to_world(-0.5 * l, 0.0, rx, ry);
  r.rear_bottom_minus_h0_m = ry - sl.disks()[0].r - h0_surface_;
  r.heap_grains = heap_count();
  r.pull_force_N = sl.pull_force_N;
  r.drive_x_m = sl.virtual_x() - sl.drive_x0;
  r.vx_m_s = sl.vx;
  r.touching_bottom = sl.touching_bottom;
  r.touching_front = sl.touching_front;
  r.touching_rear = sl.touching_rear;
  r.rear_corner_touching = sl.rear_corner_touching ? 1 : 0;
  r.active_grains = static_cast<int>(world_->grains.active_list.size());
  r.max_overlap_over_d = world_->last_stats.max_overlap_m / scene_.grains.diameter_m;
  return r;
}

void Experiment::begin_drive_loop() {
  const Scene& s = scene_;
  loop_.steps = step_count(s, drive_time_s(s), world_->dt(), "drive.speed_mm_s", s.drive.speed_m_s * 1e3, "the drive");
  // a run of no step measures nothing: an error, never a verdict
  if (loop_.steps == 0) {
    std::ostringstream v;
    v.precision(10);
    v << (s.drive.speed_m_s > 0 ? s.run.distance_m : s.drive.speed_m_s) * 1e3;
    throw SceneError(s.path, s.drive.speed_m_s > 0 ? "run.distance_mm" : "drive.speed_mm_s", v.str(),
                     "the drive would make no time step (run.distance_mm / drive.speed_mm_s = 0): a run must move");
  }
  loop_.k = 0;
  loop_.step0 = world_->grains.step;
  loop_.signals.clear();
  loop_.signals.push_back(sample());
  loop_.next_signal = s.run.signal_every_m;
  loop_.next_frame = 0.0;
  loop_.active_sum = 0;
  loop_.active_n = 0;
  loop_.wall = 0;
  loop_.started = true;
  // the scraping test: which grains the plough has ahead of it now, where they end
  if (s.slider.mode == SliderMode::Fixed)
    scraping_ = std::make_unique<ScrapingMeter>(*world_, *slider_, 0.5 * s.run.distance_m);
}

nlohmann::json Experiment::kick_summary(const ExperimentResult& res) const {
  const Scene& s = scene_;
  KickSetup k;
  k.slider_length_m = s.slider.length_m;
  k.grain_diameter_m = s.grains.diameter_m;
  k.at_m = s.kick.at_m;
  // each kick at the slider's travel where the drive reached it
  for (double at : s.kick.at_m) {
    double x = kNaN;
    for (const auto& r : res.signals)
      if (r.drive_x_m >= at) {
        x = r.x_m;
        break;
      }
    k.x_m.push_back(std::isfinite(x) ? x : (res.signals.empty() ? 0.0 : res.signals.back().x_m));
  }
  Signal theta;
  if (res.signals.size() >= 2) {
    std::vector<double> x, v;
    for (const auto& r : res.signals) {
      x.push_back(r.x_m);
      v.push_back(r.theta_rad);
    }
    theta = resample_uniform(x, v, s.run.signal_every_m, 0.0);
  }
  return kick_responses_json(theta, res.topography, k);
}

ExperimentResult Experiment::run(const ProgressFn& progress) {
  const Scene& s = scene_;
  const double d = s.grains.diameter_m;
  ExperimentResult res;
  World& w = *world_;
  if (!loop_.started) begin_drive_loop();
  const double t0 = now_s();
  const uint64_t k_first = loop_.k;
  if (on_frame_ && frame_every_m_ > 0 && loop_.k == 0 && loop_.next_frame == 0.0) {
    on_frame_(w, *slider_, 0.0, 0.0);
    loop_.next_frame = frame_every_m_;
  }
  const uint64_t report = 2000;
  interrupted_ = false;
  for (; loop_.k < loop_.steps; ++loop_.k) {
    if ((stop_ && stop_->load(std::memory_order_relaxed)) || loop_.k == stop_at_) {
      interrupted_ = true;
      break;
    }
    const uint64_t k = loop_.k;
    step_world();
    max_overlap_m_ = std::max(max_overlap_m_, w.last_stats.max_overlap_m);
    if (energy_) energy_->after_step(w, slider_);
    if (std::fabs(slider_->theta) > 0.5 * M_PI) {
      // never a silently wrong result: a slider on its back measures nothing the paper measures
      std::ostringstream os;
      os << "the slider flipped over at x = " << travel_m() * 1e3 << " mm (step " << w.grains.step
         << "): pitch theta = " << slider_->theta * 180.0 / M_PI
         << " deg; the push point (slider.push_dx_mm, slider.push_dy_mm) or the load tips it over";
      throw SimulationError(os.str());
    }
    check_above_floor(s, *slider_, travel_m(), w);
    const double drive_x = slider_->drive_v * slider_->drive_t;
    if (profile_ && drive_x >= s.output.force_profile_from_m) profile_->add(*slider_);
    if (scraping_) scraping_->add(w, *slider_, drive_x, s.run.heap_speed_fraction * s.drive.speed_m_s);
    if (drive_x >= loop_.next_signal) {
      loop_.signals.push_back(sample());
      loop_.next_signal += s.run.signal_every_m;
    }
    if (on_frame_ && frame_every_m_ > 0 && drive_x >= loop_.next_frame) {
      on_frame_(w, *slider_, travel_m(), loop_.next_frame);
      loop_.next_frame += frame_every_m_;
    }
    if (k % 64 == 0) {
      loop_.active_sum += static_cast<double>(w.grains.active_list.size());
      ++loop_.active_n;
    }
    if (progress && k % report == 0) {
      const double el = now_s() - t0;
      std::ostringstream os;
      os.precision(3);
      os << "x = " << travel_m() * 1e3 << " mm, " << w.grains.active_list.size() << " active grains, "
         << (el > 0 ? loop_.active_sum / std::max<uint64_t>(1, loop_.active_n) * double(k - k_first) / el : 0.0)
         << " grain-steps/s";
      progress(double(k) / double(std::max<uint64_t>(1, loop_.steps)), os.str());
    }
  }
  loop_.wall += now_s() - t0;
  res.signals = loop_.signals;
  if (interrupted_) return res;
  const double wall = loop_.wall;
  const double active_sum = loop_.active_sum;
  const uint64_t active_n = loop_.active_n;
  const uint64_t step0 = loop_.step0;

  // the wake: from the rear corner's start to its present position, minus a few d
  double rx, ry;
  slider_->body_to_world(-0.5 * s.slider.length_m, 0.0, rx, ry);
  const double wake_end = std::max(rear_start_, rx - 2.0 * d);
  const std::vector<double> top = ray_cast_surface(w, rear_start_, wake_end, d);
  res.topography.x0_m = 0.5 * d;
  res.topography.dx_m = d;
  res.floor.x0_m = 0.5 * d;
  res.floor.dx_m = d;
  for (size_t k = 0; k < top.size(); ++k) {
    const double prev = k < initial_surface_.size() ? initial_surface_[k] : h0_surface_;
    // a bin no grain covers (should not happen in a dense bed) takes the previous value
    const double v = std::isnan(top[k]) ? (res.topography.v.empty() ? 0.0 : res.topography.v.back())
                                        : top[k] - h0_surface_;
    res.topography.v.push_back(v);
    res.floor.v.push_back(std::isnan(prev) ? 0.0 : prev - h0_surface_);
  }

  const AnalysisOptions aopt = AnalysisOptions::for_grain_diameter(d);
  nlohmann::json j;
  const double l = s.slider.length_m;
  if (res.topography.size() >= 16) {
    res.wake = analyse_wake(res.topography, aopt, &res.floor);
  } else {
    res.wake.reason = "wake too short to analyse";
  }
  // means over the steady part of the signals
  const double from = std::isfinite(res.wake.steady_from_m) ? res.wake.steady_from_m : 0.0;
  double th = 0, hm = 0, heap = 0, pull = 0, spat = 0;
  int n = 0;
  for (const auto& r : res.signals)
    if (r.x_m >= from) {
      th += r.theta_rad;
      heap += r.heap_grains;
      pull += r.pull_force_N;
      spat += r.touching_front > 0 ? 1 : 0;
      ++n;
    }
  for (double v : res.topography.v) hm += v;
  const double nn = std::max(1, n);
  j = wake_summary_json(res.wake, l);
  j["scene"] = s.name;
  j["pressure_Pa"] = s.pressure_Pa();
  j["mean_theta_deg"] = th / nn * 180.0 / M_PI;
  j["mean_h_minus_h0_mm"] = res.topography.empty() ? 0.0 : hm / double(res.topography.size()) * 1e3;
  j["mean_heap_grains"] = heap / nn;
  j["mean_pull_force_N"] = pull / nn;
  j["drag_over_mg"] = pull / nn / (s.slider.mass_kg * w.gravity());
  j["spatula_contact_fraction"] = spat / nn;
  j["y0_mm"] = y0_ * 1e3;
  j["h0_mm"] = bed_.thickness_m * 1e3;
  j["distance_mm"] = travel_m() * 1e3;
  j["wake_length_mm"] = res.topography.length_m() * 1e3;
  j["steps"] = w.grains.step - step0;
  j["dt_s"] = w.dt();
  j["signal_every_mm"] = s.run.signal_every_m * 1e3;  // the grid analyze --kicks refits the pitch on
  j["wall_seconds"] = wall;
  j["active_grains_mean"] = active_n ? active_sum / double(active_n) : 0.0;
  j["grain_steps_per_second"] = wall > 0 ? j["active_grains_mean"].get<double>() * double(w.grains.step - step0) / wall : 0.0;
  j["seconds_per_metre"] = travel_m() > 0 ? wall / travel_m() : 0.0;
  j["bed_grains"] = bed_.grains;
  j["bed_hash"] = bed_.hash;
  j["seed"] = s.bed.seed;
  j["slider_mass_g"] = s.slider.mass_kg * 1e3;
  j["slider_length_mm"] = l * 1e3;
  j["slider_inertia_kg_m2"] = slider_->inertia();
  j["version"] = SANDSLIDER_VERSION;
  j["max_overlap_over_d"] = max_overlap_m_ / d;
  if (energy_) j["energy"] = energy_->report(w, slider_).to_json();
  j["kick"] = kick_summary(res);
  j["slider_mode"] = slider_mode_name(s.slider.mode);
  if (profile_) {
    res.force_profile = profile_->rows(*slider_);
    j["force_profile_samples"] = profile_->samples();
  }
  if (scraping_) j.update(scraping_->summary(w, *slider_));
  res.summary = j;
  return res;
}

}  // namespace ss

namespace ss {

namespace {
nlohmann::json row_to_json(const SignalRow& r) {
  return nlohmann::json::array({r.x_m, r.t_s, r.y_minus_y0_m, r.theta_rad, r.h_rear_minus_h0_m,
                                r.rear_bottom_minus_h0_m, r.heap_grains, r.pull_force_N, r.drive_x_m, r.vx_m_s,
                                r.touching_bottom, r.touching_front, r.touching_rear, r.rear_corner_touching,
                                r.active_grains, r.max_overlap_over_d});
}
SignalRow row_from_json(const nlohmann::json& a) {
  SignalRow r;
  r.x_m = a.at(0);
  r.t_s = a.at(1);
  r.y_minus_y0_m = a.at(2);
  r.theta_rad = a.at(3);
  r.h_rear_minus_h0_m = a.at(4);
  r.rear_bottom_minus_h0_m = a.at(5);
  r.heap_grains = a.at(6);
  r.pull_force_N = a.at(7);
  r.drive_x_m = a.at(8);
  r.vx_m_s = a.at(9);
  r.touching_bottom = a.at(10);
  r.touching_front = a.at(11);
  r.touching_rear = a.at(12);
  r.rear_corner_touching = a.at(13);
  r.active_grains = a.at(14);
  r.max_overlap_over_d = a.at(15);
  return r;
}
}  // namespace

void Experiment::save_checkpoint(const std::string& path, const nlohmann::json& extra) const {
  nlohmann::json h = extra;
  h["kind"] = "checkpoint";
  h["scene"] = scene_.name;
  h["experiment"] = {{"y0_m", y0_},
                     {"x_start_m", x_start_},
                     {"rear_start_m", rear_start_},
                     {"h0_surface_m", h0_surface_},
                     {"max_overlap_m", max_overlap_m_},
                     {"initial_surface_m", initial_surface_},
                     {"bed", bed_.to_json()},
                     {"loop",
                      {{"started", loop_.started},
                       {"steps", loop_.steps},
                       {"k", loop_.k},
                       {"step0", loop_.step0},
                       {"next_signal", loop_.next_signal},
                       {"next_frame", loop_.next_frame},
                       {"active_sum", loop_.active_sum},
                       {"active_n", loop_.active_n},
                       {"wall", loop_.wall}}}};
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : loop_.signals) rows.push_back(row_to_json(r));
  h["experiment"]["signals"] = rows;
  if (energy_) h["experiment"]["energy"] = energy_->save();
  if (profile_) h["experiment"]["force_profile"] = profile_->save();
  if (scraping_) h["experiment"]["scraping"] = scraping_->save();
  save_state(*world_, path, h);
}

std::unique_ptr<Experiment> Experiment::resume(const Scene& s, const std::string& path, nlohmann::json* header) {
  auto ex = std::make_unique<Experiment>(s);
  auto slider = std::make_unique<Slider>(s, s.contact);
  ex->slider_ = slider.get();
  ex->world_->tools.push_back(std::move(slider));
  nlohmann::json h = load_state(*ex->world_, path);
  if (h.value("kind", std::string()) != "checkpoint")
    throw StateFileError(path + ": not a run checkpoint (kind \"" + h.value("kind", std::string()) + "\")");
  try {
    const auto& e = h.at("experiment");
    ex->y0_ = e.at("y0_m");
    ex->x_start_ = e.at("x_start_m");
    ex->rear_start_ = e.at("rear_start_m");
    ex->h0_surface_ = e.at("h0_surface_m");
    ex->max_overlap_m_ = e.value("max_overlap_m", 0.0);
    ex->initial_surface_ = e.at("initial_surface_m").get<std::vector<double>>();
    ex->bed_ = BedInfo::from_json(e.at("bed"));
    const auto& l = e.at("loop");
    ex->loop_.started = l.at("started");
    ex->loop_.steps = l.at("steps");
    ex->loop_.k = l.at("k");
    ex->loop_.step0 = l.at("step0");
    ex->loop_.next_signal = l.at("next_signal");
    ex->loop_.next_frame = l.at("next_frame");
    ex->loop_.active_sum = l.at("active_sum");
    ex->loop_.active_n = l.at("active_n");
    ex->loop_.wall = l.at("wall");
    for (const auto& r : e.at("signals")) ex->loop_.signals.push_back(row_from_json(r));
    if (s.run.energy_balance && e.contains("energy")) {
      ex->energy_ = std::make_unique<EnergyAccount>();
      ex->energy_->load(e.at("energy"), ex->slider_);
    }
    if (s.output.force_profile) {
      ex->profile_ = std::make_unique<ForceProfile>(*ex->slider_, s);
      if (e.contains("force_profile")) ex->profile_->load(e.at("force_profile"));
    }
    // a checkpoint of a fixed run made before the scraping test existed resumes without it
    if (e.contains("scraping")) {
      ex->scraping_ = std::make_unique<ScrapingMeter>();
      ex->scraping_->load(e.at("scraping"));
    }
  } catch (const nlohmann::json::exception& err) {
    throw StateFileError(path + ": checkpoint header incomplete: " + err.what());
  }
  if (header) *header = h;
  return ex;
}

nlohmann::json wake_summary_json(const WakeAnalysis& a, double l) {
  nlohmann::json j;
  j["wavelength_mm"] = json_number(a.wavelength_m * 1e3);
  j["wavelength_err_mm"] = json_number(a.wavelength_err_m * 1e3);
  j["amplitude_mm"] = json_number(a.amplitude_m * 1e3);
  j["amplitude_err_mm"] = json_number(a.amplitude_err_m * 1e3);
  j["amplitude_rms_mm"] = json_number(a.amplitude_rms_m * 1e3);
  j["lambda_over_l"] = json_number(a.wavelength_m / l);
  j["a_over_l"] = json_number(a.amplitude_m / l);
  j["periodicity"] = a.periodicity;
  j["cycles"] = a.cycles;
  j["rms_over_floor"] = json_number(a.rms_over_floor);
  j["stable"] = a.stable;
  j["reason"] = a.reason;
  return j;
}

}  // namespace ss
