// run.threads (World::set_threads): the force loop and the integration on several threads give
// the very same bits as one thread, over runs with neighbour-list rebuilds, contacts opening and
// closing, side walls, and an active window that leaves some grains frozen.
#include "dem_fixtures.h"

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

TEST(Threads, SceneKeyAndClamp) {
  ss::World w(threads_scene(1, 2));
  EXPECT_EQ(w.threads(), 2);
  w.set_threads(0);
  EXPECT_EQ(w.threads(), 1);
}

}  // namespace
