// An 8-bit RGBA image (rows top-down) with PNG text metadata; PNG writing and reading via libpng.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace ss {

struct Rgba {
  uint8_t r = 0, g = 0, b = 0, a = 255;
  bool operator==(const Rgba&) const = default;
};

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4, row 0 at the top
  // PNG tEXt chunks, in order (key, value). render_frame fills scene, time_s, x_mm, version.
  std::vector<std::pair<std::string, std::string>> text;

  Image() = default;
  Image(int w, int h, Rgba fill = {0, 0, 0, 0});
  Rgba at(int x, int y) const {
    const uint8_t* p = &rgba[(static_cast<size_t>(y) * width + x) * 4];
    return {p[0], p[1], p[2], p[3]};
  }
  void set(int x, int y, Rgba c) {
    uint8_t* p = &rgba[(static_cast<size_t>(y) * width + x) * 4];
    p[0] = c.r; p[1] = c.g; p[2] = c.b; p[3] = c.a;
  }
  // The value of a text chunk, or "" if absent.
  std::string text_value(const std::string& key) const;
  void set_text(const std::string& key, const std::string& value);
};

// Thrown for any PNG I/O failure; what() names the path and the system error text.
struct ImageIoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct PngWriteOptions {
  // Our own encoder for rendered frames (render/frame_deflate.h: a greedy match at four places
  // only, one dynamic Huffman block per strip of rows), in one thread; the fields below are then
  // ignored. On the 38 PNGs of docs/img 0.95x the bytes of zlib level 1 for 0.45x its CPU, on the
  // 20 000-grain bench frame libdeflate level 2's size for 60 % of its CPU (docs/rendering.md,
  // "Speed"). false: zlib or libdeflate, as below (figures that want zlib level 9, A/B runs).
  bool frame_deflate = true;
  int zlib_level = 1;        // 0..9; 1 is ~3x faster than zlib's default 6, and on our frames
                             // (flat colours, no filter) no bigger
  bool drop_alpha = true;    // write RGB when every alpha is 255 (smaller, faster); all encoders
  // Deflate in this many threads (strips of rows, each its own deflate stream ended by a sync
  // flush, joined into one zlib stream as pigz does; libpng writes the chunks). 0 = the number of
  // cores (at most 4); 1 = one thread: libdeflate when it is installed (see below), else
  // libpng's own deflate.
  int threads = 0;
  // One-thread encodes with zlib_level >= 1 and no rle go through libdeflate (libdeflate.so.0,
  // loaded with dlopen) at level zlib_level + 1 when it is installed: at level 2 it gives zlib
  // level 1's size on our frames for ~20 % less CPU (docs/rendering.md, "Speed"). false: zlib.
  bool libdeflate = true;
  // Deflate strategy. false: zlib's default (string matching). true: Z_RLE (runs of one byte
  // only): on the 20 000-grain bench frame about 30 % less deflate time for 50 % larger files
  // (docs/rendering.md, "Speed"), but no faster on real frames, whose files it doubles. zlib only.
  bool rle = false;
};

// Encodes the image (and its text chunks) to PNG bytes in memory. The second form reuses out's
// memory (it is cleared first).
std::vector<uint8_t> encode_png(const Image& img, const PngWriteOptions& opt = {});
void encode_png(const Image& img, const PngWriteOptions& opt, std::vector<uint8_t>& out);

// Writes atomically: encodes, writes PATH.tmp, fsyncs it, renames it over PATH and fsyncs the
// directory. The encoded bytes go through a per-thread buffer that is kept between calls (fresh
// memory is expensive to touch, see OffscreenContext::read_rgba). On failure PATH is untouched, PATH.tmp is removed, and ImageIoError says
// "cannot write PNG 'PATH': <what> (<strerror>)".
void write_png(const std::string& path, const Image& img, const PngWriteOptions& opt = {});

// Writes PNG files (write_png: atomic, fsynced) on a thread of its own, so that encoding and
// writing frame k overlap rendering frame k+1. One frame at most waits in it: submit() swaps the
// caller's image with the buffer of a frame already written (so the caller renders the next
// frame into memory that is already allocated; no copy), after waiting while the frame before is
// still being written. A failed write is reported, as the ImageIoError that write_png threw, by
// the next submit() or by finish(); a frame submitted after a failure is still written.
// Files are complete or absent (write_png's atomicity); finish() returns when all are on disk.
class AsyncPngWriter {
 public:
  AsyncPngWriter();  // default options (frame_deflate, one thread): the overlap is the parallelism
  explicit AsyncPngWriter(const PngWriteOptions& opt);
  ~AsyncPngWriter();  // waits for the pending frame; an error not reported by then is dropped
  AsyncPngWriter(const AsyncPngWriter&) = delete;
  AsyncPngWriter& operator=(const AsyncPngWriter&) = delete;

  // Queues img for PATH; img gets back an earlier buffer (its pixels are undefined).
  void submit(const std::string& path, Image& img);
  // Waits until every submitted frame is written; throws the first unreported error.
  void finish();
  size_t frames_written() const;

 private:
  void loop();
  void throw_pending_error();  // with mu_ held
  PngWriteOptions opt_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  Image job_;           // the frame being written (or the last one written)
  std::string job_path_;
  bool has_job_ = false, busy_ = false, stop_ = false;
  size_t written_ = 0;
  std::exception_ptr error_;
  std::thread thread_;
};

// Reads any PNG into RGBA8 with its tEXt/zTXt/iTXt chunks. Throws ImageIoError.
Image read_png(const std::string& path);

}  // namespace ss
