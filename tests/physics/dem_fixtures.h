// Small helpers shared by the DEM verification tests (test_contact.cpp, test_bed.cpp,
// test_world.cpp): scenes for free-space worlds, pair forces recomputed from the current state,
// and bitwise state comparison.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <numbers>
#include <string>
#include <unistd.h>
#include <vector>

#include "physics/experiment/bed.h"
#include "physics/laws/contact_law.h"
#include "physics/engine/grains.h"
#include "physics/engine/pair_loop.h"
#include "physics/scene/scene.h"
#include "physics/io/state_io.h"
#include "physics/engine/world.h"

namespace ss_test {

constexpr double kPi = std::numbers::pi;
constexpr double kD = 0.5e-3;  // the default grain diameter d [m]

// A scene for hand-built worlds: monodisperse grains of the default d, the given contact law
// parameters. `max_diameter_ratio` (largest grain diameter / d) sizes the neighbour cells.
inline ss::Scene hand_scene(double restitution, double friction, double max_diameter_ratio = 1.5) {
  ss::Scene s;
  s.grains.polydispersity = 0.0;
  s.contact.restitution = restitution;
  s.contact.friction = friction;
  s.bed.floor_diameter_ratio = max_diameter_ratio;
  return s;
}

inline double mass_of(const ss::World& w, double r) { return w.areal_density() * kPi * r * r; }

// Force on grain i from grain j (or from a fixed grain j), recomputed from the current state with
// a copy of the pair's history and a zero law time step (the spring does not move), i.e. the
// force of the last step up to the velocity half-step.
inline ss::PairForce pair_force_now(const ss::World& w, uint32_t i, uint32_t j, ss::PairHistory h) {
  const ss::GrainState& g = w.grains;
  const double dx = g.x[i] - g.x[j], dy = g.y[i] - g.y[j];
  const ss::PairInput in{dx,           dy,          dx * dx + dy * dy, g.r[i], g.r[j], g.vx[i] - g.vx[j],
                         g.vy[i] - g.vy[j], g.w[i], g.w[j], ss::effective_mass(g, i, j)};
  return w.grain_law().pair(in, h, 0.0);
}

// Force of side wall `side` (0: x = wall_xlo, 1: x = wall_xhi) on grain i, same convention.
inline ss::PairForce wall_force_now(const ss::World& w, int side, uint32_t i) {
  const ss::GrainState& g = w.grains;
  auto it = w.wall_hist[side].find(i);
  ss::PairHistory h = it == w.wall_hist[side].end() ? ss::PairHistory{} : it->second;
  const double dx = g.x[i] - (side == 0 ? w.wall_xlo : w.wall_xhi);
  const ss::PairInput in{dx, 0.0, dx * dx, g.r[i], 0.0, g.vx[i], g.vy[i], g.w[i], 0.0, g.m[i]};
  return w.grain_law().pair(in, h, 0.0);
}

// Every per-grain array, time and step compared with == (bitwise for finite doubles).
inline ::testing::AssertionResult same_state(const ss::GrainState& a, const ss::GrainState& b) {
  if (a.size() != b.size()) return ::testing::AssertionFailure() << "sizes " << a.size() << " vs " << b.size();
  if (a.step != b.step) return ::testing::AssertionFailure() << "steps " << a.step << " vs " << b.step;
  if (a.time_s != b.time_s) return ::testing::AssertionFailure() << "times differ";
  struct F {
    const char* name;
    const std::vector<double> ss::GrainState::*v;
  };
  const F fields[] = {{"x", &ss::GrainState::x},   {"y", &ss::GrainState::y},   {"vx", &ss::GrainState::vx},
                      {"vy", &ss::GrainState::vy}, {"w", &ss::GrainState::w},   {"fx", &ss::GrainState::fx},
                      {"fy", &ss::GrainState::fy}, {"tq", &ss::GrainState::tq}, {"r", &ss::GrainState::r}};
  for (const auto& f : fields) {
    const auto& va = a.*(f.v);
    const auto& vb = b.*(f.v);
    for (size_t i = 0; i < va.size(); ++i)
      if (!(va[i] == vb[i]))
        return ::testing::AssertionFailure() << f.name << "[" << i << "] differs: " << va[i] << " vs " << vb[i]
                                             << " (step " << a.step << ")";
  }
  return ::testing::AssertionSuccess();
}

// Bed options with the cache the slider tests share (test_slider.cpp, test_hard_cases.cpp: the
// same 60 mm bed, settled once per machine).
inline ss::BedOptions cached_bed_options() {
  const auto p = std::filesystem::temp_directory_path() / "sandslider-test-cache";
  std::filesystem::create_directories(p);
  ss::BedOptions o;
  o.cache_dir = p.string();
  return o;
}

inline std::string temp_path(const std::string& stem) {
  const char* dir = std::getenv("TMPDIR");
  const ::testing::TestInfo* t = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = t ? t->name() : "x";
  std::replace(name.begin(), name.end(), '/', '_');  // parametrized tests: "Name/0"
  return std::string(dir && *dir ? dir : "/tmp") + "/sandslider-" + stem + "-" + name + "-" +
         std::to_string(::getpid()) + ".state";
}

// A straight row of n fixed grains of radius rf, centre spacing s, going down towards +x at angle
// beta [rad] from (x0, y0). t = (cos beta, -sin beta) is downhill along the row, n = (sin beta,
// cos beta) its upward normal.
struct Row {
  double x0, y0, rf, s, beta;
  double tx() const { return std::cos(beta); }
  double ty() const { return -std::sin(beta); }
  double nx() const { return std::sin(beta); }
  double ny() const { return std::cos(beta); }
  double gx(double k) const { return x0 + k * s * tx(); }
  double gy(double k) const { return y0 + k * s * ty(); }
  // centre of a disk of radius r touching grains k and k+1 (the seat between them)
  double seat_x(int k, double r) const { return gx(k + 0.5) + nx() * seat_height(r); }
  double seat_y(int k, double r) const { return gy(k + 0.5) + ny() * seat_height(r); }
  double seat_height(double r) const { return std::sqrt((r + rf) * (r + rf) - 0.25 * s * s); }
  // half-angle of the seat: angle between each contact normal and the row normal
  double seat_angle(double r) const { return std::asin(0.5 * s / (r + rf)); }
};

inline Row add_row(ss::World& w, double x0, double y0, int n, double rf, double s, double beta) {
  Row row{x0, y0, rf, s, beta};
  for (int k = 0; k < n; ++k) w.grains.add(row.gx(k), row.gy(k), rf, w.areal_density(), true);
  return row;
}

// A small settled bed (20 mm long, 3 mm thick, the default grains and contact law), deposited
// and settled once per test process with ss::deposit_bed + ss::settle_bed, and kept as a state
// file so that each test can load its own fresh copy.
struct SettledBed {
  SettledBed() = default;
  SettledBed(const SettledBed&) = delete;
  ss::Scene scene;
  ss::BedInfo info;
  std::string file;
  ~SettledBed() {
    if (!file.empty()) std::remove(file.c_str());
  }
};

inline ss::Scene small_bed_scene() {
  return ss::parse_scene("[scene]\nname = \"test_bed\"\n[bed]\nlength_mm = 20\nthickness_mm = 3\nseed = 3\n",
                         "test_bed");
}

inline const SettledBed& settled_bed() {
  static const std::unique_ptr<SettledBed> bed = [] {
    auto b = std::make_unique<SettledBed>();
    b->scene = small_bed_scene();
    ss::World w(b->scene);
    ss::deposit_bed(w);
    b->info = ss::settle_bed(w, nullptr);
    const char* tmp = std::getenv("TMPDIR");
    b->file = std::string(tmp && *tmp ? tmp : "/tmp") + "/sandslider-test-bed-" + std::to_string(::getpid()) + ".state";
    ss::save_state(w, b->file, {{"kind", "test bed"}});
    return b;
  }();
  return *bed;
}

// A fresh world holding the settled bed, ready to step (load_state: do not call init()).
inline std::unique_ptr<ss::World> load_settled_bed() {
  const SettledBed& b = settled_bed();
  auto w = std::make_unique<ss::World>(b.scene);
  ss::load_state(*w, b.file);
  return w;
}

// The bed of test_slider.cpp (60 mm x 3 mm, k_N = 100 N/m, cached), l = 8 mm, m = 0.0102 g (25 Pa),
// a 2 mm track, the energy account on (the hard cases, the kick responses).
inline const char* const kSmallSliderScene = R"(
[scene]
name = "hard_case"
[bed]
length_mm = 60
thickness_mm = 3
[contact]
kn_N_per_m = 100
[slider]
length_mm = 8
mass_g = 0.010194
[run]
distance_mm = 2
rest_time_s = 0.02
energy_balance = true
[window]
ahead_mm = 5
behind_mm = 6
)";

}  // namespace ss_test
