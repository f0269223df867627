// Recordings (physics/io/recording.h): frames round-trip bitwise with random access; a recording cut
// at any byte, or with any single byte corrupted, gives the frames before the damage exactly and
// a clear error (file, frame) for the rest, never a crash; files that are not recordings are
// refused by name. Snapshots are built by hand: no simulation.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "physics/io/recording.h"

#include <sys/wait.h>

namespace {

using namespace ss;
namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("sandslider_test_rec_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A frame of n grains (some fixed), m contacts (some with slider disks) and, when `slider`, three
// slider disks; values random, with the awkward doubles that only a bitwise copy keeps.
FrameSnapshot make_frame(unsigned seed, size_t n, size_t m, bool slider) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  FrameSnapshot f;
  f.scene_name = "hand";
  f.time_s = 0.125 * seed + u(rng) * 1e-9;
  f.step = 1000ull * seed + 7;
  f.drive_speed_m_s = 0.01 + 1e-3 * u(rng);
  f.heap_speed_fraction = 0.625;
  f.pressure_Pa = 12.5 + u(rng);
  f.mean_diameter_m = 0.5e-3;
  for (size_t k = 0; k < n; ++k) {
    f.x_m.push_back(1e-3 * k + 1e-4 * u(rng));
    f.y_m.push_back(2e-3 + 1e-3 * u(rng));
    f.r_m.push_back(0.25e-3 * (1.0 + 0.2 * u(rng)));
    f.vx_m_s.push_back(1e-3 * u(rng));
    f.vy_m_s.push_back(1e-3 * u(rng));
    f.omega_rad_s.push_back(10 * u(rng));
    f.fixed.push_back(k % 5 == 0);
    f.active.push_back(k % 3 != 0);
  }
  if (n > 3) {
    f.vx_m_s[1] = -0.0;
    f.vy_m_s[1] = std::numeric_limits<double>::denorm_min();
    f.omega_rad_s[2] = std::numeric_limits<double>::quiet_NaN();
    f.omega_rad_s[3] = -std::numeric_limits<double>::infinity();
  }
  const size_t nd = slider ? 3 : 0;
  for (size_t k = 0; k < m && n > 1; ++k) {
    SnapshotContact c;
    c.i = static_cast<int32_t>(k % n);
    c.j = (slider && k % 4 == 3) ? -1 - static_cast<int32_t>(k % nd) : static_cast<int32_t>((k + 1) % n);
    c.fn_N = 1e-4 * (1.0 + u(rng));
    c.ft_N = 1e-5 * u(rng);
    const double a = M_PI * u(rng);
    c.nx = std::cos(a);
    c.ny = std::sin(a);
    f.contacts.push_back(c);
  }
  if (slider) {
    f.has_tool = true;
    f.tool_x_m = 0.05 + u(rng) * 1e-3;
    f.tool_y_m = 0.01;
    f.tool_theta_rad = 0.01 * u(rng);
    f.tool_vx_m_s = 0.01;
    f.tool_vy_m_s = 1e-5 * u(rng);
    f.tool_omega_rad_s = 1e-3 * u(rng);
    for (size_t d = 0; d < nd; ++d)
      f.tool_disks.push_back({f.tool_x_m + 1e-3 * d, f.tool_y_m, 0.5e-3, 1e-3 * u(rng), 1e-3 * u(rng)});
  }
  return f;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// Every field, doubles compared bit for bit.
void expect_same(const FrameSnapshot& a, const FrameSnapshot& b, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(a.scene_name, b.scene_name);
  EXPECT_TRUE(same_bits(a.time_s, b.time_s));
  EXPECT_EQ(a.step, b.step);
  EXPECT_TRUE(same_bits(a.drive_speed_m_s, b.drive_speed_m_s));
  EXPECT_TRUE(same_bits(a.heap_speed_fraction, b.heap_speed_fraction));
  EXPECT_TRUE(same_bits(a.pressure_Pa, b.pressure_Pa));
  EXPECT_TRUE(same_bits(a.mean_diameter_m, b.mean_diameter_m));
  EXPECT_TRUE(same_bits(a.x_m, b.x_m));
  EXPECT_TRUE(same_bits(a.y_m, b.y_m));
  EXPECT_TRUE(same_bits(a.r_m, b.r_m));
  EXPECT_TRUE(same_bits(a.vx_m_s, b.vx_m_s));
  EXPECT_TRUE(same_bits(a.vy_m_s, b.vy_m_s));
  EXPECT_TRUE(same_bits(a.omega_rad_s, b.omega_rad_s));
  EXPECT_EQ(a.fixed, b.fixed);
  EXPECT_EQ(a.active, b.active);
  ASSERT_EQ(a.contacts.size(), b.contacts.size());
  for (size_t k = 0; k < a.contacts.size(); ++k) {
    const auto &p = a.contacts[k], &q = b.contacts[k];
    EXPECT_EQ(p.i, q.i);
    EXPECT_EQ(p.j, q.j);
    EXPECT_TRUE(same_bits(p.fn_N, q.fn_N) && same_bits(p.ft_N, q.ft_N) && same_bits(p.nx, q.nx) && same_bits(p.ny, q.ny))
        << "contact " << k;
  }
  EXPECT_EQ(a.has_tool, b.has_tool);
  EXPECT_TRUE(same_bits(a.tool_x_m, b.tool_x_m));
  EXPECT_TRUE(same_bits(a.tool_y_m, b.tool_y_m));
  EXPECT_TRUE(same_bits(a.tool_theta_rad, b.tool_theta_rad));
  EXPECT_TRUE(same_bits(a.tool_vx_m_s, b.tool_vx_m_s));
  EXPECT_TRUE(same_bits(a.tool_vy_m_s, b.tool_vy_m_s));
  EXPECT_TRUE(same_bits(a.tool_omega_rad_s, b.tool_omega_rad_s));
  ASSERT_EQ(a.tool_disks.size(), b.tool_disks.size());
  for (size_t k = 0; k < a.tool_disks.size(); ++k) {
    const auto &p = a.tool_disks[k], &q = b.tool_disks[k];
    EXPECT_TRUE(same_bits(p.x_m, q.x_m) && same_bits(p.y_m, q.y_m) && same_bits(p.r_m, q.r_m) &&
                same_bits(p.fx_N, q.fx_N) && same_bits(p.fy_N, q.fy_N))
        << "disk " << k;
  }
}

// Exact equality without gtest output (for the sweeps, where thousands of files are opened).
bool identical(const FrameSnapshot& a, const FrameSnapshot& b) {
  if (a.step != b.step || !same_bits(a.time_s, b.time_s) || !same_bits(a.x_m, b.x_m) || !same_bits(a.y_m, b.y_m) ||
      !same_bits(a.r_m, b.r_m) || !same_bits(a.vx_m_s, b.vx_m_s) || !same_bits(a.vy_m_s, b.vy_m_s) ||
      !same_bits(a.omega_rad_s, b.omega_rad_s) || a.fixed != b.fixed || a.active != b.active ||
      a.contacts.size() != b.contacts.size() || a.tool_disks.size() != b.tool_disks.size() ||
      a.has_tool != b.has_tool || !same_bits(a.tool_x_m, b.tool_x_m))
    return false;
  for (size_t k = 0; k < a.contacts.size(); ++k) {
    const auto &p = a.contacts[k], &q = b.contacts[k];
    if (p.i != q.i || p.j != q.j || !same_bits(p.fn_N, q.fn_N) || !same_bits(p.ft_N, q.ft_N) || !same_bits(p.nx, q.nx) ||
        !same_bits(p.ny, q.ny))
      return false;
  }
  for (size_t k = 0; k < a.tool_disks.size(); ++k)
    if (!same_bits(a.tool_disks[k].fx_N, b.tool_disks[k].fx_N) || !same_bits(a.tool_disks[k].x_m, b.tool_disks[k].x_m))
      return false;
  return true;
}

std::vector<FrameSnapshot> some_frames() {
  return {make_frame(1, 40, 60, true), make_frame(2, 41, 0, true), make_frame(3, 0, 0, false),
          make_frame(4, 25, 30, false), make_frame(5, 60, 90, true), make_frame(6, 2, 1, true)};
}

const char* kSceneToml = "[scene]\nname = \"hand\"\n[grains]\ndiameter_mm = 0.5\n";

std::string write_recording(const fs::path& p, const std::vector<FrameSnapshot>& frames, bool close = true,
                            RecordingWriter::Options opt = {}) {
  RecordingWriter w(p.string(), "hand", kSceneToml, {{"y0_mm", 1.25}, {"bed", "bed_small.state"}}, opt);
  for (size_t k = 0; k < frames.size(); ++k) w.append(frames[k], 0.001 * static_cast<double>(k));
  EXPECT_EQ(w.frames(), frames.size());
  if (close) w.close();
  return p.string();
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
}

// Overwrites one byte of a file in place.
void poke(const fs::path& p, size_t off, char c) {
  std::fstream io(p, std::ios::binary | std::ios::in | std::ios::out);
  io.seekp(static_cast<std::streamoff>(off));
  io.put(c);
  ASSERT_TRUE(io.good()) << p;
}

TEST(Recording, RoundTripsBitwiseWithRandomAccess) {
  const fs::path d = temp_dir("roundtrip");
  const auto frames = some_frames();
  const std::string path = write_recording(d / "run.ssrec", frames);
  RecordingReader r(path);
  ASSERT_EQ(r.frames(), frames.size());
  EXPECT_TRUE(r.finished());
  EXPECT_FALSE(r.damaged()) << r.damage();
  EXPECT_NO_THROW(r.require_intact());
  for (size_t k : {4u, 0u, 5u, 2u, 1u, 3u, 4u}) {
    expect_same(r.read(k), frames[k], "frame " + std::to_string(k));
    EXPECT_TRUE(same_bits(r.info(k).time_s, frames[k].time_s));
    EXPECT_EQ(r.info(k).step, frames[k].step);
    EXPECT_DOUBLE_EQ(r.info(k).travel_x_m, 0.001 * static_cast<double>(k));
  }
  EXPECT_EQ(r.verify(), frames.size());
  const auto& m = r.metadata();
  EXPECT_EQ(m["format"], "sandslider-recording");
  EXPECT_EQ(m["format_version"], kRecordingFormatVersion);
  EXPECT_EQ(m["scene_name"], "hand");
  EXPECT_EQ(m["scene_text"], kSceneToml);
  EXPECT_EQ(m["scene_text_format"], "toml");
  EXPECT_EQ(m["extra"]["y0_mm"], 1.25);
  EXPECT_EQ(m["extra"]["bed"], "bed_small.state");
  EXPECT_THROW((void)r.read(frames.size()), RecordingError);
  // compressed: far smaller than the raw arrays for these frames' byte columns and zeros
  uint64_t stored = 0, raw = 0;
  for (size_t k = 0; k < r.frames(); ++k) stored += r.info(k).stored_bytes, raw += r.info(k).raw_bytes;
  EXPECT_LT(stored, raw);
  fs::remove_all(d);
}

TEST(Recording, UncompressedAndJsonParametersRoundTrip) {
  const fs::path d = temp_dir("stored");
  const auto frames = some_frames();
  {
    RecordingWriter w((d / "raw.ssrec").string(), "params", R"({"grains": {"diameter_mm": 0.5}})", {},
                      RecordingWriter::Options{0, true});
    for (const auto& f : frames) w.append(f);
    w.close();
    w.close();  // idempotent
    EXPECT_THROW(w.append(frames[0]), RecordingError);
  }
  RecordingReader r((d / "raw.ssrec").string(), /*verify_payloads=*/true);
  ASSERT_EQ(r.frames(), frames.size());
  EXPECT_EQ(r.metadata()["scene_text_format"], "json");
  for (size_t k = 0; k < frames.size(); ++k) {
    FrameSnapshot want = frames[k];
    want.scene_name = "params";  // the reader names frames after the recording's scene
    expect_same(r.read(k), want, "frame " + std::to_string(k));
    EXPECT_EQ(r.info(k).stored_bytes, r.info(k).raw_bytes);
    EXPECT_TRUE(std::isnan(r.info(k).travel_x_m));
  }
  fs::remove_all(d);
}

TEST(Recording, UnclosedRecordingKeepsEveryFrameAndGrowsUnderAReader) {
  const fs::path d = temp_dir("growing");
  const auto frames = some_frames();
  const std::string path = (d / "live.ssrec").string();
  RecordingWriter w(path, "hand", kSceneToml);
  w.append(frames[0]);
  w.append(frames[1]);
  RecordingReader r(path);
  EXPECT_EQ(r.frames(), 2u);
  EXPECT_FALSE(r.finished());
  EXPECT_FALSE(r.damaged()) << r.damage();
  w.append(frames[2]);
  w.append(frames[3]);
  EXPECT_EQ(r.refresh(), 2u);
  ASSERT_EQ(r.frames(), 4u);
  expect_same(r.read(3), frames[3], "appended after open");
  w.close();
  EXPECT_EQ(r.refresh(), 0u);
  EXPECT_TRUE(r.finished());
  EXPECT_FALSE(r.damaged()) << r.damage();
  {
    // a writer dropped without close() (a run stopped by an error): all frames, not finished
    RecordingWriter w2((d / "dropped.ssrec").string(), "hand", kSceneToml);
    w2.append(frames[4]);
  }
  RecordingReader r2((d / "dropped.ssrec").string());
  EXPECT_EQ(r2.frames(), 1u);
  EXPECT_FALSE(r2.finished());
  EXPECT_FALSE(r2.damaged());
  expect_same(r2.read(0), frames[4], "dropped writer");
  fs::remove_all(d);
}

// Cut the recording at every byte offset: below the end of the file header the open fails with a
// message naming the file; above it the frames wholly before the cut read back exactly, the rest
// are not there, and a cut inside a record is reported as damage naming the file and the frame.
TEST(Recording, TruncatedAtEveryOffsetGivesTheIntactPrefixOrAClearError) {
  const fs::path d = temp_dir("truncated");
  const std::vector<FrameSnapshot> frames = {make_frame(11, 6, 5, true), make_frame(12, 5, 4, false),
                                             make_frame(13, 7, 6, true)};
  const std::string path = write_recording(d / "full.ssrec", frames);
  const std::string bytes = slurp(path);
  std::vector<uint64_t> ends;  // byte just past each frame record
  uint64_t header_end = 0;
  {
    RecordingReader r(path);
    ASSERT_EQ(r.frames(), frames.size());
    header_end = r.info(0).offset;
    for (size_t k = 0; k < r.frames(); ++k) ends.push_back(r.info(k).offset + 64 + r.info(k).stored_bytes);
    ASSERT_EQ(ends.back() + 64, bytes.size());  // then the end marker
  }
  const fs::path cut = d / "cut.ssrec";
  spit(cut, bytes);
  size_t errors = 0, prefixes = 0;
  // from the end down, cutting the same file shorter each time (rewriting a truncated file on
  // ext4 forces a flush each time, which would make the test slow)
  for (size_t off = bytes.size(); off-- > 0;) {
    fs::resize_file(cut, off);
    size_t whole = 0;
    while (whole < ends.size() && ends[whole] <= off) ++whole;
    try {
      RecordingReader r(cut.string());
      ++prefixes;
      ASSERT_GE(off, header_end) << "opened a file cut inside its header at " << off;
      ASSERT_EQ(r.frames(), whole) << "cut at " << off;
      EXPECT_FALSE(r.finished());
      const bool on_boundary = off == header_end || std::find(ends.begin(), ends.end(), off) != ends.end();
      ASSERT_EQ(r.damaged(), !on_boundary) << "cut at " << off << ": " << r.damage();
      if (r.damaged()) {
        EXPECT_NE(r.damage().find(cut.string()), std::string::npos) << r.damage();
        EXPECT_NE(r.damage().find("frame " + std::to_string(whole) + ":"), std::string::npos) << r.damage();
        EXPECT_THROW(r.require_intact(), RecordingError);
      }
      for (size_t k = 0; k < whole; ++k) ASSERT_TRUE(identical(r.read(k), frames[k])) << "cut at " << off << ", frame " << k;
      EXPECT_THROW((void)r.read(whole), RecordingError);
    } catch (const RecordingError& e) {
      ++errors;
      ASSERT_LT(off, header_end) << "cut at " << off << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(cut.string()), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(errors, header_end);
  EXPECT_EQ(prefixes, bytes.size() - header_end);
  fs::remove_all(d);
}

// Flip every byte in turn: the file header's damage is refused by name; a damaged record header
// ends the readable prefix at that frame; a damaged payload makes exactly that frame fail to read
// (or, with verify_payloads, ends the prefix there); every other frame reads back exactly.
TEST(Recording, CorruptedByteAnywhereNeverCrashesAndSparesTheOtherFrames) {
  const fs::path d = temp_dir("corrupt");
  const std::vector<FrameSnapshot> frames = {make_frame(21, 6, 5, true), make_frame(22, 5, 4, false),
                                             make_frame(23, 7, 6, true)};
  const std::string path = write_recording(d / "full.ssrec", frames);
  const std::string bytes = slurp(path);
  std::vector<RecordingFrameInfo> info;
  {
    RecordingReader r(path);
    for (size_t k = 0; k < r.frames(); ++k) info.push_back(r.info(k));
  }
  const uint64_t header_end = info[0].offset;
  const fs::path bad = d / "bad.ssrec";
  spit(bad, bytes);
  for (size_t off = 0; off < bytes.size(); ++off) {
    // one byte damaged in place (and restored below)
    poke(bad, off, static_cast<char>(bytes[off] ^ 0x5a));
    struct Restore {
      const fs::path& p;
      size_t off;
      char c;
      ~Restore() { poke(p, off, c); }
    } restore{bad, off, bytes[off]};
    if (off < header_end) {
      try {
        RecordingReader r(bad.string());
        ADD_FAILURE() << "a damaged file header at byte " << off << " was accepted";
      } catch (const RecordingError& e) {
        EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
      }
      continue;
    }
    // which frame holds the byte, and is it in its 64-byte record header?
    size_t hit = info.size();  // the end marker
    for (size_t k = 0; k < info.size(); ++k)
      if (off >= info[k].offset && off < info[k].offset + 64 + info[k].stored_bytes) hit = k;
    const bool in_record_header = hit == info.size() || off < info[hit].offset + 64;
    for (bool verify : {false, true}) {
      RecordingReader r(bad.string(), verify);
      const size_t expect_frames = (in_record_header || verify) ? hit : info.size();
      ASSERT_EQ(r.frames(), expect_frames) << "byte " << off << " verify " << verify;
      EXPECT_TRUE(r.damaged() || (hit < info.size() && !in_record_header && !verify)) << "byte " << off;
      if (r.damaged()) {
        EXPECT_NE(r.damage().find(bad.string()), std::string::npos);
      }
      for (size_t k = 0; k < r.frames(); ++k) {
        if (k == hit) {
          try {
            (void)r.read(k);
            ADD_FAILURE() << "frame " << k << " read despite the damaged byte " << off;
          } catch (const RecordingError& e) {
            const std::string m = e.what();
            EXPECT_NE(m.find(bad.string() + ": frame " + std::to_string(k)), std::string::npos) << m;
          }
          std::string first;
          EXPECT_EQ(r.verify(&first), k);
          EXPECT_NE(first.find("frame " + std::to_string(k)), std::string::npos) << first;
        } else {
          ASSERT_TRUE(identical(r.read(k), frames[k])) << "byte " << off << ", frame " << k;
        }
      }
    }
  }
  fs::remove_all(d);
}

TEST(Recording, FilesThatAreNotRecordingsAreRefusedByName) {
  const fs::path d = temp_dir("notrec");
  auto refused = [](const std::string& p, const std::string& says) {
    try {
      RecordingReader r(p);
      ADD_FAILURE() << p << " was opened as a recording";
    } catch (const RecordingError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(p + ": ", 0), 0u) << m;
      EXPECT_NE(m.find(says), std::string::npos) << m;
    }
  };
  refused((d / "missing.ssrec").string(), "cannot open");
  refused(d.string(), "directory");
  spit(d / "empty.ssrec", "");
  refused((d / "empty.ssrec").string(), "not a sandslider recording");
  spit(d / "text.ssrec", "x_mm,t_s\n0,0\n1,0.1\n2,0.2\n3,0.3\n4,0.4\n");
  refused((d / "text.ssrec").string(), "not a sandslider recording");
  spit(d / "bed.state", std::string("SANDSLIDER-STATE") + std::string(64, '\1'));
  refused((d / "bed.state").string(), "state file");
  // a valid header with a JSON that is not a recording's
  {
    const std::string path = write_recording(d / "ok.ssrec", {make_frame(31, 3, 2, false)});
    std::string b = slurp(path);
    b[16] = 9;  // format version 9 (the header's checksum no longer matches either)
    spit(d / "v9.ssrec", b);
    refused((d / "v9.ssrec").string(), "header");
  }
  // the writer refuses a path it cannot create, and a snapshot whose arrays disagree
  EXPECT_THROW(RecordingWriter((d / "no" / "such" / "dir.ssrec").string(), "x", ""), RecordingError);
  {
    RecordingWriter w((d / "partial.ssrec").string(), "x", "");
    FrameSnapshot f = make_frame(32, 4, 2, false);
    w.append(f);
    f.active.pop_back();
    try {
      w.append(f);
      ADD_FAILURE() << "inconsistent snapshot appended";
    } catch (const RecordingError& e) {
      EXPECT_NE(std::string(e.what()).find("frame 1"), std::string::npos) << e.what();
    }
    w.close();
  }
  RecordingReader r((d / "partial.ssrec").string());
  EXPECT_EQ(r.frames(), 1u);
  EXPECT_FALSE(r.damaged()) << r.damage();
  fs::remove_all(d);
}

TEST(Recording, LayoutIsTheDocumentedOne) {
  // docs/recording.md: magic, version, JSON length, JSON, CRC; then 64-byte records.
  const fs::path d = temp_dir("layout");
  const std::string path = write_recording(d / "l.ssrec", {make_frame(41, 3, 2, true)});
  const std::string b = slurp(path);
  ASSERT_GT(b.size(), 24u);
  EXPECT_EQ(b.substr(0, 16), std::string("SANDSLIDER-REC\r\n"));
  uint32_t version, n;
  std::memcpy(&version, b.data() + 16, 4);
  std::memcpy(&n, b.data() + 20, 4);
  EXPECT_EQ(version, 1u);
  const nlohmann::json meta = nlohmann::json::parse(b.substr(24, n));
  EXPECT_EQ(meta["scene_name"], "hand");
  const size_t rec = 24 + n + 4;
  EXPECT_EQ(b.substr(rec, 4), "FRAM");
  uint64_t stored;
  std::memcpy(&stored, b.data() + rec + 16, 8);
  EXPECT_EQ(b.substr(rec + 64 + stored, 4), "END ");
  EXPECT_EQ(b.size(), rec + 64 + stored + 64);
  fs::remove_all(d);
}

// The Python reader of docs/recording.md (standard library only), run on a recording and on a
// truncated copy: the same frames, the same doubles (repr round-trips), the intact prefix.
TEST(Recording, ThePythonReaderOfTheDocsReadsIt) {
  if (std::system("python3 -c pass > /dev/null 2>&1") != 0) GTEST_SKIP() << "no python3";
  const std::string doc = slurp(fs::path(SANDSLIDER_SOURCE_DIR) / "docs" / "recording.md");
  const size_t sec = doc.find("## Reading it from Python");
  ASSERT_NE(sec, std::string::npos);
  const size_t start = doc.find("```python\n", sec);
  ASSERT_NE(start, std::string::npos);
  const size_t end = doc.find("```", start + 10);
  ASSERT_NE(end, std::string::npos);
  const fs::path d = temp_dir("python");
  spit(d / "ssrec.py", doc.substr(start + 10, end - start - 10));
  spit(d / "check.py",
       "import sys\nfrom ssrec import Recording\nr = Recording(sys.argv[1])\n"
       "print(len(r), int(r.finished))\n"
       "for k in range(len(r)):\n"
       "    f = r.read(k)\n"
       "    x, fn = f['grains/x_m'], f['contacts/fn_N']\n"
       "    print(f['step'][0], len(x), len(fn), repr(x[-1]) if x else 'none', repr(fn[0]) if fn else 'none',\n"
       "          repr(r.info[k]['travel_x_m']), f['tool/present'][0], len(f['tool/disk_fx_N']))\n");
  const auto frames = some_frames();
  const std::string path = write_recording(d / "run.ssrec", frames);
  const std::string bytes = slurp(path);
  spit(d / "cut.ssrec", bytes.substr(0, bytes.size() - 200));  // inside the last frame
  RecordingReader cut((d / "cut.ssrec").string());
  ASSERT_EQ(cut.frames(), frames.size() - 1);
  for (const char* name : {"run", "cut"}) {
    SCOPED_TRACE(name);
    const fs::path out = d / (std::string(name) + ".txt");
    const std::string cmd = "cd '" + d.string() + "' && python3 check.py " + name + ".ssrec > '" + out.string() + "' 2>&1";
    const int rc = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << slurp(out);
    std::istringstream is(slurp(out));
    size_t n = 0;
    int finished = 0;
    is >> n >> finished;
    const size_t want = std::string(name) == "run" ? frames.size() : frames.size() - 1;
    ASSERT_EQ(n, want) << slurp(out);
    EXPECT_EQ(finished, std::string(name) == "run" ? 1 : 0);
    for (size_t k = 0; k < n; ++k) {
      const FrameSnapshot& f = frames[k];
      uint64_t step;
      size_t ng, nc, nd;
      std::string x_last, fn0, travel;
      int present;
      ASSERT_TRUE(is >> step >> ng >> nc >> x_last >> fn0 >> travel >> present >> nd) << slurp(out);
      EXPECT_EQ(step, f.step);
      EXPECT_EQ(ng, f.x_m.size());
      EXPECT_EQ(nc, f.contacts.size());
      if (ng) {
        EXPECT_TRUE(same_bits(std::strtod(x_last.c_str(), nullptr), f.x_m.back())) << x_last;
      }
      if (nc) {
        EXPECT_TRUE(same_bits(std::strtod(fn0.c_str(), nullptr), f.contacts[0].fn_N)) << fn0;
      }
      EXPECT_TRUE(same_bits(std::strtod(travel.c_str(), nullptr), 0.001 * static_cast<double>(k))) << travel;
      EXPECT_EQ(present, f.has_tool ? 1 : 0);
      EXPECT_EQ(nd, f.tool_disks.size());
    }
  }
  fs::remove_all(d);
}

}  // namespace
