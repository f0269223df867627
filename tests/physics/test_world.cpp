// Known-answer tests of the world as a whole: precision at x = 3 m, determinism (same scene and
// seed; a saved state continuing), the neighbour list (every touching pair listed, histories kept
// across rebuilds), blow-up detection, and the energy budget without damping or friction.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <fstream>
#include <string>
#include <typeinfo>
#include <vector>

#include "dem_fixtures.h"
#include "physics/experiment/bed.h"
#include "physics/io/state_io.h"

namespace {

using namespace ss_test;

// ------------------------------------------------------------------ precision at x = 3 m

struct Seat {
  double overlap_left = 0, overlap_right = 0, x_drift = 0, weight_overlap = 0, theta = 0;
};

// A disk (radius d/2) settling under gravity in the seat between two touching fixed grains
// (diameter 1.5 d) centred at x = x_c, from exact touching at rest; run for 400 collision times.
Seat settle_in_seat(double x_c, double mu) {
  ss::Scene s = hand_scene(0.5, mu);
  ss::World w(s);
  w.walls = false;
  const double R = 0.5 * kD, rf = 0.75 * kD, sp = 2 * rf;
  const Row row = add_row(w, x_c - 0.5 * sp, 0.0, 2, rf, sp, 0.0);
  const uint32_t a = w.grains.add(row.seat_x(0, R), row.seat_y(0, R), R, w.areal_density(), false);
  w.init();
  const double m = w.grains.m[a];
  const double tc = ss::collision_time(s.contact, m);
  while (w.grains.time_s < 400 * tc) w.step();
  const auto& g = w.grains;
  Seat out;
  out.overlap_left = R + rf - std::hypot(g.x[a] - g.x[0], g.y[a] - g.y[0]);
  out.overlap_right = R + rf - std::hypot(g.x[a] - g.x[1], g.y[a] - g.y[1]);
  out.x_drift = g.x[a] - row.seat_x(0, R);
  out.weight_overlap = m * w.gravity() / s.contact.kn_N_per_m;
  out.theta = row.seat_angle(R);
  return out;
}

// A grain resting on a fixed grain straight below it, both at x = 3 m: overlap W / k_N.
TEST(Precision, GrainOnFixedGrainAtThreeMetresHasWeightOverlap) {
  ss::Scene s = hand_scene(0.5, 0.8);
  ss::World w(s);
  w.walls = false;
  const double R = 0.5 * kD, rf = 0.75 * kD, x = 3.0;
  w.grains.add(x, 0.0, rf, w.areal_density(), true);
  const uint32_t a = w.grains.add(x, R + rf, R, w.areal_density(), false);
  w.init();
  const double m = w.grains.m[a], W = m * w.gravity();
  while (w.grains.time_s < 400 * ss::collision_time(s.contact, m)) w.step();
  const double overlap = R + rf - std::hypot(w.grains.x[a] - x, w.grains.y[a]);
  EXPECT_NEAR(overlap / (W / s.contact.kn_N_per_m), 1.0, 0.01) << "overlap " << overlap << " m";
}

// The same weight carried by two contacts whose normals lean by theta = asin(0.6) = 36.87 deg:
// the contact geometry now involves x differences of 0.375 mm computed from x ~ 3 m. In float
// (spacing 2.4e-7 m at 3 m, 200x the overlap) this is impossible; in double the overlaps must be
// the analytic ones. Without friction each contact takes N = W / (2 cos theta):
// overlap = W / (2 k_N cos theta).
TEST(Precision, FrictionlessGrainInSeatAtThreeMetresHasAnalyticOverlaps) {
  for (double xc : {0.0, 3.0}) {
    const Seat r = settle_in_seat(xc, 0.0);
    const double expect = r.weight_overlap / (2.0 * std::cos(r.theta));
    EXPECT_NEAR(r.overlap_left / expect, 1.0, 0.01) << "x = " << xc << " m";
    EXPECT_NEAR(r.overlap_right / expect, 1.0, 0.01) << "x = " << xc << " m";
    EXPECT_LT(std::fabs(r.x_drift), 0.01 * expect) << "x = " << xc << " m";
  }
}

// With friction (mu = 0.8, k_T = k_N/3) and no slip, the disk sinks by dy with overlap dy cos theta
// and tangential spring dy sin theta on each contact: vertical stiffness
// 2 (k_N cos^2 theta + k_T sin^2 theta), so overlap = W cos theta / (2 (k_N cos^2 + k_T sin^2)).
// (No slip: F_t / F_n = (k_T/k_N) tan theta = 0.25 < mu.)
TEST(Precision, FrictionalGrainInSeatAtThreeMetresHasAnalyticOverlaps) {
  const ss::Scene s = hand_scene(0.5, 0.8);
  const double kn = s.contact.kn_N_per_m, kt = s.contact.kt_over_kn * kn;
  for (double xc : {0.0, 3.0}) {
    const Seat r = settle_in_seat(xc, 0.8);
    const double c = std::cos(r.theta), sn = std::sin(r.theta);
    const double expect = r.weight_overlap * kn * c / (2.0 * (kn * c * c + kt * sn * sn));
    EXPECT_NEAR(r.overlap_left / expect, 1.0, 0.01) << "x = " << xc << " m";
    EXPECT_NEAR(r.overlap_right / expect, 1.0, 0.01) << "x = " << xc << " m";
  }
}

// ------------------------------------------------------------------ determinism

// A small bed scene (10 mm x 2 mm, ~80 grains): deposited grains fall and land during the first
// ~20 000 steps, so the neighbour list is rebuilt often.
ss::Scene falling_scene(int seed) {
  return ss::parse_scene("[bed]\nlength_mm = 10\nthickness_mm = 2\nseed = " + std::to_string(seed) + "\n",
                         "determinism");
}

// A world of scene s, its bed deposited and run `steps` steps: the start of the state-file tests.
std::unique_ptr<ss::World> fallen_world(const ss::Scene& s, int steps) {
  auto w = std::make_unique<ss::World>(s);
  ss::deposit_bed(*w);
  w->init();
  w->run(static_cast<uint64_t>(steps));
  return w;
}

TEST(Determinism, SameSceneAndSeedGiveBitwiseIdenticalStates) {
  ss::World a(falling_scene(7)), b(falling_scene(7)), c(falling_scene(8));
  for (ss::World* w : {&a, &b, &c}) {
    ss::deposit_bed(*w);
    w->init();
  }
  ASSERT_TRUE(same_state(a.grains, b.grains));
  const uint64_t builds0 = a.neighbors.builds;
  for (int k = 0; k < 10; ++k) {
    a.run(1000);
    b.run(1000);
    c.run(1000);
    ASSERT_TRUE(same_state(a.grains, b.grains)) << "after " << a.grains.step << " steps";
  }
  EXPECT_GT(a.neighbors.builds - builds0, 3u) << "the run should include neighbour-list rebuilds";
  EXPECT_EQ(a.neighbors.builds, b.neighbors.builds);
  EXPECT_FALSE(same_state(a.grains, c.grains)) << "another seed should give another bed";
}

// Under both dashpot choices: the predicted one's kicks are scratch of the step, derived from the
// saved forces, not state.
class SavedState : public ::testing::TestWithParam<ss::DashpotVelocity> {};

// `bytes`: the state file's.
void expect_saved_state_continues_bitwise(const ss::Scene& s, std::string& bytes, int steps = 6000) {
  const auto fallen = fallen_world(s, steps);  // 6000: grains still falling
  ss::World& a = *fallen;
  const std::string file = temp_path("continue");
  ss::save_state(a, file, {{"kind", "test"}});
  {
    std::ifstream in(file, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ss::World b(s);
  ss::load_state(b, file);
  std::remove(file.c_str());
  ASSERT_TRUE(same_state(a.grains, b.grains));
  const uint64_t builds_a = a.neighbors.builds, builds_b = b.neighbors.builds;
  for (int k = 0; k < 20; ++k) {
    a.run(250);
    b.run(250);
    ASSERT_TRUE(same_state(a.grains, b.grains)) << "after " << a.grains.step << " steps";
  }
  EXPECT_GT(a.neighbors.builds - builds_a, 3u) << "the continuation should include neighbour-list rebuilds";
  EXPECT_EQ(a.neighbors.builds - builds_a, b.neighbors.builds - builds_b);
  // the lists and their histories too
  ASSERT_EQ(a.neighbors.j, b.neighbors.j);
  ASSERT_EQ(a.neighbors.start, b.neighbors.start);
  size_t rolling = 0;
  for (size_t k = 0; k < a.neighbors.hist.size(); ++k) {
    const auto &ha = a.neighbors.hist[k], &hb = b.neighbors.hist[k];
    EXPECT_TRUE(ha.sx == hb.sx && ha.sy == hb.sy && ha.sr == hb.sr && ha.touching == hb.touching) << "history " << k;
    rolling += ha.sr != 0.0;
  }
  if (s.contact.rolling_friction > 0.0) EXPECT_GT(rolling, 10u) << "the rolling springs should be stretched";
  else EXPECT_EQ(rolling, 0u);
}

TEST_P(SavedState, ContinuesBitwiseLikeOneNeverSaved) {
  ss::Scene s = falling_scene(5);
  s.contact.dashpot_velocity = GetParam();
  std::string bytes;
  expect_saved_state_continues_bitwise(s, bytes);
  // the history records keep their layout: no ROLL section without rolling resistance
  EXPECT_EQ(bytes.find("ROLL"), std::string::npos);
}

// With rolling resistance the rolling springs are state too: they go in the ROLL section, and the
// continuation is still bitwise that of the run never saved.
TEST_P(SavedState, ContinuesBitwiseWithRollingResistance) {
  ss::Scene s = falling_scene(5);
  s.contact.dashpot_velocity = GetParam();
  s.contact.rolling_friction = 0.2;
  std::string bytes;
  expect_saved_state_continues_bitwise(s, bytes, 20000);  // the first grains have landed
  EXPECT_NE(bytes.find("ROLL"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Determinism, SavedState,
                         ::testing::Values(ss::DashpotVelocity::HalfStep, ss::DashpotVelocity::Predicted));

// A state file holding one section twice is refused: a second grain section could change the
// grain count the histories before it were checked against.
TEST(Determinism, StateWithASectionTwiceIsRefused) {
  const ss::Scene s = falling_scene(5);
  const auto fallen = fallen_world(s, 200);
  ss::World& a = *fallen;
  const std::string file = temp_path("twice");
  ss::save_state(a, file, {{"kind", "test"}});
  std::ifstream in(file, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::remove(file.c_str());
  ss::World b(s);
  ASSERT_NO_THROW(ss::load_state_bytes(b, bytes, "ok.state"));
  // the layout: 24-byte header + JSON, then sections of tag, length, payload, checksum
  uint32_t hlen;
  std::memcpy(&hlen, bytes.data() + 20, 4);
  const size_t first = 24 + hlen;
  ASSERT_EQ(bytes.substr(first, 4), "GRNS");
  uint64_t len;
  std::memcpy(&len, bytes.data() + first + 4, 8);
  const std::string section = bytes.substr(first, 12 + len + 8);
  const std::string twice = bytes.substr(0, first) + section + bytes.substr(first);
  ss::World c(s);
  try {
    ss::load_state_bytes(c, twice, "twice.state");
    FAIL() << "a state with GRNS twice was loaded";
  } catch (const ss::StateFileError& e) {
    EXPECT_NE(std::string(e.what()).find("twice.state: section GRNS appears twice"), std::string::npos) << e.what();
  }
}

// Two processes saving one path at once (two runs caching the same bed) both succeed, and the
// file left is a whole state. With one shared temporary name, one process's rename took the file
// away from under the other ("rename failed") or truncated it mid-write.
TEST(Determinism, TwoProcessesSavingOnePathAtOnceBothSucceed) {
  const ss::Scene s = falling_scene(5);
  const auto fallen = fallen_world(s, 200);
  ss::World& a = *fallen;
  const std::string file = temp_path("two_writers");
  pid_t kids[2];
  for (pid_t& k : kids) {
    k = ::fork();
    ASSERT_GE(k, 0);
    if (k == 0) {
      int failed = 0;
      for (int i = 0; i < 40; ++i) {
        try {
          ss::save_state(a, file, {{"kind", "test"}});
        } catch (const ss::StateWriteError&) {
          ++failed;
        }
      }
      ::_exit(failed == 0 ? 0 : 1);
    }
  }
  for (pid_t k : kids) {
    int status = 0;
    ASSERT_EQ(::waitpid(k, &status, 0), k);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "a writer failed to save " << file;
  }
  ss::World b(s);
  ASSERT_NO_THROW(ss::load_state(b, file));
  std::remove(file.c_str());
  EXPECT_TRUE(same_state(a.grains, b.grains));
}

// ------------------------------------------------------------------ neighbour list

TEST(Neighbors, EveryTouchingPairIsInTheListWithAHistory) {
  ss::World w(falling_scene(2));
  ss::deposit_bed(w);
  w.init();
  const uint64_t builds0 = w.neighbors.builds;
  const auto& g = w.grains;
  const auto& nl = w.neighbors;
  size_t checked = 0;
  for (int step = 0; step < 20000; ++step) {
    w.step();
    if (step % 10 != 0) continue;
    for (uint32_t i = 0; i < g.size(); ++i)
      for (uint32_t j = i + 1; j < g.size(); ++j) {
        if (g.fixed[i] && g.fixed[j]) continue;
        const double dx = g.x[i] - g.x[j], dy = g.y[i] - g.y[j], rs = g.r[i] + g.r[j];
        if (dx * dx + dy * dy >= rs * rs) continue;
        ++checked;
        const auto b = nl.j.begin() + nl.start[i], e = nl.j.begin() + nl.start[i + 1];
        const auto it = std::lower_bound(b, e, j);
        ASSERT_TRUE(it != e && *it == j) << "touching pair (" << i << ", " << j << ") missing at step " << g.step;
        ASSERT_TRUE(nl.hist[static_cast<size_t>(it - nl.j.begin())].touching)
            << "pair (" << i << ", " << j << ") has no history at step " << g.step;
      }
  }
  EXPECT_GT(w.neighbors.builds - builds0, 5u);
  EXPECT_GT(checked, 1000u);
}

// Histories of the contacts of a block held by friction on an incline (its tangential springs
// carry the downhill pull of gravity: a sheared contact) must survive neighbour-list rebuilds.
// The rebuilds are triggered by an unrelated grain falling freely far away, and forced once.
TEST(Neighbors, ShearedContactKeepsItsHistoryAcrossRebuilds) {
  ss::Scene s = hand_scene(0.5, 0.8, 1.0);
  ss::World w(s);
  w.walls = false;
  const double R = 0.5 * kD, beta = 30.0 * kPi / 180.0;
  const Row row = add_row(w, 0.0, 0.0, 60, 0.5 * kD, 0.1 * kD, beta);
  const uint32_t block = w.grains.add(row.seat_x(20, R), row.seat_y(20, R), R, w.areal_density(), false);
  w.grains.inv_I[block] = 0.0;  // cannot roll: held by friction alone
  const uint32_t faller = w.grains.add(0.0, 0.1, R, w.areal_density(), false);
  w.init();
  w.run(5000);  // the block settles in its seat
  auto block_springs = [&] {
    std::vector<std::pair<uint64_t, ss::PairHistory>> out;
    const auto& nl = w.neighbors;
    for (uint32_t i : nl.rows)
      for (uint32_t k = nl.start[i]; k < nl.start[i + 1]; ++k)
        if ((i == block || nl.j[k] == block) && nl.hist[k].touching)
          out.emplace_back((uint64_t(i) << 32) | nl.j[k], nl.hist[k]);
    return out;
  };
  const auto before = block_springs();
  ASSERT_FALSE(before.empty());
  double smax = 0;
  for (const auto& [key, h] : before) smax = std::max(smax, std::hypot(h.sx, h.sy));
  // the springs hold m g sin(beta): |s| ~ m g sin(beta) / k_T, far from zero
  const double m = w.grains.m[block];
  ASSERT_GT(smax, 0.3 * m * w.gravity() * std::sin(beta) / (s.contact.kt_over_kn * s.contact.kn_N_per_m));
  const uint64_t builds0 = w.neighbors.builds;
  const double x0 = w.grains.x[block], y0 = w.grains.y[block];
  w.run(4000);
  EXPECT_GT(w.neighbors.builds - builds0, 3u) << "the falling grain should trigger rebuilds";
  EXPECT_LT(w.grains.y[faller], 0.1);
  auto same_springs = [&](const char* when, double rel) {
    const auto now = block_springs();
    ASSERT_EQ(now.size(), before.size()) << when;
    for (size_t k = 0; k < now.size(); ++k) {
      EXPECT_EQ(now[k].first, before[k].first) << when;
      EXPECT_NEAR(now[k].second.sx, before[k].second.sx, rel * smax) << when;
      EXPECT_NEAR(now[k].second.sy, before[k].second.sy, rel * smax) << when;
    }
  };
  same_springs("after natural rebuilds", 1e-6);
  EXPECT_LT(std::hypot(w.grains.x[block] - x0, w.grains.y[block] - y0), 1e-6 * kD) << "the block slipped";
  // a forced rebuild moves nothing: histories bitwise equal
  const auto pre = block_springs();
  w.neighbors.update(w.grains, w.region, true);
  const auto post = block_springs();
  ASSERT_EQ(pre.size(), post.size());
  for (size_t k = 0; k < pre.size(); ++k) {
    EXPECT_EQ(pre[k].first, post[k].first);
    EXPECT_TRUE(pre[k].second.sx == post[k].second.sx && pre[k].second.sy == post[k].second.sy);
  }
}

// ------------------------------------------------------------------ blow-ups

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Keeps the address space of this process below its current size + 2 GiB while alive, so that a
// runaway allocation fails fast instead of eating the machine's memory.
struct AddressSpaceGuard {
  rlimit saved{};
  bool ok = false;
  AddressSpaceGuard() {
    std::ifstream statm("/proc/self/statm");
    unsigned long pages = 0;
    if (!(statm >> pages) || getrlimit(RLIMIT_AS, &saved) != 0) return;
    rlimit lim = saved;
    const rlim_t want = static_cast<rlim_t>(pages) * static_cast<rlim_t>(sysconf(_SC_PAGESIZE)) + (rlim_t(2) << 30);
    if (saved.rlim_cur != RLIM_INFINITY && saved.rlim_cur < want) return;
    lim.rlim_cur = want;
    ok = setrlimit(RLIMIT_AS, &lim) == 0;
  }
  ~AddressSpaceGuard() {
    if (ok) setrlimit(RLIMIT_AS, &saved);
  }
};

TEST(BlowUp, OverlapBeyondTheLimitRaisesErrorNamingGrainsAndStep) {
  ss::Scene s = hand_scene(0.5, 0.8);
  ss::World w(s);
  w.walls = false;
  w.set_gravity(0.0);
  const double R = 0.5 * kD;
  w.grains.add(0.0, 0.0, R, w.areal_density(), false);
  w.grains.add(1.8 * R, 0.0, R, w.areal_density(), false);  // overlap 0.1 d, below the limit
  w.grains.add(10 * kD, 0.0, R, w.areal_density(), false);
  w.grains.add(10 * kD + R, 0.0, R, w.areal_density(), false);  // overlap d/2 (limit 0.2 d)
  w.init();
  try {
    w.step();
    FAIL() << "no SimulationError";
  } catch (const ss::SimulationError& e) {
    const std::string m = e.what();
    EXPECT_TRUE(contains(m, "step 1")) << m;
    EXPECT_TRUE(contains(m, "grains 2 and 3")) << m;
    EXPECT_TRUE(contains(m, "overlap")) << m;
  }
}

// A NaN velocity: caught in the very step it would move the grain (the per-step displacement
// check in World::step), naming the grain, before any neighbour-list rebuild could cast the NaN
// position to a cell index.
TEST(BlowUp, NonFiniteStateRaisesErrorNamingTheGrain) {
  ss::World w(falling_scene(1));
  ss::deposit_bed(w);
  const uint32_t lone = w.grains.add(5e-3, 20e-3, 0.25e-3, w.areal_density(), false);
  w.init();
  w.run(100);
  w.grains.vx[lone] = std::nan("");
  w.grains.vy[40] = 10.0;  // a grain flying up fast: the list is rebuilt while the NaN is there
  const uint64_t builds0 = w.neighbors.builds;
  AddressSpaceGuard guard;
  try {
    w.run(100);
    FAIL() << "no SimulationError";
  } catch (const ss::SimulationError& e) {
    EXPECT_EQ(w.neighbors.builds, builds0) << "caught before the list was rebuilt around a NaN";
    const std::string m = e.what();
    EXPECT_TRUE(contains(m, "grain " + std::to_string(lone))) << m;
    EXPECT_TRUE(contains(m, "step " + std::to_string(w.grains.step))) << m;
    EXPECT_TRUE(contains(m, "nan")) << m;
  }
}

// dt far beyond stability on a settled bed: overlaps grow by ~an order of magnitude per step and
// the run stops with a SimulationError naming the step and grains. The last good state (kept
// every backup_interval() steps) is swapped back in, equal to the state recorded at that step, and
// once written and reloaded it continues bitwise like a run that never blew up.
void blow_up_and_restore(double dt_over_tc) {
  auto w = load_settled_bed();
  const double dt = w->dt();
  while (w->grains.step % w->backup_interval() != 0) w->step();
  const ss::GrainState good = w->grains;
  w->set_dt(dt_over_tc * w->tc_min());
  {
    AddressSpaceGuard guard;
    try {
      w->run(200);
      ADD_FAILURE() << "no SimulationError with dt = " << dt_over_tc << " t_c";
    } catch (const ss::SimulationError& e) {
      const std::string m = e.what();
      EXPECT_TRUE(contains(m, "step " + std::to_string(w->grains.step))) << m;
      EXPECT_TRUE(contains(m, "grain")) << m;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "dt = " << dt_over_tc << " t_c: a " << typeid(e).name() << " (\"" << e.what()
             << "\") escaped instead of a SimulationError, at step " << w->grains.step;
    }
  }
  ASSERT_TRUE(w->restore_last_good());
  EXPECT_TRUE(same_state(w->grains, good));
  EXPECT_FALSE(w->restore_last_good()) << "only one backup";
  const std::string file = temp_path("restored");
  ss::save_state(*w, file, {{"kind", "last good"}});
  ss::World b(w->scene());
  ss::load_state(b, file);
  std::remove(file.c_str());
  EXPECT_EQ(b.dt(), dt);
  auto ref = load_settled_bed();
  while (ref->grains.step < good.step) ref->step();
  ASSERT_TRUE(same_state(ref->grains, good));
  ref->run(500);
  b.run(500);
  EXPECT_TRUE(same_state(ref->grains, b.grains));
}

TEST(BlowUp, LargeTimeStepIsCaughtAndLastGoodStateRestored) { blow_up_and_restore(2.0); }

// An absurd dt (1000 t_c): grains move metres in one step.
TEST(BlowUp, AbsurdTimeStepIsCaughtAndLastGoodStateRestored) { blow_up_and_restore(1000.0); }

// On a bed much longer than its active window a backup (a copy of the whole bed) is taken less
// often, in proportion, so that its cost per step stays that of the window; a blow-up then brings
// back the state of the last multiple of backup_interval(), not of kBackupInterval.
TEST(BlowUp, BackupsAreRarerOnABedMuchLongerThanItsWindow) {
  auto w = load_settled_bed();
  EXPECT_EQ(w->backup_interval(), ss::World::kBackupInterval) << "every grain active";
  double xmin = 1e300, xmax = -1e300;
  for (size_t i = 0; i < w->grains.size(); ++i) {
    xmin = std::min(xmin, w->grains.x[i]);
    xmax = std::max(xmax, w->grains.x[i]);
  }
  w->region = ss::ActiveRegion{xmin, xmin + 0.04 * (xmax - xmin)};
  w->neighbors.update(w->grains, w->region, true);
  const uint64_t n = w->grains.size(), a = w->grains.active_list.size();
  ASSERT_GT(a, 0u);
  const uint64_t every = w->backup_interval();
  EXPECT_EQ(every, ss::World::kBackupInterval * std::max<uint64_t>(1, n / (ss::World::kBackupActiveShare * a)));
  ASSERT_GE(every, 2 * ss::World::kBackupInterval) << n << " grains, " << a << " active";
  while (w->grains.step % every != 0) w->step();
  const ss::GrainState good = w->grains;
  // past the next multiple of kBackupInterval, which is not one of `every`: no backup there
  while (w->grains.step % ss::World::kBackupInterval != 0 || w->grains.step % every == 0) w->step();
  w->run(32);
  w->set_dt(2.0 * w->tc_min());
  EXPECT_THROW(w->run(200), ss::SimulationError);
  ASSERT_TRUE(w->restore_last_good());
  EXPECT_TRUE(same_state(w->grains, good)) << "restored step " << w->grains.step << ", backup at " << good.step;
}

// ------------------------------------------------------------------ energy budget

// No damping (e = 1) and no friction: kinetic + elastic + gravitational energy is conserved
// (velocity Verlet: bounded O(dt^2) oscillation, no drift). A few grains in a closed box of fixed
// grains (3 mm x 3 mm inside), dt = t_c/50, 200 000 steps (0.1 s), hundreds of collisions.
TEST(Energy, BudgetIsConservedWithoutDampingAndFriction) {
  ss::Scene s = hand_scene(1.0, 0.0, 1.0);
  ss::World w(s);
  w.walls = false;
  const double R = 0.5 * kD, rf = 0.5 * kD, side = 3e-3 + 2 * rf, pitch = 0.5 * rf;
  const int n = static_cast<int>(std::round(side / pitch));
  for (int k = 0; k < n; ++k) {
    const double t = k * pitch;
    w.grains.add(t, 0.0, rf, w.areal_density(), true);
    w.grains.add(side, t, rf, w.areal_density(), true);
    w.grains.add(side - t, side, rf, w.areal_density(), true);
    w.grains.add(0.0, side - t, rf, w.areal_density(), true);
  }
  const double vx[] = {0.21, -0.15, 0.09, -0.24, 0.18}, vy[] = {0.06, 0.18, -0.21, -0.03, 0.12};
  std::vector<uint32_t> mob;
  for (int k = 0; k < 5; ++k) {
    const uint32_t i = w.grains.add(rf + 0.3e-3 + 0.55e-3 * k, rf + 0.4e-3 + 0.45e-3 * k, R, w.areal_density(), false);
    w.grains.vx[i] = vx[k];
    w.grains.vy[i] = vy[k];
    mob.push_back(i);
  }
  const double meff = 0.5 * mass_of(w, R);
  w.set_dt(ss::collision_time(s.contact, meff) / 50.0);
  w.init();
  const double e0 = w.energy().total();
  // energy above the ground state (every grain resting on the floor grains' tops)
  double ground = 0;
  for (uint32_t i : mob) ground += w.grains.m[i] * w.gravity() * (rf + w.grains.r[i]);
  const double scale = e0 - ground;
  ASSERT_GT(scale, 0);
  double drift = 0;
  uint64_t prev = 0, collisions = 0;
  for (int step = 0; step < 200000; ++step) {
    w.step();
    if (w.last_stats.contacts > prev) collisions += w.last_stats.contacts - prev;
    prev = w.last_stats.contacts;
    if (step % 10 == 0) drift = std::max(drift, std::fabs(w.energy().total() - e0));
  }
  EXPECT_GT(collisions, 100u);
  EXPECT_LT(drift / scale, 1e-3) << "largest energy deviation " << drift << " J of " << scale << " J";
  // every grain still inside the box
  for (uint32_t i : mob) {
    EXPECT_GT(w.grains.x[i], 0.0);
    EXPECT_LT(w.grains.x[i], side);
    EXPECT_GT(w.grains.y[i], 0.0);
    EXPECT_LT(w.grains.y[i], side);
  }
}

}  // namespace
