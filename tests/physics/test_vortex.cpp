// The vortex detector (physics/analysis/vortex.h) on fields whose answer is known: a Rankine
// vortex and a solid-body rotation (centre, circulation, sense), none in a uniform shear flow or at
// a saddle, and the vorticity of a solid-body rotation.
#include <gtest/gtest.h>

#include <cmath>

#include "physics/analysis/vortex.h"

using namespace ss;

namespace {

constexpr double kDx = 0.25e-3;  // a cell, as the flow command's default for d = 0.5 mm

// An n x n grid from (0, 0) of cell kDx.
template <class F>
GridField field(int n, F f) {
  return GridField::from_function(n, n, 0.0, 0.0, kDx, f);
}

// A Rankine vortex centred at (xc, yc): solid rotation Omega inside radius R, Omega R^2 / r outside,
// counter-clockwise for Omega > 0. Its circulation outside the core is 2 pi Omega R^2.
GridField rankine(int n, double xc, double yc, double omega, double R) {
  return field(n, [=](double x, double y) {
    const double dx = x - xc, dy = y - yc, r2 = dx * dx + dy * dy;
    const double k = r2 < R * R ? omega : omega * R * R / r2;  // v_theta / r
    return std::pair<double, double>{-k * dy, k * dx};
  });
}

}  // namespace

TEST(Vortex, RankineVortexCentreWithinOneCellAndCirculationWithinTenPercent) {
  const int n = 61;
  const double xc = 30.37 * kDx, yc = 28.81 * kDx, omega = 4.0, R = 8 * kDx;  // 4 rad/s, a 2 mm core
  for (double sense : {1.0, -1.0}) {
    const VortexSearch s = find_vortices(rankine(n, xc, yc, sense * omega, R));
    ASSERT_EQ(s.vortices.size(), 1u) << "sense " << sense;
    const Vortex& v = s.vortices[0];
    EXPECT_LT(std::hypot(v.x_m - xc, v.y_m - yc), kDx);
    const double gamma = sense * 2 * M_PI * omega * R * R;
    EXPECT_NEAR(v.circulation_m2_s, gamma, 0.1 * std::fabs(gamma));
    EXPECT_EQ(v.counter_clockwise(), sense > 0);
    EXPECT_NEAR(v.swirl_s, omega, 0.05 * omega);  // the core turns at Omega
    EXPECT_NEAR(v.spiral_s, 0.0, 0.05 * omega);   // a centre, not a spiral
    // the closed rings reach out to about the nearest edge of the grid (28.81 cells away)
    EXPECT_GE(v.closed_rings, 24);
    EXPECT_LE(v.closed_rings, 29);
  }
}

// Solid-body rotation: circulation round a line is 2 Omega times the area it encloses, and the
// outermost closed line reaches to about the nearest edge.
TEST(Vortex, SolidBodyRotationCirculationIsTwiceOmegaTimesTheArea) {
  const int n = 41;
  const double xc = 22.6 * kDx, yc = 19.3 * kDx, omega = -2.5;
  const GridField g = field(n, [=](double x, double y) {
    return std::pair<double, double>{-omega * (y - yc), omega * (x - xc)};
  });
  const VortexSearch s = find_vortices(g);
  ASSERT_EQ(s.vortices.size(), 1u);
  const Vortex& v = s.vortices[0];
  EXPECT_LT(std::hypot(v.x_m - xc, v.y_m - yc), kDx);
  EXPECT_FALSE(v.counter_clockwise());
  EXPECT_NEAR(v.area_m2, M_PI * v.radius_m * v.radius_m, 0.05 * v.area_m2);  // a circle
  EXPECT_NEAR(v.circulation_m2_s, 2 * omega * v.area_m2, 0.1 * std::fabs(2 * omega * v.area_m2));
  EXPECT_NEAR(v.radius_m, 17.4 * kDx, 1.5 * kDx);  // nearest edge: the right one, 40 - 22.6 cells away
  for (double w : vorticity(g)) {
    if (std::isnan(w)) continue;
    EXPECT_NEAR(w, 2 * omega, 1e-9);
  }
}

// A uniform shear flow (with its zero line inside the grid), a saddle and a uniform stream have
// stagnation lines or points of the wrong kind, or none: no vortex.
TEST(Vortex, NoneInAShearFlowASaddleOrAUniformStream) {
  const int n = 41;
  const double yc = 17.5 * kDx, gamma = 30.0;
  const VortexSearch shear = find_vortices(field(n, [=](double, double y) {
    return std::pair<double, double>{gamma * (y - yc), 0.0};
  }));
  EXPECT_TRUE(shear.vortices.empty());
  EXPECT_TRUE(shear.rejected.empty());
  const VortexSearch saddle = find_vortices(field(n, [=](double x, double y) {
    return std::pair<double, double>{x - 20.3 * kDx, -(y - 19.7 * kDx)};
  }));
  EXPECT_TRUE(saddle.vortices.empty());
  EXPECT_EQ(saddle.stagnation_points, 1);
  EXPECT_TRUE(find_vortices(field(n, [](double, double) { return std::pair<double, double>{-0.04, 0.001}; })).vortices.empty());
}

// A vortex carried past in a stream is no recirculation in that frame: a Rankine vortex weaker
// than the stream (Omega R < U) has no stagnation point of complex type.
TEST(Vortex, VortexWeakerThanTheStreamIsNone) {
  const int n = 61;
  const double R = 8 * kDx, omega = 4.0, U = 2.0 * omega * R;
  GridField g = rankine(n, 30.4 * kDx, 30.2 * kDx, omega, R);
  for (double& u : g.vx) u += U;
  EXPECT_TRUE(find_vortices(g).vortices.empty());
}

// The ring test stops at masked nodes: a vortex whose field is valid only within 10 cells of the
// centre closes rings up to there and no further.
TEST(Vortex, MaskedNodesBoundTheRings) {
  const int n = 61;
  const double xc = 30.5 * kDx, yc = 30.5 * kDx;
  GridField g = rankine(n, xc, yc, 4.0, 8 * kDx);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      if (std::hypot(i * kDx - xc, j * kDx - yc) > 10 * kDx) g.valid[g.index(i, j)] = 0;
  const VortexSearch s = find_vortices(g);
  ASSERT_EQ(s.vortices.size(), 1u);
  EXPECT_GE(s.vortices[0].closed_rings, 7);
  EXPECT_LE(s.vortices[0].closed_rings, 9);
}

// Two stagnation points inside one recirculation cell (a noisy field) are one vortex, with the
// cell's circulation; the other point is listed among the rejected.
TEST(Vortex, APointInsideAStrongerVortexIsTheSameVortex) {
  const int n = 61;
  const double xc = 30.4 * kDx, yc = 30.2 * kDx, R = 8 * kDx;
  GridField g = rankine(n, xc, yc, 4.0, R);
  // a small eddy of the same sense 4 cells off the centre, with a centre of its own
  const GridField e = rankine(n, xc + 4 * kDx, yc, 20.0, 1.5 * kDx);
  for (size_t q = 0; q < g.vx.size(); ++q) {
    const double x = (q % n) * kDx - (xc + 4 * kDx), y = (q / n) * kDx - yc;
    if (std::hypot(x, y) < 3 * kDx) { g.vx[q] += e.vx[q]; g.vy[q] += e.vy[q]; }
  }
  const VortexSearch s = find_vortices(g);
  ASSERT_EQ(s.vortices.size(), 1u);
  EXPECT_LT(std::hypot(s.vortices[0].x_m - xc, s.vortices[0].y_m - yc), 4.5 * kDx);  // one of the two centres
  const double gamma = 2 * M_PI * 4.0 * R * R;
  EXPECT_NEAR(s.vortices[0].circulation_m2_s, gamma, 0.1 * gamma);
  EXPECT_GE(s.rejected.size(), 1u) << "the eddy's own centre was found";
}
