// Fault injection: a real full filesystem (a small tmpfs, mounted for each test) during run,
// render and sweep. Unlike the `ulimit -f` cases of test_errors.cpp (one file cannot grow), a full
// filesystem is shared: a file that fails frees its space again, the files after it may fit or
// not, and the error is ENOSPC. Each test checks that every file left complete is intact, that
// nothing the simulation computed is lost (signals.csv, topography.csv and summary.json go first;
// when they do not fit, the finished run is kept as a checkpoint and `run --resume` writes them
// once space is freed) and the exit codes of docs/errors.md (4: an output could not be written).
//
// Mounting needs root (or CAP_SYS_ADMIN); without it each test is skipped with a message.
// The space left is set by a ballast file: the tmpfs is larger than needed, and the ballast
// leaves exactly the free bytes a test asks for; "freeing space" removes the ballast.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/run_output.h"
#include "app/sweep.h"
#include "cli_run.h"
#include "physics/io/recording.h"
#include "physics/scene/scene.h"

namespace fs = std::filesystem;
using cli_test::Result;
using cli_test::sh;
using cli_test::slurp;

namespace {

// 50 mm x 3 mm bed, an 8 mm slider, k_N = 100, 4 mm of track (the CLI tests' tiny scene)
const char* kTiny =
    "[bed]\nlength_mm = 50\nthickness_mm = 3\n[contact]\nkn_N_per_m = 100\n"
    "[slider]\nlength_mm = 8\nmass_g = 0.0102\n[run]\ndistance_mm = 4\nrest_time_s = 0.02\n"
    "[window]\nahead_mm = 5\nbehind_mm = 6\n";
const char* kPictures =
    "[output]\nframes_every_mm = 0.5\nrecording_every_mm = 0.25\nwidth_px = 320\nheight_px = 180\nview_width_mm = 20\n";

fs::path root() {
  static const fs::path r = [] {
    const fs::path p = fs::temp_directory_path() / "sandslider-full-disk" / std::to_string(getpid());
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return r;
}
std::string q(const fs::path& p) {
  std::string s = "'";
  s += p.string();
  s += '\'';
  return s;
}
std::string cache() { return (root() / "cache").string(); }

fs::path scene(const std::string& name, const std::string& text) {
  const fs::path f = root() / (name + ".toml");
  if (!fs::exists(f)) std::ofstream(f) << text;
  return f;
}

// A tmpfs mounted on root()/<name>, unmounted (and its folder removed) at the end of the test.
struct FullDisk {
  fs::path dir;
  std::string why_not;  // why it could not be mounted ("" when mounted)
  explicit FullDisk(const std::string& name, size_t bytes = 8u << 20) : dir(root() / name) {
    fs::create_directories(dir);
    const std::string opt = "size=" + std::to_string(bytes) + ",mode=0755";
    if (::mount("tmpfs", dir.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, opt.c_str()) != 0)
      why_not = std::string("mount -t tmpfs ") + dir.string() + ": " + std::strerror(errno);
  }
  ~FullDisk() {
    if (why_not.empty()) ::umount2(dir.c_str(), MNT_DETACH);
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  size_t available() const {
    struct statvfs v{};
    ::statvfs(dir.c_str(), &v);
    return static_cast<size_t>(v.f_bavail) * v.f_frsize;
  }
  // fills the filesystem so that `bytes` (rounded down to pages) stay free
  void leave_free(size_t bytes) {
    const size_t avail = available();
    ASSERT_GT(avail, bytes);
    std::ofstream b(dir / ".ballast", std::ios::binary);
    const std::string block(1 << 16, '\0');
    size_t n = avail - bytes;
    for (; n >= block.size(); n -= block.size()) b.write(block.data(), static_cast<std::streamsize>(block.size()));
    b.write(block.data(), static_cast<std::streamsize>(n));
    b.close();
    ASSERT_TRUE(b.good() || available() <= bytes + 4096);
  }
  void free_space() { fs::remove(dir / ".ballast"); }
};

#define MOUNT_OR_SKIP(disk)                                                                     \
  if (!(disk).why_not.empty())                                                                  \
  GTEST_SKIP() << "cannot mount a tmpfs for the full-filesystem test (" << (disk).why_not      \
               << "): it needs root or CAP_SYS_ADMIN"

// every file under `dir` whose name says it is a temporary file (atomic_file.h: NAME.tmp.<pid>)
std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> t;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp") != std::string::npos) t.push_back(e.path().string());
  return t;
}

// every PNG under `dir` is whole (ends with its IEND chunk); returns how many there are
int complete_pngs(const fs::path& dir) {
  int n = 0;
  if (!fs::exists(dir)) return 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().extension(), ".png") << e.path();
    const std::string png = slurp(e.path());
    EXPECT_TRUE(png.size() > 12 && png.substr(png.size() - 8, 4) == "IEND") << "not whole: " << e.path();
    ++n;
  }
  return n;
}

// A reference run with all the space it needs (made once per scene and shared).
const fs::path& reference(const std::string& name, const std::string& text) {
  static std::map<std::string, fs::path> done;
  auto it = done.find(name);
  if (it != done.end()) return it->second;
  const fs::path out = root() / ("ref-" + name);
  const Result r = sh("run " + q(scene(name, text)) + " --cache " + cache() + " --out " + q(out) + " -q");
  EXPECT_EQ(r.code, 0) << r.out;
  return done[name] = out;
}

// the summary without what depends on the machine (wall time, speed)
nlohmann::json physics_of(const fs::path& summary) {
  nlohmann::json j = nlohmann::json::parse(slurp(summary));
  for (const char* k : {"wall_seconds", "grain_steps_per_second", "seconds_per_metre", "threads"}) j.erase(k);
  return j;
}

}  // namespace

// The results do not fit (signals.csv with a row every 2 um, 300 KB, and 64 KB free): exit 4,
// no half-written file, no summary.json (the run's result is absent, not wrong), and the message
// says what was kept. What this test found: the finished run's checkpoint (which holds the bed's
// grains and every signal row, 580 KB here) is always larger than signals.csv, so on a filesystem
// that is really full the fallback "the finished run is kept in OUT/checkpoint.state" of
// app/cmd_run.cpp can never succeed when signals.csv failed: the computed run is lost. (The
// `ulimit -f` case of test_errors.cpp limits every file alike and so cannot show it either.)
// The test checks the honest message; when a fallback that fits exists, make it check that
// `run --resume OUT` writes the same results once space is freed.
TEST(FullDisk, RunResultsThatDoNotFitLeaveNoHalfFileAndSayWhatWasKept) {
  std::string text = kTiny;
  text.insert(text.find("[window]"), "signal_every_mm = 0.002\n");
  const fs::path& ref = reference("fine-signals", text);
  const size_t sig = fs::file_size(ref / "signals.csv");
  FullDisk disk("run-results");
  MOUNT_OR_SKIP(disk);
  disk.leave_free(64 * 1024);
  ASSERT_GT(sig, 128u * 1024);
  const fs::path out = disk.dir / "out";
  const Result r = sh("run " + q(scene("fine-signals", text)) + " --cache " + cache() + " --out " + q(out) + " -q");
  EXPECT_EQ(r.code, 4) << r.out;
  // the room for the results could not be kept before the run: said at its start
  EXPECT_NE(r.out.find("could not keep"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("signals.csv: write failed: No space left on device"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("terminate called"), std::string::npos) << r.out;
  EXPECT_TRUE(temporaries(out).empty()) << temporaries(out)[0];
  EXPECT_FALSE(fs::exists(out / "signals.csv"));
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  if (fs::exists(out / "checkpoint.state")) {
    // the fallback worked: the resume writes the results of the run that was computed
    EXPECT_NE(r.out.find("run --resume"), std::string::npos) << r.out;
    disk.free_space();
    const Result s = sh("run --resume " + q(out) + " -q");
    EXPECT_EQ(s.code, 0) << s.out;
    EXPECT_EQ(slurp(out / "signals.csv"), slurp(ref / "signals.csv"));
    EXPECT_EQ(slurp(out / "topography.csv"), slurp(ref / "topography.csv"));
    EXPECT_EQ(physics_of(out / "summary.json"), physics_of(ref / "summary.json"));
    EXPECT_FALSE(fs::exists(out / "checkpoint.state"));
  } else {
    EXPECT_NE(r.out.find("nothing of the finished run could be kept"), std::string::npos) << r.out;
  }
}

// Frames and the recording fill the disk: the pictures stop, the run does not; its results are
// written (the failed picture files freed their space), equal to a run with room, and every PNG
// left and the recording's frames are whole.
TEST(FullDisk, RunPicturesThatFillTheDiskStopAndTheResultsAreWritten) {
  const std::string text = std::string(kTiny) + kPictures;
  const fs::path& ref = reference("pictures", text);
  size_t need = 0;
  for (const char* f : {"signals.csv", "topography.csv", "summary.json"}) need += fs::file_size(ref / f);
  size_t pictures = fs::file_size(ref / "recording.ssrec");
  for (const auto& e : fs::directory_iterator(ref / "frames")) pictures += fs::file_size(e.path());
  FullDisk disk("run-pictures");
  MOUNT_OR_SKIP(disk);
  // room for the results and about half of the pictures
  disk.leave_free(need + 16 * 1024 + pictures / 2);
  const fs::path out = disk.dir / "out";
  const Result r = sh("run " + q(scene("pictures", text)) + " --cache " + cache() + " --out " + q(out) + " -q");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("No space left on device"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("summary.json are written"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("terminate called"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(out / "signals.csv"), slurp(ref / "signals.csv"));
  EXPECT_EQ(slurp(out / "topography.csv"), slurp(ref / "topography.csv"));
  EXPECT_EQ(physics_of(out / "summary.json"), physics_of(ref / "summary.json"));
  EXPECT_TRUE(temporaries(out).empty()) << temporaries(out)[0];
  complete_pngs(out / "frames");
  if (fs::exists(out / "recording.ssrec")) {
    ss::RecordingReader rec((out / "recording.ssrec").string());
    EXPECT_FALSE(rec.damaged()) << rec.damage();
    EXPECT_EQ(rec.verify(), rec.frames());
  }
  EXPECT_FALSE(fs::exists(out / "checkpoint.state"));
}

// Results of 300 KB (a signals.csv row every 2 um) and pictures that fill the disk: the room kept
// for the results before the run is theirs at its end, so the pictures stop and the finished run
// is written whole, equal to a run with room; nothing of the reserve is left in the folder.
// Without the reserve the recording takes the space and signals.csv cannot be written.
TEST(FullDisk, RunResultsKeepTheirRoomWhenThePicturesFillTheDisk) {
  std::string text = std::string(kTiny) + kPictures;
  text.insert(text.find("[window]"), "signal_every_mm = 0.002\n");
  const fs::path& ref = reference("fine-pictures", text);
  const uint64_t bound = ss::app::results_bytes_bound(ss::load_scene(scene("fine-pictures", text).string()));
  size_t results = 0, pictures = fs::file_size(ref / "recording.ssrec");
  for (const char* f : {"signals.csv", "topography.csv", "summary.json"}) results += fs::file_size(ref / f);
  ASSERT_GE(bound, results) << "the bound holds the results";
  ASSERT_GT(pictures, 128u * 1024) << "the pictures can fill what is left";
  FullDisk disk("run-reserve");
  MOUNT_OR_SKIP(disk);
  disk.leave_free(bound + 32 * 1024);
  const fs::path out = disk.dir / "out";
  const Result r = sh("run " + q(scene("fine-pictures", text)) + " --cache " + cache() + " --out " + q(out) + " -q");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_EQ(r.out.find("could not keep"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("No space left on device"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("summary.json are written"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(out / "signals.csv"), slurp(ref / "signals.csv"));
  EXPECT_EQ(slurp(out / "topography.csv"), slurp(ref / "topography.csv"));
  EXPECT_EQ(physics_of(out / "summary.json"), physics_of(ref / "summary.json"));
  EXPECT_FALSE(fs::exists(out / ss::app::ResultsReserve::kName));
  EXPECT_TRUE(temporaries(out).empty()) << temporaries(out)[0];
  complete_pngs(out / "frames");
}

// render into a full disk, as PNG frames and as an MP4: exit 4, the frames written are whole, no
// temporary file, no half video.
TEST(FullDisk, RenderIntoAFullDiskLeavesWholeFramesAndNoHalfVideo) {
  const fs::path& ref = reference("pictures", std::string(kTiny) + kPictures);
  size_t frames = 0;
  for (const auto& e : fs::directory_iterator(ref / "frames")) frames += fs::file_size(e.path());
  FullDisk disk("render");
  MOUNT_OR_SKIP(disk);
  disk.leave_free(frames / 2);
  const std::string rec = q(ref / "recording.ssrec");
  const Result r = sh("render " + rec + " --out " + q(disk.dir / "frames") + " --size 320x180 -q");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("No space left on device"), std::string::npos) << r.out;
  EXPECT_GE(complete_pngs(disk.dir / "frames"), 1);
  EXPECT_TRUE(temporaries(disk.dir).empty()) << temporaries(disk.dir)[0];
  fs::remove_all(disk.dir / "frames");
  // a video: almost no room (the encoder's first packets do not fit)
  disk.free_space();
  disk.leave_free(8 * 1024);
  const Result v = sh("render " + rec + " --out " + q(disk.dir / "v.mp4") + " --size 320x180 -q");
  EXPECT_EQ(v.code, 4) << v.out;
  EXPECT_FALSE(fs::exists(disk.dir / "v.mp4"));
  EXPECT_TRUE(temporaries(disk.dir).empty()) << temporaries(disk.dir)[0];
  EXPECT_EQ(v.out.find("terminate called"), std::string::npos) << v.out;
}

// A sweep whose folder fills up: exit 3 (runs failed) or 4 (its tables could not be written),
// nothing half-written; once space is freed the same command finishes, and its results.csv
// equals a sweep that had room.
TEST(FullDisk, SweepIntoAFullDiskFinishesOnceSpaceIsFreedWithTheSameResults) {
  scene("sweep-tiny", kTiny);
  const fs::path file = root() / "fd.toml";
  std::ofstream(file) << "[sweep]\nname = \"fd\"\nscene = \"sweep-tiny.toml\"\nseeds = [1]\n[grid]\n"
                         "\"slider.mass_g\" = [0.0102, 0.02]\n";
  const fs::path local = root() / "sweep-local";
  const Result l = sh("sweep " + q(file) + " --jobs 2 --out " + q(local) + " --cache " + cache() + " -q");
  ASSERT_EQ(l.code, 0) << l.out;
  size_t one_run = 0;
  for (const auto& e : fs::recursive_directory_iterator(local / "runs"))
    if (e.is_regular_file()) one_run = std::max<size_t>(one_run, fs::file_size(e.path()));
  FullDisk disk("sweep");
  MOUNT_OR_SKIP(disk);
  disk.leave_free(one_run / 2);
  const fs::path out = disk.dir / "out";
  const Result r = sh("sweep " + q(file) + " --jobs 2 --out " + q(out) + " --cache " + cache() + " -q");
  EXPECT_TRUE(r.code == 3 || r.code == 4) << r.code << "\n" << r.out;
  EXPECT_EQ(r.out.find("terminate called"), std::string::npos) << r.out;
  if (fs::exists(out)) {
    EXPECT_TRUE(temporaries(out).empty()) << temporaries(out)[0];
  }
  // what was written is whole: the manifest, if any, parses
  if (fs::exists(out / "manifest.json")) {
    EXPECT_TRUE(nlohmann::json::accept(slurp(out / "manifest.json"))) << "manifest.json is not whole";
  }
  disk.free_space();
  const Result s = sh("sweep " + q(file) + " --jobs 2 --out " + q(out) + " --cache " + cache() + " -q");
  ASSERT_EQ(s.code, 0) << s.out;
  auto rows = [](const fs::path& csv) {
    std::ifstream in(csv);
    std::vector<std::map<std::string, std::string>> rows;
    std::string line;
    std::getline(in, line);
    const auto header = ss::app::csv_split(line);
    while (std::getline(in, line)) {
      const auto f = ss::app::csv_split(line);
      std::map<std::string, std::string> m;
      for (size_t i = 0; i < header.size() && i < f.size(); ++i)
        if (header[i] != "wall_seconds") m[header[i]] = f[i];
      rows.push_back(m);
    }
    return rows;
  };
  EXPECT_EQ(rows(out / "results.csv"), rows(local / "results.csv"));
  EXPECT_EQ(slurp(out / "points.csv"), slurp(local / "points.csv"));
}
