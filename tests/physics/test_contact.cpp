// Known-answer tests of the Cundall-Strack contact law in the engine (the linear spring-dashpot
// formulas of t_c and e_n, and the Cundall-Strack gross-sliding and rolling limits):
// normal impacts (restitution, contact duration, energy), oblique impacts in gross sliding, a disk
// going from sliding to rolling, and stick/slip of grains on an inclined row of fixed grains.
//
// Our law does NOT clamp the normal force at zero (physics/laws/cundall_strack.cpp follows LAMMPS
// gran/hooke/history: the end of a contact is slightly attractive), so the plain linear
// spring-dashpot formulas hold: e = exp(-zeta pi / sqrt(1 - zeta^2)) and t_c = pi / omega_d,
// contact ending when the overlap returns to zero.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "dem_fixtures.h"

namespace {

using namespace ss_test;

double restitution_of(const ss::ContactParams& p, double meff) {
  const double zeta = ss::normal_damping(p, meff) / (2.0 * std::sqrt(meff * p.kn_N_per_m));
  return std::exp(-zeta * kPi / std::sqrt(1.0 - zeta * zeta));
}

double kinetic_energy(const ss::GrainState& g) {
  double e = 0.0;
  for (size_t i = 0; i < g.size(); ++i)
    if (!g.fixed[i])
      e += 0.5 * g.m[i] * (g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i]) + (g.inv_I[i] > 0 ? 0.5 * g.w[i] * g.w[i] / g.inv_I[i] : 0);
  return e;
}

// ------------------------------------------------------------------ normal impact

struct Impact {
  double e = 0, duration_s = 0, energy_ratio = 0;  // measured
  double e_theory = 0, tc_s = 0;                   // from the law's parameters
  bool done = false;
};

// Grain a (radius d/2) moves at +v along x into a target: a free identical grain moving at -v, or
// a fixed floor grain (diameter 1.5 d). No gravity, no walls. dt = t_c / steps_per_tc.
Impact normal_impact(double e_n, bool fixed_target, double steps_per_tc = 50.0,
                     ss::DashpotVelocity dashpot = ss::DashpotVelocity::HalfStep) {
  ss::Scene s = hand_scene(e_n, 0.8);
  s.contact.dashpot_velocity = dashpot;
  ss::World w(s);
  w.walls = false;
  w.set_gravity(0.0);
  const double R = 0.5 * kD, Rt = fixed_target ? 0.75 * kD : R;
  const double m = mass_of(w, R), mt = mass_of(w, Rt);
  const double meff = fixed_target ? m : m * mt / (m + mt);
  Impact out;
  out.tc_s = ss::collision_time(s.contact, meff);
  out.e_theory = restitution_of(s.contact, meff);
  const double dt = out.tc_s / steps_per_tc;
  w.set_dt(dt);
  const double v = 0.05;
  const double vrel0 = fixed_target ? v : 2.0 * v;
  const double gap = 3.37 * vrel0 * dt;  // contact starts inside a step, not on a step boundary
  const uint32_t a = w.grains.add(-R - gap, 0.0, R, w.areal_density(), false);
  const uint32_t b = w.grains.add(Rt, 0.0, Rt, w.areal_density(), fixed_target);
  w.grains.vx[a] = v;
  if (!fixed_target) w.grains.vx[b] = -v;
  w.init();
  const double ke0 = kinetic_energy(w.grains);
  auto overlap = [&] { return R + Rt - std::fabs(w.grains.x[b] - w.grains.x[a]); };
  double t_prev = w.grains.time_s, d_prev = overlap(), t_in = -1, t_out = -1;
  const int max_steps = static_cast<int>(20 * steps_per_tc);
  for (int k = 0; k < max_steps; ++k) {
    w.step();
    const double t = w.grains.time_s, dl = overlap();
    if (d_prev <= 0 && dl > 0) t_in = t_prev + (t - t_prev) * (-d_prev) / (dl - d_prev);
    if (t_in >= 0 && d_prev > 0 && dl <= 0) {
      t_out = t_prev + (t - t_prev) * d_prev / (d_prev - dl);
      w.step();  // one more step: the contact's last (zero) force has been applied
      break;
    }
    t_prev = t;
    d_prev = dl;
  }
  if (t_in < 0 || t_out < 0) return out;
  out.done = true;
  out.duration_s = t_out - t_in;
  const double vrel1 = w.grains.vx[b] - w.grains.vx[a];
  out.e = vrel1 / vrel0;
  out.energy_ratio = kinetic_energy(w.grains) / ke0;
  return out;
}

// dt = t_c/50 (brief). Measured with this engine's velocity Verlet, whose dashpot sees
// the half-step velocity v(n+1/2) exactly as LAMMPS's fix nve/sphere + gran/hooke/history do:
// the error on e is first order in dt and grows with damping. Relative error of e at t_c/50:
// e = 0.9: -0.04 %, e = 0.5: -1.5 %, e = 0.1: -4.2 % (t_c/100: -2.0 %, t_c/200: -1.0 %,
// t_c/400: -0.5 %); the same for grain-grain and grain-fixed grain pairs.
class NormalImpact : public ::testing::TestWithParam<double> {};

TEST_P(NormalImpact, GrainGrainRestitutionAndDurationMatchTheLinearDashpot) {
  const double e_n = GetParam();
  const Impact r = normal_impact(e_n, false);
  ASSERT_TRUE(r.done) << "no complete collision";
  EXPECT_NEAR(r.e_theory, e_n, 1e-12);  // the dashpot is set from e_n through the inverse formula
  EXPECT_NEAR(r.e / r.e_theory, 1.0, 0.02) << "measured e = " << r.e << ", e(zeta) = " << r.e_theory;
  EXPECT_NEAR(r.duration_s / r.tc_s, 1.0, 0.02) << "contact lasted " << r.duration_s << " s, t_c = " << r.tc_s;
}

TEST_P(NormalImpact, GrainFixedGrainRestitutionAndDurationMatchTheLinearDashpot) {
  const double e_n = GetParam();
  const Impact r = normal_impact(e_n, true);
  ASSERT_TRUE(r.done) << "no complete collision";
  EXPECT_NEAR(r.e / r.e_theory, 1.0, 0.02) << "measured e = " << r.e << ", e(zeta) = " << r.e_theory;
  EXPECT_NEAR(r.duration_s / r.tc_s, 1.0, 0.02) << "contact lasted " << r.duration_s << " s, t_c = " << r.tc_s;
}

INSTANTIATE_TEST_SUITE_P(Restitution, NormalImpact, ::testing::Values(0.5, 0.9));

// e_n = 0.1 (zeta = 0.59): the contact duration holds to 2 % at t_c/50, but e is 4.2 % low, and
// the error halves with dt (first order, the half-step velocity in the dashpot), reaching 2 % only
// below t_c/100. Asserted: the duration at t_c/50, the first-order convergence, and e within 2 %
// at t_c/200.
TEST(NormalImpactStrongDamping, RestitutionConvergesToTheLinearDashpotAtFirstOrder) {
  for (bool fixed : {false, true}) {
    const Impact r50 = normal_impact(0.1, fixed, 50.0), r100 = normal_impact(0.1, fixed, 100.0),
                 r200 = normal_impact(0.1, fixed, 200.0);
    ASSERT_TRUE(r50.done && r100.done && r200.done);
    EXPECT_NEAR(r50.duration_s / r50.tc_s, 1.0, 0.02) << (fixed ? "grain-fixed grain" : "grain-grain");
    const double e50 = r50.e / r50.e_theory - 1.0, e100 = r100.e / r100.e_theory - 1.0,
                 e200 = r200.e / r200.e_theory - 1.0;
    EXPECT_NEAR(e50 / e100, 2.0, 0.1) << "errors " << e50 << ", " << e100;
    EXPECT_NEAR(e100 / e200, 2.0, 0.1) << "errors " << e100 << ", " << e200;
    EXPECT_NEAR(r200.e / r200.e_theory, 1.0, 0.02) << "t_c/200: e = " << r200.e;
  }
}

// The brief's literal requirement, e within 2 % at dt = t_c/50 for e_n in {0.1, 0.5, 0.9}, with
// contact.dashpot_velocity = predicted: the dashpot sees v(n+1/2) + (dt/2) a(n), and the error
// becomes second order (measured at t_c/50, e_n = 0.1: +0.14 %; docs/speed_vs_error.md, "The dashpot"). The half-step
// default (LAMMPS's arithmetic) meets it for e_n >= 0.5 only (above).
constexpr auto kPredicted = ss::DashpotVelocity::Predicted;

class NormalImpactPredicted : public ::testing::TestWithParam<double> {};

TEST_P(NormalImpactPredicted, RestitutionAndDurationWithinTwoPercentAtTcOver50) {
  const double e_n = GetParam();
  for (bool fixed : {false, true}) {
    const Impact r = normal_impact(e_n, fixed, 50.0, kPredicted);
    ASSERT_TRUE(r.done) << "no complete collision";
    EXPECT_NEAR(r.e / r.e_theory, 1.0, 0.02)
        << (fixed ? "grain-fixed grain" : "grain-grain") << ": measured e = " << r.e << ", e(zeta) = " << r.e_theory;
    EXPECT_NEAR(r.duration_s / r.tc_s, 1.0, 0.02) << "contact lasted " << r.duration_s << " s, t_c = " << r.tc_s;
  }
}

INSTANTIATE_TEST_SUITE_P(Restitution, NormalImpactPredicted, ::testing::Values(0.1, 0.5, 0.9));

// The predictor removes the first-order error of the strong dashpot: at e_n = 0.1 and t_c/50 the
// predicted dashpot is at least 10 times closer to e(zeta) than the half-step one.
TEST(NormalImpactPredicted, StrongDampingErrorIsTenTimesSmallerThanTheHalfStepOne) {
  for (bool fixed : {false, true}) {
    const Impact half = normal_impact(0.1, fixed, 50.0), pred = normal_impact(0.1, fixed, 50.0, kPredicted);
    ASSERT_TRUE(half.done && pred.done);
    const double eh = std::fabs(half.e / half.e_theory - 1.0), ep = std::fabs(pred.e / pred.e_theory - 1.0);
    EXPECT_LT(10.0 * ep, eh) << "half step " << eh << ", predicted " << ep;
  }
}

// Second order: halving dt from t_c/50 to t_c/100 divides the error by about 4 (measured 3.7;
// the half-step scheme's ratio is 2.1).
TEST(NormalImpactPredicted, StrongDampingErrorConvergesAtSecondOrder) {
  for (bool fixed : {false, true}) {
    const Impact r50 = normal_impact(0.1, fixed, 50.0, kPredicted), r100 = normal_impact(0.1, fixed, 100.0, kPredicted);
    ASSERT_TRUE(r50.done && r100.done);
    const double e50 = r50.e / r50.e_theory - 1.0, e100 = r100.e / r100.e_theory - 1.0;
    EXPECT_GT(e50 / e100, 3.0) << "errors " << e50 << ", " << e100;
    EXPECT_LT(e50 / e100, 5.0) << "errors " << e50 << ", " << e100;
  }
}

// The side walls take the same predictor (World::wall_forces): a grain into the wall x = 0.
double wall_restitution(double e_n, ss::DashpotVelocity dashpot, double& e_theory) {
  ss::Scene s = hand_scene(e_n, 0.8);
  s.contact.dashpot_velocity = dashpot;
  s.bed.length_m = 20 * kD;
  ss::World w(s);
  w.set_gravity(0.0);
  const double R = 0.5 * kD, m = mass_of(w, R);
  const double tc = ss::collision_time(s.contact, m), dt = tc / 50.0, v = 0.05;
  e_theory = restitution_of(s.contact, m);
  w.set_dt(dt);
  const uint32_t a = w.grains.add(R + 3.37 * v * dt, 5 * kD, R, w.areal_density(), false);
  w.grains.vx[a] = -v;
  w.init();
  for (int k = 0; k < 400 && !(w.grains.x[a] > R + 2 * v * dt && w.grains.vx[a] > 0); ++k) w.step();
  return w.grains.vx[a] / v;
}

TEST(NormalImpactPredicted, SideWallRestitutionWithinTwoPercentAtTcOver50) {
  double et = 0;
  const double half = wall_restitution(0.1, ss::DashpotVelocity::HalfStep, et);
  const double pred = wall_restitution(0.1, kPredicted, et);
  EXPECT_NEAR(pred / et, 1.0, 0.02) << "e = " << pred << ", e(zeta) = " << et;
  EXPECT_LT(half / et, 0.97) << "the half-step wall contact lost its first-order error: is the predictor used?";
}

// The table of docs/speed_vs_error.md ("The dashpot"), printed by
//   build/tests/test_physics --gtest_filter='NormalImpactPredicted.TableOfErrors'
// Asserted: the predicted dashpot within 1.5 % of e(zeta) and t_c at every dt from t_c/20 down,
// for every e_n of the table (the half-step one is 12 % low at e_n = 0.1 and t_c/20).
TEST(NormalImpactPredicted, TableOfErrors) {
  std::printf("| e_n | dt | e error, half_step | e error, predicted | duration error, half_step | predicted |\n"
              "|---|---|---|---|---|---|\n");
  for (double e : {0.1, 0.5, 0.9})
    for (double n : {20.0, 25.0, 50.0, 100.0}) {
      const Impact h = normal_impact(e, false, n), p = normal_impact(e, false, n, kPredicted);
      ASSERT_TRUE(h.done && p.done);
      const double eh = h.e / h.e_theory - 1, ep = p.e / p.e_theory - 1;
      const double dh = h.duration_s / h.tc_s - 1, dp = p.duration_s / p.tc_s - 1;
      std::printf("| %.1f | t_c/%g | %+.2f %% | %+.2f %% | %+.2f %% | %+.2f %% |\n", e, n, 100 * eh, 100 * ep, 100 * dh,
                  100 * dp);
      EXPECT_LT(std::fabs(ep), 0.015) << "e_n " << e << ", t_c/" << n;
      EXPECT_LT(std::fabs(dp), 0.015) << "e_n " << e << ", t_c/" << n;
      // the grain-fixed grain pair gives the same errors (the same m_eff scaling)
      const Impact pf = normal_impact(e, true, n, kPredicted);
      EXPECT_NEAR(pf.e / pf.e_theory - 1, ep, 1e-6);
    }
}

TEST(NormalImpactPredicted, ElasticContactStillReturnsTheKineticEnergy) {
  for (bool fixed : {false, true}) {
    const Impact r = normal_impact(1.0, fixed, 50.0, kPredicted);
    ASSERT_TRUE(r.done);
    EXPECT_NEAR(r.energy_ratio, 1.0, 1e-4) << (fixed ? "grain-fixed grain" : "grain-grain");
  }
}

TEST(NormalImpactElastic, RestitutionOneReturnsTheKineticEnergy) {
  for (bool fixed : {false, true}) {
    const Impact r = normal_impact(1.0, fixed);
    ASSERT_TRUE(r.done);
    EXPECT_NEAR(r.energy_ratio, 1.0, 1e-4) << (fixed ? "grain-fixed grain" : "grain-grain");
    EXPECT_NEAR(r.e, 1.0, 1e-4);
    EXPECT_NEAR(r.duration_s / r.tc_s, 1.0, 0.02);
  }
}

// ------------------------------------------------------------------ oblique impact, gross sliding

// Integral of |F_n| over the contact divided by the integral of F_n (= m_eff (1+e) v_n), for the
// unclamped linear dashpot of damping ratio zeta: the attractive tail of the contact (F_n < 0)
// still loads the Coulomb cap mu |F_n| (LAMMPS's fabs), so the tangential impulse in gross
// sliding is mu (1+e) v_n m times this factor. Analytic delta(t), midpoint rule.
double attractive_tail_factor(double zeta) {
  const double w0 = 1.0, wd = std::sqrt(1.0 - zeta * zeta), tc = kPi / wd;
  const int n = 200000;
  const double h = tc / n;
  double in = 0, ia = 0;
  for (int k = 0; k < n; ++k) {
    const double t = (k + 0.5) * h, ex = std::exp(-zeta * w0 * t);
    const double dl = ex * std::sin(wd * t) / wd;
    const double dd = ex * (wd * std::cos(wd * t) - zeta * w0 * std::sin(wd * t)) / wd;
    const double f = w0 * w0 * dl + 2.0 * zeta * w0 * dd;
    in += f * h;
    ia += std::fabs(f) * h;
  }
  return ia / in;
}

struct Oblique {
  double dvt = 0, dvn = 0, dw = 0;  // of grain a, along the initial tangent (+x) and normal (+y)
  double vn = 0, e_theory = 0, zeta = 0;
  bool done = false;
};

// Grain a (radius R = d/2) hits a target from above with normal speed vn and tangential slip
// speed u0 along +x (no spin). Target: a large fixed grain (radius 20 d, locally flat), or an
// identical free grain moving the other way. Keep u0^2 t_c / (v_n (R + R_t)) small: while the
// grains slide past each other their line of centres turns, which adds u0 sin(angle) to the
// normal approach speed (at v_n = 5 cm/s between two grains this cost 10 %; the tests use
// v_n = 2 mm/s, where it is 0.2 %).
Oblique oblique_impact(double e_n, double mu, double vn, double u0, bool fixed_target) {
  const double Rt_ratio = fixed_target ? 40.0 : 1.0;  // target diameter / d
  ss::Scene s = hand_scene(e_n, mu, std::max(1.5, Rt_ratio));
  ss::World w(s);
  w.walls = false;
  w.set_gravity(0.0);
  const double R = 0.5 * kD, Rt = 0.5 * Rt_ratio * kD;
  const double m = mass_of(w, R);
  const double meff = fixed_target ? m : 0.5 * m;
  const double tc = ss::collision_time(s.contact, meff);
  const double dt = tc / 50.0;
  w.set_dt(dt);
  Oblique out;
  out.vn = vn;
  out.e_theory = restitution_of(s.contact, meff);
  out.zeta = ss::normal_damping(s.contact, meff) / (2.0 * std::sqrt(meff * s.contact.kn_N_per_m));
  const double gap = 3.37 * vn * dt;
  uint32_t a, b;
  if (fixed_target) {
    a = w.grains.add(0.0, R + gap, R, w.areal_density(), false);
    b = w.grains.add(0.0, -Rt, Rt, w.areal_density(), true);
    w.grains.vx[a] = u0;
    w.grains.vy[a] = -vn;
  } else {
    a = w.grains.add(0.0, R + 0.5 * gap, R, w.areal_density(), false);
    b = w.grains.add(0.0, -R - 0.5 * gap, R, w.areal_density(), false);
    w.grains.vx[a] = 0.5 * u0;
    w.grains.vy[a] = -0.5 * vn;
    w.grains.vx[b] = -0.5 * u0;
    w.grains.vy[b] = 0.5 * vn;
  }
  w.init();
  const double vx0 = w.grains.vx[a], vy0 = w.grains.vy[a], w0 = w.grains.w[a];
  bool touched = false;
  for (int k = 0; k < 2000; ++k) {
    w.step();
    const double dx = w.grains.x[a] - w.grains.x[b], dy = w.grains.y[a] - w.grains.y[b];
    const bool touching = dx * dx + dy * dy < (R + Rt) * (R + Rt);
    if (touching) touched = true;
    if (touched && !touching) {
      w.step();
      out.done = true;
      break;
    }
  }
  out.dvt = w.grains.vx[a] - vx0;
  out.dvn = w.grains.vy[a] - vy0;
  out.dw = w.grains.w[a] - w0;
  (void)a;
  return out;
}

// Gross sliding on a fixed grain: u0 = 2 x the threshold 3 mu (1+e) v_n (= (1 + 1/q) mu (1+e) v_n
// for a disk, q = 1/2), so
// the contact slides all through the impact. Then dv_t = -mu (1+e) v_n and
// dw = -mu (1+e) v_n / (q R), q = 1/2, whatever k_T. e = 0.9: the attractive tail adds 0.2 %
// (attractive_tail_factor) and dt = t_c/50 costs 0.04 % on e; measured within 0.25 %; 1 % allowed.
TEST(ObliqueImpact, GrossSlidingOnFixedGrainGivesCoulombImpulse) {
  const double e = 0.9, mu = 0.8, vn = 2e-3, R = 0.5 * kD, q = 0.5;
  const double u0 = 2.0 * 3.0 * mu * (1.0 + e) * vn;
  const Oblique r = oblique_impact(e, mu, vn, u0, true);
  ASSERT_TRUE(r.done);
  EXPECT_NEAR(r.dvn / ((1.0 + e) * vn), 1.0, 0.01);
  const double dvt = -mu * (1.0 + e) * vn, dw = -mu * (1.0 + e) * vn / (q * R);
  EXPECT_NEAR(r.dvt / dvt, 1.0, 0.01) << "dv_t = " << r.dvt << ", expected " << dvt;
  EXPECT_NEAR(r.dw / dw, 1.0, 0.01) << "dw = " << r.dw << ", expected " << dw;
}

// The same between two identical free grains: impulse J = mu (1+e) m_eff v_n with m_eff = m/2
// (v_n the relative normal speed), so each grain gets dv_t = -mu (1+e) v_n / 2 and
// dw = -mu (1+e) v_n / (2 q R), both grains spinning the same way.
TEST(ObliqueImpact, GrossSlidingBetweenTwoGrainsGivesCoulombImpulse) {
  const double e = 0.9, mu = 0.8, vn = 2e-3, R = 0.5 * kD, q = 0.5;
  const double u0 = 2.0 * 3.0 * mu * (1.0 + e) * vn;
  const Oblique r = oblique_impact(e, mu, vn, u0, false);
  ASSERT_TRUE(r.done);
  const double dvt = -0.5 * mu * (1.0 + e) * vn, dw = -0.5 * mu * (1.0 + e) * vn / (q * R);
  EXPECT_NEAR(r.dvt / dvt, 1.0, 0.01) << "dv_t = " << r.dvt << ", expected " << dvt;
  EXPECT_NEAR(r.dw / dw, 1.0, 0.01) << "dw = " << r.dw << ", expected " << dw;
}

// At e = 0.5 the attractive end of the unclamped contact is no longer negligible: the Coulomb cap
// mu |F_n| acts during it too, so the tangential impulse is mu m (1+e) v_n times
// attractive_tail_factor(zeta) = 1.067. Known in advance from the law's definition.
TEST(ObliqueImpact, GrossSlidingWithStrongDampingIncludesTheAttractiveTail) {
  const double e = 0.5, mu = 0.8, vn = 2e-3, R = 0.5 * kD, q = 0.5;
  const double u0 = 2.0 * 3.0 * mu * (1.0 + e) * vn * 1.1;
  const Oblique r = oblique_impact(e, mu, vn, u0, true);
  ASSERT_TRUE(r.done);
  const double tail = attractive_tail_factor(r.zeta);
  EXPECT_NEAR(tail, 1.067, 0.001);
  const double dvt = -mu * (1.0 + e) * vn * tail, dw = dvt / (q * R);
  EXPECT_NEAR(r.dvt / dvt, 1.0, 0.015) << "dv_t = " << r.dvt << ", expected " << dvt;
  EXPECT_NEAR(r.dw / dw, 1.0, 0.015) << "dw = " << r.dw << ", expected " << dw;
}

// ------------------------------------------------------------------ sliding -> rolling

struct Rolling {
  double v_final = 0, slip_final = 0, v0 = 0, t_star = 0;
};

// A disk (radius d/2) launched at v0 without spin on a floor under gravity; the floor is either a
// very large fixed grain (radius 50 d, flat on the scale of the slide) or a dense row of fixed
// grains (diameter d, spacing 0.05 d: bumps 0.3 µm high, 250 times the weight overlap of
// 1.2 nm, so the disk does feel them). Kinetic friction mu g decelerates the
// centre and spins the disk up until it rolls at t* = v0 / (3 mu g): v_f = 2 v0 / 3.
// Returned: speed and slip (v + R w) averaged over [1.5 t*, 2 t*] (after the tangential spring's
// oscillation at the onset of rolling has died out).
Rolling slide_to_roll(bool on_row) {
  const double ratio = on_row ? 1.5 : 100.0;
  ss::Scene s = hand_scene(0.5, 0.8, ratio);
  ss::World w(s);
  w.walls = false;
  const double R = 0.5 * kD, mu = 0.8, g = w.gravity();
  const double m = mass_of(w, R), dw = m * g / s.contact.kn_N_per_m;  // weight overlap
  Rolling out;
  out.v0 = 0.03;
  out.t_star = out.v0 / (3.0 * mu * g);
  const double slide = 5.0 * out.v0 * out.v0 / (18.0 * mu * g);
  uint32_t a;
  if (on_row) {
    const Row row = add_row(w, -1.5e-3, 0.0, 121, 0.5 * kD, 0.05 * kD, 0.0);
    a = w.grains.add(row.seat_x(30, R), row.seat_y(30, R), R, w.areal_density(), false);
  } else {
    const double Rt = 50.0 * kD, x0 = -0.5 * slide;
    w.grains.add(0.0, -Rt, Rt, w.areal_density(), true);
    a = w.grains.add(x0, std::sqrt((R + Rt - dw) * (R + Rt - dw) - x0 * x0) - Rt, R, w.areal_density(), false);
  }
  w.grains.vx[a] = out.v0;
  w.init();
  double sv = 0, ss_ = 0;
  int n = 0;
  while (w.grains.time_s < 2.0 * out.t_star) {
    w.step();
    if (w.grains.time_s > 1.5 * out.t_star) {
      sv += std::hypot(w.grains.vx[a], w.grains.vy[a]);
      ss_ += w.grains.vx[a] + R * w.grains.w[a];
      ++n;
    }
  }
  out.v_final = sv / n;
  out.slip_final = ss_ / n;
  return out;
}

TEST(SlidingToRolling, DiskOnLargeFixedGrainEndsRollingAtTwoThirds) {
  const Rolling r = slide_to_roll(false);
  EXPECT_NEAR(r.v_final / (2.0 * r.v0 / 3.0), 1.0, 0.01) << "v_final = " << r.v_final;
  EXPECT_LT(std::fabs(r.slip_final), 0.005 * r.v0) << "still slipping at " << r.slip_final;
}

// The bumpy row: the contact normal leans by up to 0.025 rad either way and each cusp between two
// floor grains costs a small collision, so a few % are allowed (measured: 0.998; on the large
// grain 1.0003).
TEST(SlidingToRolling, DiskOnDenseRowOfFixedGrainsEndsRollingAtTwoThirds) {
  const Rolling r = slide_to_roll(true);
  EXPECT_NEAR(r.v_final / (2.0 * r.v0 / 3.0), 1.0, 0.03) << "v_final = " << r.v_final;
  EXPECT_LT(std::fabs(r.slip_final), 0.02 * r.v0) << "still slipping at " << r.slip_final;
}

// ------------------------------------------------------------------ stick / slip on an incline

// Gravity points along -y, so the incline is the floor: a row of fixed grains going down towards
// +x at angle beta. Returns the displacement along the row (downhill +) after `duration` of the
// mobile grains added by `place` (their mean), and their final largest speed.
struct Incline {
  double moved_m = 0, speed_m_s = 0;
};

template <class Place>
Incline on_incline(double beta, double rf, double s, int n_row, double duration, Place place, double mur = 0.0) {
  ss::Scene sc = hand_scene(0.5, 0.8, 2.0 * rf / kD);
  sc.contact.rolling_friction = mur;
  ss::World w(sc);
  w.walls = false;
  const Row row = add_row(w, 0.0, 0.0, n_row, rf, s, beta);
  const size_t first = w.grains.size();
  place(w, row);
  w.init();
  auto along = [&] {
    double sum = 0;
    for (size_t i = first; i < w.grains.size(); ++i) sum += w.grains.x[i] * row.tx() + w.grains.y[i] * row.ty();
    return sum / double(w.grains.size() - first);
  };
  const double p0 = along();
  while (w.grains.time_s < duration) w.step();
  Incline out;
  out.moved_m = along() - p0;
  for (size_t i = first; i < w.grains.size(); ++i)
    out.speed_m_s = std::max(out.speed_m_s, std::hypot(w.grains.vx[i], w.grains.vy[i]));
  return out;
}

// A disk (radius d/2) in the seat between two touching floor grains (diameter 1.5 d) of the
// inclined row. The seat holds it while gravity points inside the angle of the two contact
// normals, i.e. for beta < theta = asin(s / (2 (R + R_f))) = asin(0.6) = 36.87 deg; above, it
// rolls over the downhill grain, and since every seat of the row is the same, keeps going.
// (Friction does not enter: rolling over a grain needs no slip.)
TEST(Incline, DiskInSeatOfFloorRowSticksBelowSeatAngleAndRollsAbove) {
  const double R = 0.5 * kD, rf = 0.75 * kD, s = 1.5 * kD;
  const double theta = std::asin(0.5 * s / (R + rf));
  ASSERT_NEAR(theta * 180 / kPi, 36.87, 0.01);
  auto place = [&](ss::World& w, const Row& row) {
    w.grains.add(row.seat_x(2, R), row.seat_y(2, R), R, w.areal_density(), false);
  };
  const Incline stick = on_incline(0.75 * theta, rf, s, 30, 0.03, place);
  EXPECT_LT(std::fabs(stick.moved_m), 1e-3 * kD) << "beta = 0.75 theta moved " << stick.moved_m << " m";
  EXPECT_LT(stick.speed_m_s, 1e-5) << "beta = 0.75 theta";
  const Incline roll = on_incline(1.25 * theta, rf, s, 30, 0.08, place);
  EXPECT_GT(roll.moved_m, 3.0 * s) << "beta = 1.25 theta moved only " << roll.moved_m << " m";
}

// A rigid block that cannot roll: two touching grains whose rotation is locked (inverse inertia
// 0, as for a glued cluster) in seats of a dense floor row (diameter d, spacing 0.1 d). Contact
// normals lean by theta = asin(0.05) = 2.87 deg either side of the row normal, and each carries a
// friction cone of half-angle atan(mu); the reaction can balance gravity while
// beta < beta_c = atan(mu) + theta = 41.5 deg (mu = 0.8). Below it the block sticks; above it
// slides, and every seat being the same, keeps sliding. A free (rotating) disk in the same seat
// rolls away already at 35 deg (its threshold is theta alone): rotation is what the block lacks.
TEST(Incline, NonRotatingBlockSticksBelowFrictionAngleAndSlidesAbove) {
  const double R = 0.5 * kD, rf = 0.5 * kD, s = 0.1 * kD, mu = 0.8;
  const double theta = std::asin(0.5 * s / (R + rf));
  const double beta_c = std::atan(mu) + theta;
  ASSERT_NEAR(beta_c * 180 / kPi, 41.53, 0.01);
  auto block = [&](ss::World& w, const Row& row) {
    // seats 20 and 30: centres 10 s = 2 R apart, the two grains touch
    for (int k : {20, 30}) {
      const uint32_t i = w.grains.add(row.seat_x(k, R), row.seat_y(k, R), R, w.areal_density(), false);
      w.grains.inv_I[i] = 0.0;
    }
  };
  const double deg = kPi / 180.0;
  const Incline stick = on_incline(35 * deg, rf, s, 200, 0.03, block);
  EXPECT_LT(std::fabs(stick.moved_m), 1e-3 * kD) << "35 deg: block moved " << stick.moved_m << " m";
  EXPECT_LT(stick.speed_m_s, 1e-5) << "35 deg";
  const Incline slide = on_incline(48 * deg, rf, s, 200, 0.03, block);
  EXPECT_GT(slide.moved_m, 0.5 * kD) << "48 deg: block moved only " << slide.moved_m << " m";
  auto disk = [&](ss::World& w, const Row& row) {
    w.grains.add(row.seat_x(20, R), row.seat_y(20, R), R, w.areal_density(), false);
  };
  const Incline roll = on_incline(35 * deg, rf, s, 200, 0.03, disk);
  EXPECT_GT(roll.moved_m, 0.5 * kD) << "35 deg: a rotating disk moved only " << roll.moved_m << " m";
}

// ------------------------------------------------------------------ rolling resistance

// contact.rolling_friction = mu_r (physics/laws/cundall_strack.h): a torque up to mu_r R_r |F_n| against
// the relative rotation of the two grains, R_r = r_i r_j / (r_i + r_j).
//
// A disk (radius R = d/2) rolling without slip at v0 on the large fixed grain (radius 50 d, flat
// on the scale of the roll, started symmetric about its top). On the cap the torque is
// M = mu_r R_r m g, and the energy 1/2 (m + I/R^2) v^2 falls at M v / R: a constant deceleration
// a = mu_r (R_r / R) m g / (m + I / R^2) (2/3 mu_r g R_r / R for a disk), so that it stops after
// v0^2 / (2 a), and then stays, held by the rolling spring. Without rolling resistance it keeps
// rolling.
struct RollStop {
  double distance_m = 0, predicted_m = 0, t_stop_s = 0, speed_after_m_s = 0, drift_after_m = 0;
};
RollStop roll_to_a_stop(double mur) {
  ss::Scene s = hand_scene(0.5, 0.8, 100.0);
  s.contact.rolling_friction = mur;
  ss::World w(s);
  w.walls = false;
  const double R = 0.5 * kD, Rt = 50.0 * kD, v0 = 0.01, g = w.gravity();
  const double m = mass_of(w, R), dw = m * g / s.contact.kn_N_per_m;
  const double I = 0.5 * m * R * R, Rr = R * Rt / (R + Rt);
  const double a_pred = (mur > 0 ? mur : 0.1) * (Rr / R) * m * g / (m + I / (R * R));
  RollStop out;
  out.predicted_m = v0 * v0 / (2.0 * a_pred);
  out.t_stop_s = v0 / a_pred;
  const double x0 = -0.5 * out.predicted_m;
  w.grains.add(0.0, -Rt, Rt, w.areal_density(), true);
  const uint32_t i = w.grains.add(x0, std::sqrt((R + Rt - dw) * (R + Rt - dw) - x0 * x0) - Rt, R, w.areal_density(), false);
  EXPECT_NEAR(1.0 / w.grains.inv_I[i], I, 1e-9 * I);
  w.grains.vx[i] = v0;
  w.grains.w[i] = -v0 / R;  // rolling: the contact point at rest
  w.init();
  while (w.grains.time_s < 1.5 * out.t_stop_s) w.step();
  out.distance_m = w.grains.x[i] - x0;
  const double x_stop = w.grains.x[i];
  while (w.grains.time_s < 2.0 * out.t_stop_s) w.step();
  out.speed_after_m_s = std::hypot(w.grains.vx[i], w.grains.vy[i]);
  out.drift_after_m = std::fabs(w.grains.x[i] - x_stop);
  return out;
}

TEST(RollingResistance, RollingDiskStopsAtTheDistanceOfItsTorque) {
  for (double mur : {0.05, 0.2}) {
    const RollStop r = roll_to_a_stop(mur);
    std::printf("mu_r = %.2f: stopped after %.4g m, predicted %.4g m (ratio %.4f); speed after %.3g m/s\n", mur,
                r.distance_m, r.predicted_m, r.distance_m / r.predicted_m, r.speed_after_m_s);
    EXPECT_NEAR(r.distance_m / r.predicted_m, 1.0, 0.005) << "mu_r = " << mur << ": stopped after " << r.distance_m
                                                         << " m, predicted " << r.predicted_m << " m";
    EXPECT_LT(r.speed_after_m_s, 1e-4 * 0.01) << "mu_r = " << mur;
    EXPECT_LT(r.drift_after_m, 1e-4 * kD) << "mu_r = " << mur;
  }
  // the same roll without rolling resistance: after the time mu_r = 0.1 would take to stop, it
  // has gone twice that distance and still rolls (a little faster: it is past the grain's top)
  const RollStop free = roll_to_a_stop(0.0);
  EXPECT_GT(free.distance_m, 1.4 * free.predicted_m);
  EXPECT_GT(free.speed_after_m_s, 0.01);
}

// A disk in a seat of a dense inclined row of fixed grains of its own size (spacing 0.02 d: the
// seat holds it only below asin(0.01) = 0.57 deg). With rolling resistance the two contacts can
// take a torque of mu_r R_r m g cos(beta) in all, R_r = R / 2; rolling needs m g sin(beta) R, so
// the disk rests while tan(beta) < mu_r / 2 (+ the seat's 0.57 deg): 11.9 deg at mu_r = 0.4. It
// rests at 9 deg; at 15 deg it rolls down with the acceleration the torque leaves,
// a = g (sin(beta) - (mu_r / 2) cos(beta)) / (1 + I / (m R^2)), 0.43 m/s^2 against 1.69 without
// it (measured: 2.3 % below, the bumps of the row); without rolling resistance it rolls at 9 deg.
TEST(RollingResistance, DiskOnInclinedRowRestsBelowTheRollingAngleAndRollsAbove) {
  const double R = 0.5 * kD, rf = 0.5 * kD, s = 0.02 * kD, deg = kPi / 180.0, mur = 0.4;
  auto disk = [&](ss::World& w, const Row& row) {
    w.grains.add(row.seat_x(40, R), row.seat_y(40, R), R, w.areal_density(), false);
  };
  const Incline rest = on_incline(9 * deg, rf, s, 300, 0.03, disk, mur);
  EXPECT_LT(std::fabs(rest.moved_m), 1e-3 * kD) << "9 deg, mu_r = 0.4: moved " << rest.moved_m << " m";
  EXPECT_LT(rest.speed_m_s, 1e-5) << "9 deg, mu_r = 0.4";
  const double T = 0.03, a = 9.81 * (std::sin(15 * deg) - 0.5 * mur * std::cos(15 * deg)) / 1.5;
  const Incline roll = on_incline(15 * deg, rf, s, 300, T, disk, mur);
  EXPECT_NEAR(roll.moved_m / (0.5 * a * T * T), 1.0, 0.05) << "15 deg, mu_r = 0.4: moved " << roll.moved_m << " m";
  const Incline free = on_incline(9 * deg, rf, s, 300, 0.03, disk, 0.0);
  EXPECT_GT(free.moved_m, 0.5 * kD) << "9 deg, no rolling resistance: moved only " << free.moved_m << " m";
}

}  // namespace
