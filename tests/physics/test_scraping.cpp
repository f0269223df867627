// The scraping test (physics/analysis/scraping.h): the count on grains placed by hand, whose
// fates are known, and a short fixed-mode run of the small slider scene, whose shares must add up,
// survive a checkpoint, and be absent from runs of the other modes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dem_fixtures.h"
#include "physics/analysis/scraping.h"
#include "physics/experiment/experiment.h"

namespace {

using ss::ScrapeFate;

TEST(Scraping, AGrainsFateIsWhereItEndsAgainstTheCornerAndTheBottomLine) {
  // corner at x = 10, bottom line at y = 0
  EXPECT_EQ(ss::scrape_fate(10.0, -5.0, 10.0, 0.0), ScrapeFate::Heap);  // level with the corner: ahead
  EXPECT_EQ(ss::scrape_fate(12.0, 3.0, 10.0, 0.0), ScrapeFate::Heap);
  EXPECT_EQ(ss::scrape_fate(9.0, -0.1, 10.0, 0.0), ScrapeFate::Under);
  EXPECT_EQ(ss::scrape_fate(9.0, 0.0, 10.0, 0.0), ScrapeFate::Other);  // on the line: not under it
  EXPECT_EQ(ss::scrape_fate(-3.0, 2.0, 10.0, 0.0), ScrapeFate::Other);
}

// Nine grains by hand: the corner sweeps x from 0 to 10 with the bottom line at y = 0. Three are
// scraped (radii 1, 2 and 1: areas pi, 4 pi, pi) and end in the heap, under and over; the others
// are not scraped: one starts ahead of where the corner ends, one exactly there, one below the
// line, one behind the corner, one is a floor grain.
TEST(Scraping, TheCountOnKnownStartsAndEndsGivesTheKnownShares) {
  //                             0     1     2     3     4     5     6     7     8
  const std::vector<double> x0 = {1.0, 2.0, 3.0, 12.0, 5.0, -1.0, 4.0, 10.0, 6.0};
  const std::vector<double> y0 = {0.5, 0.2, 0.3, 1.0, -0.1, 1.0, 1.0, 1.0, 0.1};
  const std::vector<double> r = {1.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.5};
  const std::vector<uint8_t> fixed = {0, 0, 0, 0, 0, 0, 1, 0, 0};
  const auto cand = ss::scrape_candidates(x0, y0, r, fixed, 0.0, 0.0);
  std::vector<uint32_t> ids;
  for (const auto& c : cand) ids.push_back(c.id);
  EXPECT_EQ(ids, (std::vector<uint32_t>{0, 1, 2, 3, 7, 8}));
  //                             heap under over  -     -     -     -     -    heap (at the corner)
  const std::vector<double> x1 = {11.0, 5.0, 4.0, 20.0, 5.0, -1.0, 4.0, 30.0, 10.0};
  const std::vector<double> y1 = {1.0, -0.5, 2.0, 1.0, -0.1, 1.0, 1.0, 1.0, 0.0};
  const ss::ScrapeCount c = ss::count_scraping(cand, x1, y1, 10.0, 0.0);
  EXPECT_EQ(c.scraped, 4u);
  EXPECT_EQ(c.heap, 2u);
  EXPECT_EQ(c.under, 1u);
  EXPECT_EQ(c.other, 1u);
  const double pi = M_PI, total = pi * (1 + 4 + 1 + 0.25);
  EXPECT_DOUBLE_EQ(c.scraped_m2, total);
  EXPECT_DOUBLE_EQ(c.efficiency(), pi * 1.25 / total);  // by area, not by number (2 of 4)
  EXPECT_DOUBLE_EQ(c.under_share(), 4 * pi / total);
  EXPECT_DOUBLE_EQ(c.other_share(), pi / total);
  EXPECT_DOUBLE_EQ(c.efficiency() + c.under_share() + c.other_share(), 1.0);

  // nothing scraped: no share at all, not 0
  const ss::ScrapeCount none = ss::count_scraping(cand, x1, y1, 0.5, 0.0);
  EXPECT_EQ(none.scraped, 0u);
  EXPECT_TRUE(std::isnan(none.efficiency()));
  // an end state with fewer grains than the start names the grain
  EXPECT_THROW(ss::count_scraping(cand, {1.0}, {1.0}, 10.0, 0.0), std::invalid_argument);
}

ss::Scene scrape_scene(std::vector<std::string> set) {
  set.insert(set.begin(), {"slider.mode=fixed", "slider.fixed_depth_mm=0.5", "run.distance_mm=3"});
  return ss::parse_scene(ss_test::kSmallSliderScene, "scraping_test", set);
}

double num(const nlohmann::json& j, const char* key) {
  EXPECT_TRUE(j.contains(key) && j[key].is_number()) << key << " in " << j.dump();
  return j.value(key, std::nan(""));
}

// A plough one grain diameter deep, 3 mm of drive: it scrapes grains, most end ahead of it, the
// shares add up to one, the forces are those of a plough (drag against the motion) and a resumed
// run counts the same.
TEST(Scraping, AFixedRunReportsSharesThatAddUpAndSurviveACheckpoint) {
  ss::Experiment ex(scrape_scene({}));
  ex.prepare(ss_test::cached_bed_options(), nullptr);
  const ss::ExperimentResult r = ex.run(nullptr);
  const nlohmann::json& j = r.summary;
  const double eff = num(j, "scraping_efficiency"), under = num(j, "scraping_under_share"),
               other = num(j, "scraping_other_share");
  EXPECT_GE(eff, 0.0);
  EXPECT_LE(eff, 1.0);
  EXPECT_GT(eff, 0.3) << "a 45 deg plough keeps a good part of what it scrapes";
  EXPECT_NEAR(eff + under + other, 1.0, 1e-12);
  const auto scraped = j.at("scraping_scraped_grains").get<uint64_t>();
  EXPECT_GE(scraped, 5u);
  EXPECT_EQ(j.at("scraping_heap_grains").get<uint64_t>() + j.at("scraping_under_grains").get<uint64_t>() +
                j.at("scraping_other_grains").get<uint64_t>(),
            scraped);
  // the stretch is the corner's travel, the bottom line one depth below the surface
  EXPECT_NEAR(num(j, "scraping_stretch_mm"), num(j, "distance_mm"), 0.05);
  EXPECT_GT(num(j, "scraping_drag_N"), 0.0);
  EXPECT_GT(num(j, "scraping_heap_weight_N"), 0.0);
  EXPECT_GT(num(j, "scraping_spatula_drag_N"), 0.0);
  EXPECT_DOUBLE_EQ(num(j, "scraping_drag_over_heap_weight"),
                   num(j, "scraping_drag_N") / num(j, "scraping_heap_weight_N"));
  EXPECT_DOUBLE_EQ(num(j, "scraping_lift_over_heap_weight"),
                   num(j, "scraping_lift_N") / num(j, "scraping_heap_weight_N"));
  EXPECT_GT(j.at("scraping_force_samples").get<uint64_t>(), 1000u);

  // stopped half way, checkpointed and resumed: the same count and means to the last bit
  ss::Experiment half(scrape_scene({}));
  half.prepare(ss_test::cached_bed_options(), nullptr);
  half.set_stop_at_step(r.summary.at("steps").get<uint64_t>() * 3 / 4);  // inside the averaged half
  (void)half.run(nullptr);
  ASSERT_TRUE(half.interrupted());
  const std::string cp = ss_test::temp_path("scraping-checkpoint");
  half.save_checkpoint(cp, {});
  auto resumed = ss::Experiment::resume(scrape_scene({}), cp);
  const ss::ExperimentResult q = resumed->run(nullptr);
  std::remove(cp.c_str());
  for (const auto& [k, v] : j.items()) {
    if (k.rfind("scraping_", 0) != 0) continue;
    EXPECT_EQ(q.summary.at(k), v) << k;
  }
}

// The other modes measure no scraping: their summary.json has no scraping key.
TEST(Scraping, OnlyFixedRunsReportIt) {
  ss::Experiment ex(ss::parse_scene(ss_test::kSmallSliderScene, "scraping_test", {"run.distance_mm=0.5"}));
  ex.prepare(ss_test::cached_bed_options(), nullptr);
  const ss::ExperimentResult r = ex.run(nullptr);
  for (const auto& [k, v] : r.summary.items()) {
    EXPECT_NE(k.rfind("scraping", 0), 0u) << k;
  }
}

}  // namespace
