#include "physics/experiment/bed.h"

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <sstream>

#include "physics/io/state_io.h"
#include "physics/analysis/surface.h"
#include "physics/engine/world.h"

namespace ss {

namespace {

// A portable uniform double in [0, 1) (std::uniform_real_distribution is not specified bit for bit).
struct Rng {
  std::mt19937_64 g;
  explicit Rng(uint64_t seed) : g(seed) {}
  double uniform() { return static_cast<double>(g() >> 11) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
};

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

nlohmann::json BedInfo::to_json() const {
  return {{"grains", grains},
          {"floor_grains", floor_grains},
          {"length_mm", length_m * 1e3},
          {"thickness_mm", thickness_m * 1e3},
          {"floor_top_mm", floor_top_m * 1e3},
          {"surface_y_mm", surface_y_m * 1e3},
          {"packing_fraction", packing_fraction},
          {"settle_time_s", settle_time_s},
          {"steps", steps},
          {"dt_s", dt_s},
          {"tc_s", tc_s},
          {"wall_seconds", wall_seconds},
          {"grain_steps_per_second", grain_steps_per_second},
          {"max_speed_mm_s", max_speed_m_s * 1e3},
          {"hash", hash},
          {"bed_file", file},
          {"from_cache", from_cache}};
}

BedInfo BedInfo::from_json(const nlohmann::json& j) {
  BedInfo b;
  b.grains = j.value("grains", size_t{0});
  b.floor_grains = j.value("floor_grains", size_t{0});
  b.length_m = j.value("length_mm", 0.0) * 1e-3;
  b.thickness_m = j.value("thickness_mm", 0.0) * 1e-3;
  b.floor_top_m = j.value("floor_top_mm", 0.0) * 1e-3;
  b.surface_y_m = j.value("surface_y_mm", 0.0) * 1e-3;
  b.packing_fraction = j.value("packing_fraction", 0.0);
  b.settle_time_s = j.value("settle_time_s", 0.0);
  b.steps = j.value("steps", uint64_t{0});
  b.dt_s = j.value("dt_s", 0.0);
  b.tc_s = j.value("tc_s", 0.0);
  b.wall_seconds = j.value("wall_seconds", 0.0);
  b.grain_steps_per_second = j.value("grain_steps_per_second", 0.0);
  b.max_speed_m_s = j.value("max_speed_mm_s", 0.0) * 1e-3;
  b.hash = j.value("hash", std::string());
  b.file = j.value("bed_file", std::string());
  return b;
}

void deposit_bed(World& w) {
  const Scene& s = w.scene();
  const double d = s.grains.diameter_m, p = s.grains.polydispersity;
  const double L = s.bed.length_m;
  const double areal = w.areal_density();
  Rng rng(static_cast<uint64_t>(s.bed.seed) * 0x9E3779B97F4A7C15ull + 12345);
  GrainState& g = w.grains;

  // Floor: a monolayer of fixed large grains, evenly spread over the length.
  const double df = s.bed.floor_diameter_ratio * d;
  const long nf = std::max(1L, static_cast<long>(std::floor(L / df)));
  const double pitch = L / static_cast<double>(nf);
  // Loose grains: enough to fill thickness h0 at a packing fraction of about 0.82.
  const double mean_area = 0.25 * M_PI * d * d * (1.0 + p * p / 3.0);
  const long n = static_cast<long>(std::ceil(0.82 * L * s.bed.thickness_m / mean_area));
  const double dmax = (1.0 + p) * d;
  const double sp = 1.05 * dmax;
  const long cols = std::max(1L, static_cast<long>(std::floor((L - 0.5 * sp) / sp)));
  g.reserve(static_cast<size_t>(nf + n));
  for (long k = 0; k < nf; ++k) g.add((k + 0.5) * pitch, 0.5 * df, 0.5 * df, areal, true);
  for (long k = 0; k < n; ++k) {
    const long row = k / cols, col = k % cols;
    const double x = (col + 0.5 + 0.25 * (row % 2)) * sp + rng.uniform(-0.02, 0.02) * sp;
    const double y = df + 0.5 * dmax + row * sp + rng.uniform(0.0, 0.04) * sp;
    const double diam = d * rng.uniform(1.0 - p, 1.0 + p);
    const uint32_t i = g.add(std::min(std::max(x, 0.5 * dmax), L - 0.5 * dmax), y, 0.5 * diam, areal, false);
    g.vx[i] = rng.uniform(-0.01, 0.01);
    g.vy[i] = rng.uniform(-0.01, 0.0);
  }
}

void measure_bed(const World& w, BedInfo& info) {
  const Scene& s = w.scene();
  const GrainState& g = w.grains;
  const double d = s.grains.diameter_m, L = s.bed.length_m;
  info.length_m = L;
  info.floor_top_m = s.bed.floor_diameter_ratio * d;
  info.grains = info.floor_grains = 0;
  for (size_t i = 0; i < g.size(); ++i) (g.fixed[i] ? info.floor_grains : info.grains)++;
  const double margin = std::min(5.0 * d, 0.1 * L);
  const SurfaceProfile sp = surface_profile(g, 0.0, L, d);
  info.surface_y_m = mean_height(sp, margin, L - margin);
  info.thickness_m = info.surface_y_m - info.floor_top_m;
  // Packing fraction: grain area with centres inside a box away from walls, floor and surface.
  const double ya = info.floor_top_m + d, yb = info.surface_y_m - 2.0 * d;
  double area = 0.0;
  for (size_t i = 0; i < g.size(); ++i)
    if (!g.fixed[i] && g.x[i] > margin && g.x[i] < L - margin && g.y[i] > ya && g.y[i] < yb)
      area += M_PI * g.r[i] * g.r[i];
  info.packing_fraction = (yb > ya) ? area / ((L - 2 * margin) * (yb - ya)) : 0.0;
  info.max_speed_m_s = 0.0;
  for (size_t i = 0; i < g.size(); ++i)
    if (!g.fixed[i]) info.max_speed_m_s = std::max(info.max_speed_m_s, std::hypot(g.vx[i], g.vy[i]));
  info.dt_s = w.dt();
  info.tc_s = w.tc_min();
}

namespace {

struct SettleControl {
  const std::atomic<bool>* stop = nullptr;
  uint64_t stop_at_step = 0;   // 0 = never
  uint64_t step0 = 0;          // grains.step at the deposit
  double wall_before = 0;      // wall seconds of earlier (interrupted) settling
};

// The settling loop from the world's present state (init() already done, or a loaded state).
// Convergence is tested every 1000 steps counted from the deposit, so that a continuation from
// any step makes the same decisions. Returns false when stopped (flag or stop_at_step).
bool settle_loop(World& w, const ProgressFn& progress, const SettleControl& c, BedInfo& info) {
  const Scene& s = w.scene();
  const double t0 = now_s();
  const uint64_t chunk = 1000, poll = 100;
  const double tmin = s.bed.settle_min_time_s, tmax = s.bed.settle_max_time_s;
  size_t mobile = 0;
  for (auto f : w.grains.fixed) mobile += f ? 0 : 1;
  auto finish = [&] {
    info.steps = w.grains.step - c.step0;
    info.settle_time_s = w.grains.time_s;
    info.wall_seconds = c.wall_before + now_s() - t0;
    info.grain_steps_per_second =
        info.wall_seconds > 0 ? double(mobile) * double(info.steps) / info.wall_seconds : 0;
  };
  for (;;) {
    // up to the next multiple of `chunk`, `poll` steps at a time, watching the stop flag
    const uint64_t done = w.grains.step - c.step0;
    const uint64_t target = (done / chunk + 1) * chunk;
    for (uint64_t k = done; k < target;) {
      if ((c.stop && c.stop->load(std::memory_order_relaxed)) || (c.stop_at_step && k >= c.stop_at_step)) {
        finish();
        return false;
      }
      uint64_t n = std::min(poll, target - k);
      if (c.stop_at_step && k < c.stop_at_step) n = std::min(n, c.stop_at_step - k);
      w.run(n);
      k += n;
    }
    const double t = w.grains.time_s;
    const double vmax = w.max_speed_m_s();
    if (progress) {
      std::ostringstream os;
      os.precision(3);
      os << "settling: t = " << t << " s, fastest grain " << vmax * 1e3 << " mm/s (rest below "
         << s.bed.rest_speed_m_s * 1e3 << ")";
      // the fraction is a guess: the minimum time, then the speed's approach to rest
      const double f = t < tmin ? 0.5 * t / tmin
                                : 0.5 + 0.5 * std::clamp(std::log(0.5 / std::max(vmax, 1e-30)) /
                                                         std::log(0.5 / s.bed.rest_speed_m_s), 0.0, 1.0);
      progress(std::min(f, 0.99), os.str());
    }
    if (t >= tmin && vmax < s.bed.rest_speed_m_s) break;
    if (t > tmax) {
      std::ostringstream os;
      os << "bed did not settle: after " << t << " s the fastest grain moves at " << vmax * 1e3
         << " mm/s (bed.rest_speed_mm_s = " << s.bed.rest_speed_m_s * 1e3
         << "); raise bed.settle_max_time_s or bed.rest_speed_mm_s";
      throw SimulationError(os.str());
    }
  }
  finish();
  measure_bed(w, info);
  return true;
}

}  // namespace

BedInfo settle_bed(World& w, const ProgressFn& progress) {
  BedInfo info;
  w.init();
  SettleControl c;
  c.step0 = w.grains.step;
  settle_loop(w, progress, c, info);
  return info;
}

std::string bed_hash(const Scene& s) {
  // Everything that shapes the settled bed, in a canonical text form.
  std::ostringstream os;
  os.precision(17);
  os << "format=" << kStateFormatVersion << ";law=" << s.contact.law << ";d=" << s.grains.diameter_m
     << ";p=" << s.grains.polydispersity << ";rho=" << s.grains.density_kg_m3 << ";L=" << s.bed.length_m
     << ";h0=" << s.bed.thickness_m << ";floor=" << s.bed.floor_diameter_ratio << ";seed=" << s.bed.seed
     << ";rest=" << s.bed.rest_speed_m_s << ";tmin=" << s.bed.settle_min_time_s;
  // the law's parameters, as the law writes them (LawSpec::bed_hash, physics/laws/contact_law.h)
  std::string law_text, law_added;
  law_bed_hash(s.contact, law_text, law_added);
  os << law_text << ";dt=" << s.run.dt_over_tc;
  // added after beds were cached: only the non-default choice enters the text, so that the
  // existing hashes (half_step) stay valid
  if (s.contact.dashpot_velocity == DashpotVelocity::Predicted) os << ";dashpot=predicted";
  os << law_added;
  if (s.bed.settle_friction >= 0.0) os << ";settle_mu=" << s.bed.settle_friction;
  const uint64_t h = fnv1a(os.str());
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string default_cache_dir(const Scene& s) {
  if (!s.bed.cache_dir.empty()) return s.bed.cache_dir;
  if (const char* e = std::getenv("SANDSLIDER_CACHE"); e && *e) return e;
  if (const char* e = std::getenv("XDG_CACHE_HOME"); e && *e) return std::string(e) + "/sandslider";
  if (const char* e = std::getenv("HOME"); e && *e) return std::string(e) + "/.cache/sandslider";
  return ".sandslider-cache";
}

std::string partial_bed_file(const Scene& s, const std::string& cache_dir) {
  const std::string dir = cache_dir.empty() ? default_cache_dir(s) : cache_dir;
  return dir + "/bed-" + bed_hash(s) + ".partial.state";
}

BedInfo prepare_bed(World& w, const BedOptions& opt, const ProgressFn& progress) {
  const Scene& s = w.scene();
  const std::string dir = opt.cache_dir.empty() ? default_cache_dir(s) : opt.cache_dir;
  const std::string hash = bed_hash(s);
  const std::string file = dir + "/bed-" + hash + ".state";
  const std::string partial = partial_bed_file(s, dir);
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string again = "; delete it (or run `sandslider bed --rebuild`) to settle the bed again";
  if (!opt.rebuild && fs::exists(file)) {
    const double t0 = now_s();
    nlohmann::json header;
    try {
      header = load_state(w, file);
    } catch (const StateWriteError&) {
      throw;
    } catch (const StateFileError& e) {
      throw StateFileError(std::string("the cached bed is unusable: ") + e.what() + again);
    }
    if (header.value("kind", std::string()) != "bed" || !header.contains("bed") || !header["bed"].is_object())
      throw StateFileError(file + ": not a settled bed (kind \"" + header.value("kind", std::string()) + "\")" + again);
    BedInfo info;
    try {
      info = BedInfo::from_json(header.at("bed"));
    } catch (const nlohmann::json::exception& e) {
      throw StateFileError(file + ": the bed's header is incomplete: " + e.what() + again);
    }
    info.from_cache = true;
    info.file = file;
    info.wall_seconds = now_s() - t0;
    return info;
  }
  if (opt.rebuild) fs::remove(partial, ec);
  // the cache must take the bed: found out now, not after minutes of settling
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw StateWriteError(dir + ": cannot create the bed cache folder: " +
                          (ec ? ec.message() : std::string("it is an existing file")));
  if (::access(dir.c_str(), W_OK) != 0)
    throw StateWriteError(dir + ": the bed cache folder is not writable: " + std::strerror(errno));

  BedInfo info;
  SettleControl c;
  c.stop = opt.stop;
  c.stop_at_step = opt.stop_at_step;
  bool continued = false;
  if (!opt.rebuild && fs::exists(partial)) {
    // an interrupted settling of this very bed: continue it
    // (the header is checked first; load_state leaves the world untouched when it refuses a file)
    try {
      const nlohmann::json h = read_state_header(partial);
      if (h.value("kind", std::string()) != "bed_partial" || h.value("hash", std::string()) != hash)
        throw StateFileError(partial + ": not a partial bed of this scene (kind \"" + h.value("kind", std::string()) +
                             "\", hash \"" + h.value("hash", std::string()) + "\")");
      uint64_t step0 = 0;
      double wall = 0;
      try {
        step0 = h.at("settle").at("step0").get<uint64_t>();
        wall = h.at("settle").at("wall_seconds").get<double>();
      } catch (const nlohmann::json::exception& e) {
        throw StateFileError(partial + ": the partial bed's header is incomplete: " + e.what());
      }
      load_state(w, partial);
      if (step0 > w.grains.step) throw StateFileError(partial + ": settling began after the saved step");
      c.step0 = step0;
      c.wall_before = wall;
      continued = true;
      info.continued_from = partial;
    } catch (const StateFileError& e) {
      // unusable (damaged, another version): start over, and say so
      info.partial_refused = e.what();
      if (w.grains.size()) throw;  // cannot happen (see above); never settle on top of a loaded state
    }
  }
  if (!continued) {
    deposit_bed(w);
    w.init();
    c.step0 = w.grains.step;
  }
  // bed.settle_friction: settle with another Coulomb coefficient (0 packs the bed densest), and
  // step with the scene's own again once settling ends, however it ends (the law is not part of
  // the saved state)
  struct FrictionScope {
    World& w;
    bool on;
    FrictionScope(World& world, double mu) : w(world), on(mu >= 0.0) {
      if (on) w.set_grain_friction(mu);
    }
    ~FrictionScope() {
      if (on) w.set_grain_friction(w.scene().contact.friction);
    }
  };
  bool settled;
  {
    FrictionScope scope(w, s.bed.settle_friction);
    settled = settle_loop(w, progress, c, info);
  }
  if (!settled) {
    std::string werr;
    try {
      fs::create_directories(dir, ec);
      if (ec) throw StateWriteError(dir + ": cannot create the bed cache folder: " + ec.message());
      const nlohmann::json header = {{"kind", "bed_partial"},
                                     {"scene", s.name},
                                     {"hash", hash},
                                     {"note", "an interrupted settling, NOT a settled bed; sandslider continues it"},
                                     {"settle",
                                      {{"step0", c.step0},
                                       {"steps", info.steps},
                                       {"time_s", w.grains.time_s},
                                       {"wall_seconds", info.wall_seconds}}}};
      save_state(w, partial, header);
    } catch (const StateFileError& e) {
      werr = e.what();
    }
    std::ostringstream os;
    os.precision(4);
    os << "interrupted while settling the bed at t = " << w.grains.time_s << " s of simulated time (" << info.steps
       << " steps; settled means t >= " << s.bed.settle_min_time_s << " s and every grain slower than "
       << s.bed.rest_speed_m_s * 1e3 << " mm/s): there is no settled bed yet; ";
    if (werr.empty())
      os << "the partial state is kept in " << partial << " (not a bed); rerunning continues settling from it";
    else
      os << "the partial state could not be written (" << werr << "); rerunning starts settling over";
    throw BedInterrupted(os.str(), werr.empty() ? partial : std::string(), werr, w.grains.time_s, info.steps);
  }
  info.hash = hash;
  info.file = file;
  fs::create_directories(dir, ec);
  if (ec) throw StateWriteError(dir + ": cannot create the bed cache folder: " + ec.message());
  nlohmann::json header = {{"kind", "bed"}, {"scene", s.name}, {"hash", hash}, {"bed", info.to_json()}};
  try {
    save_state(w, file, header);
  } catch (const StateWriteError& e) {
    throw StateWriteError(std::string("the settled bed could not be written to the cache: ") + e.what());
  }
  fs::remove(partial, ec);
  return info;
}

}  // namespace ss
