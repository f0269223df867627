// The hard cases (docs/hard_cases.md), each on a tiny, soft bed (k_N = 100 N/m, a tenth of the paper's: the
// overlaps it gives are ten times the paper's, so the bounds asserted here are conservative) and a
// short track: a heavy slider, an overhanging spatula, extreme push points, a fast drive, a bed
// three grains thick, a dropped slider, a time step just under the refusal limit, and grains
// pressed between the slider and the floor. Each either runs with bounded overlaps and a closed
// energy balance (physics/analysis/energy.h) or stops with a clear message; never a NaN. The documented
// runs at the paper's k_N are in docs/hard_cases.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "dem_fixtures.h"
#include "physics/analysis/energy.h"
#include "physics/experiment/experiment.h"

namespace {

// The small slider scene of dem_fixtures.h: the bed of test_slider.cpp, l = 8 mm at 25 Pa, a 2 mm
// track, the energy account on.
const char* const kScene = ss_test::kSmallSliderScene;

using ss_test::cached_bed_options;

struct Outcome {
  ss::ExperimentResult res;
  ss::EnergyReport energy;
  double max_overlap_d = 0;
};

Outcome run_case(const std::vector<std::string>& set) {
  ss::Experiment ex(ss::parse_scene(kScene, "hard_case", set));
  ex.prepare(cached_bed_options(), nullptr);
  Outcome o;
  o.res = ex.run(nullptr);
  o.energy = ex.energy_account()->report(ex.world(), &ex.slider());
  o.max_overlap_d = ex.max_overlap_m() / 0.5e-3;
  return o;
}

// Every signal finite, overlaps below `overlap_d`, the energy balance closed: the residual the
// states give as dissipated is non-negative, and equals the dissipation tallied per contact plus
// the window's loss within `tol` of the energy put in.
void expect_sound(const Outcome& o, double overlap_d, double tol) {
  ASSERT_FALSE(o.res.signals.empty());
  for (const auto& r : o.res.signals) {
    ASSERT_TRUE(std::isfinite(r.y_minus_y0_m) && std::isfinite(r.theta_rad) && std::isfinite(r.pull_force_N) &&
                std::isfinite(r.max_overlap_over_d))
        << "non-finite signal at x = " << r.x_m * 1e3 << " mm";
  }
  for (double v : o.res.topography.v) ASSERT_TRUE(std::isfinite(v));
  EXPECT_LT(o.max_overlap_d, overlap_d);
  EXPECT_DOUBLE_EQ(o.res.summary["max_overlap_over_d"].get<double>(), o.max_overlap_d);
  const ss::EnergyReport& e = o.energy;
  EXPECT_TRUE(std::isfinite(e.dissipated_residual_J) && std::isfinite(e.dissipated_contacts_J));
  EXPECT_GT(e.energy_in_J, 0.0);
  EXPECT_GT(e.dissipated_contacts_J, 0.0);
  EXPECT_GE(e.dissipated_residual_J, -tol * e.energy_in_J);
  EXPECT_LT(std::fabs(e.relative_error), tol)
      << "residual " << e.dissipated_residual_J << " J, contacts " << e.dissipated_contacts_J << " J, window "
      << e.window_loss_J << " J, in " << e.energy_in_J << " J";
  // nothing dissipated that was not put in
  EXPECT_LE(e.dissipated_contacts_J + e.window_loss_J, (1.0 + tol) * (e.energy_in_J + std::fabs(e.delta_elastic_J) +
                                                                      std::fabs(e.delta_kinetic_J)));
}

double theta_change(const Outcome& o) { return o.res.signals.back().theta_rad - o.res.signals.front().theta_rad; }

// The reference: the base case runs clean, and the account is not a tautology (without the
// tally the residual would be closed by construction).
TEST(HardCases, BaseCaseHasAClosedEnergyBalance) {
  const Outcome o = run_case({});
  expect_sound(o, 0.02, 0.03);
  EXPECT_GT(o.energy.drive_work_J, 0.0);
}

// Rolling resistance (contact.rolling_friction, an addition to the paper's model) on every contact,
// the slider's too: its torques are in the energy account (tallied per contact as F_r v_r, the
// rolling springs' energy with the tangential ones'), so the balance must still close. The
// slider's state keeps its pairs' rolling springs in a tail that loads back to the same bytes.
TEST(HardCases, RollingResistanceKeepsTheEnergyBalanceClosed) {
  ss::Experiment ex(ss::parse_scene(kScene, "hard_case", {"contact.rolling_friction=0.2"}));
  ex.prepare(cached_bed_options(), nullptr);
  Outcome o;
  o.res = ex.run(nullptr);
  o.energy = ex.energy_account()->report(ex.world(), &ex.slider());
  o.max_overlap_d = ex.max_overlap_m() / 0.5e-3;
  expect_sound(o, 0.02, 0.03);
  std::string st;
  ex.slider().save(st);
  const uint32_t roll_tag = 0x4C4C4F52;  // "ROLL"
  const size_t tail = sizeof roll_tag + ex.slider().pairs().size() * sizeof(double);
  ASSERT_GT(st.size(), tail);
  uint32_t tag = 0;
  std::memcpy(&tag, st.data() + st.size() - tail, sizeof tag);
  EXPECT_EQ(tag, roll_tag) << "no rolling springs in the slider's state";
  ex.slider().load(st, ex.world().grains.size());
  std::string again;
  ex.slider().save(again);
  EXPECT_EQ(again, st);
  // a rolling spring that is not a number is refused
  std::string bad = st;
  const double nan = std::nan("");
  std::memcpy(&bad[bad.size() - sizeof(double)], &nan, sizeof nan);
  EXPECT_THROW(ex.slider().load(bad, ex.world().grains.size()), std::runtime_error);
}

// The paper's heaviest slider (0.25 g) on the thin soft bed: at l = 8 mm, P = 613 Pa, beyond the
// paper's largest 330 Pa. It sinks about 2 d into the bed and ploughs a heap.
TEST(HardCases, HeaviestSliderOnTheLightBed) {
  const Outcome o = run_case({"slider.mass_g=0.25"});
  expect_sound(o, 0.1, 0.03);
  EXPECT_GT(o.res.summary["mean_heap_grains"].get<double>(), 10.0);
}

TEST(HardCases, OverhangingSpatula) {
  expect_sound(run_case({"slider.front_angle_deg=120"}), 0.02, 0.03);
}

// The paper's extreme push points, 20 mm (2.5 l here) below and above the plate: the drive's
// torque pitches the slider nose up (below) and nose down (above), as it must.
TEST(HardCases, PushPointTwentyMillimetresBelow) {
  const Outcome o = run_case({"slider.push_dy_mm=-20"});
  expect_sound(o, 0.02, 0.03);
  EXPECT_GT(theta_change(o), 0.01);
}

TEST(HardCases, PushPointTwentyMillimetresAbove) {
  const Outcome o = run_case({"slider.push_dy_mm=20"});
  expect_sound(o, 0.02, 0.03);
  EXPECT_LT(theta_change(o), -0.01);
}

// v = 1000 mm/s, the paper's fastest: impacts at 1 m/s give the largest overlaps, still bounded.
TEST(HardCases, FastDrive) {
  const Outcome o = run_case({"drive.speed_mm_s=1000"});
  expect_sound(o, 0.1, 0.03);
  EXPECT_GT(o.energy.delta_kinetic_J, 0.5 * o.energy.drive_work_J);  // the spring throws the slider
}

TEST(HardCases, BedThreeGrainsThick) {
  expect_sound(run_case({"bed.thickness_mm=1.5"}), 0.02, 0.03);
}

// Dropped from one d above the bed: the fall's energy is in the account of the rest phase.
TEST(HardCases, SliderDroppedFromOneDiameter) {
  const Outcome o = run_case({"slider.drop_height_mm=0.5"});
  expect_sound(o, 0.03, 0.03);
  const double fall = 0.010194e-3 * 9.81 * 0.5e-3;
  EXPECT_GT(o.energy.gravity_work_J, 0.9 * fall);
}

// Just under the refusal limit the balance is looser (the step integrates the contacts less
// well) but closed within 10 %; just over it the scene is refused, naming the key.
TEST(HardCases, TimeStepJustUnderTheRefusalLimit) {
  expect_sound(run_case({"run.dt_over_tc=0.199"}), 0.02, 0.10);
  try {
    ss::parse_scene(kScene, "hard_case", {"run.dt_over_tc=0.201"});
    FAIL() << "dt_over_tc = 0.201 should be refused";
  } catch (const ss::SceneError& e) {
    EXPECT_EQ(e.key, "run.dt_over_tc") << e.what();
    EXPECT_NE(std::string(e.what()).find("dt_over_tc = 0.201"), std::string::npos) << e.what();
  }
}

// Grains pressed between the slider and the floor. A free slider presses them with its weight:
// the heaviest one on a bed one grain thick gives bounded overlaps.
TEST(HardCases, GrainsPressedBetweenAHeavySliderAndTheFloor) {
  expect_sound(run_case({"bed.thickness_mm=0.5", "slider.mass_g=0.25"}), 0.15, 0.03);
}

// A slider whose height is imposed (mode fixed) presses them with whatever force it takes: lowered
// 1 mm into a bed three grains thick, the grains under it jam and the run stops, saying why and
// what to change, with a finite last good state.
TEST(HardCases, GrainsPressedBetweenAnImposedSliderAndTheFloorStopTheRun) {
  ss::Experiment ex(
      ss::parse_scene(kScene, "hard_case", {"bed.thickness_mm=1.5", "slider.mode=fixed", "slider.fixed_depth_mm=1"}));
  try {
    ex.prepare(cached_bed_options(), nullptr);
    ex.run(nullptr);
    FAIL() << "expected the blow-up guard to stop the run";
  } catch (const ss::SimulationError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("overlap by"), std::string::npos) << m;
    EXPECT_NE(m.find("slider.fixed_depth_mm = 1"), std::string::npos) << m;
    EXPECT_NE(m.find("slider.mode = free"), std::string::npos) << m;
  }
  ASSERT_TRUE(ex.world().restore_last_good());
  const ss::GrainState& g = ex.world().grains;
  for (size_t i = 0; i < g.size(); ++i) ASSERT_TRUE(std::isfinite(g.x[i]) && std::isfinite(g.vy[i]));
}

// Mode fixed is lowered to its depth below the mean surface (not set down at once, which launched
// grains at metres per second): half a diameter deep, it scrapes a heap with a closed balance.
TEST(HardCases, ImposedSliderScrapesAtItsDepth) {
  const Outcome o = run_case({"slider.mode=fixed", "slider.fixed_depth_mm=0.25"});
  expect_sound(o, 0.03, 0.03);
  EXPECT_GT(o.res.summary["mean_heap_grains"].get<double>(), 10.0);
  EXPECT_LT(std::fabs(o.energy.imposed_work_J), 2.0 * o.energy.energy_in_J);
}

}  // namespace
