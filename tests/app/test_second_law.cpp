// A second contact law, defined here and nowhere else: frictionless Hooke (a linear spring and a
// normal dashpot of damping ratio zeta, no tangential force). Registered with add_contact_law(),
// it gets what every law gets without another file changed (docs/architecture.md, "Add a
// contact law"): its scene keys (validated, bounded, listed by `sandslider keys`), the time step
// from its contact time, the energy account from its energy(), and a bed cached under its
// parameters.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include "app/commands.h"
#include "physics/analysis/energy.h"
#include "physics/engine/pair_loop.h"
#include "physics/engine/world.h"
#include "physics/experiment/bed.h"
#include "physics/laws/contact_law.h"
#include "physics/scene/scene.h"

namespace {

// ---- the law ----

struct FrictionlessHooke {
  double kn, zeta;

  void begin(const ss::PairInput& in, ss::PairHistory& h) const {
    h = ss::PairHistory{};
    h.eta_n = 2.0 * zeta * std::sqrt(in.meff * kn);
    h.touching = 1;
  }
  void end(ss::PairHistory& h) const { h = ss::PairHistory{}; }
  ss::PairForce force(const ss::PairInput& in, ss::PairHistory& h, double) const {
    const double r = std::sqrt(in.rsq), nx = in.dx / r, ny = in.dy / r;
    const double vn = (in.vrx + in.dvx) * nx + (in.vry + in.dvy) * ny;
    ss::PairForce f;
    f.overlap = in.radi + in.radj - r;
    f.fn = kn * f.overlap - h.eta_n * vn;
    f.fx = f.fn * nx;
    f.fy = f.fn * ny;
    return f;
  }
  // the damped oscillator's half period
  double contact_time(double meff, double, double) const {
    return std::numbers::pi / (std::sqrt(kn / meff) * std::sqrt(1.0 - zeta * zeta));
  }
  ss::PairEnergy energy(const ss::PairInput& in, const ss::PairHistory& h) const {
    const double r = std::sqrt(in.rsq), ov = in.radi + in.radj - r;
    const double vn = (in.vrx * in.dx + in.vry * in.dy) / r;
    ss::PairEnergy e;
    e.elastic = 0.5 * kn * ov * ov;
    e.power = h.eta_n * vn * vn;
    return e;
  }
};

std::unique_ptr<ss::ContactLaw> make_hooke(const ss::ContactParams& p, double) {
  const FrictionlessHooke law{ss::law_value(p, "hooke_kn_N_per_m"), ss::law_value(p, "hooke_damping_ratio")};
  return std::make_unique<ss::LawAdapter<FrictionlessHooke>>(law, "frictionless_hooke");
}

void add_hooke() {
  if (ss::find_contact_law("frictionless_hooke")) return;
  ss::LawSpec spec;
  spec.name = "frictionless_hooke";
  spec.make = make_hooke;
  spec.keys = {
      {"hooke_kn_N_per_m", "N/m", "frictionless_hooke: spring stiffness", 0, 1e12, true, false, true, 2000.0},
      {"hooke_damping_ratio", "", "frictionless_hooke: damping ratio zeta of the normal dashpot", 0, 1, false, true,
       false, 0.3},
  };
  ss::add_contact_law(spec);
}

const std::string kOrigin = "second_law.toml";
constexpr double kPi = std::numbers::pi;

ss::Scene hooke_scene(std::vector<std::string> sets = {}) {
  add_hooke();
  sets.insert(sets.begin(), "contact.law=frictionless_hooke");
  return ss::parse_scene("[bed]\nlength_mm = 10\nthickness_mm = 2\nseed = 4\n", kOrigin, sets);
}

std::string load_error(const std::vector<std::string>& sets) {
  try {
    (void)ss::parse_scene("", kOrigin, sets);
  } catch (const ss::SceneError& e) {
    return e.what();
  }
  return "(accepted)";
}

// ---- keys ----

TEST(SecondLaw, DeclaresItsKeysWhichAreValidatedAndListed) {
  add_hooke();
  bool seen = false;
  for (const auto& d : ss::scene_key_docs())
    if (d.key == "contact.hooke_kn_N_per_m") {
      seen = true;
      EXPECT_EQ(d.unit, "N/m");
      EXPECT_EQ(d.default_value, "2000");
      EXPECT_EQ(d.valid, "(0, 1000000000000]");
    }
  EXPECT_TRUE(seen);
  // set, read back by the law
  const ss::Scene s = hooke_scene({"contact.hooke_kn_N_per_m=5000"});
  EXPECT_EQ(ss::law_value(s.contact, "hooke_kn_N_per_m"), 5000.0);
  EXPECT_EQ(ss::law_value(s.contact, "hooke_damping_ratio"), 0.3);  // the default
  // bounds, with the key, value and interval in the message
  EXPECT_NE(load_error({"contact.law=frictionless_hooke", "contact.hooke_damping_ratio=1"})
                .find("[contact] hooke_damping_ratio = 1: must be in [0, 1)"),
            std::string::npos);
  EXPECT_NE(load_error({"contact.law=frictionless_hooke", "contact.hooke_kn_N_per_m=0"})
                .find("[contact] hooke_kn_N_per_m = 0: must be > 0 (N/m)"),
            std::string::npos);
  // a law's keys belong to it: refused for another law, both ways
  EXPECT_NE(load_error({"contact.hooke_kn_N_per_m=5000"})
                .find("is a key of the contact law \"frictionless_hooke\", not of [contact] law = \"cundall_strack\""),
            std::string::npos);
  EXPECT_NE(load_error({"contact.law=frictionless_hooke", "contact.kn_N_per_m=5000"})
                .find("is a key of the contact law \"cundall_strack\""),
            std::string::npos);
  EXPECT_NE(load_error({"contact.law=no_such_law"}).find("unknown contact law; known: \"cundall_strack\""),
            std::string::npos);
}

TEST(SecondLaw, KeysCommandListsItsKeys) {
  add_hooke();
  CLI::App app;
  ss::app::add_keys_command(app);
  testing::internal::CaptureStdout();
  const char* argv[] = {"sandslider", "keys"};
  app.parse(2, argv);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("contact.hooke_kn_N_per_m"), std::string::npos) << out;
  EXPECT_NE(out.find("frictionless_hooke: damping ratio zeta"), std::string::npos) << out;
  EXPECT_NE(out.find("contact.kn_N_per_m"), std::string::npos);  // Cundall-Strack's, still there
}

// ---- dt ----

TEST(SecondLaw, ItsContactTimeSetsTheTimeStep) {
  const ss::Scene s = hooke_scene({"contact.hooke_kn_N_per_m=8000", "contact.hooke_damping_ratio=0.6"});
  const ss::World w(s);
  const auto& gp = s.grains;
  const double r_min = 0.5 * (1.0 - gp.polydispersity) * gp.diameter_m;
  const double meff = 0.5 * w.areal_density() * kPi * r_min * r_min;
  const double tc = kPi / (std::sqrt(8000.0 / meff) * std::sqrt(1.0 - 0.36));
  EXPECT_DOUBLE_EQ(w.tc_min(), tc);
  EXPECT_DOUBLE_EQ(w.dt(), s.run.dt_over_tc * tc);
  // four times the stiffness, half the contact time
  const ss::World w4(hooke_scene({"contact.hooke_kn_N_per_m=32000", "contact.hooke_damping_ratio=0.6"}));
  EXPECT_DOUBLE_EQ(w4.tc_min() / w.tc_min(), 0.5);
}

// ---- energy ----

// Two grains meet head on in free space: the account's elastic energy mid-collision is the law's
// spring, and the kinetic energy lost is what its dashpot dissipated (a closed balance).
TEST(SecondLaw, TheEnergyAccountUsesItsEnergy) {
  ss::Scene s = hooke_scene({"contact.hooke_damping_ratio=0.2"});
  s.grains.polydispersity = 0.0;
  ss::World w(s);
  w.walls = false;
  w.set_gravity(0.0);
  const double R = 0.5 * s.grains.diameter_m, v = 0.05;
  const uint32_t a = w.grains.add(0.01 - 1.01 * R, 0.01, R, w.areal_density(), false);
  const uint32_t b = w.grains.add(0.01 + 1.01 * R, 0.01, R, w.areal_density(), false);
  w.grains.vx[a] = v;
  w.grains.vx[b] = -v;
  w.set_dt(w.tc_min() / 100.0);
  w.init();
  ASSERT_TRUE(w.grain_law().has_energy());
  ss::EnergyAccount acc;
  acc.begin(w, nullptr);
  bool checked_mid = false;
  for (int k = 0; k < 3000; ++k) {
    w.step();
    acc.after_step(w, nullptr);
    const double gap = w.grains.x[b] - w.grains.x[a];
    if (!checked_mid && gap < 2 * R - 1e-7) {
      const double ov = 2 * R - gap;
      EXPECT_NEAR(ss::energy_state(w, nullptr).elastic_J, 0.5 * 2000.0 * ov * ov, 1e-9 * 2000.0 * ov * ov);
      EXPECT_NEAR(w.energy().elastic_J, 0.5 * 2000.0 * ov * ov, 1e-9 * 2000.0 * ov * ov);
      checked_mid = true;
    }
  }
  ASSERT_TRUE(checked_mid);
  ASSERT_GT(w.grains.x[b] - w.grains.x[a], 2 * R);  // apart again
  const ss::EnergyReport r = acc.report(w, nullptr);
  EXPECT_TRUE(r.tally_available);
  EXPECT_LT(r.delta_kinetic_J, 0.0);
  EXPECT_GT(r.dissipated_contacts_J, 0.2 * -r.delta_kinetic_J);  // the dashpot took a real share
  EXPECT_NEAR(r.dissipated_contacts_J, -r.delta_kinetic_J, 0.02 * -r.delta_kinetic_J);
}

// ---- bed caching ----

TEST(SecondLaw, ABedIsCachedUnderItsParameters) {
  const ss::Scene s = hooke_scene();
  EXPECT_EQ(ss::bed_hash(s), ss::bed_hash(hooke_scene()));
  EXPECT_NE(ss::bed_hash(s), ss::bed_hash(hooke_scene({"contact.hooke_kn_N_per_m=2001"})));
  EXPECT_NE(ss::bed_hash(s), ss::bed_hash(hooke_scene({"contact.hooke_damping_ratio=0.31"})));
  ss::Scene cs = s;
  cs.contact.law = "cundall_strack";
  EXPECT_NE(ss::bed_hash(s), ss::bed_hash(cs));

  const std::string dir = testing::TempDir() + "sandslider_second_law_beds";
  std::filesystem::remove_all(dir);
  ss::BedOptions opt;
  opt.cache_dir = dir;
  ss::World w1(s);
  const ss::BedInfo first = ss::prepare_bed(w1, opt, nullptr);
  EXPECT_FALSE(first.from_cache);
  EXPECT_EQ(first.hash, ss::bed_hash(s));
  EXPECT_TRUE(std::filesystem::exists(dir + "/bed-" + first.hash + ".state"));
  ss::World w2(s);
  const ss::BedInfo again = ss::prepare_bed(w2, opt, nullptr);
  EXPECT_TRUE(again.from_cache);
  EXPECT_EQ(w1.grains.x, w2.grains.x);
  std::filesystem::remove_all(dir);
}

}  // namespace
