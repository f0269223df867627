// Coarse-grained flow fields and evenly spaced streamlines (physics/coarse_grain, physics/streamlines).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "physics/analysis/coarse_grain.h"
#include "physics/analysis/streamlines.h"

using namespace ss;

namespace {

// A dense random-radius pile on a triangular lattice filling [0, 40 mm] x [0, 10 mm], every
// grain moving with (vx, vy); a slider at xs moving with (ux, 0).
FrameSnapshot moving_pile(double vx, double vy, double xs, double ux, uint32_t seed = 3) {
  FrameSnapshot s;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.4e-3, 0.5e-3);
  const double d = 1e-3 * 0.5, dy = d * std::sqrt(3.0) / 2;
  for (int j = 0; j * dy < 10e-3; ++j)
    for (int i = 0; i * d < 40e-3; ++i) {
      s.x_m.push_back((i + 0.5 * (j % 2)) * d);
      s.y_m.push_back(j * dy);
      s.r_m.push_back(0.5 * U(rng));
      s.vx_m_s.push_back(vx);
      s.vy_m_s.push_back(vy);
      s.omega_rad_s.push_back(0);
      s.fixed.push_back(0);
      s.active.push_back(1);
    }
  s.has_tool = true;
  s.tool_x_m = xs;
  s.tool_vx_m_s = ux;
  s.drive_speed_m_s = ux;
  return s;
}

FlowFieldParams grid_params() {
  FlowFieldParams p;
  p.x_min_m = -15e-3; p.x_max_m = 15e-3; p.y_min_m = -2e-3; p.y_max_m = 12e-3;
  p.cell_m = 0.25e-3; p.kernel_width_m = 0.25e-3;
  return p;
}

double min_distance_between_lines(const std::vector<Streamline>& lines) {
  double best = 1e300;
  for (size_t a = 0; a < lines.size(); ++a)
    for (size_t b = a + 1; b < lines.size(); ++b)
      for (size_t i = 0; i < lines[a].size(); ++i)
        for (size_t j = 0; j < lines[b].size(); ++j)
          best = std::min(best, std::hypot(lines[a].x_m[i] - lines[b].x_m[j], lines[a].y_m[i] - lines[b].y_m[j]));
  return best;
}

}  // namespace

// Grains moving uniformly give that velocity (minus the slider's) wherever the field is defined,
// over several frames with the slider moving on; cells off the pile are masked.
TEST(CoarseGrain, UniformMotionGivesThatVelocity) {
  const double vx = 0.012, vy = -0.003, ux = 0.04;
  FlowField f(grid_params());
  for (int t = 0; t < 4; ++t) f.accumulate(moving_pile(vx, vy, 20e-3 + t * 0.7e-3, ux));
  int valid = 0;
  for (int j = 0; j < f.ny(); ++j)
    for (int i = 0; i < f.nx(); ++i) {
      if (f.masked(i, j)) continue;
      ++valid;
      double u, v;
      f.velocity(i, j, u, v);
      ASSERT_NEAR(u, vx - ux, 1e-12);
      ASSERT_NEAR(v, vy, 1e-12);
    }
  EXPECT_GT(valid, f.nx() * f.ny() / 2);
  // above the pile (y = 12 mm) and below it (y = -2 mm) there is nothing
  EXPECT_TRUE(f.masked(f.nx() / 2, f.ny() - 1));
  EXPECT_TRUE(f.masked(f.nx() / 2, 0));
  // bulk packing fraction of a triangular lattice of these disks: pi/(2 sqrt 3) (r/(d/2))^2 ~ 0.74
  EXPECT_NEAR(f.bulk_density(), 0.74, 0.08);
  const GridField g = f.velocity_grid();
  double u, v;
  ASSERT_TRUE(g.sample(0.1e-3, 5.3e-3, u, v));
  EXPECT_NEAR(u, vx - ux, 1e-12);
}

// Time average as a ratio of averages: sum of momentum over sum of density, not the mean of the
// frames' velocities.
TEST(CoarseGrain, TimeAverageIsARatioOfAverages) {
  FrameSnapshot a = moving_pile(0.01, 0.0, 20e-3, 0.0);
  FrameSnapshot b = moving_pile(0.03, 0.0, 20e-3, 0.0);
  // b: a sparser material (every other grain removed) moving faster
  FrameSnapshot bs = b;
  bs.x_m.clear(); bs.y_m.clear(); bs.r_m.clear(); bs.vx_m_s.clear(); bs.vy_m_s.clear();
  for (size_t g = 0; g < b.grain_count(); g += 2) {
    bs.x_m.push_back(b.x_m[g]); bs.y_m.push_back(b.y_m[g]); bs.r_m.push_back(b.r_m[g]);
    bs.vx_m_s.push_back(b.vx_m_s[g]); bs.vy_m_s.push_back(b.vy_m_s[g]);
  }
  FlowField fa(grid_params()), fb(grid_params()), both(grid_params());
  fa.accumulate(a);
  fb.accumulate(bs);
  both.accumulate(a);
  both.accumulate(bs);
  int checked = 0;
  for (int j = 0; j < both.ny(); ++j)
    for (int i = 0; i < both.nx(); ++i) {
      if (both.masked(i, j) || fa.masked(i, j) || fb.masked(i, j)) continue;
      double u, v, ua, va, ub, vb;
      both.velocity(i, j, u, v);
      fa.velocity(i, j, ua, va);
      fb.velocity(i, j, ub, vb);
      const double ra = fa.density(i, j), rb = fb.density(i, j);
      ASSERT_NEAR(u, (ra * ua + rb * ub) / (ra + rb), 1e-12);
      ++checked;
    }
  EXPECT_GT(checked, 1000);
}

// RK4 with arc-length steps on a solid rotation comes back to its start after one turn, with a
// fourth-order error.
TEST(Streamlines, Rk4OnSolidRotationReturnsToStart) {
  const double w = 3.0;
  GridField g = GridField::from_function(81, 81, -0.02, -0.02, 0.0005, [&](double x, double y) {
    return std::pair{-w * y, w * x};
  });
  const double R = 0.01;
  double err[2];
  for (int pass = 0; pass < 2; ++pass) {
    const int n = pass == 0 ? 60 : 120;
    const double h = 2 * M_PI * R / n;
    double x = R, y = 0;
    for (int k = 0; k < n; ++k) ASSERT_TRUE(rk4_step(g, x, y, h));
    err[pass] = std::hypot(x - R, y);
  }
  EXPECT_LT(err[0], 1e-4 * R);
  EXPECT_LT(err[1], 1e-5 * R);
  EXPECT_GT(err[0] / err[1], 10.0);  // ~16 for fourth order
}

// A uniform field gives straight parallel lines exactly d_sep apart, across the whole domain.
TEST(Streamlines, UniformFieldGivesParallelLinesAtTheSpacing) {
  GridField g = GridField::from_function(81, 41, 0.0, 0.0, 0.25e-3, [](double, double) { return std::pair{0.02, 0.0}; });
  StreamlineParams p;
  p.d_sep_m = 1e-3;
  auto lines = evenly_spaced_streamlines(g, p);
  ASSERT_GE(lines.size(), 9u);
  std::vector<double> ys;
  for (const auto& L : lines) {
    for (size_t k = 0; k < L.size(); ++k) ASSERT_NEAR(L.y_m[k], L.y_m[0], 1e-12);
    EXPECT_LT(L.x_m.front(), p.d_sep_m * p.step_fraction * 1.01);
    EXPECT_GT(L.x_m.back(), g.x_max_m() - p.d_sep_m * p.step_fraction * 1.01);
    EXPECT_NEAR(L.angle_rad[0], 0.0, 1e-12);
    ys.push_back(L.y_m[0]);
  }
  std::sort(ys.begin(), ys.end());
  for (size_t k = 1; k < ys.size(); ++k) EXPECT_NEAR(ys[k] - ys[k - 1], p.d_sep_m, 1e-9);
  EXPECT_GT(ys.front(), 0.0);
  EXPECT_LE(ys.front(), p.d_sep_m);
  EXPECT_LT(ys.back(), g.y_max_m());
  EXPECT_GE(ys.back(), g.y_max_m() - p.d_sep_m);
}

// On a flow with vortices, a saddle and a masked region, no two lines come closer than d_test,
// no line enters the masked cells, and closed orbits are recognised.
TEST(Streamlines, NoTwoLinesCloserThanDTest) {
  const double Lx = 0.02;
  GridField g = GridField::from_function(81, 41, 0.0, 0.0, 0.25e-3, [&](double x, double y) {
    // cellular flow (two counter-rotating vortices) plus a little drift
    const double kx = M_PI / (Lx / 2), ky = M_PI / 0.01;
    return std::pair{std::sin(kx * x) * std::cos(ky * y) + 0.1, -kx / ky * std::cos(kx * x) * std::sin(ky * y)};
  });
  for (int i = 70; i < 81; ++i)
    for (int j = 0; j < 20; ++j) g.valid[g.index(i, j)] = 0;
  StreamlineParams p;
  p.d_sep_m = 0.8e-3;
  auto lines = evenly_spaced_streamlines(g, p);
  ASSERT_GT(lines.size(), 10u);
  EXPECT_GE(min_distance_between_lines(lines), p.d_test_fraction * p.d_sep_m * (1 - 1e-9));
  for (const auto& L : lines)
    for (size_t k = 0; k < L.size(); ++k)
      EXPECT_FALSE(L.x_m[k] > 70 * 0.25e-3 && L.y_m[k] < 19 * 0.25e-3) << "vertex in masked region";

  // pure rotation: lines are closed circles
  GridField rot = GridField::from_function(81, 81, -0.01, -0.01, 0.25e-3, [](double x, double y) { return std::pair{-y, x}; });
  auto circles = evenly_spaced_streamlines(rot, p);
  int closed = 0;
  for (const auto& L : circles) closed += L.closed;
  EXPECT_GT(closed, 5);
  EXPECT_GE(min_distance_between_lines(circles), p.d_test_fraction * p.d_sep_m * (1 - 1e-9));
}

TEST(CoarseGrain, SliderForceProfileAveragesInTheBodyFrame) {
  SliderForceProfile prof;
  FrameSnapshot s;
  s.has_tool = true;
  s.tool_disks.resize(2);
  // the same body-frame force (0, 1 N) on disk 0 seen at two pitches
  for (double th : {0.1, -0.1}) {
    s.tool_theta_rad = th;
    s.tool_disks[0].fx_N = -std::sin(th);
    s.tool_disks[0].fy_N = std::cos(th);
    s.tool_disks[1].fx_N = 2.0;
    s.tool_disks[1].fy_N = 0.0;
    prof.accumulate(s);
  }
  EXPECT_EQ(prof.frames(), 2);
  EXPECT_NEAR(prof.fx_body_N(0), 0.0, 1e-12);
  EXPECT_NEAR(prof.fy_body_N(0), 1.0, 1e-12);
  double fx, fy;
  prof.force_lab(0, 0.2, fx, fy);
  EXPECT_NEAR(fx, -std::sin(0.2), 1e-12);
  EXPECT_NEAR(fy, std::cos(0.2), 1e-12);
  EXPECT_NEAR(prof.fx_body_N(1), 2.0 * std::cos(0.1), 1e-12);
}
