// VideoWriter: frame count, codec, size and fps as ffprobe reports them; decoded colours and
// positions; odd sizes, missing folders, full disks; atomic publication.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

#include "render/image.h"
#include "render/video.h"

namespace fs = std::filesystem;
using namespace ss;

namespace {

fs::path temp_dir_path() {
  return fs::temp_directory_path() / ("ss_video_test_" + std::to_string(::getpid()));
}
fs::path temp_dir() {
  fs::path p = temp_dir_path();
  fs::create_directories(p);
  return p;
}
// Removes this process's scratch folder after the last test (ctest runs each test in its own
// process, so each one cleans up after itself).
struct TempDirCleanup : ::testing::Environment {
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(temp_dir_path(), ec);
  }
};
[[maybe_unused]] const auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new TempDirCleanup);

constexpr Rgba kBackground{30, 60, 120, 255};
constexpr Rgba kSquare{230, 200, 40, 255};
constexpr int kSide = 16;

// Frame i: background with a kSide square whose top-left corner is at square_x(i), square_y(i).
int square_x(int i) { return 8 + 6 * i; }
int square_y(int i) { return 10 + 2 * i; }
Image moving_square(int w, int h, int i) {
  Image img(w, h, kBackground);
  for (int y = square_y(i); y < square_y(i) + kSide; ++y)
    for (int x = square_x(i); x < square_x(i) + kSide; ++x) img.set(x, y, kSquare);
  return img;
}

std::string run(const std::string& cmd) {
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) throw std::runtime_error("popen failed: " + cmd);
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  int status = ::pclose(p);
  if (status != 0) throw std::runtime_error("command failed (" + std::to_string(status) + "): " + cmd + "\n" + out);
  return out;
}

// The value of "key": in ffprobe's JSON (strings and numbers; enough for one stream).
std::string json_field(const std::string& json, const std::string& key) {
  size_t k = json.find("\"" + key + "\"");
  if (k == std::string::npos) return "<missing " + key + ">";
  size_t c = json.find(':', k);
  size_t b = json.find_first_not_of(" \t\n", c + 1);
  if (json[b] == '"') return json.substr(b + 1, json.find('"', b + 1) - b - 1);
  size_t e = json.find_first_of(",}\n", b);
  return json.substr(b, e - b);
}

std::string probe(const fs::path& file) {
  return run("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
             "stream=codec_name,width,height,r_frame_rate,avg_frame_rate,pix_fmt,nb_frames,nb_read_frames "
             "-of json '" + file.string() + "' 2>&1");
}

// Decodes frame n (0-based) with the ffmpeg binary into a PNG and reads it back.
Image decode_frame(const fs::path& file, int n) {
  const fs::path png = file.string() + ".frame" + std::to_string(n) + ".png";
  run("ffmpeg -v error -y -i '" + file.string() + "' -vf 'select=eq(n\\," + std::to_string(n) +
      ")' -frames:v 1 -pix_fmt rgba '" + png.string() + "' 2>&1");
  Image img = read_png(png.string());
  fs::remove(png);
  return img;
}

bool close_to(Rgba a, Rgba b, int tol) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

// Centroid of the pixels nearer to kSquare than to kBackground.
void square_centroid(const Image& img, double* cx, double* cy, int* count) {
  double sx = 0, sy = 0;
  int n = 0;
  auto d2 = [](Rgba a, Rgba b) {
    return (a.r - b.r) * (a.r - b.r) + (a.g - b.g) * (a.g - b.g) + (a.b - b.b) * (a.b - b.b);
  };
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (d2(img.at(x, y), kSquare) < d2(img.at(x, y), kBackground)) { sx += x; sy += y; ++n; }
  *count = n;
  *cx = n ? sx / n : -1;
  *cy = n ? sy / n : -1;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const VideoError& e) {
    return e.what();
  }
  return "<no VideoError>";
}

}  // namespace

TEST(Video, TenFramesH264RequestedSizeAndFps) {
  const fs::path file = temp_dir() / "ten.mp4";
  fs::remove(file);
  const int w = 128, h = 96;
  {
    VideoWriter v(file.string(), w, h, 25.0, {});
    EXPECT_FALSE(v.encoder_name().empty());
    for (int i = 0; i < 10; ++i) v.add(moving_square(w, h, i));
    EXPECT_EQ(v.frames(), 10);
    EXPECT_TRUE(fs::exists(v.temp_path()));
    EXPECT_FALSE(fs::exists(file)) << "the final name must appear only at finish()";
    v.finish();
    EXPECT_TRUE(v.finished());
    EXPECT_FALSE(fs::exists(v.temp_path()));
  }
  ASSERT_TRUE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".tmp.mp4"));
  const std::string j = probe(file);
  EXPECT_EQ(json_field(j, "codec_name"), "h264") << j;
  EXPECT_EQ(json_field(j, "width"), "128") << j;
  EXPECT_EQ(json_field(j, "height"), "96") << j;
  EXPECT_EQ(json_field(j, "pix_fmt"), "yuv420p") << j;
  EXPECT_EQ(json_field(j, "r_frame_rate"), "25/1") << j;
  EXPECT_EQ(json_field(j, "avg_frame_rate"), "25/1") << j;
  EXPECT_EQ(json_field(j, "nb_frames"), "10") << j;       // the container's count
  EXPECT_EQ(json_field(j, "nb_read_frames"), "10") << j;  // frames actually decoded
}

TEST(Video, DecodedFramesShowTheSquareWhereItWas) {
  const fs::path file = temp_dir() / "square.mp4";
  const int w = 128, h = 96;
  {
    VideoWriter v(file.string(), w, h, 10.0, {});
    for (int i = 0; i < 10; ++i) v.add(moving_square(w, h, i));
    v.finish();
  }
  for (int i : {0, 9}) {  // the first frame, and the last (lost if the encoder is not drained)
    SCOPED_TRACE("frame " + std::to_string(i));
    Image img = decode_frame(file, i);
    ASSERT_EQ(img.width, w);
    ASSERT_EQ(img.height, h);
    const int x0 = square_x(i), y0 = square_y(i);
    // Inside the square, away from its edges (chroma is subsampled 2x2).
    const Rgba in = img.at(x0 + kSide / 2, y0 + kSide / 2);
    EXPECT_TRUE(close_to(in, kSquare, 12)) << int(in.r) << " " << int(in.g) << " " << int(in.b);
    // Background far from the square; top-left pixel also catches a row-order flip.
    const Rgba out = img.at(w - 4, h - 4);
    EXPECT_TRUE(close_to(out, kBackground, 12)) << int(out.r) << " " << int(out.g) << " " << int(out.b);
    const Rgba corner = img.at(2, 2);
    EXPECT_TRUE(close_to(corner, kBackground, 12));
    double cx, cy;
    int n;
    square_centroid(img, &cx, &cy, &n);
    EXPECT_NEAR(n, kSide * kSide, kSide * 2);
    EXPECT_NEAR(cx, x0 + (kSide - 1) / 2.0, 1.0);
    EXPECT_NEAR(cy, y0 + (kSide - 1) / 2.0, 1.0);  // rows top-down: y grows downwards
  }
}

TEST(Video, FractionalFrameRate) {
  const fs::path file = temp_dir() / "ntsc.mp4";
  {
    VideoWriter v(file.string(), 64, 48, 30000.0 / 1001.0, {.crf = 28, .preset = "ultrafast"});
    for (int i = 0; i < 10; ++i) v.add(moving_square(64, 48, i % 4));
  }  // the destructor finishes
  const std::string j = probe(file);
  EXPECT_EQ(json_field(j, "r_frame_rate"), "30000/1001") << j;
  EXPECT_EQ(json_field(j, "nb_read_frames"), "10") << j;
}

TEST(Video, BitrateModeAndLongerVideoKeepEveryFrame) {
  const fs::path file = temp_dir() / "bitrate.mp4";
  VideoOptions o;
  o.bitrate_bps = 500'000;
  o.preset = "veryfast";
  {
    VideoWriter v(file.string(), 96, 64, 30.0, o);
    for (int i = 0; i < 75; ++i) v.add(moving_square(96, 64, i % 10));
    v.finish();
  }
  const std::string j = probe(file);
  EXPECT_EQ(json_field(j, "nb_read_frames"), "75") << j;
  EXPECT_EQ(json_field(j, "r_frame_rate"), "30/1") << j;
}

TEST(Video, OddSizeIsRefusedClearly) {
  const fs::path file = temp_dir() / "odd.mp4";
  const std::string msg = error_of([&] { VideoWriter v(file.string(), 37, 20, 25.0); });
  EXPECT_NE(msg.find(file.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("37x20"), std::string::npos) << msg;
  EXPECT_NE(msg.find("even"), std::string::npos) << msg;
  EXPECT_NE(error_of([&] { VideoWriter v(file.string(), 40, 21, 25.0); }).find("40x21"), std::string::npos);
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".tmp.mp4"));
}

TEST(Video, BadArgumentsAreRefused) {
  const std::string p = (temp_dir() / "bad.mp4").string();
  EXPECT_NE(error_of([&] { VideoWriter v(p, 0, 20, 25.0); }).find("invalid frame size"), std::string::npos);
  EXPECT_NE(error_of([&] { VideoWriter v(p, 20, 20, 0.0); }).find("frame rate"), std::string::npos);
  EXPECT_NE(error_of([&] { VideoWriter v(p, 20, 20, 25.0, {.crf = 60}); }).find("crf"), std::string::npos);
  EXPECT_NE(error_of([&] { VideoWriter v(p, 20, 20, 25.0, {.codec = "mpeg4"}); }).find("not an H.264"),
            std::string::npos);
  const std::string preset = error_of([&] { VideoWriter v(p, 20, 20, 25.0, {.preset = "warp9"}); });
  EXPECT_NE(preset.find("warp9"), std::string::npos) << preset;
  EXPECT_FALSE(fs::exists(p + ".tmp.mp4"));
  // Frames of the wrong size; the writer is dead afterwards and leaves nothing behind.
  VideoWriter v(p, 20, 20, 25.0);
  const std::string size = error_of([&] { v.add(Image(22, 20)); });
  EXPECT_NE(size.find("22x20"), std::string::npos) << size;
  EXPECT_THROW(v.add(Image(20, 20)), VideoError);
  EXPECT_THROW(v.finish(), VideoError);
  EXPECT_FALSE(fs::exists(p));
  EXPECT_FALSE(fs::exists(p + ".tmp.mp4"));
}

TEST(Video, UnknownCodecFallsBackToAnotherH264Encoder) {
  const fs::path file = temp_dir() / "fallback.mp4";
  {
    VideoWriter v(file.string(), 64, 48, 25.0, {.codec = "no_such_encoder"});
    EXPECT_EQ(v.encoder_name(), "libx264");  // libx264 is installed here
    for (int i = 0; i < 10; ++i) v.add(moving_square(64, 48, i % 4));
    v.finish();
  }
  EXPECT_EQ(json_field(probe(file), "nb_read_frames"), "10");
}

TEST(Video, MissingFolderGivesClearError) {
  const std::string path = "/nonexistent_dir_for_sandslider/movie.mp4";
  const std::string msg = error_of([&] { VideoWriter v(path, 64, 48, 25.0); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("No such file or directory"), std::string::npos) << msg;
}

TEST(Video, FullDiskGivesClearErrorAndLeavesNothing) {
  const fs::path file = temp_dir() / "full.mp4";
  fs::remove(file);
  struct rlimit old_lim;
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old_lim), 0);
  auto old_handler = signal(SIGXFSZ, SIG_IGN);
  struct rlimit lim = old_lim;
  lim.rlim_cur = 4000;  // bytes: the header fits, the frames do not
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &lim), 0);
  std::string msg = "<no VideoError>";
  try {
    VideoWriter v(file.string(), 256, 192, 25.0, {.crf = 0, .preset = "ultrafast"});
    Image noise(256, 192);
    uint32_t s = 1;
    for (int i = 0; i < 30; ++i) {
      for (auto& b : noise.rgba) b = static_cast<uint8_t>((s = s * 1664525u + 1013904223u) >> 24);
      v.add(noise);
    }
    v.finish();
  } catch (const VideoError& e) {
    msg = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old_lim);
  signal(SIGXFSZ, old_handler);
  EXPECT_NE(msg.find(file.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("File too large"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".tmp.mp4"));
}

TEST(Video, UnfinishedVideoIsNeverPublished) {
  const fs::path file = temp_dir() / "aborted.mp4";
  fs::remove(file);
  // Stack unwinding through the writer discards the partial video.
  try {
    VideoWriter v(file.string(), 64, 48, 25.0);
    for (int i = 0; i < 5; ++i) v.add(moving_square(64, 48, i));
    throw std::runtime_error("renderer failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".tmp.mp4"));
  // abort() likewise; and an empty video is refused rather than written.
  {
    VideoWriter v(file.string(), 64, 48, 25.0);
    v.add(moving_square(64, 48, 0));
    v.abort();
  }
  EXPECT_FALSE(fs::exists(file));
  {
    VideoWriter v(file.string(), 64, 48, 25.0);
    EXPECT_NE(error_of([&] { v.finish(); }).find("no frame"), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".tmp.mp4"));
}

TEST(Video, KilledWriterLeavesOnlyAnUnplayableTemporary) {
  const fs::path file = temp_dir() / "killed.mp4";
  fs::remove(file);
  pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    VideoWriter v(file.string(), 64, 48, 25.0);
    for (int i = 0; i < 10; ++i) v.add(moving_square(64, 48, i));
    ::_exit(0);  // no destructor, no finish(): like a kill
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_FALSE(fs::exists(file));
  EXPECT_TRUE(fs::exists(file.string() + ".tmp.mp4"));
  EXPECT_THROW(probe(file.string() + ".tmp.mp4"), std::runtime_error);  // no moov atom
  fs::remove(file.string() + ".tmp.mp4");
}
