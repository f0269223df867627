// Known-answer tests of a settled bed (ss::deposit_bed + ss::settle_bed, 20 mm x 3 mm): the floor
// and the side walls carry the weight, the vertical force across a horizontal line equals the
// weight above it, the packing fraction is that of a 2D random packing, the bed is at rest and
// stays so, also when moved to x = 3 m (the case float positions fail).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "dem_fixtures.h"
#include "physics/experiment/bed.h"

namespace {

using namespace ss_test;

struct Support {
  double weight = 0, floor = 0, walls = 0;  // [N], vertical
};

// Vertical forces on the mobile grains from the fixed floor grains and from the side walls,
// recomputed from the state (pair_force_now), and the weight of the mobile grains.
Support support(const ss::World& w) {
  const ss::GrainState& g = w.grains;
  const ss::NeighborList& nl = w.neighbors;
  Support s;
  for (size_t i = 0; i < g.size(); ++i)
    if (!g.fixed[i]) s.weight += g.m[i] * w.gravity();
  for (uint32_t i : nl.rows)
    for (uint32_t k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      const uint32_t j = nl.j[k];
      if (g.fixed[i] == g.fixed[j]) continue;
      const ss::PairForce f = pair_force_now(w, i, j, nl.hist[k]);
      s.floor += g.fixed[j] ? f.fy : -f.fy;  // on the mobile one
    }
  for (int side = 0; side < 2; ++side)
    for (uint32_t i = 0; i < g.size(); ++i)
      if (!g.fixed[i]) s.walls += wall_force_now(w, side, i).fy;
  return s;
}

struct LineForce {
  double across = 0;   // vertical force on A from the grains whose centres lie below the line
  double lateral = 0;  // vertical force on A from grains above the line outside the column
  double weight = 0;   // weight of A
  int grains = 0;
};

// A = mobile grains with centre above y_line and x in [xa, xb]. Its balance is
// across + lateral = weight; `across` is the "vertical stress at depth" times the width.
LineForce line_force(const ss::World& w, double y_line, double xa, double xb) {
  const ss::GrainState& g = w.grains;
  const ss::NeighborList& nl = w.neighbors;
  auto in_a = [&](uint32_t i) { return !g.fixed[i] && g.y[i] > y_line && g.x[i] >= xa && g.x[i] <= xb; };
  LineForce out;
  for (uint32_t i = 0; i < g.size(); ++i)
    if (in_a(i)) {
      out.weight += g.m[i] * w.gravity();
      ++out.grains;
    }
  for (uint32_t i : nl.rows)
    for (uint32_t k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      const uint32_t j = nl.j[k];
      const bool ai = in_a(i), aj = in_a(j);
      if (ai == aj) continue;  // internal to A, or not touching A
      const ss::PairForce f = pair_force_now(w, i, j, nl.hist[k]);
      const uint32_t other = ai ? j : i;
      const double fy_on_a = ai ? f.fy : -f.fy;
      (g.y[other] <= y_line ? out.across : out.lateral) += fy_on_a;
    }
  return out;
}

// A bed "at rest" (every grain slower than 0.1 mm/s) still rings: at contact frequencies of
// ~1e5 rad/s such speeds mean accelerations of order g, so instantaneous contact forces carry
// inertia of the order of a grain's weight. Balances are therefore time-averaged over
// `steps` steps (sampled every 10), which removes the ringing.
Support mean_support(ss::World& w, int steps) {
  Support s;
  const int n = steps / 10;
  for (int k = 0; k < n; ++k) {
    w.run(10);
    const Support one = support(w);
    s.weight = one.weight;
    s.floor += one.floor / n;
    s.walls += one.walls / n;
  }
  return s;
}

LineForce mean_line_force(ss::World& w, double y_line, double xa, double xb, int steps) {
  LineForce lf;
  const int n = steps / 10;
  for (int k = 0; k < n; ++k) {
    w.run(10);
    const LineForce one = line_force(w, y_line, xa, xb);
    lf.weight = one.weight;
    lf.grains = one.grains;
    lf.across += one.across / n;
    lf.lateral += one.lateral / n;
  }
  return lf;
}

// Area fraction of the grains in the box [xa, xb] x [ya, yb], by rasterising every grain on a
// grid of spacing h (exact partial areas at the box edges, unlike counting centres).
double area_fraction(const ss::GrainState& g, double xa, double xb, double ya, double yb, double h) {
  const int nx = static_cast<int>((xb - xa) / h), ny = static_cast<int>((yb - ya) / h);
  std::vector<uint8_t> cov(static_cast<size_t>(nx) * ny, 0);
  for (size_t i = 0; i < g.size(); ++i) {
    const int i0 = std::max(0, static_cast<int>((g.x[i] - g.r[i] - xa) / h) - 1);
    const int i1 = std::min(nx - 1, static_cast<int>((g.x[i] + g.r[i] - xa) / h) + 1);
    const int j0 = std::max(0, static_cast<int>((g.y[i] - g.r[i] - ya) / h) - 1);
    const int j1 = std::min(ny - 1, static_cast<int>((g.y[i] + g.r[i] - ya) / h) + 1);
    for (int jj = j0; jj <= j1; ++jj)
      for (int ii = i0; ii <= i1; ++ii) {
        const double px = xa + (ii + 0.5) * h - g.x[i], py = ya + (jj + 0.5) * h - g.y[i];
        if (px * px + py * py < g.r[i] * g.r[i]) cov[static_cast<size_t>(jj) * nx + ii] = 1;
      }
  }
  size_t k = 0;
  for (uint8_t c : cov) k += c;
  return double(k) / double(cov.size());
}

TEST(SettledBed, FloorAndWallsCarryTheWholeWeight) {
  auto w = load_settled_bed();
  const Support s = mean_support(*w, 2000);
  ASSERT_GT(s.weight, 0);
  // In (time-averaged) equilibrium: floor + walls = weight.
  EXPECT_NEAR((s.floor + s.walls) / s.weight, 1.0, 0.01)
      << "floor " << s.floor << " N, walls " << s.walls << " N, weight " << s.weight << " N";
  // The side walls' friction carries only a small share in a bed 40 d wide and 6 d deep
  // (Janssen length ~ L / (2 K mu) >> h0): measured floor alone / weight = 0.986 ... 1.007 for
  // seeds 1-6 (time-averaged), so the floor reaction alone is asserted within 2 %.
  EXPECT_NEAR(s.floor / s.weight, 1.0, 0.02) << "floor alone carries " << s.floor / s.weight << " of the weight";
}

// The vertical force across a horizontal line under a column of the bed, against the weight of
// the column's grains above the line. The column is the central 80 % (16 mm = 32 d, 2 mm from
// each wall): the shear carried by the column's sides is a few grain forces, not averaged out by
// statistics in so small a bed (measured: 2-3 % of the weight for 32 d, up to 12 % for 20 d).
TEST(SettledBed, VerticalForceAtDepthMatchesWeightAbove) {
  auto w = load_settled_bed();
  const ss::BedInfo& info = settled_bed().info;
  const double L = w->scene().bed.length_m;
  for (double frac : {0.25, 0.5, 0.75}) {
    const double y_line = info.floor_top_m + frac * info.thickness_m;
    const LineForce lf = mean_line_force(*w, y_line, 0.1 * L, 0.9 * L, 1000);
    ASSERT_GT(lf.grains, 30);
    EXPECT_NEAR((lf.across + lf.lateral) / lf.weight, 1.0, 0.01) << "column balance at " << frac << " h0";
    EXPECT_NEAR(lf.across / lf.weight, 1.0, 0.05)
        << "line at " << frac << " h0 above the floor: across " << lf.across << " N, weight above " << lf.weight
        << " N (" << lf.grains << " grains), lateral " << lf.lateral << " N";
  }
}

// 2D random packings of polydisperse disks: 0.78 (loose, high friction) to 0.86 (close). Both the
// bed's own measure (centres counted in a box) and an area fraction from rasterised grains over
// the bulk (5 d from the walls, 1 d above the floor grains' tops, 1.5 d below the surface).
// Deposition with mu = 0.8 packs loosely: for seeds 1-6 of this scene the two measures range
// over 0.774-0.834 and 0.775-0.805 (seed 3: 0.798 and 0.805), at the lower end of the range.
TEST(SettledBed, PackingFractionIsInThe2DRandomRange) {
  const ss::BedInfo& info = settled_bed().info;
  EXPECT_GE(info.packing_fraction, 0.78);
  EXPECT_LE(info.packing_fraction, 0.86);
  auto w = load_settled_bed();
  const double L = w->scene().bed.length_m;
  const double phi = area_fraction(w->grains, 5 * kD, L - 5 * kD, info.floor_top_m + kD, info.surface_y_m - 1.5 * kD,
                                   0.01 * kD);
  EXPECT_GE(phi, 0.78);
  EXPECT_LE(phi, 0.86);
  // and the bed has the thickness it was built for (deposit aims at 3 mm at a packing of 0.82)
  EXPECT_NEAR(info.thickness_m, 3e-3, 0.5e-3);
}

// bed.settle_friction = 0: the grains settle without friction and pack closer than at the
// scene's mu = 0.8 (the same seed: 0.798 above), into the 2D close range; the bed is then stepped
// with mu = 0.8 again (a pair pushed far along its tangent is capped at 0.8 |F_n|), and its hash
// is its own.
TEST(SettledBed, FrictionlessSettlingPacksDenserAndTheRunKeepsItsFriction) {
  ss::Scene s = small_bed_scene();
  s.bed.settle_friction = 0.0;
  EXPECT_NE(ss::bed_hash(s), ss::bed_hash(small_bed_scene()));
  ss::World w(s);
  const ss::BedInfo info = ss::prepare_bed(w, cached_bed_options(), nullptr);
  EXPECT_GT(info.packing_fraction, settled_bed().info.packing_fraction + 0.02)
      << "mu = 0 while settling: " << info.packing_fraction << ", mu = 0.8: " << settled_bed().info.packing_fraction;
  EXPECT_LE(info.packing_fraction, 0.87);
  const double R = 0.5 * kD;
  ss::PairInput in{2 * R - 1e-6, 0.0, 0.0, R, R, 0.0, 0.0, 0.0, 0.0, 1e-7};
  in.rsq = in.dx * in.dx;
  ss::PairHistory h;
  h.touching = 1;
  h.sy = 1e-3;  // far beyond the cone
  const ss::PairForce f = w.grain_law().pair(in, h, 0.0);
  EXPECT_NEAR(std::fabs(f.ft) / std::fabs(f.fn), 0.8, 1e-9);
}

TEST(SettledBed, IsAtRestAndStaysAtRest) {
  const SettledBed& b = settled_bed();
  EXPECT_LT(b.info.max_speed_m_s, b.scene.bed.rest_speed_m_s);
  auto w = load_settled_bed();
  const std::vector<double> x0 = w->grains.x, y0 = w->grains.y;
  double vmax = 0;
  for (int k = 0; k < 40; ++k) {
    w->run(100);
    vmax = std::max(vmax, w->max_speed_m_s());
  }
  EXPECT_LT(vmax, b.scene.bed.rest_speed_m_s) << "a grain moved at " << vmax << " m/s within 4000 steps";
  double moved = 0;
  for (size_t i = 0; i < x0.size(); ++i) moved = std::max(moved, std::hypot(w->grains.x[i] - x0[i], w->grains.y[i] - y0[i]));
  EXPECT_LT(moved, 1e-3 * kD);
}

// The same bed moved to x = 3 m (the far end of the paper's bed). Double positions have a
// spacing of 4.4e-16 m there, float ones 2.4e-7 m, 200 times the weight overlap of a grain
// (m g / k_N = 1.2e-9 m): in float the bed would explode or sink; in double it must stay at rest
// and carry its weight exactly as at x = 0.
TEST(Precision, BedMovedToThreeMetresStaysAtRestAndCarriesItsWeight) {
  auto ref = load_settled_bed();
  auto w = load_settled_bed();
  const double shift = 3.0;
  for (auto& x : w->grains.x) x += shift;
  w->wall_xlo += shift;
  w->wall_xhi += shift;
  w->init();  // new list from the moved positions; histories kept (law time step 0)
  ref->init();
  const int steps = 2000;
  ref->run(steps);
  w->run(steps);
  EXPECT_LT(w->max_speed_m_s(), w->scene().bed.rest_speed_m_s);
  // every grain where it is in the bed at x = 0, to far better than the weight overlap
  double dmax = 0;
  for (size_t i = 0; i < w->grains.size(); ++i)
    dmax = std::max(dmax, std::hypot(w->grains.x[i] - shift - ref->grains.x[i], w->grains.y[i] - ref->grains.y[i]));
  const double m = mass_of(*w, 0.5 * kD);
  EXPECT_LT(dmax, 0.01 * m * w->gravity() / w->scene().contact.kn_N_per_m);
  const Support s = support(*w), s0 = support(*ref);
  EXPECT_NEAR(s.floor / s0.floor, 1.0, 1e-3) << "floor reaction at 3 m vs at 0";
  const Support sm = mean_support(*w, 1000);
  EXPECT_NEAR(sm.floor / sm.weight, 1.0, 0.01);
}

}  // namespace
