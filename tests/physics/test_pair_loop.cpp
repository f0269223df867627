// The blocked pair loop (physics/engine/pair_loop.h) and its two paths: a law with a vectorized
// force_block() (Cundall-Strack) and a law with only a scalar force() (the generic path, taken by
// any law added later). Both must give the very same bits as the scalar law, pair by pair and
// over a whole run, and so must the two copies of the hot loops (baseline and AVX2, physics/engine/isa.h).
#include <cstdlib>
#include <cstring>
#include <random>
#include <stdexcept>

#include "dem_fixtures.h"
#include "physics/laws/cundall_strack.h"
#include "physics/engine/isa.h"

namespace {

using namespace ss_test;

// The Cundall-Strack law without force_block(): the pair loop calls force() lane by lane. It is a
// second law added from outside the engine, as any new law would be (registered by name here,
// nothing in the stepper changed).
template <class Law>
struct ScalarLaw {
  static constexpr bool kRolling = Law::kRolling;
  Law cs;
  void begin(const ss::PairInput& in, ss::PairHistory& h) const { cs.begin(in, h); }
  void end(ss::PairHistory& h) const { cs.end(h); }
  ss::PairForce force(const ss::PairInput& in, ss::PairHistory& h, double dt) const { return cs.force(in, h, dt); }
  double contact_time(double meff, double ri, double rj) const { return cs.contact_time(meff, ri, rj); }
};
using ScalarCundallStrack = ScalarLaw<ss::CundallStrack>;
using ScalarCundallStrackRolling = ScalarLaw<ss::CundallStrackRolling>;
static_assert(ss::HasForceBlock<ss::CundallStrack>);
static_assert(!ss::HasForceBlock<ScalarCundallStrack>);
static_assert(ss::LawRolls<ScalarCundallStrackRolling> && !ss::LawRolls<ScalarCundallStrack>);

std::unique_ptr<ss::ContactLaw> make_scalar_cundall_strack(const ss::ContactParams& p, double friction) {
  const double kt = p.kt_over_kn * p.kn_N_per_m;
  if (p.rolling_friction > 0.0) {
    ScalarCundallStrackRolling law{ss::CundallStrackRolling{p, p.kn_N_per_m, kt, friction, p.rolling_friction}};
    return std::make_unique<ss::LawAdapter<ScalarCundallStrackRolling>>(law, "test_cundall_strack_scalar");
  }
  ScalarCundallStrack law{ss::CundallStrack{p, p.kn_N_per_m, kt, friction}};
  return std::make_unique<ss::LawAdapter<ScalarCundallStrack>>(law, "test_cundall_strack_scalar");
}
// Registered (explicitly, once) by the tests that use it: Cundall-Strack's keys and bed hash.
void add_scalar_law() {
  if (ss::find_contact_law("test_cundall_strack_scalar")) return;
  ss::LawSpec spec = ss::cundall_strack_law();
  spec.name = "test_cundall_strack_scalar";
  spec.make = make_scalar_cundall_strack;
  ss::add_contact_law(spec);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Sets the instruction set for a scope, and puts the previous one back.
class IsaScope {
 public:
  explicit IsaScope(ss::Isa want) : before_(ss::isa_in_use()) { ss::set_isa(want); }
  ~IsaScope() { ss::set_isa(before_); }

 private:
  ss::Isa before_;
};
// The copies this CPU can run.
std::vector<ss::Isa> isas() {
  std::vector<ss::Isa> v{ss::Isa::baseline};
  if (ss::best_isa() == ss::Isa::avx2) v.push_back(ss::Isa::avx2);
  return v;
}

ss::CundallStrack make_law(double kt_over_kn) {
  ss::ContactParams p;
  p.kt_over_kn = kt_over_kn;
  return ss::CundallStrack{p, p.kn_N_per_m, kt_over_kn * p.kn_N_per_m, 0.8};
}
ss::CundallStrackRolling make_rolling_law(double kt_over_kn, double mur) {
  ss::ContactParams p;
  p.kt_over_kn = kt_over_kn;
  p.rolling_friction = mur;
  return ss::CundallStrackRolling{p, p.kn_N_per_m, kt_over_kn * p.kn_N_per_m, 0.8, mur};
}

// Random touching pairs of grains of the default size: random velocities and springs (on both
// sides of the Coulomb cone), and a third of the pairs slow with a spring tuned onto the cone to
// within 0 .. 1e-6 relative (both sides), where the vectorized test hands over to the exact one.
// Some pairs have no dashpot, some an unstretched spring.
struct Lane {
  ss::PairInput in;
  ss::PairHistory h;
};
// With a rolling law, the rolling springs are random too, a third of them on or near their cap.
template <class Law>
std::vector<Lane> random_lanes(const Law& law, int n, double dt, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Lane> out;
  const double R = 0.25e-3;
  while (static_cast<int>(out.size()) < n) {
    Lane l{};
    const int kind = static_cast<int>(u(rng) * 3.0);  // 0: unstretched, 1: random spring, 2: on the cone
    const double ri = R * (0.8 + 0.4 * u(rng)), rj = R * (0.8 + 0.4 * u(rng));
    const double dist = (ri + rj) * (1.0 - 1e-3 * u(rng)), a = 2.0 * kPi * u(rng);
    const double v = kind == 2 ? 1e-9 : 0.05, w = kind == 2 ? 1e-6 : 200.0;
    l.in = {dist * std::cos(a), dist * std::sin(a), 0.0, ri, rj, v * (u(rng) - 0.5), v * (u(rng) - 0.5),
            w * (u(rng) - 0.5), w * (u(rng) - 0.5), 1e-7};
    l.in.rsq = l.in.dx * l.in.dx + l.in.dy * l.in.dy;
    law.begin(l.in, l.h);
    if (u(rng) < 0.1) l.h.eta_n = l.h.eta_t = 0.0;
    if (kind > 0) {
      // a spring along the tangent
      const double tx = -l.in.dy / dist, ty = l.in.dx / dist, s0 = 1e-6 * (0.1 + 2.0 * u(rng));
      l.h.sx = tx * s0;
      l.h.sy = ty * s0;
    }
    if (kind == 2 && law.kt > 0.0) {
      const double eps = u(rng) < 0.2 ? 0.0 : (u(rng) - 0.5) * std::pow(10.0, -6.0 * (1.0 + u(rng)));
      for (int it = 0; it < 3; ++it) {
        const auto c = law.template core_of<true, false>(l.in, l.h, dt);
        const double scale = c.fnmax / std::sqrt(c.fsq) * (1.0 + eps);
        l.h.sx *= scale;
        l.h.sy *= scale;
      }
    }
    if constexpr (Law::kRolling) {
      ss::PairHistory h0 = l.h;
      const double f = ss::CundallStrack{law.p, law.kn, law.kt, law.mu}.force(l.in, h0, 0.0).fn;
      const double cap = law.kt > 0.0 ? law.mur * std::fabs(f) / law.kt : 0.0;
      const double sign = u(rng) < 0.5 ? -1.0 : 1.0;
      l.h.sr = sign * cap * (kind == 2 ? 1.0 + (u(rng) - 0.5) * 1e-3 : 2.0 * u(rng));
    }
    out.push_back(l);
  }
  return out;
}

// force_block() against force() lane by lane, in blocks of every fill (1 .. kSize lanes).
struct Counts {
  int flagged = 0;        // lanes handed to the exact path (near the cone)
  int capped = 0;         // lanes on the cone after the force (|F_t| = mu |F_n|)
  int flagged_inside = 0; // near the cone, yet inside it
  int rolling_capped = 0; // rolling laws: lanes whose rolling torque is on its cap
};
// pred: the lanes also carry a dashpot predictor dv (contact.dashpot_velocity = predicted), a
// tenth of the velocities or below, some of it zero.
template <class Law>
void expect_block_equals_scalar(const Law& law, double dt, uint64_t seed, Counts& n_, bool pred = false) {
  const int n = 3 * ss::PairBlock::kSize;
  std::vector<Lane> lanes = random_lanes(law, n, dt, seed);
  if (pred) {
    std::mt19937_64 rng(seed + 100);
    std::uniform_real_distribution<double> u(-0.1, 0.1);
    for (Lane& l : lanes) {
      const double k = u(rng) < -0.08 ? 0.0 : 1.0;
      l.in.dvx = k * u(rng) * (std::fabs(l.in.vrx) + 1e-9);
      l.in.dvy = k * u(rng) * (std::fabs(l.in.vry) + 1e-9);
      l.in.dwi = k * u(rng) * std::fabs(l.in.wi);
      l.in.dwj = k * u(rng) * std::fabs(l.in.wj);
    }
  }
  int used = 0, fill = 1;
  while (used < n) {
    ss::PairBlock b;
    b.n = std::min(fill, n - used);
    b.pred = pred;
    for (int l = 0; l < b.n; ++l) {
      const Lane& x = lanes[static_cast<size_t>(used + l)];
      b.dx[l] = x.in.dx;
      b.dy[l] = x.in.dy;
      b.rsq[l] = x.in.rsq;
      b.radi[l] = x.in.radi;
      b.radj[l] = x.in.radj;
      b.vrx[l] = x.in.vrx;
      b.vry[l] = x.in.vry;
      b.wi[l] = x.in.wi;
      b.wj[l] = x.in.wj;
      b.dvx[l] = x.in.dvx;
      b.dvy[l] = x.in.dvy;
      b.dwi[l] = x.in.dwi;
      b.dwj[l] = x.in.dwj;
      b.sx[l] = x.h.sx;
      b.sy[l] = x.h.sy;
      b.eta_n[l] = x.h.eta_n;
      b.eta_t[l] = x.h.eta_t;
      b.sr[l] = x.h.sr;
    }
    law.force_block(b, dt);
    for (int l = 0; l < b.n; ++l) {
      const Lane& x = lanes[static_cast<size_t>(used + l)];
      ss::PairHistory h = x.h;
      const ss::PairForce f = law.force(x.in, h, dt);
      const bool capped = std::fabs(f.ft) >= 0.8 * std::fabs(f.fn) * (1.0 - 1e-12);
      n_.capped += capped;
      n_.flagged += b.flag[l] != 0.0;
      n_.flagged_inside += b.flag[l] != 0.0 && !capped;
      ASSERT_TRUE(same_bits(b.fx[l], f.fx) && same_bits(b.fy[l], f.fy) && same_bits(b.tor[l], f.tor) &&
                  same_bits(b.overlap[l], f.overlap) && same_bits(b.sx_out[l], h.sx) && same_bits(b.sy_out[l], h.sy))
          << "lane " << l << " of a block of " << b.n << ", pair " << used + l << ", dt = " << dt << ": fx "
          << b.fx[l] << " vs " << f.fx << ", sx " << b.sx_out[l] << " vs " << h.sx;
      if constexpr (Law::kRolling) {
        ASSERT_TRUE(same_bits(b.roll[l], f.roll) && same_bits(b.sr_out[l], h.sr))
            << "lane " << l << ": roll " << b.roll[l] << " vs " << f.roll << ", sr " << b.sr_out[l] << " vs " << h.sr;
        const double rr = x.in.radi * x.in.radj / (x.in.radi + x.in.radj);
        n_.rolling_capped += std::fabs(f.roll) >= law.mur * rr * std::fabs(f.fn) * (1.0 - 1e-12);
        EXPECT_LE(std::fabs(f.roll), law.mur * rr * std::fabs(f.fn) * (1.0 + 1e-12)) << "lane " << l;
      }
    }
    used += b.n;
    fill = fill % ss::PairBlock::kSize + 7;
  }
}

TEST(PairLoop, BlockForcesAreBitwiseThoseOfTheScalarLaw) {
  Counts n;
  for (ss::Isa isa : isas()) {
    IsaScope scope(isa);
    SCOPED_TRACE(ss::isa_name(isa));
    for (double kt_over_kn : {2.0 / 7.0, 1.0 / 3.0, 0.0})
      for (double dt : {5e-7, 0.0})
        for (uint64_t seed : {1u, 2u, 3u}) {
          expect_block_equals_scalar(make_law(kt_over_kn), dt, seed, n);
          if (HasFatalFailure()) return;
        }
  }
  // the exact path (pairs near or on the cone) was taken, not only the vectorized one
  EXPECT_GT(n.flagged, 100);
  EXPECT_GT(n.capped, 100);
  EXPECT_GT(n.flagged_inside, 10);
}

// The rolling-resistance law (contact.rolling_friction > 0): its rolling lanes, on and off their
// cap, with and without the dashpot predictor, are bitwise those of force() too, and never exceed
// the cap mu_r R_r |F_n|.
TEST(PairLoop, RollingBlockForcesAreBitwiseThoseOfTheScalarLaw) {
  Counts n;
  for (ss::Isa isa : isas()) {
    IsaScope scope(isa);
    SCOPED_TRACE(ss::isa_name(isa));
    for (double kt_over_kn : {1.0 / 3.0, 0.0})
      for (double dt : {5e-7, 0.0})
        for (bool pred : {false, true})
          for (uint64_t seed : {1u, 2u}) {
            expect_block_equals_scalar(make_rolling_law(kt_over_kn, 0.1), dt, seed, n, pred && dt != 0.0);
            if (HasFatalFailure()) return;
          }
  }
  EXPECT_GT(n.rolling_capped, 100);
  EXPECT_GT(n.capped, 50);
}

// The same with the dashpot predictor in the lanes (force() then takes its Pred path too, except
// on the lanes whose dv is zero, where both paths must still agree).
TEST(PairLoop, BlockForcesWithTheDashpotPredictorAreBitwiseThoseOfTheScalarLaw) {
  Counts n;
  for (ss::Isa isa : isas()) {
    IsaScope scope(isa);
    SCOPED_TRACE(ss::isa_name(isa));
    for (double kt_over_kn : {2.0 / 7.0, 1.0 / 3.0, 0.0})
      for (uint64_t seed : {1u, 2u, 3u}) {
        expect_block_equals_scalar(make_law(kt_over_kn), 5e-7, seed, n, true);
        if (HasFatalFailure()) return;
      }
  }
  EXPECT_GT(n.flagged, 50);
  EXPECT_GT(n.capped, 50);
}

// Two worlds, one with the vectorized law and one with the generic path, over a run in which
// grains fall, land, slide and settle (neighbour-list rebuilds, contacts opening and closing).
class PairLoopRun : public ::testing::TestWithParam<ss::DashpotVelocity> {};

void expect_generic_path_runs_like_the_vectorized_law(ss::DashpotVelocity dashpot, double mur) {
  ss::Scene s = ss::parse_scene("[bed]\nlength_mm = 10\nthickness_mm = 2\nseed = 4\n", "pair_loop");
  s.contact.dashpot_velocity = dashpot;
  s.contact.rolling_friction = mur;
  ss::Scene s2 = s;
  add_scalar_law();
  s2.contact.law = "test_cundall_strack_scalar";
  ss::World a(s), b(s2);
  ASSERT_EQ(b.grain_law().name(), "test_cundall_strack_scalar");
  ss::deposit_bed(a);
  ss::deposit_bed(b);
  a.init();
  b.init();
  ASSERT_TRUE(same_state(a.grains, b.grains));
  const uint64_t builds0 = a.neighbors.builds;
  uint64_t contacts = 0;
  for (int k = 0; k < 12; ++k) {
    a.run(2000);
    b.run(2000);
    ASSERT_TRUE(same_state(a.grains, b.grains)) << "after " << a.grains.step << " steps";
    contacts += a.last_stats.contacts;
  }
  EXPECT_GT(a.neighbors.builds - builds0, 3u);
  EXPECT_GT(contacts, 100u);
  ASSERT_EQ(a.neighbors.j, b.neighbors.j);
  for (size_t k = 0; k < a.neighbors.hist.size(); ++k) {
    const ss::PairHistory ha = a.neighbors.hist[k], hb = b.neighbors.hist[k];
    ASSERT_TRUE(same_bits(ha.sx, hb.sx) && same_bits(ha.sy, hb.sy) && same_bits(ha.sr, hb.sr) &&
                ha.touching == hb.touching)
        << "history " << k;
  }
  if (mur > 0.0) {  // the rolling springs were used
    size_t stretched = 0;
    for (size_t k = 0; k < a.neighbors.hist.size(); ++k) stretched += a.neighbors.hist[k].sr != 0.0;
    EXPECT_GT(stretched, 10u);
  }
}

TEST_P(PairLoopRun, GenericPathRunsBitwiseLikeTheVectorizedLaw) {
  expect_generic_path_runs_like_the_vectorized_law(GetParam(), 0.0);
}

// With rolling resistance (contact.rolling_friction), whose lanes the pair loop gathers and
// scatters only for such a law.
TEST_P(PairLoopRun, GenericPathRunsBitwiseLikeTheVectorizedLawWithRollingResistance) {
  expect_generic_path_runs_like_the_vectorized_law(GetParam(), 0.1);
}

// The same run with the baseline copies of the hot loops and with the AVX2 ones (the law's lanes,
// the kick and the drift): the very same bits.
TEST_P(PairLoopRun, EitherInstructionSetRunsTheSameBits) {
  if (ss::best_isa() != ss::Isa::avx2) GTEST_SKIP() << "this CPU has no AVX2: one copy only";
  ss::Scene s = ss::parse_scene("[bed]\nlength_mm = 10\nthickness_mm = 2\nseed = 5\n", "pair_loop");
  s.contact.dashpot_velocity = GetParam();
  ss::World a(s), b(s);
  {
    IsaScope scope(ss::Isa::baseline);
    ss::deposit_bed(a);
    a.init();
  }
  {
    IsaScope scope(ss::Isa::avx2);
    ss::deposit_bed(b);
    b.init();
  }
  ASSERT_TRUE(same_state(a.grains, b.grains));
  uint64_t contacts = 0;
  for (int k = 0; k < 12; ++k) {
    {
      IsaScope scope(ss::Isa::baseline);
      a.run(2000);
    }
    {
      IsaScope scope(ss::Isa::avx2);
      b.run(2000);
    }
    ASSERT_TRUE(same_state(a.grains, b.grains)) << "after " << a.grains.step << " steps";
    contacts += a.last_stats.contacts;
  }
  EXPECT_GT(contacts, 100u);
}

TEST(Isa, NamesAreParsedAndOthersRefused) {
  EXPECT_EQ(ss::parse_isa("baseline"), ss::Isa::baseline);
  EXPECT_EQ(ss::parse_isa("avx2"), ss::Isa::avx2);
  EXPECT_STREQ(ss::isa_name(ss::Isa::avx2), "avx2");
  try {
    ss::parse_isa("avx512");
    FAIL() << "avx512 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SANDSLIDER_ISA = \"avx512\""), std::string::npos) << e.what();
  }
  // the command line refuses a value it does not know, naming it
  ::setenv("SANDSLIDER_ISA", "avx-512", 1);
  EXPECT_NE(ss::isa_environment_error().find("SANDSLIDER_ISA = \"avx-512\": unknown"), std::string::npos)
      << ss::isa_environment_error();
  ::setenv("SANDSLIDER_ISA", "baseline", 1);
  EXPECT_EQ(ss::isa_environment_error(), "");
  ::unsetenv("SANDSLIDER_ISA");
  EXPECT_EQ(ss::isa_environment_error(), "");
  // asking for more than the CPU has gives what it has
  IsaScope scope(ss::Isa::avx2);
  EXPECT_EQ(ss::isa_in_use(), ss::best_isa());
  EXPECT_EQ(ss::set_isa(ss::Isa::baseline), ss::Isa::baseline);
}

INSTANTIATE_TEST_SUITE_P(DashpotVelocity, PairLoopRun,
                         ::testing::Values(ss::DashpotVelocity::HalfStep, ss::DashpotVelocity::Predicted));

}  // namespace
