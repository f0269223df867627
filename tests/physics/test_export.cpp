// Exports (physics/io/export.h): the LAMMPS dump and dump local parse back as LAMMPS dumps (items,
// counts, box, columns) and carry the snapshot's values exactly (forces included); LAMMPS itself
// reads the dump when it is installed; the contacts CSV; trajectories from a recording.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "physics/io/atomic_file.h"
#include "physics/io/export.h"
#include "physics/io/recording.h"

namespace {

using namespace ss;
namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("sandslider_test_export_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Five grains (the first a fixed floor grain) and a slider of two disks; grain-grain contacts
// between touching grains and two grain-disk contacts, with forces that are not round numbers.
FrameSnapshot small_frame(uint64_t step = 4321) {
  FrameSnapshot f;
  f.scene_name = "export";
  f.step = step;
  f.time_s = 1e-6 * static_cast<double>(step);
  const double r = 0.25e-3;
  const double xs[] = {0.5e-3, 0.99e-3, 1.48e-3, 1.2e-3, 0.75e-3};
  const double ys[] = {0.25e-3, 0.27e-3, 0.26e-3, 0.7e-3, 0.69e-3};
  for (int k = 0; k < 5; ++k) {
    f.x_m.push_back(xs[k]);
    f.y_m.push_back(ys[k]);
    f.r_m.push_back(r * (1.0 + 0.01 * k));
    f.vx_m_s.push_back(k == 0 ? 0.0 : 1.1e-3 * k);
    f.vy_m_s.push_back(k == 0 ? 0.0 : -0.3e-3 * k);
    f.omega_rad_s.push_back(k == 0 ? 0.0 : 0.7 * k - 1.0);
    f.fixed.push_back(k == 0);
    f.active.push_back(1);
  }
  f.has_tool = true;
  f.tool_x_m = 1.0e-3;
  f.tool_y_m = 1.5e-3;
  f.tool_theta_rad = 0.02;
  f.tool_vx_m_s = 0.01;
  f.tool_vy_m_s = -1e-4;
  f.tool_omega_rad_s = 0.3;
  f.tool_disks.push_back({0.8e-3, 1.2e-3, 0.26e-3, 1.5e-5, -2.5e-4});
  f.tool_disks.push_back({1.3e-3, 1.2e-3, 0.26e-3, -1e-6, -3.1e-4});
  auto contact = [&](int32_t i, int32_t j, double fn, double ft) {
    double xj, yj;
    if (j >= 0) {
      xj = f.x_m[j];
      yj = f.y_m[j];
    } else {
      xj = f.tool_disks[-1 - j].x_m;
      yj = f.tool_disks[-1 - j].y_m;
    }
    const double dx = f.x_m[i] - xj, dy = f.y_m[i] - yj, d = std::hypot(dx, dy);
    f.contacts.push_back({i, j, fn, ft, dx / d, dy / d});
  };
  contact(1, 0, 3.3e-5, -1.2e-6);
  contact(2, 1, 2.1e-5, 4.4e-7);
  contact(4, 1, 1.7e-5, 0.0);
  contact(3, 2, 9.9e-6, -3.0e-7);
  contact(4, -1, 1.23456789e-4, 2.5e-5);
  contact(3, -2, 3.1e-4, -1e-5);
  return f;
}

struct DumpFrame {
  bool has_time = false;
  double time = 0;
  uint64_t step = 0;
  std::string count_item;
  size_t count = 0;
  std::string bounds;
  double lo[3] = {}, hi[3] = {};
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;

  size_t col(const std::string& name) const {
    for (size_t k = 0; k < columns.size(); ++k)
      if (columns[k] == name) return k;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  double at(size_t row, const std::string& name) const { return std::strtod(rows[row][col(name)].c_str(), nullptr); }
  long long integer(size_t row, const std::string& name) const { return std::stoll(rows[row][col(name)]); }
};

std::vector<std::string> words(const std::string& line) {
  std::istringstream is(line);
  std::vector<std::string> w;
  for (std::string s; is >> s;) w.push_back(s);
  return w;
}

// A strict reader of LAMMPS text dumps (atom and local): the items in LAMMPS's order, counts,
// three box lines, and exactly `count` rows of as many fields as there are columns.
std::vector<DumpFrame> parse_dump(const std::string& text, const std::string& count_item) {
  std::istringstream in(text);
  std::vector<DumpFrame> frames;
  std::string line;
  auto next = [&](std::string& l) {
    if (!std::getline(in, l)) {
      ADD_FAILURE() << "the dump ends early";
      return false;
    }
    return true;
  };
  while (std::getline(in, line)) {
    DumpFrame f;
    if (line == "ITEM: TIME") {
      if (!next(line)) return frames;
      f.has_time = true;
      f.time = std::strtod(line.c_str(), nullptr);
      if (!next(line)) return frames;
    }
    EXPECT_EQ(line, "ITEM: TIMESTEP");
    if (!next(line)) return frames;
    f.step = std::stoull(line);
    if (!next(line)) return frames;
    EXPECT_EQ(line, "ITEM: NUMBER OF " + count_item);
    f.count_item = count_item;
    if (!next(line)) return frames;
    f.count = std::stoul(line);
    if (!next(line)) return frames;
    EXPECT_EQ(line.rfind("ITEM: BOX BOUNDS", 0), 0u) << line;
    f.bounds = line.substr(std::string("ITEM: BOX BOUNDS").size());
    for (int a = 0; a < 3; ++a) {
      if (!next(line)) return frames;
      const auto w = words(line);
      EXPECT_EQ(w.size(), 2u) << line;
      if (w.size() != 2) return frames;
      f.lo[a] = std::strtod(w[0].c_str(), nullptr);
      f.hi[a] = std::strtod(w[1].c_str(), nullptr);
      EXPECT_LE(f.lo[a], f.hi[a]);
    }
    if (!next(line)) return frames;
    const std::string item = "ITEM: " + count_item + " ";
    EXPECT_EQ(line.rfind(item, 0), 0u) << line;
    f.columns = words(line.substr(item.size()));
    for (size_t k = 0; k < f.count; ++k) {
      if (!next(line)) return frames;
      f.rows.push_back(words(line));
      EXPECT_EQ(f.rows.back().size(), f.columns.size()) << line;
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(Export, DumpParsesAsLammpsAndCarriesTheSnapshot) {
  const FrameSnapshot f = small_frame();
  std::ostringstream os;
  write_lammps_dump(os, f);
  const auto frames = parse_dump(os.str(), "ATOMS");
  ASSERT_EQ(frames.size(), 1u);
  const DumpFrame& d = frames[0];
  EXPECT_FALSE(d.has_time);
  EXPECT_EQ(d.step, f.step);
  EXPECT_EQ(d.bounds, " ff ff pp");
  const std::vector<std::string> cols = {"id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "omegaz"};
  EXPECT_EQ(d.columns, cols);
  ASSERT_EQ(d.count, 7u);
  ASSERT_EQ(d.rows.size(), 7u);
  for (size_t k = 0; k < 7; ++k) {
    EXPECT_EQ(d.integer(k, "id"), static_cast<long long>(k) + 1);
    const double x = d.at(k, "x"), y = d.at(k, "y"), rad = d.at(k, "radius");
    EXPECT_EQ(d.at(k, "z"), 0.0);
    EXPECT_EQ(d.at(k, "vz"), 0.0);
    // inside the box
    EXPECT_GE(x - rad, d.lo[0]);
    EXPECT_LE(x + rad, d.hi[0]);
    EXPECT_GE(y - rad, d.lo[1]);
    EXPECT_LE(y + rad, d.hi[1]);
    EXPECT_LT(d.lo[2], 0.0);
    EXPECT_GT(d.hi[2], 0.0);
    if (k < 5) {
      EXPECT_EQ(d.integer(k, "type"), k == 0 ? kLammpsTypeFloorGrain : kLammpsTypeGrain);
      EXPECT_TRUE(same_bits(x, f.x_m[k]) && same_bits(y, f.y_m[k]) && same_bits(rad, f.r_m[k]));
      EXPECT_TRUE(same_bits(d.at(k, "vx"), f.vx_m_s[k]) && same_bits(d.at(k, "vy"), f.vy_m_s[k]));
      EXPECT_TRUE(same_bits(d.at(k, "omegaz"), f.omega_rad_s[k]));
    } else {
      const auto& disk = f.tool_disks[k - 5];
      EXPECT_EQ(d.integer(k, "type"), kLammpsTypeSliderDisk);
      EXPECT_TRUE(same_bits(x, disk.x_m) && same_bits(y, disk.y_m) && same_bits(rad, disk.r_m));
      // rigid-body velocity of the disk centre
      EXPECT_DOUBLE_EQ(d.at(k, "vx"), f.tool_vx_m_s - f.tool_omega_rad_s * (disk.y_m - f.tool_y_m));
      EXPECT_DOUBLE_EQ(d.at(k, "vy"), f.tool_vy_m_s + f.tool_omega_rad_s * (disk.x_m - f.tool_x_m));
      EXPECT_EQ(d.at(k, "omegaz"), f.tool_omega_rad_s);
    }
  }
}

TEST(Export, DumpLocalForcesEqualTheSnapshots) {
  const FrameSnapshot f = small_frame();
  std::ostringstream os;
  write_lammps_dump_local(os, f);
  const auto frames = parse_dump(os.str(), "ENTRIES");
  ASSERT_EQ(frames.size(), 1u);
  const DumpFrame& d = frames[0];
  EXPECT_EQ(d.step, f.step);
  const std::vector<std::string> cols = {"ParticleIdentifiers.A", "ParticleIdentifiers.B", "fn", "ft", "nx", "ny",
                                         "fx", "fy", "branch", "overlap"};
  EXPECT_EQ(d.columns, cols);
  ASSERT_EQ(d.count, f.contacts.size());
  ASSERT_EQ(d.rows.size(), f.contacts.size());
  // the same box as the atom dump of the frame
  std::ostringstream atoms;
  write_lammps_dump(atoms, f);
  const auto af = parse_dump(atoms.str(), "ATOMS");
  ASSERT_EQ(af.size(), 1u);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(d.lo[a], af[0].lo[a]);
    EXPECT_EQ(d.hi[a], af[0].hi[a]);
  }
  for (size_t k = 0; k < f.contacts.size(); ++k) {
    const SnapshotContact& c = f.contacts[k];
    const long long idj = c.j >= 0 ? c.j + 1 : static_cast<long long>(f.x_m.size()) + (-1 - c.j) + 1;
    EXPECT_EQ(d.integer(k, "ParticleIdentifiers.A"), c.i + 1);
    EXPECT_EQ(d.integer(k, "ParticleIdentifiers.B"), idj);
    EXPECT_EQ(lammps_id(f, c.j), idj);
    // forces exactly the snapshot's
    EXPECT_TRUE(same_bits(d.at(k, "fn"), c.fn_N)) << k;
    EXPECT_TRUE(same_bits(d.at(k, "ft"), c.ft_N)) << k;
    EXPECT_TRUE(same_bits(d.at(k, "nx"), c.nx)) << k;
    EXPECT_TRUE(same_bits(d.at(k, "ny"), c.ny)) << k;
    EXPECT_DOUBLE_EQ(d.at(k, "fx"), c.fn_N * c.nx - c.ft_N * c.ny);
    EXPECT_DOUBLE_EQ(d.at(k, "fy"), c.fn_N * c.ny + c.ft_N * c.nx);
    // geometry from the atoms' rows of the atom dump
    const auto& ai = af[0].rows;
    const size_t ri = static_cast<size_t>(c.i), rj = static_cast<size_t>(idj - 1);
    const double dx = std::strtod(ai[ri][2].c_str(), nullptr) - std::strtod(ai[rj][2].c_str(), nullptr);
    const double dy = std::strtod(ai[ri][3].c_str(), nullptr) - std::strtod(ai[rj][3].c_str(), nullptr);
    EXPECT_NEAR(d.at(k, "branch"), std::hypot(dx, dy), 1e-15);
    EXPECT_NEAR(d.at(k, "overlap"),
                std::strtod(ai[ri][8].c_str(), nullptr) + std::strtod(ai[rj][8].c_str(), nullptr) - std::hypot(dx, dy),
                1e-15);
    EXPECT_NEAR(dx / std::hypot(dx, dy), c.nx, 1e-12);  // n points from j to i
  }
  // plain column names on request
  std::ostringstream plain;
  DumpOptions o;
  o.ovito_bond_columns = false;
  write_lammps_dump_local(plain, f, o);
  const auto pf = parse_dump(plain.str(), "ENTRIES");
  ASSERT_EQ(pf.size(), 1u);
  EXPECT_EQ(pf[0].columns[0], "i");
  EXPECT_EQ(pf[0].columns[1], "j");
}

TEST(Export, MillimetresTimeAndAFixedBox) {
  const FrameSnapshot f = small_frame();
  DumpOptions o;
  o.millimetres = true;
  o.write_time = true;
  o.xlo_m = 0.0;
  o.xhi_m = 0.01;
  o.ylo_m = -0.001;
  o.yhi_m = 0.005;
  std::ostringstream os, ls;
  write_lammps_dump(os, f, o);
  write_lammps_dump_local(ls, f, o);
  const auto d = parse_dump(os.str(), "ATOMS");
  const auto l = parse_dump(ls.str(), "ENTRIES");
  ASSERT_EQ(d.size(), 1u);
  ASSERT_EQ(l.size(), 1u);
  EXPECT_TRUE(d[0].has_time);
  EXPECT_DOUBLE_EQ(d[0].time, f.time_s);
  EXPECT_DOUBLE_EQ(d[0].lo[0], 0.0);
  EXPECT_DOUBLE_EQ(d[0].hi[0], 10.0);
  EXPECT_DOUBLE_EQ(d[0].lo[1], -1.0);
  EXPECT_DOUBLE_EQ(d[0].hi[1], 5.0);
  EXPECT_DOUBLE_EQ(d[0].at(2, "x"), f.x_m[2] * 1e3);
  EXPECT_DOUBLE_EQ(d[0].at(2, "vy"), f.vy_m_s[2] * 1e3);
  EXPECT_DOUBLE_EQ(d[0].at(2, "radius"), f.r_m[2] * 1e3);
  EXPECT_EQ(d[0].at(2, "omegaz"), f.omega_rad_s[2]);
  EXPECT_EQ(l[0].at(0, "fn"), f.contacts[0].fn_N);  // forces stay in N
  EXPECT_NEAR(l[0].at(0, "branch"), 1e3 * std::hypot(f.x_m[1] - f.x_m[0], f.y_m[1] - f.y_m[0]), 1e-12);
}

TEST(Export, ContactsCsvOfOneFrame) {
  const FrameSnapshot f = small_frame();
  const fs::path dir = temp_dir("csv");
  const std::string path = (dir / "contacts.csv").string();
  write_contacts_csv_file(path, f);
  std::ifstream in(path);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "i,j,j_is_slider,fn_N,ft_N,nx,ny,fx_N,fy_N,branch_mm,overlap_mm,contact_x_mm,contact_y_mm");
  size_t k = 0;
  while (std::getline(in, line)) {
    ASSERT_LT(k, f.contacts.size());
    std::vector<std::string> v;
    std::stringstream ss(line);
    for (std::string s; std::getline(ss, s, ',');) v.push_back(s);
    ASSERT_EQ(v.size(), 13u) << line;
    const SnapshotContact& c = f.contacts[k];
    EXPECT_EQ(std::stoi(v[0]), c.i);
    EXPECT_EQ(std::stoi(v[1]), c.j);
    EXPECT_EQ(std::stoi(v[2]), c.j < 0 ? 1 : 0);
    EXPECT_TRUE(same_bits(std::strtod(v[3].c_str(), nullptr), c.fn_N));
    EXPECT_TRUE(same_bits(std::strtod(v[4].c_str(), nullptr), c.ft_N));
    EXPECT_TRUE(same_bits(std::strtod(v[5].c_str(), nullptr), c.nx));
    EXPECT_TRUE(same_bits(std::strtod(v[6].c_str(), nullptr), c.ny));
    const double xj = c.j >= 0 ? f.x_m[c.j] : f.tool_disks[-1 - c.j].x_m;
    const double yj = c.j >= 0 ? f.y_m[c.j] : f.tool_disks[-1 - c.j].y_m;
    const double rj = c.j >= 0 ? f.r_m[c.j] : f.tool_disks[-1 - c.j].r_m;
    const double branch = std::hypot(f.x_m[c.i] - xj, f.y_m[c.i] - yj);
    EXPECT_NEAR(std::strtod(v[9].c_str(), nullptr), branch * 1e3, 1e-12);
    const double overlap = f.r_m[c.i] + rj - branch;
    EXPECT_NEAR(std::strtod(v[10].c_str(), nullptr), overlap * 1e3, 1e-12);
    // the contact point lies between the two centres, r_i - overlap/2 from i
    EXPECT_NEAR(std::strtod(v[11].c_str(), nullptr), 1e3 * (f.x_m[c.i] - (f.r_m[c.i] - overlap / 2) * c.nx), 1e-12);
    EXPECT_NEAR(std::strtod(v[12].c_str(), nullptr), 1e3 * (f.y_m[c.i] - (f.r_m[c.i] - overlap / 2) * c.ny), 1e-12);
    ++k;
  }
  EXPECT_EQ(k, f.contacts.size());
  EXPECT_FALSE(fs::exists(atomic_temp_name(path)));
  fs::remove_all(dir);
}

TEST(Export, TrajectoryFromARecording) {
  const fs::path dir = temp_dir("traj");
  const std::string rec = (dir / "run.ssrec").string();
  {
    RecordingWriter w(rec, "export", "");
    for (uint64_t s : {100u, 200u, 300u, 400u}) w.append(small_frame(s));
    w.close();
  }
  RecordingReader r(rec);
  const std::string dump = (dir / "grains.dump").string(), local = (dir / "contacts.dump").string();
  EXPECT_EQ(export_lammps(r, 0, 100, 2, dump, local), 2u);  // frames 0 and 2; `last` is clamped
  std::ifstream a(dump), b(local);
  const std::string at((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
  const std::string lt((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
  const auto da = parse_dump(at, "ATOMS"), dl = parse_dump(lt, "ENTRIES");
  ASSERT_EQ(da.size(), 2u);
  ASSERT_EQ(dl.size(), 2u);
  EXPECT_EQ(da[0].step, 100u);
  EXPECT_EQ(da[1].step, 300u);
  EXPECT_EQ(dl[1].step, 300u);
  EXPECT_EQ(dl[1].count, small_frame().contacts.size());
  EXPECT_EQ(export_lammps(r, 1, 4, 1, dump, ""), 3u);
  EXPECT_THROW(export_lammps(r, 0, 4, 0, dump, ""), ExportError);
  fs::remove_all(dir);
}

TEST(Export, BadSnapshotsAndPathsAreClearErrors) {
  FrameSnapshot f = small_frame();
  f.contacts.push_back({2, 17, 1.0, 0.0, 1.0, 0.0});
  std::ostringstream os;
  try {
    write_lammps_dump_local(os, f);
    ADD_FAILURE() << "a contact with grain 17 of 5 was written";
  } catch (const ExportError& e) {
    EXPECT_NE(std::string(e.what()).find("grain 17"), std::string::npos) << e.what();
  }
  f.contacts.back().j = -9;
  EXPECT_THROW(write_contacts_csv(os, f), ExportError);
  f = small_frame();
  f.fixed.pop_back();
  EXPECT_THROW(write_lammps_dump(os, f), ExportError);
  try {
    write_contacts_csv_file("/nonexistent/dir/c.csv", small_frame());
    ADD_FAILURE() << "wrote into a missing directory";
  } catch (const ExportError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/c.csv"), std::string::npos) << e.what();
  }
}

std::string find_on_path(const std::string& name) {
  const char* p = std::getenv("PATH");
  std::stringstream ss(p ? p : "");
  for (std::string dir; std::getline(ss, dir, ':');) {
    const fs::path c = fs::path(dir) / name;
    if (!dir.empty() && ::access(c.c_str(), X_OK) == 0) return c.string();
  }
  return "";
}

// LAMMPS itself (Debian package lammps, in scripts/install-deps.sh) reads the dump and writes the
// atoms back: same count, ids, types and coordinates.
TEST(Export, LammpsReadsTheDump) {
  const std::string lmp = find_on_path("lmp");
  if (lmp.empty()) GTEST_SKIP() << "lmp not on PATH";
  const fs::path dir = temp_dir("lmp");
  const FrameSnapshot f = small_frame(77);
  write_lammps_files((dir / "frame.dump").string(), "", f);
  {
    std::ofstream in(dir / "in.read");
    in << "units si\ndimension 2\natom_style sphere\nboundary f f p\n"
          "region box block 0 1 0 1 -0.5 0.5\ncreate_box 3 box\n"
          "read_dump frame.dump 77 x y vx vy box yes add yes\n"
          "write_dump all custom back.dump id type x y vx vy modify sort id format float %.17g\n";
  }
  const std::string cmd = "cd '" + dir.string() + "' && '" + lmp +
                          "' -in in.read -screen none -nocite -log log.txt > lmp.out 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << "LAMMPS failed; see " << dir / "log.txt";
  std::ifstream b(dir / "back.dump");
  const std::string text((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
  const auto back = parse_dump(text, "ATOMS");
  ASSERT_EQ(back.size(), 1u);
  ASSERT_EQ(back[0].count, 7u);
  for (size_t k = 0; k < 7; ++k) {
    EXPECT_EQ(back[0].integer(k, "id"), static_cast<long long>(k) + 1);
    const double x = k < 5 ? f.x_m[k] : f.tool_disks[k - 5].x_m;
    const double vy = k < 5 ? f.vy_m_s[k] : back[0].at(k, "vy");
    EXPECT_EQ(back[0].at(k, "x"), x);
    EXPECT_EQ(back[0].at(k, "vy"), vy);
    EXPECT_EQ(back[0].integer(k, "type"), k == 0 ? 3 : (k < 5 ? 1 : 2));
  }
  fs::remove_all(dir);
}

}  // namespace

namespace {

// A strict reading of the XML a VTK file is: every tag closed in order, attributes quoted, and the
// text of each DataArray as numbers. Enough to check the structure VTK's XML readers expect.
struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attr;
  std::string text;
  std::vector<XmlElement> children;
  const XmlElement* child(const std::string& n, const std::string& array_name = "") const {
    for (const auto& c : children)
      if (c.name == n && (array_name.empty() || (c.attr.count("Name") && c.attr.at("Name") == array_name))) return &c;
    return nullptr;
  }
  std::vector<double> numbers() const {
    std::istringstream in(text);
    std::vector<double> v;
    std::string t;
    while (in >> t) {
      size_t used = 0;
      v.push_back(std::stod(t, &used));
      EXPECT_EQ(used, t.size()) << "'" << t << "' in " << attr.at("Name");
    }
    return v;
  }
};

XmlElement parse_xml(const std::string& s) {
  size_t p = s.find("?>");
  EXPECT_EQ(s.rfind("<?xml version=\"1.0\"?>", 0), 0u);
  p = p == std::string::npos ? 0 : p + 2;
  XmlElement root;
  std::vector<XmlElement*> stack{&root};
  while (p < s.size()) {
    const size_t lt = s.find('<', p);
    if (lt == std::string::npos) break;
    stack.back()->text += s.substr(p, lt - p);
    const size_t gt = s.find('>', lt);
    if (gt == std::string::npos) { ADD_FAILURE() << "unclosed tag at " << lt; break; }
    std::string tag = s.substr(lt + 1, gt - lt - 1);
    p = gt + 1;
    if (tag[0] == '/') {
      if (stack.size() < 2 || stack.back()->name != tag.substr(1)) { ADD_FAILURE() << "</" << tag << "> closes nothing open"; break; }
      stack.pop_back();
      continue;
    }
    const bool empty = tag.back() == '/';
    if (empty) tag.pop_back();
    XmlElement e;
    std::istringstream in(tag);
    in >> e.name;
    std::string rest;
    std::getline(in, rest);
    for (size_t q = 0; q < rest.size();) {
      while (q < rest.size() && rest[q] == ' ') ++q;
      if (q >= rest.size()) break;
      const size_t eq = rest.find('=', q);
      EXPECT_NE(eq, std::string::npos) << tag;
      EXPECT_EQ(rest[eq + 1], '"') << tag;
      const size_t close = rest.find('"', eq + 2);
      EXPECT_NE(close, std::string::npos) << tag;
      if (eq == std::string::npos || close == std::string::npos) break;
      EXPECT_TRUE(e.attr.emplace(rest.substr(q, eq - q), rest.substr(eq + 2, close - eq - 2)).second) << tag;
      q = close + 1;
    }
    stack.back()->children.push_back(e);
    if (!empty) stack.push_back(&stack.back()->children.back());
  }
  EXPECT_EQ(stack.size(), 1u) << "unclosed elements";
  EXPECT_EQ(root.children.size(), 1u);
  return root.children.empty() ? XmlElement{} : root.children[0];
}

}  // namespace

// The frame's VTK PolyData: points = grains + slider disks with their arrays, a vertex per point and
// a line per contact; every array holds tuples x components numbers; a grain's force is the sum of
// its contacts' forces, a disk's the recorded one; the lines' fn are the contacts'.
TEST(Export, VtkPolyDataHasEveryPointContactAndArray) {
  const FrameSnapshot f = small_frame();
  std::ostringstream os;
  write_vtk_polydata(os, f);
  const XmlElement vtk = parse_xml(os.str());
  ASSERT_EQ(vtk.name, "VTKFile");
  EXPECT_EQ(vtk.attr.at("type"), "PolyData");
  const XmlElement* piece = vtk.child("PolyData") ? vtk.child("PolyData")->child("Piece") : nullptr;
  ASSERT_TRUE(piece);
  const size_t np = f.grain_count() + f.tool_disks.size(), m = f.contacts.size();
  ASSERT_GT(m, 0u);
  EXPECT_EQ(piece->attr.at("NumberOfPoints"), std::to_string(np));
  EXPECT_EQ(piece->attr.at("NumberOfVerts"), std::to_string(np));
  EXPECT_EQ(piece->attr.at("NumberOfLines"), std::to_string(m));
  auto array = [&](const char* section, const std::string& name, size_t tuples, int comps) {
    const XmlElement* sec = piece->child(section);
    const XmlElement* a = sec ? sec->child("DataArray", name) : nullptr;
    EXPECT_TRUE(a) << section << "/" << name;
    if (!a) return std::vector<double>{};
    EXPECT_EQ(a->attr.at("format"), "ascii");
    EXPECT_EQ(a->attr.count("NumberOfComponents") ? a->attr.at("NumberOfComponents") : "1", std::to_string(comps)) << name;
    const auto v = a->numbers();
    EXPECT_EQ(v.size(), tuples * comps) << name;
    return v;
  };
  const auto pos = array("Points", "position", np, 3);
  const auto r = array("PointData", "radius", np, 1);
  array("PointData", "velocity", np, 3);
  const auto id = array("PointData", "id", np, 1);
  const auto type = array("PointData", "type", np, 1);
  array("PointData", "omega", np, 1);
  const auto force = array("PointData", "force", np, 3);
  const auto fn = array("CellData", "fn_N", np + m, 1);
  const auto contact = array("CellData", "contact", np + m, 1);
  const auto vconn = array("Verts", "connectivity", np, 1), voff = array("Verts", "offsets", np, 1);
  const auto lconn = array("Lines", "connectivity", 2 * m, 1), loff = array("Lines", "offsets", m, 1);
  ASSERT_EQ(pos.size(), 3 * np);
  ASSERT_EQ(fn.size(), np + m);
  ASSERT_EQ(lconn.size(), 2 * m);
  for (size_t k = 0; k < f.grain_count(); ++k) {
    EXPECT_EQ(pos[3 * k], f.x_m[k]);
    EXPECT_EQ(r[k], f.r_m[k]);
    EXPECT_EQ(id[k], double(k + 1));
    EXPECT_EQ(type[k], f.fixed[k] ? 3.0 : 1.0);
  }
  EXPECT_EQ(type[np - 1], 2.0);
  for (size_t k = 0; k < np; ++k) {
    EXPECT_EQ(vconn[k], double(k));
    EXPECT_EQ(voff[k], double(k + 1));
    EXPECT_EQ(contact[k], 0.0);
  }
  std::vector<double> fx(np, 0.0);
  for (size_t c = 0; c < m; ++c) {
    const SnapshotContact& sc = f.contacts[c];
    const double ex = sc.fn_N * sc.nx - sc.ft_N * sc.ny;
    const size_t j = sc.j >= 0 ? size_t(sc.j) : f.grain_count() + size_t(-1 - sc.j);
    EXPECT_EQ(lconn[2 * c], double(sc.i));
    EXPECT_EQ(lconn[2 * c + 1], double(j));
    EXPECT_EQ(loff[c], double(2 * c + 2));
    EXPECT_EQ(fn[np + c], sc.fn_N);
    EXPECT_EQ(contact[np + c], 1.0);
    fx[sc.i] += ex;
    if (sc.j >= 0) fx[j] -= ex;
  }
  for (size_t k = 0; k < f.grain_count(); ++k) EXPECT_NEAR(force[3 * k], fx[k], 1e-15) << k;
  for (size_t d = 0; d < f.tool_disks.size(); ++d) EXPECT_EQ(force[3 * (f.grain_count() + d)], f.tool_disks[d].fx_N);

  // the collection
  std::ostringstream pvd;
  write_vtk_collection(pvd, {{0.5, "a_00001.vtp"}, {1.25, "a & b.vtp"}});
  const XmlElement col = parse_xml(pvd.str());
  EXPECT_EQ(col.attr.at("type"), "Collection");
  ASSERT_TRUE(col.child("Collection"));
  ASSERT_EQ(col.child("Collection")->children.size(), 2u);
  EXPECT_EQ(col.child("Collection")->children[1].attr.at("file"), "a &amp; b.vtp");
  EXPECT_EQ(col.child("Collection")->children[1].attr.at("timestep"), "1.25");
}
