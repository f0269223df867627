// The slider experiment on small, fast scenes: geometry and mass data, the rear-corner relation
// of the paper (Eq. 1), the active window against the whole bed, a slider at rest, and P.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "dem_fixtures.h"
#include "physics/laws/cundall_strack.h"
#include "physics/experiment/experiment.h"
#include "physics/analysis/rigid_world.h"
#include "physics/tools/slider.h"
#include "physics/analysis/surface.h"

namespace {

// l = 8 mm, P = 25 Pa, k_N = 100 N/m: a bed of 60 mm x 3 mm that settles in a few seconds.
const char* kScene = R"(
[scene]
name = "slider_test"
[bed]
length_mm = 60
thickness_mm = 3
[contact]
kn_N_per_m = 100
[slider]
length_mm = 8
mass_g = 0.010194
[run]
distance_mm = 12
rest_time_s = 0.03
[window]
ahead_mm = 5
behind_mm = 6
)";

ss::Scene scene(const std::vector<std::string>& set = {}) { return ss::parse_scene(kScene, "slider_test", set); }

using ss_test::cached_bed_options;

TEST(SliderGeometry, PlateSpatulaAndRearPlate) {
  const ss::Scene s = scene({"slider.front_angle_deg=60", "slider.rear_angle_deg=30"});
  const auto disks = ss::slider_geometry(s);
  const double d = s.grains.diameter_m, r = 0.6 * d, l = s.slider.length_m;
  int bottom = 0;
  const ss::SliderDisk* front_tip = nullptr;
  const ss::SliderDisk* rear_tip = nullptr;
  for (const auto& k : disks) {
    EXPECT_DOUBLE_EQ(k.r, r);
    if (k.part == ss::SliderDisk::Bottom) {
      ++bottom;
      EXPECT_DOUBLE_EQ(k.by, 0.0);
      EXPECT_GE(k.bx, -0.5 * l - 1e-12);
      EXPECT_LE(k.bx, 0.5 * l + 1e-12);
    }
    if (k.part == ss::SliderDisk::Front) front_tip = &k;
    if (k.part == ss::SliderDisk::Rear) rear_tip = &k;
  }
  // touching disks of 1.2 d along 8 mm: 8 / 0.6 + 1 = 14.3 -> 14 disks
  EXPECT_EQ(bottom, 14);
  ASSERT_TRUE(front_tip && rear_tip);
  EXPECT_NEAR(std::atan2(front_tip->by, front_tip->bx - 0.5 * l) * 180 / M_PI, 60.0, 1e-9);
  EXPECT_NEAR(std::hypot(front_tip->bx - 0.5 * l, front_tip->by), 0.25 * l, 1e-12);
  EXPECT_NEAR(std::atan2(rear_tip->by, -(rear_tip->bx + 0.5 * l)) * 180 / M_PI, 30.0, 1e-9);
}

TEST(SliderGeometry, MassDataFromBox2dMatchesPointMasses) {
  const ss::Scene s = scene({"slider.com_dx_mm=1"});
  ss::Slider sl(s, s.contact);
  const auto& disks = sl.disks();
  // equal disks of equal density: I about the centre of mass = sum m_k (|r_k - c|^2 + r^2/2)
  const double mk = s.slider.mass_kg / disks.size();
  double I = 0;
  for (const auto& k : disks) I += mk * ((k.bx - 1e-3) * (k.bx - 1e-3) + k.by * k.by + 0.5 * k.r * k.r);
  EXPECT_NEAR(sl.inertia() / I, 1.0, 1e-5);
  EXPECT_DOUBLE_EQ(sl.mass(), s.slider.mass_kg);
}

TEST(SliderRun, PressureIsMgOverLd) {
  const ss::Scene s = scene();
  EXPECT_NEAR(s.pressure_Pa(), s.slider.mass_kg * 9.81 / (s.slider.length_m * s.grains.diameter_m), 1e-12);
  EXPECT_NEAR(s.pressure_Pa(), 25.0, 0.01);
}

TEST(SliderRun, AtRestWithoutDriveStaysAtRest) {
  ss::Experiment ex(scene({"drive.speed_mm_s=0"}));
  ex.prepare(cached_bed_options(), nullptr);
  ss::Slider& sl = ex.slider();
  const double x0 = sl.x, y0 = sl.y, th0 = sl.theta;
  ex.world().run(20000);  // 0.064 s
  const double d = 0.5e-3;
  EXPECT_LT(std::fabs(sl.x - x0), 0.01 * d);
  EXPECT_LT(std::fabs(sl.y - y0), 0.01 * d);
  EXPECT_LT(std::fabs(sl.theta - th0), 1e-3);
  // the drive spring (v = 0) holds it: a force far below the weight
  EXPECT_LT(std::fabs(sl.pull_force_N), 0.05 * sl.mass() * 9.81);
}

// Physical sanity before any verdict: a slider below the floor's grains has gone through the bed
// (here it is put there by hand), and the run stops with an error instead of measuring a wake.
TEST(SliderRun, ASliderBelowTheFloorIsAnErrorNotAVerdict) {
  ss::Experiment ex(scene({"run.distance_mm=2"}));
  ex.prepare(cached_bed_options(), nullptr);
  ex.slider().y = -0.05;  // 50 mm under the floor
  try {
    (void)ex.run(nullptr);
    ADD_FAILURE() << "the run went on";
  } catch (const ss::SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("the slider went through the bed"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("below the top of the floor grains"), std::string::npos) << e.what();
  }
}

// contact.dashpot_velocity = predicted on the slider's pairs (Slider::forces): a law that records
// what the pairs with a slider disk are given. Each gets the slider's angular kick (dt/2) alpha(n)
// as dwj (push point and centre of mass at the plate middle: alpha = torque of the grains / I),
// and a non-zero dv; with half_step, none.
struct SliderPairRecord {
  double disk_r = -1;
  std::vector<ss::PairInput> seen;
};
SliderPairRecord g_record;
struct RecordingCundallStrack {
  ss::CundallStrack cs;
  void begin(const ss::PairInput& in, ss::PairHistory& h) const { cs.begin(in, h); }
  void end(ss::PairHistory& h) const { cs.end(h); }
  ss::PairForce force(const ss::PairInput& in, ss::PairHistory& h, double dt) const {
    if (dt != 0.0 && std::fabs(in.radj - g_record.disk_r) < 1e-12) g_record.seen.push_back(in);
    return cs.force(in, h, dt);
  }
  double contact_time(double meff, double ri, double rj) const { return cs.contact_time(meff, ri, rj); }
};
std::unique_ptr<ss::ContactLaw> make_recording(const ss::ContactParams& p, double friction) {
  RecordingCundallStrack law{ss::CundallStrack{p, p.kn_N_per_m, p.kt_over_kn * p.kn_N_per_m, friction}};
  return std::make_unique<ss::LawAdapter<RecordingCundallStrack>>(law, "test_recording_slider_pairs");
}
void add_recording_law() {
  if (ss::find_contact_law("test_recording_slider_pairs")) return;
  ss::LawSpec spec = ss::cundall_strack_law();
  spec.name = "test_recording_slider_pairs";
  spec.make = make_recording;
  ss::add_contact_law(spec);
}

TEST(SliderRun, PredictedDashpotReachesTheSliderPairs) {
  add_recording_law();
  for (const char* mode : {"predicted", "half_step"}) {
    ss::Experiment ex(scene({"contact.law=test_recording_slider_pairs", std::string("contact.dashpot_velocity=") + mode}));
    ex.prepare(cached_bed_options(), nullptr);
    ss::Slider& sl = ex.slider();
    g_record.disk_r = sl.disks()[0].r;
    ex.world().run(300);  // the drive starts, the slider settles onto the bed
    const bool pred = std::string(mode) == "predicted";
    for (int k = 0; k < 20; ++k) {
      const double kick_omega = 0.5 * ex.world().dt() * (sl.grain_torque / sl.inertia());
      g_record.seen.clear();
      ex.world().step();
      ASSERT_FALSE(g_record.seen.empty()) << "no grain touches the slider";
      ASSERT_NE(kick_omega, 0.0) << "the grains exert no torque on the slider";
      int moving = 0;
      for (const ss::PairInput& in : g_record.seen) {
        EXPECT_EQ(in.dwj, pred ? kick_omega : 0.0) << mode;
        moving += in.dvx != 0.0 || in.dvy != 0.0;
      }
      if (pred) EXPECT_GT(moving, 0);
      else EXPECT_EQ(moving, 0);
    }
  }
}

// The slider's state holds its contact list (what snapshots, forces and pick show right after a
// checkpoint load); a state in the older layout, without it, loads with the list unknown until
// the next force evaluation.
TEST(SliderRun, StateHoldsTheContactListAndAnOlderStateLoadsWithoutIt) {
  ss::Experiment ex(scene({"drive.speed_mm_s=0"}));
  ex.prepare(cached_bed_options(), nullptr);
  ss::Slider& sl = ex.slider();
  ex.world().run(2000);
  const std::vector<ss::Slider::Contact> c0 = sl.contacts();
  ASSERT_FALSE(c0.empty());
  EXPECT_TRUE(sl.contacts_known());
  std::string st;
  sl.save(st);
  ex.world().run(5);
  const size_t ng = ex.world().grains.size();
  sl.load(st, ng);
  EXPECT_TRUE(sl.contacts_known());
  ASSERT_EQ(sl.contacts().size(), c0.size());
  for (size_t k = 0; k < c0.size(); ++k) {
    const auto &a = sl.contacts()[k], &b = c0[k];
    EXPECT_EQ(a.disk, b.disk);
    EXPECT_EQ(a.grain, b.grain);
    EXPECT_EQ(a.fn, b.fn);
    EXPECT_EQ(a.ft, b.ft);
    EXPECT_EQ(a.nx, b.nx);
    EXPECT_EQ(a.ny, b.ny);
  }
  std::string again;
  sl.save(again);
  EXPECT_EQ(again, st);
  // the layout before: no contact list at the end
  const size_t tail = sizeof(uint64_t) + c0.size() * (2 * sizeof(uint32_t) + 4 * sizeof(double));
  ASSERT_GT(st.size(), tail);
  sl.load(st.substr(0, st.size() - tail), ng);
  EXPECT_TRUE(sl.contacts().empty());
  EXPECT_FALSE(sl.contacts_known());
  ex.world().run(1);
  EXPECT_TRUE(sl.contacts_known());
  EXPECT_FALSE(sl.contacts().empty());
  // a contact naming a disk the slider does not have is refused
  std::string bad = st;
  const uint32_t disk = 100000;
  std::memcpy(&bad[st.size() - c0.size() * (2 * sizeof(uint32_t) + 4 * sizeof(double))], &disk, sizeof disk);
  EXPECT_THROW(sl.load(bad, ng), std::runtime_error);
  // so is a contact or a pair naming a grain the state does not have (a fuzzed checkpoint did
  // that: forces() then read past the grain arrays)
  std::string bad_grain = st;
  const uint32_t grain = static_cast<uint32_t>(ng);
  std::memcpy(&bad_grain[st.size() - c0.size() * (2 * sizeof(uint32_t) + 4 * sizeof(double)) + sizeof(uint32_t)], &grain,
              sizeof grain);
  EXPECT_THROW(sl.load(bad_grain, ng), std::runtime_error);
  EXPECT_NO_THROW(sl.load(st, ng + 1));
  ASSERT_FALSE(sl.pairs().empty());
  uint32_t max_grain = 0;
  for (const auto& p : sl.pairs()) max_grain = std::max(max_grain, p.grain);
  EXPECT_THROW(sl.load(st, max_grain), std::runtime_error);
  EXPECT_NO_THROW(sl.load(st, max_grain + 1));
}

TEST(SliderRun, WakeFollowsTheRearCornerWhileItTouches) {
  ss::Experiment ex(scene({"run.signal_every_mm=0.1"}));
  ex.prepare(cached_bed_options(), nullptr);
  const ss::ExperimentResult res = ex.run(nullptr);
  const double d = 0.5e-3;
  ASSERT_GT(res.topography.size(), 10u);
  int checked = 0;
  for (const auto& r : res.signals) {
    if (!r.rear_corner_touching || std::fabs(r.theta_rad) > 0.2) continue;
    // the rear corner is at x (travel) on the topography's axis, up to (l/2)(1 - cos theta)
    const double xk = r.x_m;
    const long k = std::lround((xk - res.topography.x0_m) / res.topography.dx_m);
    if (k < 2 || k + 2 >= static_cast<long>(res.topography.size())) continue;
    EXPECT_NEAR(res.topography.v[static_cast<size_t>(k)], r.h_rear_minus_h0_m, d) << "at x = " << xk * 1e3 << " mm";
    ++checked;
  }
  EXPECT_GT(checked, 8);
}

// Grain-scale dynamics are chaotic: a start shifted by 1e-11 m already changes theta by degrees
// within a few mm. So the window is checked against that intrinsic spread: the window run may
// not differ from the whole-bed run more than a perturbed whole-bed run does (with a margin).
TEST(SliderRun, ActiveWindowStaysWithinTheChaoticSpreadOfTheWholeBed) {
  const std::string x0 = "slider.start_x_mm=10.714";
  ss::Experiment win(scene({"run.distance_mm=4", x0}));
  ss::Experiment whole(scene({"run.distance_mm=4", x0, "window.enabled=false"}));
  ss::Experiment pert(scene({"run.distance_mm=4", "slider.start_x_mm=10.71400001", "window.enabled=false"}));
  for (auto* e : {&win, &whole, &pert}) e->prepare(cached_bed_options(), nullptr);
  const auto rw = win.run(nullptr), rh = whole.run(nullptr), rp = pert.run(nullptr);
  ASSERT_EQ(rw.signals.size(), rh.signals.size());
  ASSERT_EQ(rp.signals.size(), rh.signals.size());
  auto spread = [&](const ss::ExperimentResult& a, double& dy, double& dth) {
    dy = dth = 0;
    for (size_t k = 0; k < a.signals.size(); ++k) {
      dy = std::max(dy, std::fabs(a.signals[k].y_minus_y0_m - rh.signals[k].y_minus_y0_m));
      dth = std::max(dth, std::fabs(a.signals[k].theta_rad - rh.signals[k].theta_rad));
    }
  };
  double dy_w, dth_w, dy_p, dth_p;
  spread(rw, dy_w, dth_w);
  spread(rp, dy_p, dth_p);
  const double d = 0.5e-3;
  EXPECT_GT(dth_p, 0.0) << "the perturbation should change something";
  EXPECT_LT(dy_w, 2.0 * dy_p + 0.05 * d) << "window " << dy_w / d << " d, chaos " << dy_p / d << " d";
  EXPECT_LT(dth_w, 2.0 * dth_p + 0.002) << "window " << dth_w << " rad, chaos " << dth_p << " rad";
  // and the window integrated far fewer grains
  EXPECT_LT(rw.summary["active_grains_mean"].get<double>(), 0.7 * rh.summary["active_grains_mean"].get<double>());
}

TEST(SliderRun, BedTooShortForTheTrackIsRefusedNamingTheKey) {
  ss::Experiment ex(scene({"run.distance_mm=100"}));
  try {
    ex.prepare(cached_bed_options(), nullptr);
    FAIL() << "expected a SceneError";
  } catch (const ss::SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("bed.length_mm"), std::string::npos) << e.what();
  }
}

TEST(RigidWorld, RayCastSurfaceEqualsTheDoubleProfile) {
  ss::Experiment ex(scene());
  ex.prepare(cached_bed_options(), nullptr);
  const ss::World& w = ex.world();
  const double d = 0.5e-3;
  // away from the slider: 40..55 mm
  const auto rays = ss::ray_cast_surface(w, 40e-3, 55e-3, d);
  const auto prof = ss::surface_profile(w.grains, 40e-3, 55e-3, d);
  ASSERT_EQ(rays.size(), prof.top_m.size());
  for (size_t k = 0; k < rays.size(); ++k) EXPECT_NEAR(rays[k], prof.top_m[k], 1e-3 * d) << k;
}

TEST(RigidWorld, PickFindsTheGrainUnderThePoint) {
  ss::Experiment ex(scene());
  ex.prepare(cached_bed_options(), nullptr);
  const ss::World& w = ex.world();
  ss::RigidWorld rw(0.5e-3);
  rw.sync(w, &ex.slider());
  for (uint32_t i : {100u, 200u, 300u}) {
    const auto h = rw.pick(w.grains.x[i] + 0.3 * w.grains.r[i], w.grains.y[i] - 0.2 * w.grains.r[i]);
    ASSERT_TRUE(h.hit);
    EXPECT_EQ(h.grain, static_cast<int>(i));
  }
  double wx, wy;
  ex.slider().disk_position(3, wx, wy);
  const auto h = rw.pick(wx, wy);
  ASSERT_TRUE(h.hit);
  EXPECT_EQ(h.grain, -1 - 3);
}

}  // namespace
