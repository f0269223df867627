#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <filesystem>

#include "physics/io/atomic_file.h"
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
  struct Coder {
    int threads;
    bool libdeflate, rle, frame = false;
  };
  // frame_deflate (the default); 1 thread: libdeflate (if installed) or libpng's deflate; 2, 3:
  // zlib strips deflated in parallel
  for (const Coder c : {Coder{1, false, false, true}, Coder{1, true, false}, Coder{1, false, false}, Coder{1, false, true},
                        Coder{2, true, false}, Coder{3, true, false}, Coder{2, true, true}})
  for (bool alpha : {false, true}) {
    SCOPED_TRACE("threads " + std::to_string(c.threads) + (c.libdeflate ? " libdeflate" : "") + (c.rle ? " rle" : "") +
                 (c.frame ? " frame_deflate" : ""));
    Image img = pattern(37, 53, alpha);  // odd width: no row padding assumptions
    img.set_text("scene", "unit test");
    img.set_text("time_s", "0.125");
    img.set_text("x_mm", "12.5");
    img.set_text("version", SANDSLIDER_VERSION);
    const fs::path p = temp_dir() / (alpha ? "rgba.png" : "rgb.png");
    PngWriteOptions o;
    o.threads = c.threads;
    o.libdeflate = c.libdeflate;
    o.rle = c.rle;
    o.frame_deflate = c.frame;
    write_png(p.string(), img, o);
    EXPECT_FALSE(fs::exists(ss::atomic_temp_name(p.string())));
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

// The writer thread: every frame lands complete under its name, the caller gets a buffer back
// for the next frame, and a failed write is thrown by the next submit (or by finish) without
// losing the frames after it.
TEST(Png, AsyncWriterWritesEveryFrameAndReportsErrors) {
  const fs::path dir = temp_dir() / "async";
  fs::create_directories(dir);
  std::vector<Image> sent;
  {
    AsyncPngWriter w;
    Image buf;
    for (int f = 0; f < 5; ++f) {
      Image img = pattern(64 + f, 48, false);
      img.set_text("frame", std::to_string(f));
      sent.push_back(img);
      buf = img;
      w.submit((dir / ("f" + std::to_string(f) + ".png")).string(), buf);
      EXPECT_TRUE(buf.rgba.empty() || f > 0);  // an earlier frame's buffer, or empty at first
    }
    w.finish();
    EXPECT_EQ(w.frames_written(), 5u);
  }
  for (int f = 0; f < 5; ++f) {
    const fs::path p = dir / ("f" + std::to_string(f) + ".png");
    EXPECT_FALSE(fs::exists(ss::atomic_temp_name(p.string())));
    const Image back = read_png(p.string());
    EXPECT_EQ(back.width, 64 + f);
    EXPECT_EQ(back.rgba, sent[f].rgba);
    EXPECT_EQ(back.text_value("frame"), std::to_string(f));
  }

  AsyncPngWriter w;
  Image a = pattern(8, 8, false);
  w.submit("/nonexistent_dir_for_sandslider/a.png", a);
  Image b = pattern(8, 8, false);
  std::string msg;
  try {
    w.submit((dir / "after.png").string(), b);  // queued, then the earlier failure is thrown
    w.finish();                                  // (or here, if the first write was still running)
  } catch (const ImageIoError& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("/nonexistent_dir_for_sandslider/a.png"), std::string::npos) << msg;
  EXPECT_NO_THROW(w.finish());  // reported once
  EXPECT_TRUE(fs::exists(dir / "after.png"));
  EXPECT_EQ(w.frames_written(), 1u);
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
  EXPECT_FALSE(fs::exists(ss::atomic_temp_name(p.string())));
}

TEST(Png, ReadingGarbageIsAnError) {
  const fs::path p = temp_dir() / "garbage.png";
  FILE* f = fopen(p.c_str(), "wb");
  fputs("not a png at all", f);
  fclose(f);
  EXPECT_THROW(read_png(p.string()), ImageIoError);
  EXPECT_THROW(read_png((temp_dir() / "missing.png").string()), ImageIoError);
}
