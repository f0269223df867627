// sandslider render and export on a tiny recording made by `sandslider run` in the test:
// a re-rendered frame equals the run's own, --frames ranges, the MP4, the teaching layout, the
// LAMMPS dumps against the recording, and bad input (one clear error, exit 2).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.h"
#include "physics/io/recording.h"
#include "render/image.h"
#include "render/renderer.h"

namespace fs = std::filesystem;

namespace {

using cli_test::Result;
using cli_test::sh;

fs::path tmpdir(const std::string& name) { return cli_test::fresh_dir("replay", name); }

// One run for every test: x = 0 .. 4.5 mm, PNG frames every 1 mm (5), a recording every 0.5 mm
// (10 frames), 320 x 180. ctest runs each test in its own process: the first one makes the run
// (under a lock), the others reuse it while the sandslider binary is the same.
class Replay : public ::testing::Test {
 protected:
  static fs::path dir_;
  static std::string run_out_;
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / "sandslider-replay-run";
    fs::create_directories(dir_);
    const int lock = ::open((dir_ / ".lock").c_str(), O_CREAT | O_RDWR, 0644);
    ASSERT_GE(lock, 0);
    ::flock(lock, LOCK_EX);
    const fs::path bin = SANDSLIDER_BINARY;
    const std::string stamp = std::to_string(fs::file_size(bin)) + " " +
                              std::to_string(fs::last_write_time(bin).time_since_epoch().count());
    std::string have;
    std::getline(std::ifstream(dir_ / "done"), have);
    run_out_ = (dir_ / "out").string();
    if (have != stamp) {
      fs::remove(dir_ / "done");
      fs::remove_all(dir_ / "out");
      const std::string scene = (dir_ / "tiny.toml").string();
      std::ofstream(scene) << "[scene]\nname = \"tiny\"\n[bed]\nlength_mm = 50\nthickness_mm = 3\n[contact]\nkn_N_per_m = 100\n"
                              "[slider]\nlength_mm = 8\nmass_g = 0.0102\n[run]\ndistance_mm = 4.5\nrest_time_s = 0.02\n"
                              "[window]\nahead_mm = 5\nbehind_mm = 6\n"
                              "[output]\nframes_every_mm = 1\nwidth_px = 320\nheight_px = 180\nview_width_mm = 20\n"
                              "layers = [\"grains\", \"slider\", \"forces\", \"heap\", \"overlay\"]\nrecording_every_mm = 0.5\n";
      const Result r = sh("run " + scene + " --out " + run_out_ + " --cache " + (dir_ / "cache").string() + " -q");
      if (r.code == 0)
        std::ofstream(dir_ / "done") << stamp << "\n";
      else
        std::cerr << r.out, run_out_.clear();
    }
    ::flock(lock, LOCK_UN);
    ::close(lock);
  }
  void SetUp() override { ASSERT_FALSE(run_out_.empty()) << "the tiny run failed"; }
  static std::string rec() { return run_out_ + "/recording.ssrec"; }
};
fs::path Replay::dir_;
std::string Replay::run_out_;

std::vector<std::string> pngs(const fs::path& d) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(d))
    if (e.path().extension() == ".png") v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  return v;
}

int max_channel_diff(const ss::Image& a, const ss::Image& b) {
  int m = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i) m = std::max(m, std::abs(int(a.rgba[i]) - int(b.rgba[i])));
  return m;
}

// the number of lines of the output that say "error"
int error_lines(const std::string& out) {
  std::istringstream in(out);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) n += line.find("error") != std::string::npos;
  return n;
}

TEST_F(Replay, RenderedFramesEqualTheRunsOwnFrames) {
  const fs::path d = tmpdir("same");
  // every second recorded frame is at x = 0, 1, 2, 3, 4 mm: the run's frames, named like them
  const Result r = sh("render " + rec() + " --frames 0::2 --out " + (d / "frames").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto mine = pngs(d / "frames"), run = pngs(fs::path(run_out_) / "frames");
  ASSERT_EQ(run.size(), 5u);
  ASSERT_EQ(mine, run);
  for (const auto& name : run) {
    const ss::Image a = ss::read_png((d / "frames" / name).string());
    const ss::Image b = ss::read_png(run_out_ + "/frames/" + name);
    ASSERT_EQ(a.width, b.width);
    ASSERT_EQ(a.height, b.height);
    EXPECT_LE(max_channel_diff(a, b), 1) << name;
    EXPECT_EQ(a.text_value("x_mm"), b.text_value("x_mm")) << name;
  }
  // other layers and camera give another picture of the same frame
  const Result r2 = sh("render " + rec() + " --frames 4 --layers grains,speed --camera fixed:0,40,0,10 --size 400x100 --out " +
                       (d / "one.png").string() + " -q");
  ASSERT_EQ(r2.code, 0) << r2.out;
  const ss::Image one = ss::read_png((d / "one.png").string());
  EXPECT_EQ(one.width, 400);
  EXPECT_EQ(one.height, 100);
  EXPECT_EQ(one.text_value("layers"), "grains,speed");
  EXPECT_EQ(one.text_value("frame"), "4");
}

TEST_F(Replay, FramesRangeGivesThatManyFrames) {
  const fs::path d = tmpdir("range");
  const Result r = sh("render " + rec() + " --frames 1:8:3 --out " + d.string() + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  // frames 1, 4, 7 at x = 0.5, 2, 3.5 mm: not all on the 1 mm frame spacing, so named by 0.5 mm
  EXPECT_EQ(pngs(d), (std::vector<std::string>{"frame_00001.png", "frame_00004.png", "frame_00007.png"}));
  const Result all = sh("render " + rec() + " --frames 6: --out " + (d / "all").string() + " -q");
  ASSERT_EQ(all.code, 0) << all.out;
  EXPECT_EQ(pngs(d / "all").size(), 4u);  // 6, 7, 8, 9
}

std::string run_cmd(const std::string& cmd) {
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  pclose(p);
  return out;
}

TEST_F(Replay, VideoOfTenFramesHasTenH264FramesAtTheAskedSizeAndFps) {
  const fs::path d = tmpdir("video");
  const fs::path mp4 = d / "v.mp4";
  const Result r = sh("render " + rec() + " --out " + mp4.string() + " --size 320x240 --fps 12 --crf 30 -q");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string probe = run_cmd("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                    "stream=codec_name,width,height,r_frame_rate,pix_fmt,nb_read_frames -of csv=p=0 '" +
                                    mp4.string() + "' 2>&1");
  EXPECT_EQ(probe, "h264,320,240,yuv420p,12/1,10\n");
  EXPECT_FALSE(fs::exists(d / "v.mp4.tmp.mp4"));
  // an odd size is refused for video
  const Result odd = sh("render " + rec() + " --out " + (d / "odd.mp4").string() + " --size 321x240 -q");
  EXPECT_EQ(odd.code, 1) << odd.out;  // a value mistake on the command line
  EXPECT_NE(odd.out.find("even"), std::string::npos) << odd.out;
}

// pixels of the lower part (rows >= y0) that are not white, and that have the colour of the theta trace
void plot_pixels(const ss::Image& img, int y0, int& ink, int& blue) {
  ink = blue = 0;
  for (int y = y0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const ss::Rgba c = img.at(x, y);
      if (c.r < 200 || c.g < 200 || c.b < 200) ++ink;
      if (c.b > 130 && c.r < 120 && c.g > 70 && c.g < 170) ++blue;  // (31, 119, 180)
    }
}

TEST_F(Replay, TeachingLayoutHasGrowingTracesUnderTheScene) {
  const fs::path d = tmpdir("teaching");
  for (int k : {1, 9}) {
    const Result r = sh("render " + rec() + " --layout teaching --frames " + std::to_string(k) + " --size 480x400 --out " +
                        (d / ("t" + std::to_string(k) + ".png")).string() + " -q");
    ASSERT_EQ(r.code, 0) << r.out;
  }
  const ss::Image a = ss::read_png((d / "t1.png").string()), b = ss::read_png((d / "t9.png").string());
  ASSERT_EQ(a.width, 480);
  ASSERT_EQ(a.height, 400);
  EXPECT_NE(a.text_value("layout").find("signals.csv"), std::string::npos) << a.text_value("layout");
  const int scene_h = 220;  // 55 % of 400
  int ink_a, blue_a, ink_b, blue_b;
  plot_pixels(a, scene_h, ink_a, blue_a);
  plot_pixels(b, scene_h, ink_b, blue_b);
  EXPECT_GT(ink_a, 2000);        // axes, ticks, labels
  EXPECT_GT(blue_b, blue_a + 50);  // the theta trace is longer at frame 9 than at frame 1
  int diff = 0;
  for (int y = scene_h; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) diff += !(a.at(x, y) == b.at(x, y));
  EXPECT_GT(diff, 500);
  // traces computed from the frames (no signals.csv) draw too
  const Result f = sh("render " + rec() + " --layout teaching --traces frames --frames 9 --size 480x400 --out " +
                      (d / "f9.png").string() + " -q");
  ASSERT_EQ(f.code, 0) << f.out;
  int ink_f, blue_f;
  plot_pixels(ss::read_png((d / "f9.png").string()), scene_h, ink_f, blue_f);
  EXPECT_GT(blue_f, blue_a + 20);
}

// A LAMMPS dump, parsed strictly: frames of (timestep, count, box, column names, rows).
struct DumpFrame {
  long step = -1;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
};
std::vector<DumpFrame> parse_dump(const fs::path& p, const std::string& count_item, const std::string& rows_item) {
  std::ifstream in(p);
  std::vector<DumpFrame> out;
  std::string line;
  while (std::getline(in, line)) {
    DumpFrame f;
    EXPECT_EQ(line, "ITEM: TIMESTEP");
    if (line != "ITEM: TIMESTEP") return out;
    std::getline(in, line);
    f.step = std::stol(line);
    std::getline(in, line);
    EXPECT_EQ(line, "ITEM: " + count_item);
    std::getline(in, line);
    const long n = std::stol(line);
    std::getline(in, line);
    EXPECT_EQ(line, "ITEM: BOX BOUNDS ff ff pp");
    for (int i = 0; i < 3; ++i) {
      std::getline(in, line);
      double lo, hi;
      std::istringstream b(line);
      EXPECT_TRUE(static_cast<bool>(b >> lo >> hi)) << line;
      EXPECT_LT(lo, hi);
    }
    std::getline(in, line);
    EXPECT_EQ(line.rfind("ITEM: " + rows_item + " ", 0), 0u) << line;
    std::istringstream h(line.substr(rows_item.size() + 7));
    for (std::string c; h >> c;) f.columns.push_back(c);
    for (long i = 0; i < n; ++i) {
      std::getline(in, line);
      std::istringstream r(line);
      std::vector<std::string> v;
      for (std::string c; r >> c;) v.push_back(c);
      EXPECT_EQ(v.size(), f.columns.size()) << line;
      f.rows.push_back(v);
    }
    out.push_back(f);
  }
  return out;
}

TEST_F(Replay, ExportedDumpsParseAndTheirForcesAreTheRecordings) {
  const fs::path d = tmpdir("export");
  ss::RecordingReader reader(rec());
  const ss::FrameSnapshot f = reader.read(3);
  ASSERT_FALSE(f.contacts.empty());
  const Result r = sh("export " + rec() + " --frame 3 --out " + (d / "g.dump").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto g = parse_dump(d / "g.dump", "NUMBER OF ATOMS", "ATOMS");
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0].step, static_cast<long>(f.step));
  EXPECT_EQ(g[0].columns, (std::vector<std::string>{"id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "omegaz"}));
  ASSERT_EQ(g[0].rows.size(), f.grain_count() + f.tool_disks.size());
  for (size_t i = 0; i < f.grain_count(); ++i) {
    EXPECT_EQ(std::stod(g[0].rows[i][2]), f.x_m[i]);
    EXPECT_EQ(std::stod(g[0].rows[i][5]), f.vx_m_s[i]);
  }
  // contacts: dump local with the forces, bit for bit
  const Result rl = sh("export " + rec() + " --frame 3 --format dump-local --out " + (d / "c.dump").string() + " -q");
  ASSERT_EQ(rl.code, 0) << rl.out;
  const auto c = parse_dump(d / "c.dump", "NUMBER OF ENTRIES", "ENTRIES");
  ASSERT_EQ(c.size(), 1u);
  ASSERT_EQ(c[0].rows.size(), f.contacts.size());
  ASSERT_GE(c[0].columns.size(), 4u);
  EXPECT_EQ(c[0].columns[2], "fn");
  EXPECT_EQ(c[0].columns[3], "ft");
  for (size_t k = 0; k < f.contacts.size(); ++k) {
    EXPECT_EQ(std::stod(c[0].rows[k][2]), f.contacts[k].fn_N) << k;
    EXPECT_EQ(std::stod(c[0].rows[k][3]), f.contacts[k].ft_N) << k;
  }
  // a range is one trajectory; mm scales the positions
  const Result rr = sh("export " + rec() + " --frames 2:6 --mm --out " + (d / "t.dump").string() + " -q");
  ASSERT_EQ(rr.code, 0) << rr.out;
  const auto t = parse_dump(d / "t.dump", "NUMBER OF ATOMS", "ATOMS");
  ASSERT_EQ(t.size(), 4u);
  EXPECT_LT(t[0].step, t[3].step);
  EXPECT_NEAR(std::stod(t[1].rows[0][2]), f.x_m[0] * 1e3, 1e-9);
  // contacts CSV: one row per contact
  const Result rc = sh("export " + rec() + " --frame 3 --format contacts-csv --out " + (d / "c.csv").string() + " -q");
  ASSERT_EQ(rc.code, 0) << rc.out;
  std::ifstream csv(d / "c.csv");
  std::string line;
  size_t rows = 0;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("i,j,j_is_slider,fn_N,ft_N", 0), 0u) << line;
  while (std::getline(csv, line)) rows += !line.empty();
  EXPECT_EQ(rows, f.contacts.size());
}

// The streamlines layer's options on the command line: the direction background paints the bed
// under the lines, a finer line spacing draws more ink, and a flow box keeps the lines inside it;
// bad values exit 1 naming the option.
TEST_F(Replay, StreamlineOptionsOfRenderChangeThePicture) {
  const fs::path d = tmpdir("flowopts");
  auto render = [&](const std::string& name, const std::string& opts) {
    const Result r = sh("render " + rec() + " --frames 2:10:7 --layers streamlines --size 320x180 " + opts + " --out " +
                        (d / name).string() + " -q");
    EXPECT_EQ(r.code, 0) << opts << ": " << r.out;
    return ss::read_png((d / name / "frame_00009.png").string());
  };
  // pixels that are not the white background, and among them the dark ones (black lines)
  auto ink = [](const ss::Image& im, bool dark_only) {
    size_t n = 0;
    for (size_t p = 0; p + 3 < im.rgba.size(); p += 4) {
      const int lum = im.rgba[p] + im.rgba[p + 1] + im.rgba[p + 2];
      n += dark_only ? lum < 150 : lum < 740;
    }
    return n;
  };
  const ss::Image plain = render("plain", ""), bg = render("bg", "--flow-direction-background");
  const ss::Image fine = render("fine", "--streamline-spacing-mm 0.3"), coarse = render("coarse", "--streamline-spacing-mm 2");
  ASSERT_FALSE(plain.rgba.empty());
  EXPECT_GT(ink(bg, false), 3 * ink(plain, false)) << "the background is painted";
  EXPECT_GT(ink(bg, true), 0u) << "black lines over it";
  EXPECT_GT(ink(fine, false), 2 * ink(coarse, false)) << "more lines at a finer spacing";
  // a box 2 mm wide ahead of the slider: much less painted than the default box
  const ss::Image boxed = render("boxed", "--flow-direction-background --flow-box 2,4,0,3 --flow-cell-mm 0.25");
  EXPECT_LT(ink(boxed, false), ink(bg, false) / 3);
  EXPECT_GT(ink(boxed, false), 0u);
  for (const std::string bad : {"--streamline-spacing-mm 0", "--flow-box 1,2,3", "--flow-cell-mm x"}) {
    const Result r = sh("render " + rec() + " --frames 3 --layers streamlines " + bad + " --out " + (d / "x.png").string());
    EXPECT_EQ(r.code, 1) << bad << ": " << r.out;
    EXPECT_NE(r.out.find(bad.substr(0, bad.find(' '))), std::string::npos) << r.out;
  }
}

// --format vtk: a .pvd naming one .vtp per frame, which VTK's own XML reader opens (when Python's
// vtk module is installed) with every grain and slider disk as a point and every contact as a line
// carrying the recording's normal force.
TEST_F(Replay, ExportedVtkSeriesOpensInVtkWithTheRecordingsGrainsAndForces) {
  const fs::path d = tmpdir("vtk");
  const Result r = sh("export " + rec() + " --frames 2:5 --format vtk --out " + (d / "series.pvd").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string pvd = cli_test::slurp(d / "series.pvd");
  for (const char* f : {"series_00002.vtp", "series_00003.vtp", "series_00004.vtp"}) {
    EXPECT_NE(pvd.find(std::string("file=\"") + f + "\""), std::string::npos) << pvd;
    EXPECT_TRUE(fs::exists(d / f)) << f;
  }
  EXPECT_EQ(sh("export " + rec() + " --format vtk --out " + (d / "x.vtp").string()).code, 1);
  std::string py;
  for (const char* p : {"python3", "/usr/bin/python3"})
    if (std::system((std::string(p) + " -c 'import vtk' >/dev/null 2>&1").c_str()) == 0) { py = p; break; }
  if (py.empty()) GTEST_SKIP() << "Python's vtk module is not installed (python3-vtk9): the files were not read by VTK";
  std::ofstream(d / "read.py") << "import sys, vtk, xml.etree.ElementTree as ET\n"
                                  "import os\n"
                                  "pvd = sys.argv[1]\n"
                                  "for ds in ET.parse(pvd).getroot().iter('DataSet'):\n"
                                  "    r = vtk.vtkXMLPolyDataReader(); r.SetFileName(os.path.join(os.path.dirname(pvd), ds.get('file'))); r.Update()\n"
                                  "    o = r.GetOutput(); fn = o.GetCellData().GetArray('fn_N'); n = o.GetNumberOfVerts()\n"
                                  "    print(ds.get('file'), o.GetNumberOfPoints(), n, o.GetNumberOfLines(),\n"
                                  "          repr(sum(fn.GetValue(k) for k in range(n, fn.GetNumberOfTuples()))))\n";
  const Result p = cli_test::sh_raw(py + " " + (d / "read.py").string() + " " + (d / "series.pvd").string());
  ASSERT_EQ(p.code, 0) << p.out;
  EXPECT_EQ(p.out.find("ERROR"), std::string::npos) << p.out;
  ss::RecordingReader reader(rec());
  std::istringstream lines(p.out);
  for (size_t k = 2; k < 5; ++k) {
    const ss::FrameSnapshot f = reader.read(k);
    double sum = 0;
    for (const auto& c : f.contacts) sum += c.fn_N;
    std::string file;
    size_t points = 0, verts = 0, cells = 0;
    double fn_sum = 0;
    ASSERT_TRUE(lines >> file >> points >> verts >> cells >> fn_sum) << p.out;
    EXPECT_EQ(points, f.grain_count() + f.tool_disks.size()) << file;
    EXPECT_EQ(verts, points) << file;
    EXPECT_EQ(cells, f.contacts.size()) << file;
    EXPECT_NEAR(fn_sum, sum, 1e-12 * sum) << file;
  }
}

// A value mistake on the command line of render or export exits 1, as every command-line mistake
// does (README); a recording that cannot be read is bad input, exit 2. One error line each, and no
// output made.
// The picture's scales are the same on every frame of a series: the force chains' width scale
// (chosen on the first frame, or given), and a fitted camera's box; a raised camera moves by what
// was asked; a view wider than the recording says so.
TEST_F(Replay, PictureScalesHoldForEveryFrame) {
  auto texts = [](const fs::path& d, const std::string& key) {
    std::vector<std::string> v;
    for (const auto& n : pngs(d)) v.push_back(ss::read_png((d / n).string()).text_value(key));
    return v;
  };
  auto box = [](const std::string& s) {
    std::vector<double> v;
    std::stringstream in(s);
    for (std::string c; std::getline(in, c, ',');) v.push_back(std::stod(c));
    return v;
  };
  const fs::path d = tmpdir("scales");
  ASSERT_EQ(sh("render " + rec() + " --out " + (d / "auto").string() + " -q").code, 0);
  const auto autos = texts(d / "auto", "force_scale_N_per_px");
  ASSERT_EQ(autos.size(), 10u);
  ASSERT_FALSE(autos[0].empty());
  for (const auto& s : autos) EXPECT_EQ(s, autos[0]) << "one scale for the whole series";
  ASSERT_EQ(sh("render " + rec() + " --force-scale-N-per-px 2e-6 --frames 0:4 --out " + (d / "given").string() + " -q").code, 0);
  for (const auto& s : texts(d / "given", "force_scale_N_per_px")) EXPECT_DOUBLE_EQ(std::stod(s), 2e-6);

  // the default camera, the same raised by 1 mm, and fitted
  const Result plain = sh("render " + rec() + " --frames 3 --out " + (d / "plain.png").string() + " -q");
  const Result up = sh("render " + rec() + " --frames 3 --camera follow:20,0,1 --out " + (d / "up.png").string() + " -q");
  ASSERT_EQ(plain.code, 0) << plain.out;
  ASSERT_EQ(up.code, 0) << up.out;
  const auto b0 = box(ss::read_png((d / "plain.png").string()).text_value("view_mm"));
  const auto b1 = box(ss::read_png((d / "up.png").string()).text_value("view_mm"));
  ASSERT_EQ(b0.size(), 4u);
  ASSERT_EQ(b1.size(), 4u);
  EXPECT_NEAR(b1[2] - b0[2], 1.0, 1e-4);
  EXPECT_NEAR(b1[1] - b1[0], 20.0, 1e-4);
  ASSERT_EQ(sh("render " + rec() + " --camera fit --out " + (d / "fit").string() + " -q").code, 0);
  const auto fits = texts(d / "fit", "view_mm");
  ASSERT_EQ(fits.size(), 10u);
  const auto f0 = box(fits[0]);
  for (const auto& s : fits) {
    const auto b = box(s);
    EXPECT_NEAR(b[2], f0[2], 1e-3) << "the fitted box stays put vertically";
    EXPECT_NEAR(b[1] - b[0], f0[1] - f0[0], 1e-3);
  }
  // the tiny bed (3 mm) and the slider fill more of the height than in the default 20 mm view,
  // which the whole slider (8 mm and its spatula) still fits in
  EXPECT_LT(f0[3] - f0[2], 0.85 * (b0[3] - b0[2]));
  EXPECT_GT(f0[1] - f0[0], 1.2 * 8.0);
  EXPECT_LT(f0[2], b0[2] + 0.5) << "the floor stays in view";
  // a view wider than the recording's window: a warning, and the picture
  const Result wide = sh("render " + rec() + " --frames 3 --camera follow:40 --out " + (d / "wide.png").string());
  EXPECT_EQ(wide.code, 0) << wide.out;
  EXPECT_NE(wide.out.find("wider than the recorded window"), std::string::npos) << wide.out;
  const Result narrow = sh("render " + rec() + " --frames 3 --camera follow:20 --out " + (d / "narrow.png").string());
  EXPECT_EQ(narrow.out.find("wider than the recorded window"), std::string::npos) << narrow.out;
}

TEST_F(Replay, CommandLineMistakesExit1AndBadInputExit2) {
  const fs::path d = tmpdir("bad");
  struct Case {
    std::string args, expect;
    int code;
  };
  const std::string out = " --out " + (d / "o").string() + " -q";
  std::string known_layers;  // the render table's names, sorted
  for (const auto& n : ss::layer_names()) known_layers += (known_layers.empty() ? "" : ", ") + n;
  const std::string mp4 = " --out " + (d / "o.mp4").string() + " -q";
  const Case cases[] = {
      {"render " + (d / "nope.ssrec").string() + out, "nope.ssrec", 2},
      {"export " + (d / "nope.ssrec").string() + out, "nope.ssrec", 2},
      {"render " + rec() + " --frames 5:3" + out, "--frames 5:3", 1},
      {"render " + rec() + " --frames x" + out, "--frames x", 1},
      {"render " + rec() + " --frames 0:20" + out, "has 10 frames", 1},
      {"render " + rec() + " --layers grains,sparkles" + out, "unknown layer 'sparkles' (valid: " + known_layers + ")", 1},
      {"render " + rec() + " --frames 0:3 --out " + (d / "x.png").string(), "one PNG takes one frame", 1},
      {"render " + rec() + " --size 12by3" + out, "--size 12by3", 1},
      {"render " + rec() + " --size 321x240" + mp4, "even", 1},
      {"render " + rec() + " --camera sideways" + out, "--camera sideways", 1},
      {"render " + rec() + " --camera fit:1,2,3" + out, "fit takes nothing, DX or DX,DY", 1},
      {"render " + rec() + " --camera follow:1e9" + out, "out of range", 1},
      {"render " + rec() + " --camera follow:20,0,0,0" + out, "follow takes WIDTH", 1},
      {"render " + rec() + " --force-scale-N-per-px -1" + out, "--force-scale-N-per-px -1", 1},
      {"render " + rec() + " --force-threshold-N abc" + out, "--force-threshold-N abc", 1},
      {"render " + rec() + " --speed-max-mm-s nan" + out, "--speed-max-mm-s nan", 1},
      {"render " + rec() + " --colour-map rainbow" + out, "one of viridis, grey", 1},
      {"render " + rec() + " --gl vulkan" + out, "vulkan", 1},
      {"render " + rec() + " --fps 1000" + mp4, "--fps", 1},
      {"render " + rec() + " --crf 99" + mp4, "--crf 99", 1},
      {"render " + rec() + " --layout poster" + out, "--layout poster", 1},
      {"render " + rec() + " --layout teaching --size 640x480 --traces dreams" + out, "--traces dreams", 1},
      {"render " + rec() + " --out " + (d / "o.gif").string(), "--out", 1},
      {"export " + rec() + " --frame 12" + out, "has 10 frames", 1},
      {"export " + rec() + " --frame 1:3" + out, "one frame index", 1},
      {"export " + rec() + " --frame 1 --frames 1:3" + out, "not both", 1},
      {"export " + rec() + " --format xyz" + out, "--format xyz", 1},
      {"export " + rec() + " --format contacts-csv --frames 1:3" + out, "one frame", 1},
  };
  for (const auto& c : cases) {
    const Result r = sh(c.args);
    EXPECT_EQ(r.code, c.code) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.args << "\n" << r.out;
    EXPECT_EQ(error_lines(r.out), 1) << c.args << "\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(d / "o"));
  EXPECT_FALSE(fs::exists(d / "o.mp4"));
}

TEST_F(Replay, DamagedRecordingRendersWhatIsReadableAndSaysWhatWasLost) {
  const fs::path d = tmpdir("damaged");
  // cut the recording inside frame 7
  ss::RecordingReader full(rec());
  const auto cut = full.info(7).offset + 64 + full.info(7).stored_bytes / 2;
  fs::copy_file(rec(), d / "cut.ssrec");
  fs::resize_file(d / "cut.ssrec", cut);
  const Result r = sh("render " + (d / "cut.ssrec").string() + " --frames 5:9 --out " + (d / "f").string() + " -q");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(pngs(d / "f").size(), 2u);  // frames 5 and 6
  EXPECT_NE(r.out.find("2 of the frames asked for"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frame 7"), std::string::npos) << r.out;
  // all the readable frames, when no range is asked for: a warning, exit 0
  const Result all = sh("render " + (d / "cut.ssrec").string() + " --out " + (d / "all").string() + " -q");
  EXPECT_EQ(all.code, 0) << all.out;
  EXPECT_EQ(pngs(d / "all").size(), 7u);
  EXPECT_NE(all.out.find("warning"), std::string::npos) << all.out;
  // a corrupted frame in the middle: the others are exported, the lost one named
  fs::copy_file(rec(), d / "flip.ssrec");
  {
    std::fstream fl(d / "flip.ssrec", std::ios::in | std::ios::out | std::ios::binary);
    fl.seekp(static_cast<std::streamoff>(full.info(2).offset + 64 + 10));
    char ch = 0;
    fl.read(&ch, 1);
    fl.seekp(static_cast<std::streamoff>(full.info(2).offset + 64 + 10));
    ch = static_cast<char>(ch ^ 0x5a);
    fl.write(&ch, 1);
  }
  const Result e = sh("export " + (d / "flip.ssrec").string() + " --frames 1:4 --out " + (d / "t.dump").string() + " -q");
  EXPECT_EQ(e.code, 2) << e.out;
  EXPECT_NE(e.out.find("frame 2"), std::string::npos) << e.out;
  EXPECT_EQ(parse_dump(d / "t.dump", "NUMBER OF ATOMS", "ATOMS").size(), 2u);
}

}  // namespace
