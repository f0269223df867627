// run.threads (World::set_threads): the force loop and the integration on several threads give
// the very same bits as one thread, over runs with neighbour-list rebuilds, contacts opening and
// closing, side walls, and an active window that leaves some grains frozen.
#include "dem_fixtures.h"

#include <algorithm>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace {

using namespace ss_test;

ss::Scene threads_scene(int seed, int threads, bool predicted = false, double mur = 0.0) {
  ss::Scene s = ss::parse_scene(
      "[bed]\nlength_mm = 12\nthickness_mm = 2\nseed = " + std::to_string(seed) + "\n[run]\nthreads = " +
          std::to_string(threads) + "\n" + (predicted ? "[contact]\ndashpot_velocity = \"predicted\"\n" : ""),
      "threads");
  s.contact.rolling_friction = mur;
  return s;
}

::testing::AssertionResult same_lists(const ss::World& a, const ss::World& b) {
  if (a.neighbors.j != b.neighbors.j || a.neighbors.start != b.neighbors.start)
    return ::testing::AssertionFailure() << "neighbour lists differ";
  for (size_t k = 0; k < a.neighbors.hist.size(); ++k) {
    const ss::PairHistory ha = a.neighbors.hist[k], hb = b.neighbors.hist[k];
    if (!(ha.sx == hb.sx && ha.sy == hb.sy && ha.eta_n == hb.eta_n && ha.sr == hb.sr && ha.touching == hb.touching))
      return ::testing::AssertionFailure() << "history " << k << " differs";
  }
  const ss::ForceStats &sa = a.last_stats, &sb = b.last_stats;
  if (sa.contacts != sb.contacts || sa.max_overlap_m != sb.max_overlap_m || sa.max_i != sb.max_i ||
      sa.max_j != sb.max_j)
    return ::testing::AssertionFailure() << "force statistics differ";
  return ::testing::AssertionSuccess();
}

// Worlds with 1, 2 and 3 threads from the same deposit, compared every `chunk` steps.
void expect_same_for_any_thread_count(bool window, bool predicted = false, double mur = 0.0) {
  std::vector<std::unique_ptr<ss::World>> w;
  for (int threads : {1, 2, 3}) {
    w.push_back(std::make_unique<ss::World>(threads_scene(6, threads, predicted, mur)));
    ASSERT_EQ(w.back()->threads(), threads);
    ss::deposit_bed(*w.back());
    if (window) w.back()->region = ss::ActiveRegion{3e-3, 8e-3};
    w.back()->init();
  }
  const uint64_t builds0 = w[0]->neighbors.builds;
  for (int c = 0; c < 10; ++c) {
    for (auto& x : w) x->run(1500);
    for (size_t k = 1; k < w.size(); ++k) {
      ASSERT_TRUE(same_state(w[0]->grains, w[k]->grains))
          << w[k]->threads() << " threads, after " << w[0]->grains.step << " steps";
      ASSERT_TRUE(same_lists(*w[0], *w[k])) << w[k]->threads() << " threads, after " << w[0]->grains.step << " steps";
    }
  }
  EXPECT_GT(w[0]->neighbors.builds - builds0, 3u) << "the run should include neighbour-list rebuilds";
  EXPECT_GT(w[0]->last_stats.contacts, window ? 5u : 20u) << "the run should have grains in contact";
  if (window) {
    size_t frozen = 0;
    for (size_t i = 0; i < w[0]->grains.size(); ++i) frozen += !w[0]->grains.fixed[i] && !w[0]->grains.active[i];
    EXPECT_GT(frozen, 20u) << "the window should leave grains frozen";
    EXPECT_GT(w[0]->grains.active_runs.size(), 4u) << "the active grains should form several index runs";
  }
}

TEST(Threads, AnyThreadCountGivesTheSameBits) { expect_same_for_any_thread_count(false); }

TEST(Threads, AnyThreadCountGivesTheSameBitsInAWindow) { expect_same_for_any_thread_count(true); }

TEST(Threads, AnyThreadCountGivesTheSameBitsWithThePredictedDashpot) { expect_same_for_any_thread_count(true, true); }

// With rolling resistance, whose torque the threaded path adds per entry with the rest of the
// pair's torque: the serial scatter must sum it the same way.
TEST(Threads, AnyThreadCountGivesTheSameBitsWithRollingResistance) { expect_same_for_any_thread_count(true, false, 0.2); }

// OpenMP may grant fewer threads than run.threads asks (OMP_THREAD_LIMIT=1, OMP_DYNAMIC=true, or a
// nested region, as here: the world steps inside an active parallel region with one active level
// allowed, so each of its regions gets a team of one). Every part of each loop must still be done,
// with the very bits of a full team, and a warning says so once.
TEST(Threads, ASmallerTeamThanAskedDoesAllTheWorkWithTheSameBits) {
#ifdef _OPENMP
  std::vector<std::unique_ptr<ss::World>> w;
  for (int threads : {1, 3}) {
    w.push_back(std::make_unique<ss::World>(threads_scene(7, threads)));
    ss::deposit_bed(*w.back());
    w.back()->init();
  }
  const int levels = omp_get_max_active_levels();
  omp_set_max_active_levels(1);
  testing::internal::CaptureStderr();
  for (int c = 0; c < 8; ++c) {
    w[0]->run(2000);
    int team = 0;
#pragma omp parallel num_threads(2)
    {
#pragma omp single
      {
        w[1]->run(2000);  // its regions are nested: a team of one each
#pragma omp parallel num_threads(3)
        team = omp_get_num_threads();
      }
    }
    ASSERT_EQ(team, 1) << "the nested region was expected to get a team of one";
    ASSERT_TRUE(same_state(w[0]->grains, w[1]->grains)) << "after " << w[0]->grains.step << " steps";
    ASSERT_TRUE(same_lists(*w[0], *w[1])) << "after " << w[0]->grains.step << " steps";
  }
  const std::string err = testing::internal::GetCapturedStderr();
  omp_set_max_active_levels(levels);
  EXPECT_NE(err.find("OpenMP grants 1 of the run.threads = 3 threads asked"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one warning, once:\n" << err;
  EXPECT_GT(w[0]->last_stats.contacts, 20u) << "the run should have grains in contact";
#else
  GTEST_SKIP() << "built without OpenMP";
#endif
}

TEST(Threads, SceneKeyAndClamp) {
  ss::World w(threads_scene(1, 2));
  EXPECT_EQ(w.threads(), 2);
  w.set_threads(0);
  EXPECT_EQ(w.threads(), 1);
}

}  // namespace
