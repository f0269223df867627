// sandslider flow on recordings whose flow is known: grains turning as a solid body about a point
// that moves with the slider give one vortex there, with circulation 2 Omega x its area; a
// uniformly sheared bed gives none. The CSV and the VTK ImageData are checked (the .vti with
// VTK's own reader when Python's vtk module is installed), and so are bad options.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.h"
#include "physics/io/recording.h"

namespace fs = std::filesystem;
using cli_test::Result;
using cli_test::sh;

namespace {

// A recording of `frames` frames: grains of radius 0.22 mm on a 0.5 mm triangular lattice
// filling x_s + [-10, 10] mm x [0, 10] mm, the slider at x_s = 20 mm + 0.4 mm per frame moving at
// U = 40 mm/s, each grain's velocity U + v(x - x_s, y) (v in the slider's frame).
void write_recording(const fs::path& path, int frames,
                     const std::function<std::pair<double, double>(double, double)>& v) {
  ss::RecordingWriter w(path.string(), "synthetic", "[scene]\nname = \"synthetic\"\n");
  const double d = 0.5e-3, dy = d * std::sqrt(3.0) / 2, U = 0.04;
  for (int t = 0; t < frames; ++t) {
    ss::FrameSnapshot s;
    s.scene_name = "synthetic";
    s.time_s = 0.01 * t;
    s.step = static_cast<uint64_t>(t);
    s.drive_speed_m_s = U;
    s.has_tool = true;
    s.tool_kind = "slider";
    s.tool_x_m = 20e-3 + 0.4e-3 * t;
    s.tool_y_m = 12e-3;
    s.tool_vx_m_s = U;
    for (int j = 0; j * dy < 10e-3; ++j)
      for (int i = 0; i * d < 20e-3; ++i) {
        // the lattice is fixed in the slider's frame; its offset changes from frame to frame
        const double xr = -10e-3 + (i + 0.5 * (j % 2)) * d + 0.13e-3 * (t % 3), y = j * dy;
        const auto [vx, vy] = v(xr, y);
        s.x_m.push_back(s.tool_x_m + xr);
        s.y_m.push_back(y);
        s.r_m.push_back(0.22e-3);
        s.vx_m_s.push_back(U + vx);
        s.vy_m_s.push_back(vy);
        s.omega_rad_s.push_back(0);
        s.fixed.push_back(0);
        s.active.push_back(1);
      }
    w.append(s, s.tool_x_m - 20e-3);
  }
  w.close();
}

std::vector<std::vector<std::string>> csv_rows(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    rows.push_back(cells);
  }
  return rows;
}

// A Python with VTK's module, or "".
std::string python_with_vtk() {
  for (const char* py : {"python3", "/usr/bin/python3"}) {
    const std::string cmd = std::string(py) + " -c 'import vtk' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return py;
  }
  return "";
}

}  // namespace

TEST(Flow, SolidBodyRotationInTheSliderFrameIsOneVortexAtItsCentre) {
  const fs::path d = cli_test::fresh_dir("flow", "solid");
  const double xc = -2.1e-3, yc = 5.2e-3, omega = 3.0;  // counter-clockwise, 3 rad/s
  write_recording(d / "rec.ssrec", 6, [&](double x, double y) {
    return std::pair<double, double>{-omega * (y - yc), omega * (x - xc)};
  });
  const Result r = sh("flow " + (d / "rec.ssrec").string() + " --box -8,4,1,9.5 --cell-mm 0.25 --out " + (d / "f").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("grid 49 x 35 nodes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1 vortices"), std::string::npos) << r.out;

  const auto v = csv_rows(d / "f" / "vortices.csv");
  ASSERT_GE(v.size(), 2u);
  ASSERT_EQ(v[0][0], "x_mm");
  ASSERT_EQ(v[1].back(), "1") << "the first row is an accepted vortex";
  const double x = std::stod(v[1][0]), y = std::stod(v[1][1]), circ = std::stod(v[1][2]), area = std::stod(v[1][8]) * 1e-6;
  EXPECT_LT(std::hypot(x - xc * 1e3, y - yc * 1e3), 0.25) << "within one cell of the centre";
  EXPECT_NEAR(circ, 2 * omega * area, 0.1 * 2 * omega * area);
  EXPECT_GT(area, M_PI * std::pow(3e-3, 2)) << "the closed lines reach out to about the box's edge";
  EXPECT_EQ(v[1][9], "ccw");

  // the field: one row per node, the slider-frame velocity at a node, the vorticity 2 Omega
  const auto f = csv_rows(d / "f" / "flow.csv");
  ASSERT_EQ(f.size(), 1u + 49 * 35);
  EXPECT_EQ(f[0], (std::vector<std::string>{"x_mm", "y_mm", "vx_mm_s", "vy_mm_s", "packing_fraction", "samples", "vorticity_1_s"}));
  int checked = 0;
  for (size_t k = 1; k < f.size(); ++k) {
    if (f[k][2].empty() || f[k][6].empty()) continue;
    const double nx = std::stod(f[k][0]) * 1e-3, ny = std::stod(f[k][1]) * 1e-3;
    EXPECT_NEAR(std::stod(f[k][2]), -omega * (ny - yc) * 1e3, 0.5) << f[k][0] << "," << f[k][1];
    EXPECT_NEAR(std::stod(f[k][3]), omega * (nx - xc) * 1e3, 0.5);
    EXPECT_NEAR(std::stod(f[k][6]), 2 * omega, 0.3);
    EXPECT_GT(std::stod(f[k][5]), 0);
    ++checked;
  }
  EXPECT_GT(checked, 49 * 35 / 2);

  // the ImageData, read by VTK itself
  const std::string py = python_with_vtk();
  if (py.empty()) GTEST_SKIP() << "Python's vtk module is not installed (python3-vtk9): the .vti was not read by VTK";
  const fs::path script = d / "read.py";
  std::ofstream(script) << "import sys, vtk\n"
                           "r = vtk.vtkXMLImageDataReader(); r.SetFileName(sys.argv[1]); r.Update()\n"
                           "o = r.GetOutput(); pd = o.GetPointData()\n"
                           "print('dims', *o.GetDimensions()); print('spacing', *o.GetSpacing()); print('origin', *o.GetOrigin())\n"
                           "print('arrays', *sorted(pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())))\n"
                           "v = pd.GetArray('valid'); w = pd.GetArray('vorticity_1_s')\n"
                           "print('valid', sum(int(v.GetValue(i)) for i in range(v.GetNumberOfTuples())))\n"
                           "c = o.FindPoint(-2.1, 5.2, 0); print('centre_velocity', *pd.GetArray('velocity_mm_s').GetTuple3(c))\n";
  const Result p = cli_test::sh_raw(py + " " + script.string() + " " + (d / "f" / "flow.vti").string());
  ASSERT_EQ(p.code, 0) << p.out;
  EXPECT_EQ(p.out.find("ERROR"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("dims 49 35 1\n"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("spacing 0.25 0.25 1.0\n"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("origin -8.0 1.0 0.0\n"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("arrays packing_fraction samples valid velocity_mm_s vorticity_1_s\n"), std::string::npos) << p.out;
  int valid_csv = 0;
  for (size_t k = 1; k < f.size(); ++k) valid_csv += !f[k][2].empty();
  EXPECT_NE(p.out.find("valid " + std::to_string(valid_csv) + "\n"), std::string::npos) << p.out;
}

TEST(Flow, ShearedBedHasNoVortex) {
  const fs::path d = cli_test::fresh_dir("flow", "shear");
  // the bed streams backwards under y = 4 mm and forwards above, as under and over a slider
  write_recording(d / "rec.ssrec", 4, [](double, double y) { return std::pair<double, double>{10.0 * (y - 4e-3), 0.0}; });
  const Result r = sh("flow " + (d / "rec.ssrec").string() + " --out " + (d / "f").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find(" 0 vortices"), std::string::npos) << r.out;
  // the default grid reaches the highest grain's top (9.96 + 0.22 mm) plus one kernel width
  EXPECT_NE(r.out.find("y 0.00..10."), std::string::npos) << r.out;
  EXPECT_EQ(csv_rows(d / "f" / "vortices.csv").size(), 1u);  // the header only
}

TEST(Flow, BadOptionsAreOneLineNamingTheValue) {
  const fs::path d = cli_test::fresh_dir("flow", "bad");
  write_recording(d / "rec.ssrec", 2, [](double, double) { return std::pair<double, double>{0.0, 0.0}; });
  const std::string rec = (d / "rec.ssrec").string();
  struct Case {
    std::string args, says;
    int code;
  };
  for (const Case& c : std::vector<Case>{
           {"--box 1,2,3", "--box 1,2,3: four numbers", 1},
           {"--box 4,2,0,3", "--box 4,2,0,3: needs X1 > X0", 1},
           {"--box a,2,0,3", "'a' is not a number", 1},
           {"--cell-mm 0", "--cell-mm 0: a length in mm", 1},
           {"--frames 5:9", "--frames 5:9", 1},
           {"--min-rings -1", "--min-rings -1", 1},
       }) {
    const Result r = sh("flow " + rec + " " + c.args + " --out " + (d / "f").string() + " -q");
    EXPECT_EQ(r.code, c.code) << c.args << ": " << r.out;
    EXPECT_NE(r.out.find(c.says), std::string::npos) << c.args << ": " << r.out;
  }
  const Result missing = sh("flow " + (d / "nope.ssrec").string() + " -q");
  EXPECT_EQ(missing.code, 2) << missing.out;
  EXPECT_NE(missing.out.find("nope.ssrec"), std::string::npos);
}
