// Every bad input of docs/errors.md, tried for real: the command, its exit code and its message.
// Each case runs the sandslider binary in its own folder (relative paths, so that the messages
// are the ones a user sees), checks the exit code and the substrings that name the file, key and
// value, and docs/errors.md must show the exact output of each case (the doc cannot go stale).
// Regenerate the doc after changing a message:
//   SANDSLIDER_ERRORS_MD=$PWD/docs/errors.md build/tests/test_app --gtest_filter='Errors.*'
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "physics/io/recording.h"
#include "cli_run.h"

namespace fs = std::filesystem;

namespace {

using cli_test::slurp;

void put(const fs::path& p, const std::string& bytes) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << bytes;
}

struct Limits {
  long fsize = 0;          // RLIMIT_FSIZE in bytes (0 = none); SIGXFSZ ignored, so writes fail with EFBIG
  bool unprivileged = false;  // run as nobody when the tests run as root (so that permissions hold)
  std::vector<std::pair<std::string, std::string>> env = {};
};

struct Out {
  int code = -1;
  std::string text;  // stdout + stderr
};

// Runs the binary with `args` in `dir` (no shell).
Out run_in(const fs::path& dir, const std::vector<std::string>& args, const Limits& lim = {}) {
  int pipefd[2];
  if (pipe(pipefd) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(pipefd[0]);
    dup2(pipefd[1], 1);
    dup2(pipefd[1], 2);
    close(pipefd[1]);
    if (chdir(dir.c_str()) != 0) _exit(126);
    for (const auto& [k, v] : lim.env) setenv(k.c_str(), v.c_str(), 1);
    if (lim.fsize > 0) {
      signal(SIGXFSZ, SIG_IGN);  // stays ignored across exec
      rlimit rl{static_cast<rlim_t>(lim.fsize), static_cast<rlim_t>(lim.fsize)};
      setrlimit(RLIMIT_FSIZE, &rl);
    }
    if (lim.unprivileged && geteuid() == 0) {
      if (setgid(65534) != 0 || setuid(65534) != 0) _exit(125);
    }
    std::vector<std::string> a = {SANDSLIDER_BINARY};
    a.insert(a.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& s : a) argv.push_back(s.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(pipefd[1]);
  Out o;
  char buf[4096];
  for (ssize_t n; (n = read(pipefd[0], buf, sizeof buf)) > 0;) o.text.append(buf, static_cast<size_t>(n));
  close(pipefd[0]);
  int st = 0;
  waitpid(pid, &st, 0);
  o.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  return o;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t p = 0; !from.empty() && (p = s.find(from, p)) != std::string::npos; p += to.size()) s.replace(p, from.size(), to);
  return s;
}

std::string shell_word(const std::string& a) {
  if (a.find_first_of(" \t\"'$\\*?[]{}()<>|;&") == std::string::npos && !a.empty()) return a;
  std::string out(1, '\'');
  for (char ch : a) {
    if (ch == '\'') out.append("'\\''");
    else out.push_back(ch);
  }
  out.push_back('\'');
  return out;
}

// ---- shared inputs: a tiny scene with its bed settled once, a checkpoint, a recording

fs::path root() {
  static const fs::path r = [] {
    char pid[16];
    std::snprintf(pid, sizeof pid, "%010d", static_cast<int>(getpid()));  // one length: messages do not move
    const fs::path p = fs::temp_directory_path() / "sandslider-errors" / pid;
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return r;
}

// 50 mm x 3 mm bed, an 8 mm slider, k_N = 100 (the CLI tests' tiny scene)
const char* kTiny =
    "[bed]\nlength_mm = 50\nthickness_mm = 3\n[contact]\nkn_N_per_m = 100\n"
    "[slider]\nlength_mm = 8\nmass_g = 0.0102\n[run]\ndistance_mm = 6\nrest_time_s = 0.02\n"
    "[window]\nahead_mm = 5\nbehind_mm = 6\n";
// a 5 mm bed (50 grains): settles in a moment
const char* kSpeck = "[bed]\nlength_mm = 5\nthickness_mm = 1\n[contact]\nkn_N_per_m = 100\n";

// The header of a state file holds wall-clock times, whose lengths vary from run to run and so
// shift every byte offset a message names: set them to fixed values. (Its absolute path to the
// scene has one length: root() has a fixed-width name.)
void canonical_header(const fs::path& p) {
  std::string b = slurp(p);
  uint32_t h;
  std::memcpy(&h, b.data() + 20, 4);
  nlohmann::json j = nlohmann::json::parse(b.substr(24, h));
  std::function<void(nlohmann::json&)> fix = [&](nlohmann::json& v) {
    if (!v.is_object()) return;
    for (auto& [k, x] : v.items()) {
      if (k == "wall" || k == "wall_seconds" || k == "grain_steps_per_second") x = 1.0;
      else fix(x);
    }
  };
  fix(j);
  const std::string hj = j.dump();
  const uint32_t n = static_cast<uint32_t>(hj.size());
  const std::string out = b.substr(0, 20) + std::string(reinterpret_cast<const char*>(&n), 4) + hj + b.substr(24 + h);
  std::ofstream(p, std::ios::binary) << out;
}

struct Shared {
  fs::path dir, cache, bed, checkpoint, recording;
};

const Shared& shared() {
  static const Shared s = [] {
    Shared x;
    x.dir = root() / "shared";
    x.cache = x.dir / "cache";
    put(x.dir / "tiny.toml", std::string(kTiny) + "[output]\nrecording_every_mm = 0.5\n");
    Limits stop;
    stop.env.push_back({"SANDSLIDER_STOP_AT_STEP", "200"});
    const Out o = run_in(x.dir, {"run", "tiny.toml", "--out", "cp", "--cache", "cache", "-q"}, stop);
    EXPECT_EQ(o.code, 130) << o.text;
    for (const auto& e : fs::directory_iterator(x.cache))
      if (e.path().extension() == ".state") x.bed = e.path();
    x.checkpoint = x.dir / "cp" / "checkpoint.state";
    x.recording = x.dir / "cp" / "recording.ssrec";
    EXPECT_TRUE(fs::exists(x.bed) && fs::exists(x.checkpoint) && fs::exists(x.recording)) << o.text;
    canonical_header(x.bed);
    canonical_header(x.checkpoint);
    return x;
  }();
  return s;
}

std::string patched(std::string bytes, size_t at, const std::string& with) {
  bytes.replace(at, with.size(), with);
  return bytes;
}
std::string u32(uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); }
// byte offset of the first section of a state file (after the header JSON)
size_t first_section(const std::string& b) {
  uint32_t h;
  std::memcpy(&h, b.data() + 20, 4);
  return 24 + h;
}

// ---- the cases

Limits file_size_limit(long bytes) {
  Limits l;
  l.fsize = bytes;
  return l;
}
Limits unprivileged() {
  Limits l;
  l.unprivileged = true;
  return l;
}

struct Case {
  std::string id = {}, what = {};
  std::vector<std::pair<std::string, std::string>> files = {};  // shown in the doc (text files)
  std::vector<std::string> args = {};
  int code = 0;
  std::vector<std::string> expect = {};                         // substrings of the output
  std::function<void(const fs::path&)> setup = nullptr;         // other files (binary, folders)
  Limits limits = {};
  std::function<void(const fs::path&, const Out&)> after = nullptr;  // further checks on the folder
  std::string note = {};                                        // shown in the doc
};

std::vector<Case> cases() {
  const std::string tiny = kTiny;
  auto copy_of = [](fs::path from, std::string to, std::function<std::string(std::string)> edit = nullptr) {
    return [from, to, edit](const fs::path& d) {
      std::string b = slurp(from);
      if (edit) b = edit(b);
      put(d / to, b);
    };
  };
  auto copy_tiny_bed = [](const fs::path& d) {
    fs::create_directories(d / "cache");
    fs::copy_file(shared().bed, d / "cache" / shared().bed.filename());
  };
  auto no_file = [](std::string name) {
    return [name](const fs::path& d, const Out&) {
      EXPECT_FALSE(fs::exists(d / name)) << name;
    };
  };
  std::vector<Case> c;
  // -- scene files: TOML
  c.push_back({"toml-syntax", "malformed TOML (a key without a value)", {{"bad.toml", "[grains]\ndiameter_mm =\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml:2:", "TOML syntax error"}});
  c.push_back({"toml-unclosed-table", "malformed TOML (an unclosed table header)", {{"bad.toml", "[grains\ndiameter_mm = 0.5\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml:1:", "TOML syntax error", "table header"}});
  c.push_back({"toml-duplicate-key", "a key given twice", {{"bad.toml", "[slider]\nmass_g = 0.1\nmass_g = 0.2\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml:3:", "mass_g"}});
  c.push_back({"toml-binary", "not a text file at all", {}, {"run", "bad.toml"}, 2, {"bad.toml:1:"},
               [](const fs::path& d) { put(d / "bad.toml", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16)); }});
  c.push_back({"unknown-key", "a misspelt key", {{"bad.toml", "[grains]\ndiamter_mm = 0.5\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "diamter_mm", "did you mean diameter_mm?"}});
  c.push_back({"unknown-key-no-unit", "a key without its unit suffix", {{"bad.toml", "[slider]\nmass = 0.1\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml", "[slider] mass", "did you mean mass_g?"}});
  c.push_back({"unknown-section", "a misspelt section", {{"bad.toml", "[grain]\ndiameter_mm = 0.5\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[grain]", "did you mean [grains]?"}});
  c.push_back({"key-in-wrong-section", "a key in the wrong section", {{"bad.toml", "[bed]\nmass_g = 0.1\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[bed] mass_g", "did you mean [slider] mass_g?"}});
  c.push_back({"key-outside-section", "a key outside any section", {{"bad.toml", "diameter_mm = 0.5\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "diameter_mm = 0.5", "outside any section", "did you mean [grains] diameter_mm?"}});
  // -- wrong types
  c.push_back({"type-string-for-number", "a string where a number is expected", {{"bad.toml", "[grains]\ndiameter_mm = \"big\"\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml", "[grains] diameter_mm = \"big\"", "expected a number"}});
  c.push_back({"type-number-for-bool", "a number where true/false is expected", {{"bad.toml", "[window]\nenabled = 1\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml", "[window] enabled = 1", "expected true or false"}});
  c.push_back({"type-float-for-int", "a fraction where an integer is expected", {{"bad.toml", "[bed]\nseed = 1.5\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml", "[bed] seed = 1.5", "expected an integer"}});
  c.push_back({"bad-enum", "a value not among the choices", {{"bad.toml", "[slider]\nmode = \"fre\"\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[slider] mode = \"fre\"", "did you mean \"free\"?"}});
  c.push_back({"bad-layer", "an unknown layer name", {{"bad.toml", "[output]\nlayers = [\"grains\", \"force\"]\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml", "[output] layers", "\"force\"", "did you mean \"forces\"?"}});
  // -- values out of physical range
  c.push_back({"zero-diameter", "zero grain diameter", {{"bad.toml", "[grains]\ndiameter_mm = 0\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[grains] diameter_mm = 0", "must be > 0 (mm)"}});
  c.push_back({"negative-diameter", "negative grain diameter", {{"bad.toml", "[grains]\ndiameter_mm = -0.5\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[grains] diameter_mm = -0.5", "must be > 0 (mm)"}});
  c.push_back({"zero-mass", "zero slider mass", {{"bad.toml", "[slider]\nmass_g = 0\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[slider] mass_g = 0", "must be > 0 (g)"}});
  c.push_back({"negative-density", "negative grain density", {{"bad.toml", "[grains]\ndensity_kg_m3 = -1270\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[grains] density_kg_m3 = -1270", "must be > 0 (kg/m^3)"}});
  c.push_back({"negative-stiffness", "negative contact stiffness", {{"bad.toml", "[contact]\nkn_N_per_m = -3\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[contact] kn_N_per_m = -3", "must be > 0 (N/m)"}});
  c.push_back({"zero-stiffness-set", "zero stiffness through --set", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--set", "contact.kn_N_per_m=0"}, 2, {"tiny.toml", "[contact] kn_N_per_m = 0", "--set"}});
  c.push_back({"dt-above-limit", "a time step above the stability limit", {{"bad.toml", "[run]\ndt_over_tc = 0.3\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml", "[run] dt_over_tc = 0.3", "exceeds 0.2"}});
  c.push_back({"restitution-above-1", "a restitution above 1", {{"bad.toml", "[contact]\nrestitution = 1.5\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[contact] restitution = 1.5", "(0, 1]"}});
  c.push_back({"polydispersity-1", "polydispersity 1 (grains of zero size)", {{"bad.toml", "[grains]\npolydispersity = 1\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml", "[grains] polydispersity = 1", "[0, 1)"}});
  c.push_back({"force-profile-after-the-drive", "a force profile that would start after the drive",
               {{"bad.toml", "[run]\ndistance_mm = 50\n[output]\nforce_profile = true\nforce_profile_from_mm = 60\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml", "[output] force_profile_from_mm = 60", "distance_mm = 50"}});
  c.push_back({"angle-out-of-range", "a spatula angle past 180 degrees", {{"bad.toml", "[slider]\nfront_angle_deg = 190\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml", "[slider] front_angle_deg = 190", "(0, 180) (deg)"}});
  c.push_back({"nan-value", "NaN through --set", {{"tiny.toml", tiny}}, {"run", "tiny.toml", "--set", "slider.push_dx_mm=nan"}, 2,
               {"tiny.toml", "[slider] push_dx_mm = nan", "finite"}});
  c.push_back({"inf-value", "infinity in the file", {{"bad.toml", "[run]\ndistance_mm = inf\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[run] distance_mm = inf", "finite"}});
  c.push_back({"huge-seed", "a seed beyond the integer range", {{"bad.toml", "[bed]\nseed = 99999999999\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[bed] seed = 99999999999", "out of the integer range"}});
  // -- values beyond a physical upper bound, and work beyond any machine's memory (refused
  //    before a bed is built: no cache folder is made)
  c.push_back({"bed-length-huge", "a bed a million metres long", {{"tiny.toml", tiny}},
               {"bed", "tiny.toml", "--set", "bed.length_mm=1e9", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[bed] length_mm = 1000000000", "(0, 1000000] (mm)", "--set"}, nullptr, {}, no_file("cache")});
  c.push_back({"bed-thickness-huge", "a bed 1e300 mm thick", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--set", "bed.thickness_mm=1e300", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[bed] thickness_mm = 1e+300", "(0, 10000] (mm)"}, nullptr, {}, no_file("cache")});
  c.push_back({"bed-beyond-memory", "a bed of more grains than the machine can hold (100 m x 1 m)", {{"tiny.toml", tiny}},
               {"bed", "tiny.toml", "--set", "bed.length_mm=1e5", "--set", "bed.thickness_mm=1e3", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[bed] length_mm = 100000", "grains", "more than this machine's memory"}, nullptr, {},
               no_file("cache")});
  c.push_back({"grains-tiny", "grains so small that the bed cannot index them", {{"tiny.toml", tiny}},
               {"bed", "tiny.toml", "--set", "grains.diameter_mm=1e-5", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[grains] diameter_mm = 1e-05", "4.29e+09 grains a bed can index"}, nullptr, {},
               no_file("cache")});
  c.push_back({"floor-grains-tiny", "floor grains a billionth of a grain", {{"tiny.toml", tiny}},
               {"bed", "tiny.toml", "--set", "bed.floor_diameter_ratio=1e-12", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[bed] floor_diameter_ratio = 1e-12", "grains a bed can index"}, nullptr, {},
               no_file("cache")});
  c.push_back({"signals-beyond-memory", "a signal row every 1e-12 mm", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--set", "run.signal_every_mm=1e-12", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[run] signal_every_mm = 1e-12", "signal rows", "memory"}, nullptr, {}, no_file("cache")});
  c.push_back({"frames-too-many", "a frame every micrometre", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--set", "output.frames_every_mm=1e-6", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[output] frames_every_mm = 1e-06", "6e+06 frames", "more than 1000000"}, nullptr, {},
               no_file("cache")});
  c.push_back({"threads-huge", "a million threads", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--set", "run.threads=1000000", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[run] threads = 1000000", "[1, 1024]"}, nullptr, {}, no_file("cache")});
  c.push_back({"width-huge", "a frame 200000 pixels wide (found before the bed is built)", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--set", "output.width_px=200000", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[output] width_px = 200000", "[1, 16384] (px)"}, nullptr, {}, no_file("cache")});
  c.push_back({"overlap-limit-above-1", "a blow-up guard above one grain diameter", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--set", "run.max_overlap_fraction=2", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[run] max_overlap_fraction = 2", "(0, 1]"}, nullptr, {}, no_file("cache")});
  c.push_back({"speed-tiny", "a drive at 1e-300 mm/s (more steps than an integer holds)", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--set", "drive.speed_mm_s=1e-300", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[drive] speed_mm_s = 1e-300", "time steps", "more than 1e+12"}, nullptr, {}, no_file("cache")});
  c.push_back({"speed-zero", "a drive that does not move (zero steps)", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--set", "drive.speed_mm_s=0", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[drive] speed_mm_s = 0", "no time step"}, nullptr, {}, no_file("cache")});
  c.push_back({"distance-zero", "a track of zero length (zero steps)", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--set", "run.distance_mm=0", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[run] distance_mm = 0", "no time step"}, nullptr, {}, no_file("cache")});
  // -- contradictory settings
  c.push_back({"window-smaller-than-slider", "an active window smaller than the slider",
               {{"bad.toml", "[slider]\nlength_mm = 48\n[window]\nahead_mm = 10\nbehind_mm = 10\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[window] ahead_mm = 10", "window smaller than the slider", "[slider] length_mm = 48"}});
  c.push_back({"bed-shorter-than-10d", "a bed shorter than 10 grains", {{"bad.toml", "[bed]\nlength_mm = 2\n"}}, {"bed", "bad.toml"}, 2,
               {"bad.toml", "[bed] length_mm = 2", "at least 10 grain diameters"}});
  c.push_back({"slider-shorter-than-3-disks", "a slider shorter than 3 of its disks", {{"bad.toml", "[slider]\nlength_mm = 1\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml", "[slider] length_mm = 1", "at least 3 slider disk diameters", "1.8 mm"}});
  c.push_back({"bed-shorter-than-slider", "a bed shorter than the slider", {{"bad.toml", "[bed]\nlength_mm = 30\n[slider]\nlength_mm = 48\n"}},
               {"run", "bad.toml"}, 2, {"bad.toml", "[bed] length_mm = 30", "slider's horizontal extent"}});
  c.push_back({"track-longer-than-bed", "a track longer than the bed (found before settling)",
               {{"tiny.toml", tiny}}, {"run", "tiny.toml", "--set", "run.distance_mm=500", "--cache", "cache", "-q"}, 2,
               {"tiny.toml", "[bed] length_mm = 50", "too short for the track", "run.distance_mm"}, nullptr, {},
               no_file("cache")});
  c.push_back({"settle-max-below-min", "a settling limit below the minimum time",
               {{"bad.toml", "[bed]\nsettle_min_time_s = 1\nsettle_max_time_s = 0.5\n"}}, {"bed", "bad.toml"}, 2,
               {"bad.toml", "[bed] settle_max_time_s = 0.5", "[bed] settle_min_time_s = 1"}});
  c.push_back({"odd-video-size", "an odd frame width for an H.264 video",
               {{"bad.toml", "[output]\nvideo = true\nframes_every_mm = 1\nwidth_px = 321\n"}}, {"run", "bad.toml"}, 2,
               {"bad.toml", "[output] width_px = 321", "must be even"}});
  c.push_back({"no-slider", "an empty scene given to run (no slider)", {{"empty.toml", ""}}, {"run", "empty.toml"}, 2,
               {"empty.toml", "no [slider] table"}});
  // -- --set syntax
  c.push_back({"set-without-equals", "--set without =", {{"tiny.toml", tiny}}, {"run", "tiny.toml", "--set", "slider.mass_g"}, 2,
               {"tiny.toml", "--set expects section.key=value", "slider.mass_g"}});
  c.push_back({"set-unknown-key", "--set of a misspelt key", {{"tiny.toml", tiny}}, {"run", "tiny.toml", "--set", "slider.mas_g=1"}, 2,
               {"tiny.toml", "[slider] mas_g", "did you mean mass_g?"}});
  c.push_back({"set-section-only", "--set of a section", {{"tiny.toml", tiny}}, {"run", "tiny.toml", "--set", "slider=3"}, 2,
               {"tiny.toml", "--set needs section.key", "[slider]", "slider=3"}});
  c.push_back({"set-wrong-type", "--set of a word for an integer", {{"tiny.toml", tiny}}, {"run", "tiny.toml", "--set", "bed.seed=abc"}, 2,
               {"tiny.toml", "[bed] seed = \"abc\"", "expected an integer"}});
  c.push_back({"set-empty-value", "--set with nothing after =", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--set", "grains.diameter_mm="}, 2,
               {"tiny.toml", "[grains] diameter_mm = \"\"", "expected a number", "--set"}});
  // -- files that are missing or are not what they should be
  c.push_back({"missing-scene", "a scene file that does not exist", {}, {"run", "nope.toml"}, 2, {"nope.toml", "cannot open scene file"}});
  c.push_back({"scene-is-a-folder", "a folder given as the scene", {}, {"bed", "adir"}, 2, {"adir", "folder"},
               [](const fs::path& d) { fs::create_directories(d / "adir"); }});
  c.push_back({"scene-is-dev-zero", "a scene that is a link to /dev/zero", {}, {"run", "zero.toml"}, 2,
               {"zero.toml", "not a regular file (a character device)"},
               [](const fs::path& d) { fs::create_symlink("/dev/zero", d / "zero.toml"); }});
  c.push_back({"scene-is-a-fifo", "a scene that is a FIFO (nothing is written to it)", {}, {"run", "pipe.toml"}, 2,
               {"pipe.toml", "not a regular file (a FIFO)"},
               [](const fs::path& d) { ASSERT_EQ(mkfifo((d / "pipe.toml").c_str(), 0644), 0); }});
  c.push_back({"scene-huge", "a scene file of a terabyte (sparse)", {}, {"run", "huge.toml"}, 2,
               {"huge.toml", "1099511627776 bytes", "too large for a scene file"},
               [](const fs::path& d) {
                 put(d / "huge.toml", "[bed]\n");
                 fs::resize_file(d / "huge.toml", uintmax_t{1} << 40);
               }});
  // -- command-line values
  c.push_back({"no-command", "no subcommand", {}, {}, 1, {"sandslider: error: no command given; the commands are bed,"}});
  c.push_back({"unknown-command", "an unknown subcommand", {}, {"rnu", "tiny.toml"}, 1, {"unknown command \"rnu\"", "did you mean run?"}});
  c.push_back({"unknown-option", "an unknown option", {{"tiny.toml", tiny}}, {"run", "tiny.toml", "--frobnicate"}, 1, {"--frobnicate"}});
  c.push_back({"run-without-scene", "run without a scene", {}, {"run"}, 1, {"run", "a scene file is required", "--resume"}});
  c.push_back({"jobs-zero", "sweep --jobs 0", {{"s.toml", "[sweep]\nscene = \"tiny.toml\"\n"}}, {"sweep", "s.toml", "--jobs", "0"}, 1,
               {"--jobs", "0"}});
  c.push_back({"jobs-not-a-number", "sweep --jobs two", {{"s.toml", "[sweep]\nscene = \"tiny.toml\"\n"}},
               {"sweep", "s.toml", "--jobs", "two"}, 1, {"--jobs", "two"}});
  c.push_back({"resume-and-scene", "run --resume with a scene as well", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--resume", "cp"}, 1, {"--resume", "give neither"},
               [](const fs::path& d) { fs::create_directories(d / "cp"); fs::copy_file(shared().checkpoint, d / "cp" / "checkpoint.state"); }});
  c.push_back({"resume-without-checkpoint", "run --resume of a folder without a checkpoint", {}, {"run", "--resume", "out"}, 2,
               {"out/checkpoint.state", "No such file or directory"}, [](const fs::path& d) { fs::create_directories(d / "out"); }});
  c.push_back({"render-bad-size", "render --size of a word", {}, {"render", "rec.ssrec", "--size", "big", "--out", "f"}, 1,
               {"--size big"}, copy_of(shared().recording, "rec.ssrec"), {}, no_file("f")});
  c.push_back({"render-frames-past-end", "render --frames past the recording's end", {},
               {"render", "rec.ssrec", "--frames", "0:99", "--out", "f"}, 1, {"--frames 0:99", "rec.ssrec"},
               copy_of(shared().recording, "rec.ssrec"), {}, no_file("f")});
  c.push_back({"export-bad-format", "export --format that does not exist", {},
               {"export", "rec.ssrec", "--format", "xyz", "--out", "x.dump"}, 1, {"--format xyz"},
               copy_of(shared().recording, "rec.ssrec"), {}, no_file("x.dump")});
  c.push_back({"export-frame-range", "export --frame given a range", {},
               {"export", "rec.ssrec", "--frame", "1:3", "--out", "x.dump"}, 1, {"--frame 1:3", "one frame index"},
               copy_of(shared().recording, "rec.ssrec"), {}, no_file("x.dump")});
  c.push_back({"flow-bad-box", "flow --box of three numbers", {},
               {"flow", "rec.ssrec", "--box", "1,2,3", "--out", "f"}, 1, {"--box 1,2,3", "four numbers"},
               copy_of(shared().recording, "rec.ssrec"), {}, no_file("f")});
  c.push_back({"export-vtk-not-pvd", "export --format vtk to a file that is not a .pvd", {},
               {"export", "rec.ssrec", "--format", "vtk", "--out", "x.vtp"}, 1, {"--out x.vtp", "FILE.pvd"},
               copy_of(shared().recording, "rec.ssrec"), {}, no_file("x.vtp")});
  // -- output folders
  c.push_back({"out-holds-a-checkpoint", "a new run into a folder holding an interrupted run's checkpoint", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--out", "cp", "-q"}, 1, {"cp/checkpoint.state", "--resume cp", "--overwrite"},
               [](const fs::path& d) {
                 fs::create_directories(d / "cp");
                 fs::copy_file(shared().checkpoint, d / "cp" / "checkpoint.state");
               },
               {},
               [](const fs::path& d, const Out&) { EXPECT_TRUE(fs::exists(d / "cp" / "checkpoint.state")); },
               "The checkpoint stays as it was: `sandslider run --resume cp` continues that run, and `--overwrite` "
               "starts the new one there (removing what the earlier run wrote)."});
  c.push_back({"out-is-a-file", "an output folder that is a file", {{"tiny.toml", tiny}, {"afile", "x"}},
               {"bed", "tiny.toml", "--out", "afile", "-q"}, 4, {"afile", "is an existing file"}});
  c.push_back({"out-inside-a-file", "an output folder inside a file", {{"tiny.toml", tiny}, {"afile", "x"}},
               {"run", "tiny.toml", "--out", "afile/out", "-q"}, 4, {"afile/out", "Not a directory"}});
  c.push_back({"out-unwritable", "an output folder without write permission (run as nobody when root)", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--out", "ro/out", "-q"}, 4, {"ro/out", "Permission denied"},
               [](const fs::path& d) {
                 fs::create_directories(d / "ro");
                 fs::permissions(d / "ro", fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                                               fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
                 fs::permissions(d, fs::perms::all);
               },
               unprivileged()});
  c.push_back({"cache-is-a-file", "a bed cache folder that is a file (found before settling)", {{"speck.toml", kSpeck}, {"afile", "x"}},
               {"bed", "speck.toml", "--cache", "afile", "-q"}, 4, {"afile", "cannot create the bed cache folder", "Not a directory"}});
  // -- state files: beds and checkpoints
  c.push_back({"checkpoint-other-version", "a checkpoint of another format version", {}, {"run", "--resume", "cp"}, 2,
               {"cp/checkpoint.state", "format version 1", "reads version 2", "cannot be resumed"},
               copy_of(shared().checkpoint, "cp/checkpoint.state", [](std::string b) { return patched(b, 16, u32(1)); })});
  c.push_back({"checkpoint-truncated", "a checkpoint cut in the middle", {}, {"run", "--resume", "cp"}, 2,
               {"cp/checkpoint.state", "truncated in section GRNS"},
               copy_of(shared().checkpoint, "cp/checkpoint.state", [](std::string b) { return b.substr(0, first_section(b) + 4000); })});
  c.push_back({"checkpoint-corrupted", "a checkpoint with one byte changed", {}, {"run", "--resume", "cp"}, 2,
               {"cp/checkpoint.state", "checksum mismatch in section GRNS"},
               copy_of(shared().checkpoint, "cp/checkpoint.state", [](std::string b) {
                 b[first_section(b) + 100] ^= 0x20;
                 return b;
               })});
  c.push_back({"checkpoint-empty", "an empty checkpoint file", {}, {"run", "--resume", "cp"}, 2,
               {"cp/checkpoint.state", "not a sandslider state file (empty)", "cannot be resumed"},
               [](const fs::path& d) { put(d / "cp" / "checkpoint.state", ""); }});
  c.push_back({"checkpoint-is-a-bed", "a bed file where the checkpoint should be", {}, {"run", "--resume", "cp"}, 2,
               {"cp/checkpoint.state", "not a run checkpoint (kind \"bed\")"}, copy_of(shared().bed, "cp/checkpoint.state")});
  c.push_back({"checkpoint-is-a-recording", "a recording where the checkpoint should be", {}, {"run", "--resume", "cp"}, 2,
               {"cp/checkpoint.state", "not a sandslider state file", "SANDSLIDER-STATE magic", "cannot be resumed"},
               copy_of(shared().recording, "cp/checkpoint.state")});
  c.push_back({"checkpoint-is-a-folder", "a folder where the checkpoint should be", {}, {"run", "--resume", "cp"}, 2,
               {"cp/checkpoint.state", "Is a directory"}, [](const fs::path& d) { fs::create_directories(d / "cp" / "checkpoint.state"); }});
  c.push_back({"checkpoint-is-dev-zero", "a checkpoint that is a link to /dev/zero", {}, {"run", "--resume", "cp"}, 2,
               {"cp/checkpoint.state", "not a regular file (a character device)", "cannot be resumed"},
               [](const fs::path& d) {
                 fs::create_directories(d / "cp");
                 fs::create_symlink("/dev/zero", d / "cp" / "checkpoint.state");
               }});
  c.push_back({"checkpoint-is-a-fifo", "a checkpoint that is a FIFO", {}, {"run", "--resume", "cp"}, 2,
               {"cp/checkpoint.state", "not a regular file (a FIFO)"},
               [](const fs::path& d) {
                 fs::create_directories(d / "cp");
                 ASSERT_EQ(mkfifo((d / "cp" / "checkpoint.state").c_str(), 0644), 0);
               }});
  c.push_back({"checkpoint-huge", "a checkpoint of a terabyte (sparse)", {}, {"run", "--resume", "cp"}, 2,
               {"cp/checkpoint.state", "1099511627776 bytes", "too large for a state file"},
               [](const fs::path& d) {
                 put(d / "cp" / "checkpoint.state", "");
                 fs::resize_file(d / "cp" / "checkpoint.state", uintmax_t{1} << 40);
               }});
  c.push_back({"cached-bed-truncated", "a cached bed cut short (e.g. a copy that stopped)", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--cache", "cache", "-q"}, 2, {"cache/bed-", "cached bed is unusable", "truncated", "--rebuild"},
               [](const fs::path& d) {
                 const std::string b = slurp(shared().bed);
                 put(d / "cache" / shared().bed.filename(), b.substr(0, b.size() / 2));
               }});
  c.push_back({"cached-bed-other-version", "a cached bed of another format version", {{"tiny.toml", tiny}},
               {"bed", "tiny.toml", "--cache", "cache", "-q"}, 2, {"cache/bed-", "format version 3", "--rebuild"},
               copy_of(shared().bed, "cache/" + shared().bed.filename().string(), [](std::string b) { return patched(b, 16, u32(3)); })});
  c.push_back({"cached-bed-is-partial", "a partial (interrupted) bed renamed as a settled one", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--cache", "cache", "-q"}, 2, {"cache/bed-", "not a settled bed (kind \"bed_partial\")"},
               [](const fs::path& d) {
                 // a real partial state, from a bed stopped at step 300, put where the bed belongs
                 Limits stop;
                 stop.env.push_back({"SANDSLIDER_BED_STOP_AT_STEP", "300"});
                 put(d / "tiny.toml", kTiny);
                 const Out o = run_in(d, {"bed", "tiny.toml", "--cache", "cache", "-q"}, stop);
                 EXPECT_EQ(o.code, 130) << o.text;
                 for (const auto& e : fs::directory_iterator(d / "cache"))
                   if (e.path().string().find(".partial.state") != std::string::npos)
                     fs::rename(e.path(), replace_all(e.path().string(), ".partial.state", ".state"));
               }});
  // -- recordings (read by the library; a recording is not an input of run or bed)
  // -- sweep files
  c.push_back({"sweep-missing", "a sweep file that does not exist", {}, {"sweep", "nope.toml"}, 2, {"nope.toml", "cannot open"}});
  c.push_back({"sweep-is-dev-zero", "a sweep file that is a link to /dev/zero", {}, {"sweep", "zero.toml"}, 2,
               {"zero.toml", "not a regular file (a character device)"},
               [](const fs::path& d) { fs::create_symlink("/dev/zero", d / "zero.toml"); }});
  c.push_back({"sweep-syntax", "malformed TOML in a sweep file", {{"s.toml", "[sweep\nscene = \"tiny.toml\"\n"}}, {"sweep", "s.toml"}, 2,
               {"s.toml:1:"}});
  c.push_back({"sweep-no-scene", "a sweep without its scene", {{"s.toml", "[sweep]\nseeds = [1]\n"}}, {"sweep", "s.toml"}, 2,
               {"s.toml", "[sweep] scene", "is required"}});
  c.push_back({"sweep-scene-missing", "a sweep whose scene does not exist", {{"s.toml", "[sweep]\nscene = \"nope.toml\"\n"}},
               {"sweep", "s.toml"}, 2, {"s.toml", "nope.toml", "no such file"}});
  c.push_back({"sweep-unknown-key", "a misspelt key in [sweep]", {{"tiny.toml", tiny}, {"s.toml", "[sweep]\nscene = \"tiny.toml\"\nseed = [1, 2]\n"}},
               {"sweep", "s.toml"}, 2, {"s.toml", "[sweep] unknown key seed", "seeds"}});
  c.push_back({"sweep-grid-unknown-scene-key", "a grid over a scene key that does not exist",
               {{"tiny.toml", tiny}, {"s.toml", "[sweep]\nscene = \"tiny.toml\"\n[grid]\n\"slider.mass\" = [0.01, 0.02]\n"}},
               {"sweep", "s.toml"}, 2, {"s.toml", "unknown scene key slider.mass", "mass_g"}});
  c.push_back({"sweep-bad-seeds", "seeds that are not integers",
               {{"tiny.toml", tiny}, {"s.toml", "[sweep]\nscene = \"tiny.toml\"\nseeds = [1, \"two\"]\n"}}, {"sweep", "s.toml"}, 2,
               {"s.toml:3:", "[sweep] seeds", "\"two\"", "not an integer"}});
  c.push_back({"collect-not-a-sweep", "collect of a folder that is not a sweep's", {}, {"collect", "adir"}, 2,
               {"adir/manifest.json", "cannot open"}, [](const fs::path& d) { fs::create_directories(d / "adir"); }});
  // -- the environment
  c.push_back({"isa-unknown", "an unknown instruction set in SANDSLIDER_ISA", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "-q"}, 1, {"SANDSLIDER_ISA", "\"avx512\"", "baseline or avx2"},
               nullptr, Limits{0, false, {{"SANDSLIDER_ISA", "avx512"}}}, no_file("out")});
  // -- a full disk (RLIMIT_FSIZE: a file cannot grow past the limit, as on a full disk)
  c.push_back({"full-disk-bed", "bed: the settled bed does not fit (ulimit -f 4 KiB)", {{"speck.toml", kSpeck}},
               {"bed", "speck.toml", "--cache", "cache", "--out", "out", "-q"}, 4, {"cache/bed-", "File too large"}, nullptr,
               file_size_limit(4 * 1024),
               [](const fs::path& d, const Out&) {
                 // nothing that looks like a bed: no cached bed, no temporary file, no bed.json
                 for (const auto& e : fs::directory_iterator(d / "cache")) ADD_FAILURE() << "left " << e.path();
                 EXPECT_FALSE(fs::exists(d / "out" / "bed.json"));
               },
               "The bed was settled (in memory) and could not be written: the cache is left as it was, with no "
               "partial or temporary file."});
  c.push_back({"full-disk-run-signals", "run: signals.csv does not fit (ulimit -f 16 KiB)", {{"tiny.toml", tiny}},
               {"run", "tiny.toml", "--set", "run.signal_every_mm=0.02", "--cache", "cache", "--out", "out", "-q"}, 4,
               {"out/signals.csv", "File too large"}, copy_tiny_bed, file_size_limit(16 * 1024),
               [](const fs::path& d, const Out&) {
                 EXPECT_FALSE(fs::exists(d / "out" / "signals.csv"));
                 EXPECT_TRUE(cli_test::temps_left(d / "out", "signals.csv").empty());
                 EXPECT_FALSE(fs::exists(d / "out" / "summary.json"));
               },
               "No summary.json and no half-written signals.csv: the run's result is absent, not wrong."});
  c.push_back({"full-disk-run-recording", "run: the recording outgrows the disk (ulimit -f 64 KiB)",
               {{"tiny.toml", tiny + "[output]\nframes_every_mm = 1\nrecording_every_mm = 0.5\nwidth_px = 320\nheight_px = 180\n"
                                     "view_width_mm = 20\n"}},
               {"run", "tiny.toml", "--cache", "cache", "--out", "out", "-q"}, 4, {"out/recording.ssrec", "File too large"},
               copy_tiny_bed, file_size_limit(64 * 1024),
               [](const fs::path& d, const Out&) {
                 // the pictures stopped, the run did not: its results are all written
                 for (const char* f : {"signals.csv", "topography.csv", "summary.json"})
                   EXPECT_TRUE(fs::exists(d / "out" / f)) << f;
                 // the recording keeps its complete frames, cut back to the last one (not damaged)
                 ss::RecordingReader rec((d / "out" / "recording.ssrec").string());
                 EXPECT_GE(rec.frames(), 1u);
                 EXPECT_FALSE(rec.damaged()) << rec.damage();
                 EXPECT_FALSE(rec.finished());
                 EXPECT_EQ(rec.verify(), rec.frames());
                 // the PNG frames written before are complete, and nothing half-written is left
                 int pngs = 0;
                 for (const auto& e : fs::directory_iterator(d / "out" / "frames")) {
                   EXPECT_EQ(e.path().extension(), ".png") << e.path();
                   const std::string png = slurp(e.path());
                   EXPECT_EQ(png.substr(png.size() - 8, 4), "IEND") << e.path();
                   ++pngs;
                 }
                 EXPECT_GE(pngs, 1);
               },
               "The pictures stop, the run does not: it goes on to its end and writes signals.csv, topography.csv "
               "and summary.json. The frames written before stay complete PNGs and the recording keeps every "
               "complete frame (it is cut back to the last one, so a reader finds it unfinished but undamaged)."});
  c.push_back({"full-disk-run-frame", "run: a PNG frame does not fit (ulimit -f 8 KiB)",
               {{"tiny.toml", tiny + "[output]\nframes_every_mm = 1\nwidth_px = 320\nheight_px = 180\nview_width_mm = 20\n"}},
               {"run", "tiny.toml", "--cache", "cache", "--out", "out", "-q"}, 4,
               {"cannot write PNG", "out/frames/frame_00000.png", "File too large", "summary.json are written"}, copy_tiny_bed,
               file_size_limit(8 * 1024),
               [](const fs::path& d, const Out&) {
                 for (const char* f : {"signals.csv", "topography.csv", "summary.json"})
                   EXPECT_TRUE(fs::exists(d / "out" / f)) << f;
                 // each frame is written atomically on the writer thread: none is left half-written
                 for (const auto& e : fs::directory_iterator(d / "out" / "frames"))
                   ADD_FAILURE() << "left behind: " << e.path();
               },
               "Frames are encoded and written on a thread of their own while the run goes on; a failed write "
               "stops the pictures (not the run) and is reported, with the file's name, once the run's results "
               "are written. No half-written PNG is left."});
  return c;
}

// Runs one case in root()/<id>/; returns the normalised output.
Out try_case(const Case& k) {
  const fs::path d = root() / k.id;
  fs::remove_all(d);
  fs::create_directories(d);
  for (const auto& [name, text] : k.files) put(d / name, text);
  if (k.setup) k.setup(d);
  Out o = run_in(d, k.args, k.limits);
  o.text = replace_all(replace_all(o.text, d.string() + "/", ""), root().string() + "/", "../");
  if (k.after) k.after(d, o);
  return o;
}

std::string command_line(const Case& k) {
  std::ostringstream os;
  if (k.limits.fsize) os << "(ulimit -f " << k.limits.fsize / 1024 << "; ";
  for (const auto& [name, value] : k.limits.env) os << name << '=' << shell_word(value) << ' ';
  os << "sandslider";
  for (const auto& a : k.args) os << ' ' << shell_word(a);
  if (k.limits.fsize) os << ')';
  return os.str();
}

std::string doc_entry(const Case& k, size_t n, const Out& o) {
  std::ostringstream os;
  os << "### " << n << ". " << k.what << " {#" << k.id << "}\n\n";
  for (const auto& [name, text] : k.files) {
    if (name == "tiny.toml" && text == kTiny) {
      os << "`tiny.toml`: [the tiny scene](#the-tiny-scene)\n\n";
      continue;
    }
    os << "`" << name << "`:\n\n```toml\n" << text << (text.empty() || text.back() == '\n' ? "" : "\n") << "```\n\n";
  }
  os << "```sh\n" << command_line(k) << "\n```\n\nexit " << o.code << ":\n\n```\n" << o.text
     << (o.text.empty() || o.text.back() == '\n' ? "" : "\n") << "```\n\n";
  if (!k.note.empty()) os << k.note << "\n\n";
  return os.str();
}

const char* kDocHead =
    "# Errors: what each bad input gets\n\n"
    "Every entry below was run for real: the exact command (in a folder holding the files shown),\n"
    "its exit code and its complete output. They are the cases of `tests/app/test_errors.cpp`,\n"
    "which checks the exit codes and that each message names the file, the key and the value, and\n"
    "that this page shows exactly what the command prints (regenerate it after changing a message:\n"
    "`SANDSLIDER_ERRORS_MD=$PWD/docs/errors.md build/tests/test_app --gtest_filter='Errors.*'`).\n\n"
    "Exit codes: 0 ok, 1 usage (command line), 2 bad input (scene, sweep, state files), 3 simulation\n"
    "stopped (blow-up, not settled, the slider through the bed), 4 an output could not be written,\n"
    "5 internal error (out of memory, or an exception no command expected: the message names it),\n"
    "130 interrupted (Ctrl-C or SIGTERM; what can be continued is written, see\n"
    "[Interruptions](#interruptions)).\n\n"
    "Every numeric scene key has a lower and an upper bound (`sandslider keys`), and work that would\n"
    "need more memory than the machine has (a bed's grains, the run's signal rows, a frame) is refused\n"
    "when the scene is loaded, naming the key, before anything is built.\n\n"
    "State files (beds, partial beds, checkpoints) carry a format version and a checksum per section;\n"
    "a damaged one is refused with the section and byte offset, never loaded. Recordings are read by\n"
    "`RecordingReader` (docs/recording.md): a truncated recording keeps every complete frame.\n\n";

const char* kDocTail =
    "## Interruptions {#interruptions}\n\n"
    "Ctrl-C or SIGTERM (tested in `tests/app/test_interrupt.cpp` and `tests/app/test_resume.cpp`):\n\n"
    "- `run` during the drive: stops at a step boundary, writes `OUT/checkpoint.state` and the\n"
    "  signals so far, exit 130; `sandslider run --resume OUT` ends bitwise identical to a run never\n"
    "  interrupted. During the slider's rest phase: the same, the checkpoint is at x = 0.\n"
    "- `bed`, or `run` while it settles its bed: stops within 100 steps and keeps the partial state\n"
    "  `CACHE/bed-<hash>.partial.state` (kind `bed_partial`, never taken for a settled bed, which is\n"
    "  `bed-<hash>.state` with kind `bed`), exit 130. The same command again continues settling from\n"
    "  it and ends with the bed an uninterrupted settling gives, byte for byte; `bed --rebuild` starts\n"
    "  over. A partial state that cannot be read is reported and settling starts over.\n"
    "- `sweep`: no new runs; the running ones get SIGTERM, so each writes its checkpoint (or partial\n"
    "  bed) and stops; finished runs and the tables are kept, exit 130. The same `sweep` command\n"
    "  continues each stopped run from its checkpoint (`run --resume`).\n\n"
    "A full disk is tested with `ulimit -f` (RLIMIT_FSIZE): every output is written to a temporary\n"
    "file and renamed, so a file that does not fit leaves no half-written file behind, and the\n"
    "files completed before it stay valid; the exit code is 4. What the simulation computed goes\n"
    "first: a run writes signals.csv, topography.csv and summary.json (and removes its checkpoint)\n"
    "before it finishes its recording and video, and a frame or recording that cannot be written\n"
    "stops the pictures, not the run; the message says what was kept. Before the run starts, the\n"
    "room its results need (an upper bound) is kept in OUT/.results.reserve and given back just\n"
    "before they are written, so pictures that fill a real disk cannot take it (tests/app/\n"
    "test_full_disk.cpp, on a small tmpfs); when that room cannot be kept the run warns and goes on.\n"
    "When the results themselves do not fit, the finished run is kept as OUT/checkpoint.state if\n"
    "that fits, and `run --resume OUT` writes them once there is room. A file-size limit is reported\n"
    "as a failed write (EFBIG), never as the SIGXFSZ that would kill the process without a word.\n\n"
    "## Output folders {#output-folders}\n\n"
    "An output folder belongs to one run (tested in `tests/app/test_run_folder.cpp`). A new run into a\n"
    "folder holding an interrupted run's `checkpoint.state` is refused (exit 1) unless `--overwrite`;\n"
    "otherwise, once its bed is ready, the new run removes what an earlier run wrote there\n"
    "(signals, topography, summary, checkpoint, last good state, recordings, frames, video; no other\n"
    "file), so that no file of another run stays beside its results. A run's checkpoint is removed\n"
    "when the run completes. Each `run --resume` records into a file of its own\n"
    "(`recording.resumed.ssrec`, then `recording.resumed.2.ssrec`, ...): no resume overwrites what\n"
    "an earlier one recorded. A scene's name becomes a folder name under `out/` with every character\n"
    "but letters, digits and `-_.+ ` replaced by `_` (`../escaped` gives `out/.._escaped`).\n\n"
    "`render --out FILE.mp4` stopped by Ctrl-C or SIGTERM removes its temporary video and says so\n"
    "(exit 130): a video is written whole or not at all.\n";

const char* kTinyDoc =
    "## The tiny scene {#the-tiny-scene}\n\n"
    "Several cases use `tiny.toml`, the CLI tests' tiny scene (a 50 mm bed, an 8 mm slider):\n\n";

TEST(Errors, EveryBadInputGetsItsMessageAndExitCode) {
  shared();
  const std::vector<Case> all = cases();
  ASSERT_GE(all.size(), 30u);
  std::ostringstream doc, index;
  doc << kDocHead;
  index << "| # | bad input | exit |\n|---|---|---|\n";
  std::string entries;
  const std::string current = slurp(fs::path(SANDSLIDER_SOURCE_DIR) / "docs" / "errors.md");
  size_t n = 0, undocumented = 0;
  for (const Case& k : all) {
    ++n;
    const Out o = try_case(k);
    EXPECT_EQ(o.code, k.code) << k.id << ": " << command_line(k) << "\n" << o.text;
    for (const auto& e : k.expect) EXPECT_NE(o.text.find(e), std::string::npos) << k.id << ": no \"" << e << "\" in\n" << o.text;
    // one error line, first or last (a command may print what it is doing before it fails)
    EXPECT_LE(std::count(o.text.begin(), o.text.end(), '\n'), 3) << k.id << "\n" << o.text;
    EXPECT_EQ(o.text.find("terminate called"), std::string::npos) << k.id << "\n" << o.text;
    index << "| " << n << " | [" << k.what << "](#" << k.id << ") | " << o.code << " |\n";
    const std::string entry = doc_entry(k, n, o);
    entries += entry;
    const size_t block = entry.find("exit ");
    if (current.find(entry.substr(block)) == std::string::npos) {
      ++undocumented;
      ADD_FAILURE() << k.id << ": docs/errors.md does not show this case's output:\n" << entry.substr(block);
    }
  }
  doc << index.str() << "\n" << kTinyDoc << "```toml\n" << kTiny << "```\n\n## The cases\n\n" << entries << kDocTail;
  if (const char* p = std::getenv("SANDSLIDER_ERRORS_MD"); p && *p) {
    std::ofstream(p) << doc.str();
    std::printf("wrote %s (%zu cases)\n", p, all.size());
  } else if (undocumented) {
    std::printf("regenerate the page: SANDSLIDER_ERRORS_MD=%s/docs/errors.md %s --gtest_filter='Errors.*'\n",
                SANDSLIDER_SOURCE_DIR, "build/tests/test_app");
  }
}

}  // namespace
