#include "render/image.h"

#include <dlfcn.h>
#include <png.h>
#include <zlib.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <thread>

#include "physics/io/atomic_file.h"
#include "render/frame_deflate.h"

namespace ss {

Image::Image(int w, int h, Rgba fill) : width(w), height(h), rgba(static_cast<size_t>(w) * h * 4) {
  for (size_t i = 0; i < rgba.size(); i += 4) {
    rgba[i] = fill.r; rgba[i + 1] = fill.g; rgba[i + 2] = fill.b; rgba[i + 3] = fill.a;
  }
}

std::string Image::text_value(const std::string& key) const {
  for (const auto& [k, v] : text)
    if (k == key) return v;
  return {};
}

void Image::set_text(const std::string& key, const std::string& value) {
  for (auto& [k, v] : text)
    if (k == key) { v = value; return; }
  text.emplace_back(key, value);
}

namespace {

struct PngErr {
  std::string message;
};

void png_error_fn(png_structp png, png_const_charp msg) {
  auto* e = static_cast<PngErr*>(png_get_error_ptr(png));
  if (e) e->message = msg ? msg : "libpng error";
  png_longjmp(png, 1);
}
void png_warning_fn(png_structp, png_const_charp) {}

void png_mem_write(png_structp png, png_bytep data, png_size_t len) {
  auto* out = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + len);
}
void png_mem_flush(png_structp) {}

std::string sys_error(int err) { return std::strerror(err); }

}  // namespace

namespace {

// The libpng calls live in functions whose only locals are plain values, so that longjmp from
// libpng's error handler skips no destructor (and -Wclobbered has nothing to warn about).
bool encode_core(png_structp png, png_infop info, const Image* img, bool opaque, int level, int strategy,
                 std::vector<uint8_t>* out, std::vector<png_text>* texts, std::vector<uint8_t>* row) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_write_fn(png, out, png_mem_write, png_mem_flush);
  png_set_IHDR(png, info, img->width, img->height, 8, opaque ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGBA,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, level);
  png_set_compression_strategy(png, strategy);
  // No filter at fast levels: our frames are flat colours, which deflate matches better
  // unfiltered; the adaptive choice over all five filters costs about twice the time.
  png_set_filter(png, PNG_FILTER_TYPE_BASE, level <= 3 ? PNG_FILTER_NONE : PNG_ALL_FILTERS);
  if (!texts->empty()) png_set_text(png, info, texts->data(), static_cast<int>(texts->size()));
  png_write_info(png, info);
  for (int y = 0; y < img->height; ++y) {
    const uint8_t* src = &img->rgba[static_cast<size_t>(y) * img->width * 4];
    if (opaque) {
      uint8_t* d = row->data();
      for (int x = 0; x < img->width; ++x) {
        d[3 * x] = src[4 * x]; d[3 * x + 1] = src[4 * x + 1]; d[3 * x + 2] = src[4 * x + 2];
      }
      png_write_row(png, d);
    } else {
      png_write_row(png, const_cast<uint8_t*>(src));
    }
  }
  png_write_end(png, nullptr);
  return true;
}

}  // namespace

namespace {

// zlib, for the parallel path. sandslider_render links libpng only (which itself uses libz.so.1),
// so zlib's entry points are taken from the already loaded libz.so.1 with dlopen; if that fails
// the single-threaded libpng path is used.
struct ZlibApi {
  decltype(&::deflateInit2_) init2 = nullptr;
  decltype(&::deflate) deflate = nullptr;
  decltype(&::deflateEnd) end = nullptr;
  decltype(&::deflateBound) bound = nullptr;
  decltype(&::adler32) adler = nullptr;
  decltype(&::adler32_combine) adler_combine = nullptr;
  bool ok = false;
  static const ZlibApi& get() {
    static const ZlibApi api = [] {
      ZlibApi a;
      void* h = dlopen("libz.so.1", RTLD_NOW | RTLD_LOCAL);
      if (!h) return a;
      a.init2 = reinterpret_cast<decltype(a.init2)>(dlsym(h, "deflateInit2_"));
      a.deflate = reinterpret_cast<decltype(a.deflate)>(dlsym(h, "deflate"));
      a.end = reinterpret_cast<decltype(a.end)>(dlsym(h, "deflateEnd"));
      a.bound = reinterpret_cast<decltype(a.bound)>(dlsym(h, "deflateBound"));
      a.adler = reinterpret_cast<decltype(a.adler)>(dlsym(h, "adler32"));
      a.adler_combine = reinterpret_cast<decltype(a.adler_combine)>(dlsym(h, "adler32_combine"));
      a.ok = a.init2 && a.deflate && a.end && a.bound && a.adler && a.adler_combine;
      return a;
    }();
    return api;
  }
};

// libdeflate (libdeflate.so.0, Debian's libdeflate0), taken the same way when it is installed:
// one-shot whole-buffer compression, about 20 % less CPU than zlib level 1 at the same size on our
// frames (its level 2 against zlib's 1; docs/rendering.md, "Speed"), but one thread only (its streams cannot be joined
// as the strips below are). Used for single-threaded encodes; absent, zlib is used.
struct LibdeflateApi {
  void* (*alloc)(int) = nullptr;
  size_t (*zlib_compress)(void*, const void*, size_t, void*, size_t) = nullptr;
  size_t (*zlib_bound)(void*, size_t) = nullptr;
  void (*free)(void*) = nullptr;
  bool ok = false;
  static const LibdeflateApi& get() {
    static const LibdeflateApi api = [] {
      LibdeflateApi a;
      if (std::getenv("SANDSLIDER_NO_LIBDEFLATE")) return a;  // A/B and tests of the zlib path
      void* h = dlopen("libdeflate.so.0", RTLD_NOW | RTLD_LOCAL);
      if (!h) return a;
      a.alloc = reinterpret_cast<decltype(a.alloc)>(dlsym(h, "libdeflate_alloc_compressor"));
      a.zlib_compress = reinterpret_cast<decltype(a.zlib_compress)>(dlsym(h, "libdeflate_zlib_compress"));
      a.zlib_bound = reinterpret_cast<decltype(a.zlib_bound)>(dlsym(h, "libdeflate_zlib_compress_bound"));
      a.free = reinterpret_cast<decltype(a.free)>(dlsym(h, "libdeflate_free_compressor"));
      a.ok = a.alloc && a.zlib_compress && a.zlib_bound && a.free;
      return a;
    }();
    return api;
  }
};

// One compressor per thread and level, kept (allocating one touches fresh memory).
struct LibdeflateCompressor {
  void* c = nullptr;
  int level = -1;
  ~LibdeflateCompressor() {
    if (c) LibdeflateApi::get().free(c);
  }
  void* get(int lv) {
    const LibdeflateApi& ld = LibdeflateApi::get();
    if (c && level == lv) return c;
    if (c) ld.free(c);
    c = ld.alloc(lv);
    level = c ? lv : -1;
    return c;
  }
};

struct Strip {
  const uint8_t* in = nullptr;
  size_t n = 0;
  bool last = false;
  std::vector<uint8_t> out;
  uLong adler = 1;
  bool ok = false;
};

void deflate_strip(const ZlibApi& z, int level, int strategy, Strip& s) {
  z_stream st{};
  if (z.init2(&st, level, Z_DEFLATED, -15, 8, strategy, ZLIB_VERSION, static_cast<int>(sizeof(z_stream))) != Z_OK) return;
  s.out.resize(z.bound(&st, static_cast<uLong>(s.n)) + 64);
  st.next_in = const_cast<Bytef*>(s.in);
  st.avail_in = static_cast<uInt>(s.n);
  st.next_out = s.out.data();
  st.avail_out = static_cast<uInt>(s.out.size());
  const int r = z.deflate(&st, s.last ? Z_FINISH : Z_SYNC_FLUSH);
  s.ok = s.last ? r == Z_STREAM_END : (r == Z_OK && st.avail_in == 0);
  s.out.resize(st.total_out);
  z.end(&st);
  s.adler = z.adler(1, s.in, static_cast<uInt>(s.n));
}

bool write_chunks_core(png_structp png, png_infop info, const Image* img, bool opaque, std::vector<uint8_t>* out,
                       std::vector<png_text>* texts, const std::vector<uint8_t>* idat) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_write_fn(png, out, png_mem_write, png_mem_flush);
  png_set_IHDR(png, info, img->width, img->height, 8, opaque ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGBA,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (!texts->empty()) png_set_text(png, info, texts->data(), static_cast<int>(texts->size()));
  png_write_info(png, info);
  static const png_byte kIdat[5] = {'I', 'D', 'A', 'T', 0}, kIend[5] = {'I', 'E', 'N', 'D', 0};
  const size_t max_chunk = size_t(1) << 30;
  for (size_t off = 0; off < idat->size(); off += max_chunk)
    png_write_chunk(png, kIdat, idat->data() + off, std::min(max_chunk, idat->size() - off));
  png_write_chunk(png, kIend, nullptr, 0);
  return true;
}

}  // namespace

std::vector<uint8_t> encode_png(const Image& img, const PngWriteOptions& opt) {
  std::vector<uint8_t> out;
  encode_png(img, opt, out);
  return out;
}

void encode_png(const Image& img, const PngWriteOptions& opt, std::vector<uint8_t>& out) {
  out.clear();
  if (img.width <= 0 || img.height <= 0 ||
      img.rgba.size() != static_cast<size_t>(img.width) * img.height * 4)
    throw ImageIoError("cannot encode PNG: image is empty or its buffer has the wrong size");
  bool opaque = opt.drop_alpha;
  if (opaque)
    for (size_t i = 3; i < img.rgba.size(); i += 4)
      if (img.rgba[i] != 255) { opaque = false; break; }
  if (out.capacity() < img.rgba.size() / 2) out.reserve(img.rgba.size() / 2);
  std::vector<png_text> texts(img.text.size());
  for (size_t i = 0; i < img.text.size(); ++i) {
    texts[i].compression = PNG_TEXT_COMPRESSION_NONE;
    texts[i].key = const_cast<char*>(img.text[i].first.c_str());
    texts[i].text = const_cast<char*>(img.text[i].second.c_str());
    texts[i].text_length = img.text[i].second.size();
  }
  int threads = opt.threads > 0 ? opt.threads : static_cast<int>(std::min(4u, std::max(1u, std::thread::hardware_concurrency())));
  threads = std::min(threads, std::max(1, img.height / 16));
  const ZlibApi& z = ZlibApi::get();
  const int level = std::clamp(opt.zlib_level, 0, 9);
  const int strategy = opt.rle ? Z_RLE : Z_DEFAULT_STRATEGY;

  PngErr err;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, png_error_fn, png_warning_fn);
  if (!png) throw ImageIoError("cannot encode PNG: png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw ImageIoError("cannot encode PNG: png_create_info_struct failed");
  }
  bool ok;
  const LibdeflateApi& ld = LibdeflateApi::get();
  const bool use_libdeflate = !opt.frame_deflate && threads == 1 && opt.libdeflate && !opt.rle && level >= 1 && ld.ok;
  if (opt.frame_deflate || (threads > 1 && z.ok) || use_libdeflate) {
    // Filter type 0 (none) on every row: the frames are flat colours, which deflate matches
    // better unfiltered (3.3 MB against 4.1 MB with SUB for the 20 000-grain bench frame).
    const int bpp = opaque ? 3 : 4;
    const size_t row_bytes = 1 + static_cast<size_t>(img.width) * bpp;
    thread_local std::vector<uint8_t> raw;
    raw.resize(row_bytes * img.height);
    for (int y = 0; y < img.height; ++y) {
      uint8_t* d = &raw[row_bytes * y];
      const uint8_t* src = &img.rgba[static_cast<size_t>(y) * img.width * 4];
      *d++ = 0;
      if (opaque) {
        for (int x = 0; x < img.width; ++x) {
          d[3 * x] = src[4 * x]; d[3 * x + 1] = src[4 * x + 1]; d[3 * x + 2] = src[4 * x + 2];
        }
      } else {
        std::memcpy(d, src, static_cast<size_t>(img.width) * 4);
      }
    }
    if (opt.frame_deflate || use_libdeflate) {  // one-thread encoders of the whole buffer
      thread_local std::vector<uint8_t> zbuf;
      if (opt.frame_deflate) {
        frame_deflate(raw.data(), raw.size(), row_bytes, bpp, zbuf);
      } else {
        thread_local LibdeflateCompressor comp;
        void* c = comp.get(std::min(level + 1, 12));
        size_t n = 0;
        if (c) {
          zbuf.resize(ld.zlib_bound(c, raw.size()));
          n = ld.zlib_compress(c, raw.data(), raw.size(), zbuf.data(), zbuf.size());
        }
        if (n == 0) {
          png_destroy_write_struct(&png, &info);
          throw ImageIoError("cannot encode PNG: libdeflate failed");
        }
        zbuf.resize(n);
      }
      ok = write_chunks_core(png, info, &img, opaque, &out, &texts, &zbuf);
      png_destroy_write_struct(&png, &info);
      if (!ok) throw ImageIoError("cannot encode PNG: " + err.message);
      return;
    }
    thread_local std::vector<Strip> strips;
    strips.resize(threads);
    for (int k = 0; k < threads; ++k) {
      const int y0 = img.height * k / threads, y1 = img.height * (k + 1) / threads;
      strips[k].in = &raw[row_bytes * y0];
      strips[k].n = row_bytes * (y1 - y0);
      strips[k].last = k == threads - 1;
      strips[k].ok = false;
    }
    std::vector<std::thread> pool;
    for (int k = 1; k < threads; ++k) pool.emplace_back(deflate_strip, std::cref(z), level, strategy, std::ref(strips[k]));
    deflate_strip(z, level, strategy, strips[0]);
    for (auto& t : pool) t.join();
    thread_local std::vector<uint8_t> idat;
    idat.clear();
    idat.push_back(0x78);  // zlib header: deflate, 32 KiB window, check bits
    idat.push_back(0x01);
    uLong adler = 1;
    bool strips_ok = true;
    for (auto& s : strips) {
      strips_ok = strips_ok && s.ok;
      idat.insert(idat.end(), s.out.begin(), s.out.end());
      adler = z.adler_combine(adler, s.adler, static_cast<z_off_t>(s.n));
    }
    for (int b = 3; b >= 0; --b) idat.push_back(static_cast<uint8_t>(adler >> (8 * b)));
    if (!strips_ok) {
      png_destroy_write_struct(&png, &info);
      throw ImageIoError("cannot encode PNG: deflate failed");
    }
    ok = write_chunks_core(png, info, &img, opaque, &out, &texts, &idat);
  } else {
    std::vector<uint8_t> row(opaque ? static_cast<size_t>(img.width) * 3 : 0);
    ok = encode_core(png, info, &img, opaque, level, strategy, &out, &texts, &row);
  }
  png_destroy_write_struct(&png, &info);
  if (!ok) throw ImageIoError("cannot encode PNG: " + err.message);
}

void write_png(const std::string& path, const Image& img, const PngWriteOptions& opt) {
  auto fail = [&](const std::string& what, int e) -> void {
    throw ImageIoError("cannot write PNG '" + path + "': " + what + " (" + sys_error(e) + ")");
  };
  thread_local std::vector<uint8_t> bytes;
  try {
    encode_png(img, opt, bytes);
  } catch (const ImageIoError& e) {
    throw ImageIoError("cannot write PNG '" + path + "': " + e.what());
  }
  try {
    ss::write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  } catch (const ss::AtomicWriteError& e) {
    // the temporary file (PATH.tmp.<pid>) is gone by now: the message names the stage only
    switch (e.stage) {
      case ss::AtomicWriteError::Create: fail("cannot create a temporary file beside it", e.err); break;
      case ss::AtomicWriteError::Write:
        fail("write failed after " + std::to_string(e.written) + " of " + std::to_string(e.total) + " bytes", e.err);
        break;
      case ss::AtomicWriteError::Fsync: fail("fsync failed", e.err); break;
      case ss::AtomicWriteError::Close: fail("close failed", e.err); break;
      case ss::AtomicWriteError::Rename: fail("rename over it failed", e.err); break;
    }
  }
}

AsyncPngWriter::AsyncPngWriter() : AsyncPngWriter(PngWriteOptions{}) {}
AsyncPngWriter::AsyncPngWriter(const PngWriteOptions& opt) : opt_(opt), thread_([this] { loop(); }) {}

AsyncPngWriter::~AsyncPngWriter() {
  {
    std::unique_lock<std::mutex> lk(mu_);
    cv_.wait(lk, [&] { return !has_job_ && !busy_; });
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void AsyncPngWriter::loop() {
  std::unique_lock<std::mutex> lk(mu_);
  for (;;) {
    cv_.wait(lk, [&] { return has_job_ || stop_; });
    if (!has_job_) return;  // stop_ and nothing left
    has_job_ = false;
    busy_ = true;
    lk.unlock();
    std::exception_ptr e;
    try {
      write_png(job_path_, job_, opt_);
    } catch (...) {
      e = std::current_exception();
    }
    lk.lock();
    busy_ = false;
    if (e) {
      if (!error_) error_ = e;
    } else {
      ++written_;
    }
    cv_.notify_all();
  }
}

void AsyncPngWriter::throw_pending_error() {
  if (!error_) return;
  std::exception_ptr e = error_;
  error_ = nullptr;
  std::rethrow_exception(e);
}

void AsyncPngWriter::submit(const std::string& path, Image& img) {
  std::unique_lock<std::mutex> lk(mu_);
  cv_.wait(lk, [&] { return !has_job_ && !busy_; });
  std::swap(job_, img);
  job_path_ = path;
  has_job_ = true;
  cv_.notify_all();
  throw_pending_error();  // an earlier frame's failure; this frame is queued all the same
}

void AsyncPngWriter::finish() {
  std::unique_lock<std::mutex> lk(mu_);
  cv_.wait(lk, [&] { return !has_job_ && !busy_; });
  throw_pending_error();
}

size_t AsyncPngWriter::frames_written() const {
  std::lock_guard<std::mutex> lk(mu_);
  return written_;
}

namespace {

bool read_core(png_structp png, png_infop info, FILE* f, Image* img, std::vector<png_bytep>* rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, f);
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  const int ct = png_get_color_type(png, info), bd = png_get_bit_depth(png, info);
  if (bd == 16) png_set_strip_16(png);
  if (ct == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (ct == PNG_COLOR_TYPE_GRAY && bd < 8) png_set_expand_gray_1_2_4_to_8(png);
  const bool trns = png_get_valid(png, info, PNG_INFO_tRNS) != 0;
  if (trns) png_set_tRNS_to_alpha(png);
  if (ct == PNG_COLOR_TYPE_GRAY || ct == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  if (!(ct & PNG_COLOR_MASK_ALPHA) && !trns) png_set_filler(png, 0xFF, PNG_FILLER_AFTER);
  png_read_update_info(png, info);
  if (w > 65536 || h > 65536) png_error(png, "image too large");
  img->width = static_cast<int>(w);
  img->height = static_cast<int>(h);
  img->rgba.resize(static_cast<size_t>(w) * h * 4);
  rows->resize(h);
  for (png_uint_32 y = 0; y < h; ++y) (*rows)[y] = &img->rgba[static_cast<size_t>(y) * w * 4];
  png_read_image(png, rows->data());
  png_read_end(png, info);
  png_textp texts = nullptr;
  const int n = png_get_text(png, info, &texts, nullptr);
  for (int i = 0; i < n; ++i)
    img->text.emplace_back(texts[i].key, std::string(texts[i].text, texts[i].text_length));
  return true;
}

}  // namespace

Image read_png(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw ImageIoError("cannot read PNG '" + path + "': " + sys_error(errno));
  std::unique_ptr<FILE, int (*)(FILE*)> guard(f, std::fclose);
  uint8_t sig[8];
  if (std::fread(sig, 1, 8, f) != 8 || png_sig_cmp(sig, 0, 8) != 0)
    throw ImageIoError("cannot read PNG '" + path + "': not a PNG file");
  PngErr err;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, png_error_fn, png_warning_fn);
  if (!png) throw ImageIoError("cannot read PNG '" + path + "': png_create_read_struct failed");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw ImageIoError("cannot read PNG '" + path + "': png_create_info_struct failed");
  }
  Image img;
  std::vector<png_bytep> rows;
  const bool ok = read_core(png, info, f, &img, &rows);
  png_destroy_read_struct(&png, &info, nullptr);
  if (!ok) throw ImageIoError("cannot read PNG '" + path + "': " + err.message);
  return img;
}

}  // namespace ss
