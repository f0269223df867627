// The LAMMPS files of the engine benchmark (bench/lammps_io.h): the data file parses as in.bench
// expects it (header counts, box, Atoms # sphere rows, densities that give LAMMPS the disk masses),
// dumps round-trip, "Loop time" lines are read; and the benchmark's side-wall grains reproduce
// the plane walls' contacts exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

#include "bench/bench_engine.h"
#include "bench/lammps_io.h"
#include "physics/laws/contact_law.h"
#include "physics/engine/grains.h"
#include "physics/scene/scene.h"

namespace {

using namespace ss;
using namespace ss::bench;

// Two floor grains and three mobile grains of the default scene, in SI.
GrainState small_bed(const Scene& s) {
  GrainState g;
  const double d = s.grains.diameter_m, areal = s.grains.density_kg_m3 * d;
  g.add(0.75 * d, 0.75 * d, 0.75 * d, areal, true);
  g.add(2.25 * d, 0.75 * d, 0.75 * d, areal, true);
  g.add(0.6 * d, 1.9 * d, 0.45 * d, areal, false);
  g.add(1.5 * d, 2.0 * d, 0.5 * d, areal, false);
  g.add(2.4 * d, 1.95 * d, 0.55 * d, areal, false);
  g.vx[3] = 1e-3;
  g.vy[3] = -2e-3;
  g.w[4] = 0.5;
  return g;
}

TEST(LammpsIo, UnitsAreTheReadmeOnes) {
  const LjUnits u = LjUnits::of(Scene{});
  EXPECT_DOUBLE_EQ(u.length_m, 0.5e-3);
  EXPECT_NEAR(u.mass_kg, 1.2468e-7, 1e-11);
  EXPECT_NEAR(u.time_s, 1.1166e-5, 1e-9);
  // g = 9.81 m/s^2 is 2.4462e-6 in these units (README)
  EXPECT_NEAR(9.81 / u.acceleration_m_s2(), 2.4462e-6, 1e-10);
}

TEST(LammpsIo, DataFileParsesAsSpecified) {
  const Scene s;
  const LjUnits u = LjUnits::of(s);
  const GrainState g = small_bed(s);
  std::ostringstream os;
  DataFileOptions opt;
  opt.margin_d = 2.0;
  opt.headroom_d = 10.0;
  const DataFileInfo info = write_lammps_data(os, g, u, opt);
  EXPECT_EQ(info.atoms, 5u);
  EXPECT_EQ(info.mobile, 3u);
  EXPECT_EQ(info.fixed, 2u);

  const std::string text = os.str();
  EXPECT_EQ(text.rfind("LAMMPS data file", 0), 0u);
  EXPECT_NE(text.find("\n5 atoms\n"), std::string::npos);
  EXPECT_NE(text.find("\n2 atom types\n"), std::string::npos);
  EXPECT_NE(text.find("\nAtoms # sphere\n"), std::string::npos);
  EXPECT_NE(text.find("-0.5 0.5 zlo zhi"), std::string::npos);
  EXPECT_EQ(text.find("Velocities"), std::string::npos);

  std::istringstream is(text);
  const LammpsData d = read_lammps_data(is, "test.data");
  EXPECT_EQ(d.atoms, 5);
  EXPECT_EQ(d.atom_types, 2);
  EXPECT_EQ(d.atoms_style, "sphere");
  ASSERT_EQ(d.rows.size(), 5u);
  // box: margins around the grains, head room above
  EXPECT_DOUBLE_EQ(d.xlo, 0.0 - 2.0);
  EXPECT_DOUBLE_EQ(d.xhi, (2.25 + 0.75) + 2.0);  // the second floor grain's right edge
  EXPECT_DOUBLE_EQ(d.ylo, 0.0 - 2.0);
  EXPECT_DOUBLE_EQ(d.yhi, (1.95 + 0.55) + 10.0);
  EXPECT_DOUBLE_EQ(d.zlo, -0.5);
  EXPECT_DOUBLE_EQ(d.zhi, 0.5);
  for (size_t i = 0; i < g.size(); ++i) {
    const DataAtom& a = d.rows[i];
    EXPECT_EQ(a.id, static_cast<int64_t>(i + 1));
    EXPECT_EQ(a.type, g.fixed[i] ? 2 : 1);
    // positions and diameters in units of d, read back exactly
    EXPECT_EQ(a.x, g.x[i] / u.length_m);
    EXPECT_EQ(a.y, g.y[i] / u.length_m);
    EXPECT_EQ(a.z, 0.0);
    EXPECT_EQ(a.diameter, 2.0 * g.r[i] / u.length_m);
    // LAMMPS's mass of a sphere-style atom is the disk's mass in units of m_d: (D/d)^2
    const double r = 0.5 * a.diameter;
    const double lammps_mass = a.density * (4.0 * M_PI / 3.0 * r * r * r);
    EXPECT_NEAR(lammps_mass, a.diameter * a.diameter, 2e-15 * a.diameter * a.diameter) << "atom " << a.id;
    EXPECT_NEAR(lammps_mass, g.m[i] / u.mass_kg, 2e-15 * lammps_mass);
  }
  // a diameter-d grain has density 1 / (pi / 6) in these units
  GrainState one;
  one.add(0.0, 0.0, 0.5 * s.grains.diameter_m, s.grains.density_kg_m3 * s.grains.diameter_m, false);
  std::ostringstream os1;
  write_lammps_data(os1, one, u);
  std::istringstream is1(os1.str());
  EXPECT_NEAR(read_lammps_data(is1, "one.data").rows[0].density, 6.0 / M_PI, 1e-14);
}

TEST(LammpsIo, DataFileVelocities) {
  const Scene s;
  const LjUnits u = LjUnits::of(s);
  const GrainState g = small_bed(s);
  std::ostringstream os;
  DataFileOptions opt;
  opt.velocities = true;
  write_lammps_data(os, g, u, opt);
  std::istringstream is(os.str());
  const LammpsData d = read_lammps_data(is, "v.data");
  EXPECT_TRUE(d.has_velocities);
  EXPECT_EQ(d.rows[3].vx, g.vx[3] / u.velocity_m_s());
  EXPECT_EQ(d.rows[3].vy, g.vy[3] / u.velocity_m_s());
  EXPECT_EQ(d.rows[4].wz, g.w[4] * u.time_s);
  EXPECT_EQ(d.rows[0].vx, 0.0);
}

TEST(LammpsIo, DataFileReaderRejectsWrongCounts) {
  std::istringstream is("t\n\n3 atoms\n1 atom types\n\nAtoms # sphere\n\n1 1 1 1 0 0 0\n");
  EXPECT_THROW(read_lammps_data(is, "bad.data"), LammpsIoError);
  std::istringstream is2("t\n\n1 atoms\n\nAtoms # sphere\n\n1 1 1 0 0 0\n");
  EXPECT_THROW(read_lammps_data(is2, "bad2.data"), LammpsIoError);
}

TEST(LammpsIo, DumpRoundTrip) {
  const Scene s;
  const LjUnits u = LjUnits::of(s);
  GrainState g = small_bed(s);
  g.x[2] += 1.234567890123e-9;  // digits that only 17 significant figures keep
  const LammpsDump a = dump_of(g, u, 1000);
  std::ostringstream os;
  write_lammps_dump(os, a);
  std::istringstream is(os.str());
  const LammpsDump b = read_lammps_dump(is, "rt.dump");
  EXPECT_EQ(b.timestep, 1000u);
  EXPECT_EQ(b.box_flags, "ff ff pp");
  ASSERT_EQ(b.atoms.size(), g.size());
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(b.box[k][0], a.box[k][0]);
    EXPECT_EQ(b.box[k][1], a.box[k][1]);
  }
  for (size_t i = 0; i < g.size(); ++i) {
    EXPECT_EQ(b.atoms[i].id, static_cast<int64_t>(i + 1));
    EXPECT_EQ(b.atoms[i].type, g.fixed[i] ? 2 : 1);
    EXPECT_EQ(b.atoms[i].x, g.x[i] / u.length_m);  // bitwise
    EXPECT_EQ(b.atoms[i].y, g.y[i] / u.length_m);
    EXPECT_EQ(b.atoms[i].vx, a.atoms[i].vx);
    EXPECT_EQ(b.atoms[i].vy, a.atoms[i].vy);
    EXPECT_EQ(b.atoms[i].omegaz, a.atoms[i].omegaz);
    EXPECT_EQ(b.atoms[i].radius, g.r[i] / u.length_m);
  }
  EXPECT_EQ(b.atoms[4].omegaz, 0.5 * u.time_s);
}

TEST(LammpsIo, ReadsALammpsWrittenDumpByColumnName) {
  // as `write_dump all custom F id type x y vx vy omegaz radius ... format float %.17g` writes it
  // (columns found by name: a different order reads the same)
  const std::string text =
      "ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff pp\n"
      "-3.5 120.25\n-2.5 30\n-0.5 0.5\n"
      "ITEM: ATOMS id type radius x y omegaz vx vy\n"
      "1 2 0.75 0.76016082327918133 0.75 0 0 0\n"
      "2 1 0.47999999999999998 3.1000000000000001 2.2000000000000002 -1.5e-05 2.5e-06 " +
      exact(-7e-07) + "\n";
  std::istringstream is(text);
  const LammpsDump d = read_lammps_dump(is, "l.dump");
  ASSERT_EQ(d.atoms.size(), 2u);
  EXPECT_EQ(d.box[0][0], -3.5);
  EXPECT_EQ(d.box[1][1], 30.0);
  EXPECT_EQ(d.atoms[0].type, 2);
  EXPECT_EQ(d.atoms[0].radius, 0.75);
  EXPECT_EQ(d.atoms[1].x, 3.1);
  EXPECT_EQ(d.atoms[1].y, 2.2);
  EXPECT_EQ(d.atoms[1].vx, 2.5e-06);
  EXPECT_EQ(d.atoms[1].vy, -7e-07);
  EXPECT_EQ(d.atoms[1].omegaz, -1.5e-05);
  EXPECT_EQ(d.atoms[1].radius, 0.48);
}

TEST(LammpsIo, DumpReaderNamesTheLineOfAProblem) {
  const std::string head =
      "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff pp\n0 1\n0 1\n-0.5 0.5\n"
      "ITEM: ATOMS id type x y\n1 1 0.5 0.5\n";
  std::istringstream truncated(head);
  try {
    read_lammps_dump(truncated, "t.dump");
    FAIL() << "no error for a truncated dump";
  } catch (const LammpsIoError& e) {
    EXPECT_NE(std::string(e.what()).find("t.dump:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("end of file"), std::string::npos) << e.what();
  }
  std::istringstream garbled(head + "2 1 0.5 zz\n");
  try {
    read_lammps_dump(garbled, "g.dump");
    FAIL() << "no error for a garbled number";
  } catch (const LammpsIoError& e) {
    EXPECT_NE(std::string(e.what()).find("g.dump:11"), std::string::npos) << e.what();
  }
}

TEST(LammpsIo, LoopTimes) {
  std::istringstream log(
      "Setting up Verlet run ...\n"
      "Loop time of 0.0123 on 1 procs for 2000 steps with 2100 atoms\n\n"
      "Performance: 1.0 tau/day\n"
      "99.5% CPU use with 1 MPI tasks x 1 OpenMP threads\n"
      "Loop time of 1.5 on 1 procs for 10000 steps with 2100 atoms\n"
      "Loop time of 1.25 on 1 procs for 10000 steps with 2100 atoms\n");
  const auto t = parse_loop_times(log);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_DOUBLE_EQ(t[0].seconds, 0.0123);
  EXPECT_EQ(t[0].steps, 2000u);
  EXPECT_EQ(t[2].procs, 1);
  EXPECT_EQ(t[2].steps, 10000u);
  EXPECT_EQ(t[2].atoms, 2100u);
  EXPECT_DOUBLE_EQ(t[2].seconds, 1.25);
  EXPECT_DOUBLE_EQ(t[0].cpu_percent, 99.5);
  EXPECT_LT(t[1].cpu_percent, 0.0);
}

TEST(BenchEngine, SceneHasTheLammpsContactLaw) {
  const Scene s = bench_scene(2000, 8.4, 0.6094);
  const LjUnits u = LjUnits::of(s);
  EXPECT_DOUBLE_EQ(s.contact.kt_over_kn, 2.0 / 7.0);
  EXPECT_DOUBLE_EQ(s.contact.tangential_damping_ratio, 0.5);
  EXPECT_DOUBLE_EQ(s.contact.friction, 0.8);
  EXPECT_DOUBLE_EQ(s.contact.gamma_n_per_s * u.time_s, 0.6094);
  EXPECT_NEAR(s.bed.length_m, 57.8e-3, 0.1e-3);
  // gn = 0.6094 gives e = 0.5 for two diameter-d grains (meff = m_d / 2)
  const double meff = 0.5 * u.mass_kg;
  const double eta = normal_damping(s.contact, meff);
  const double w0 = std::sqrt(s.contact.kn_N_per_m / meff), b = eta / (2.0 * meff);
  const double e = std::exp(-b * M_PI / std::sqrt(w0 * w0 - b * b));
  EXPECT_NEAR(e, 0.5, 1e-3);
}

TEST(BenchEngine, WallGrainsReproduceThePlaneContacts) {
  Scene s = bench_scene(200, 8.4, 0.6094);
  const double d = s.grains.diameter_m, L = s.bed.length_m, areal = s.grains.density_kg_m3 * d;
  GrainState g;
  g.add(0.5 * L, 0.75 * d, 0.75 * d, areal, true);
  const uint32_t a = g.add(0.45 * d - 1e-6 * d, 2.0 * d, 0.45 * d, areal, false);      // touches x = 0
  const uint32_t b = g.add(L - 0.55 * d + 3e-6 * d, 3.0 * d, 0.55 * d, areal, false);  // touches x = L
  const uint32_t c = g.add(0.5 * d + 1e-3 * d, 4.0 * d, 0.5 * d, areal, false);        // near, not touching
  const size_t n0 = g.size();
  const size_t added = add_wall_grains(g, s);
  EXPECT_EQ(g.size(), n0 + added);
  int contact_disks = 0;
  for (size_t k = n0; k < g.size(); ++k) {
    EXPECT_TRUE(g.fixed[k]);
    for (uint32_t i : {a, b, c}) {
      const double dist = std::hypot(g.x[i] - g.x[k], g.y[i] - g.y[k]);
      const double ov = g.r[i] + g.r[k] - dist;
      if (ov <= 0) continue;
      ++contact_disks;
      // the plane's overlap r - |x - xw| and a horizontal normal
      const double plane_ov = i == a ? g.r[i] - g.x[i] : g.r[i] - (L - g.x[i]);
      EXPECT_NEAR(ov, plane_ov, 1e-12 * d) << "grain " << i;
      EXPECT_EQ(g.y[k], g.y[i]);
      EXPECT_NE(i, c);
    }
  }
  EXPECT_EQ(contact_disks, 2);
  // the filler columns are closed: no gap wider than d/4 along each wall up to above the grains
  int left = 0, right = 0;
  for (size_t k = n0; k < g.size(); ++k) (g.x[k] < 0.5 * L ? left : right)++;
  EXPECT_GE(left, static_cast<int>((4.55 * d + d) / (0.25 * d)));
  EXPECT_GE(right, static_cast<int>((4.55 * d + d) / (0.25 * d)));
}

}  // namespace
