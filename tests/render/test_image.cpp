#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <filesystem>

#include "render/image.h"

namespace fs = std::filesystem;
using namespace ss;

namespace {
fs::path temp_dir() {
  fs::path p = fs::temp_directory_path() / ("ss_render_test_" + std::to_string(::getpid()));
  fs::create_directories(p);
  return p;
}
Image pattern(int w, int h, bool alpha) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.set(x, y, {static_cast<uint8_t>(x * 7), static_cast<uint8_t>(y * 13), static_cast<uint8_t>(x ^ y),
                     static_cast<uint8_t>(alpha ? (x + y) % 256 : 255)});
  return img;
}
}  // namespace

TEST(Png, RoundTripWithTextChunks) {
  for (int threads : {1, 2, 3})
  for (bool alpha : {false, true}) {
    Image img = pattern(37, 53, alpha);  // odd width: no row padding assumptions
    img.set_text("scene", "unit test");
    img.set_text("time_s", "0.125");
    img.set_text("x_mm", "12.5");
    img.set_text("version", SANDSLIDER_VERSION);
    const fs::path p = temp_dir() / (alpha ? "rgba.png" : "rgb.png");
    PngWriteOptions o;
    o.threads = threads;  // 1: libpng's deflate; 2, 3: strips deflated in parallel
    write_png(p.string(), img, o);
    EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
    Image back = read_png(p.string());
    ASSERT_EQ(back.width, 37);
    ASSERT_EQ(back.height, 53);
    EXPECT_EQ(back.rgba, img.rgba);
    EXPECT_EQ(back.text_value("scene"), "unit test");
    EXPECT_EQ(back.text_value("time_s"), "0.125");
    EXPECT_EQ(back.text_value("x_mm"), "12.5");
    EXPECT_EQ(back.text_value("version"), SANDSLIDER_VERSION);
  }
}

TEST(Png, NonexistentDirectoryGivesClearError) {
  const std::string path = "/nonexistent_dir_for_sandslider/frame.png";
  try {
    write_png(path, pattern(4, 4, false));
    FAIL() << "no exception";
  } catch (const ImageIoError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find(path), std::string::npos) << w;
    EXPECT_NE(w.find("No such file or directory"), std::string::npos) << w;
  }
}

// A full disk, simulated by a file-size limit: write(2) fails with EFBIG part-way; the target
// must stay untouched and the temporary must go.
TEST(Png, WriteFailureKeepsOldFileAndRemovesTemp) {
  const fs::path p = temp_dir() / "full.png";
  write_png(p.string(), pattern(8, 8, false));
  const auto old_size = fs::file_size(p);
  struct rlimit old_lim;
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old_lim), 0);
  auto old_handler = signal(SIGXFSZ, SIG_IGN);
  struct rlimit lim = old_lim;
  lim.rlim_cur = 200;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &lim), 0);
  std::string msg;
  try {
    write_png(p.string(), pattern(200, 200, true));
  } catch (const ImageIoError& e) {
    msg = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old_lim);
  signal(SIGXFSZ, old_handler);
  EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("File too large"), std::string::npos) << msg;
  EXPECT_EQ(fs::file_size(p), old_size);
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
}

TEST(Png, ReadingGarbageIsAnError) {
  const fs::path p = temp_dir() / "garbage.png";
  FILE* f = fopen(p.c_str(), "wb");
  fputs("not a png at all", f);
  fclose(f);
  EXPECT_THROW(read_png(p.string()), ImageIoError);
  EXPECT_THROW(read_png((temp_dir() / "missing.png").string()), ImageIoError);
}
