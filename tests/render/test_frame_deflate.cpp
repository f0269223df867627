// frame_deflate (render/frame_deflate.h): zlib's inflate must give back every byte, for every shape
// of input the encoder has a branch for, and it must compress rendered-looking frames as well as
// zlib level 1 does on our frames (a broken match search still round-trips, only bigger).
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <random>

#include "render/frame_deflate.h"
#include "render/image.h"

using namespace ss;

namespace {

// PNG scanlines (filter byte 0, then the pixels) of w x h pixels of bpp bytes, from px(x, y, c).
template <class F>
std::vector<uint8_t> scanlines(int w, int h, int bpp, F px) {
  const size_t R = 1 + static_cast<size_t>(w) * bpp;
  std::vector<uint8_t> raw(R * h);
  for (int y = 0; y < h; ++y) {
    raw[R * y] = 0;
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < bpp; ++c) raw[R * y + 1 + static_cast<size_t>(x) * bpp + c] = px(x, y, c);
  }
  return raw;
}

void expect_round_trip(const std::vector<uint8_t>& raw, int w, int bpp, const std::string& what) {
  SCOPED_TRACE(what);
  const size_t R = 1 + static_cast<size_t>(w) * bpp;
  std::vector<uint8_t> z;
  frame_deflate(raw.data(), raw.size(), R, bpp, z);
  std::vector<uint8_t> back(raw.size() + 16);
  uLongf n = back.size();
  ASSERT_EQ(uncompress(back.data(), &n, z.data(), z.size()), Z_OK);
  ASSERT_EQ(n, raw.size());
  EXPECT_EQ(std::memcmp(back.data(), raw.data(), raw.size()), 0);
}

// A frame like ours: disks of a few colours, antialiased at their rims, on a flat background.
std::vector<uint8_t> disk_frame(int w, int h, int bpp, double r_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<int> col((w / 12 + 2) * (h / 12 + 2));
  for (int& c : col) c = static_cast<int>(rng() % 4);
  const uint8_t pal[4][3] = {{200, 195, 180}, {120, 110, 100}, {220, 40, 40}, {30, 30, 30}};
  return scanlines(w, h, bpp, [&](int x, int y, int c) -> uint8_t {
    if (c == 3) return 255;
    const int i = x / 12, j = y / 12;
    const double dx = x - (i * 12 + 6), dy = y - (j * 12 + 6);
    const double cover = std::clamp(r_px + 0.5 - std::sqrt(dx * dx + dy * dy), 0.0, 1.0);
    const uint8_t* p = pal[col[j * (w / 12 + 2) + i]];
    return static_cast<uint8_t>(std::lround(255 * (1 - cover) + p[c] * cover));
  });
}

}  // namespace

// The stream ends with the Adler-32 of the input, big-endian (RFC 1950).
TEST(FrameDeflate, StreamEndsWithTheAdler32OfTheInput) {
  auto trailer = [](const std::vector<uint8_t>& z) {
    const size_t k = z.size() - 4;
    return uint32_t{z[k]} << 24 | uint32_t{z[k + 1]} << 16 | uint32_t{z[k + 2]} << 8 | z[k + 3];
  };
  const std::string s = "Wikipedia";  // one "row" of 9 = 1 + 2 x 4 bytes, as far as the encoder knows
  std::vector<uint8_t> z;
  frame_deflate(reinterpret_cast<const uint8_t*>(s.data()), 9, 9, 4, z);
  EXPECT_EQ(trailer(z), 0x11E60398u);
  std::vector<uint8_t> ff(1000000, 0xff);  // many 5552-byte rounds of the modulo
  frame_deflate(ff.data(), ff.size(), 1000, 3, z);
  EXPECT_EQ(trailer(z), adler32(1, ff.data(), static_cast<uInt>(ff.size())));
}

TEST(FrameDeflate, EveryInputShapeRoundTrips) {
  std::mt19937 rng(11);
  for (int bpp : {3, 4}) {
    const std::string b = " bpp " + std::to_string(bpp);
    expect_round_trip(scanlines(1, 1, bpp, [](int, int, int) { return 0; }), 1, bpp, "1 x 1" + b);
    expect_round_trip(scanlines(1, 1, bpp, [](int, int, int c) { return 50 * c + 7; }), 1, bpp, "1 x 1 colour" + b);
    expect_round_trip(scanlines(2, 3, bpp, [&](int, int, int) { return rng(); }), 2, bpp, "2 x 3 noise" + b);
    expect_round_trip(scanlines(640, 480, bpp, [](int, int, int) { return 255; }), 640, bpp, "flat, several blocks" + b);
    expect_round_trip(scanlines(301, 257, bpp, [&](int, int, int) { return rng(); }), 301, bpp, "noise" + b);
    expect_round_trip(scanlines(333, 200, bpp, [](int x, int y, int c) { return (x / 7 + y / 5 + c) % 3 * 90; }), 333,
                      bpp, "stripes" + b);
    // byte values with a geometric distribution: Huffman depths beyond 15 bits without the limit
    expect_round_trip(scanlines(300, 300, bpp,
                                [&](int, int, int) {
                                  const uint32_t r = rng();
                                  return r ? __builtin_ctz(r) : 32;
                                }),
                      300, bpp, "skewed bytes" + b);
    expect_round_trip(disk_frame(777, 333, bpp, 4.6, 3), 777, bpp, "disks" + b);
  }
  // rows longer than deflate's 32 KiB window: no match one row up
  expect_round_trip(disk_frame(11000, 24, 3, 4.6, 5), 11000, 3, "rows of 33 001 bytes");
}

// Real frames of docs/img (a force-chain view, the heap view, a teaching frame): the three-place
// search must match what zlib level 1's hash chains find (measured 0.98-1.00x on these).
TEST(FrameDeflate, CompressesOurFramesAsWellAsZlibLevel1) {
  for (const char* name : {"render_forces.png", "gallery_fig1d_heap.png", "teaching_00540.png"}) {
    SCOPED_TRACE(name);
    const Image img = read_png(std::string(SANDSLIDER_SOURCE_DIR) + "/docs/img/" + name);
    const std::vector<uint8_t> raw = scanlines(img.width, img.height, 3, [&](int x, int y, int c) {
      return img.rgba[(static_cast<size_t>(y) * img.width + x) * 4 + c];
    });
    std::vector<uint8_t> z;
    frame_deflate(raw.data(), raw.size(), 1 + static_cast<size_t>(img.width) * 3, 3, z);
    std::vector<uint8_t> zz(compressBound(raw.size()));
    uLongf nz = zz.size();
    ASSERT_EQ(compress2(zz.data(), &nz, raw.data(), raw.size(), 1), Z_OK);
    EXPECT_LT(static_cast<double>(z.size()), 1.05 * static_cast<double>(nz));
  }
}

TEST(FrameDeflate, IsThePngDefaultAndKeepsTextChunks) {
  Image img(97, 41, {10, 20, 30, 255});
  for (int x = 0; x < 97; ++x) img.set(x, 20, {static_cast<uint8_t>(x), 200, 0, 255});
  img.set_text("scene", "frame_deflate");
  PngWriteOptions fd, zl;
  zl.frame_deflate = false;
  EXPECT_TRUE(fd.frame_deflate);
  const std::vector<uint8_t> a = encode_png(img, fd), b = encode_png(img, zl);
  EXPECT_NE(a, b);  // a different deflate stream...
  const std::string p = ::testing::TempDir() + "frame_deflate_default.png";
  write_png(p, img);
  const Image back = read_png(p);  // ...of the same pixels
  EXPECT_EQ(back.rgba, img.rgba);
  EXPECT_EQ(back.text_value("scene"), "frame_deflate");
  std::remove(p.c_str());
}
