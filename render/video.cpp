#include "render/video.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <mutex>
#include <vector>

namespace ss {

namespace {

std::string av_error_text(int err) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  if (av_strerror(err, buf, sizeof buf) < 0) std::snprintf(buf, sizeof buf, "libav error %d", err);
  return buf;
}

// SANDSLIDER_AV_LOG unset: errors only. Set: a level name or number, else libav's default.
void init_av_log() {
  static std::once_flag once;
  std::call_once(once, [] {
    const char* env = std::getenv("SANDSLIDER_AV_LOG");
    if (!env) {
      av_log_set_level(AV_LOG_ERROR);
      return;
    }
    static const struct { const char* name; int level; } names[] = {
        {"quiet", AV_LOG_QUIET},     {"panic", AV_LOG_PANIC}, {"fatal", AV_LOG_FATAL},
        {"error", AV_LOG_ERROR},     {"warning", AV_LOG_WARNING}, {"info", AV_LOG_INFO},
        {"verbose", AV_LOG_VERBOSE}, {"debug", AV_LOG_DEBUG}, {"trace", AV_LOG_TRACE}};
    for (const auto& n : names)
      if (std::strcmp(env, n.name) == 0) { av_log_set_level(n.level); return; }
    char* end = nullptr;
    long v = std::strtol(env, &end, 10);
    if (end != env && *end == '\0') av_log_set_level(static_cast<int>(v));
    // anything else: keep libav's default (AV_LOG_INFO)
  });
}

bool supports_yuv420p(const AVCodec* c) {
  if (!c->pix_fmts) return true;  // unknown: let avcodec_open2 decide
  for (const AVPixelFormat* p = c->pix_fmts; *p != AV_PIX_FMT_NONE; ++p)
    if (*p == AV_PIX_FMT_YUV420P) return true;
  return false;
}

}  // namespace

struct VideoWriter::Impl {
  std::string path, tmp, encoder;
  int width = 0, height = 0;
  AVRational rate{0, 1};
  VideoOptions opt;
  int uncaught_at_birth = 0;

  AVFormatContext* fmt = nullptr;
  AVCodecContext* enc = nullptr;
  AVStream* st = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* pkt = nullptr;
  SwsContext* sws = nullptr;
  bool tmp_exists = false;    // PATH.tmp.mp4 was created and not yet renamed
  bool header_written = false;
  bool finished = false;
  bool dead = false;          // an error happened or abort(): no more writes
  int64_t n_frames = 0;

  ~Impl() { release(); }

  [[noreturn]] void fail(const std::string& what, const std::string& why) {
    discard();
    throw VideoError("cannot write video '" + path + "': " + what + (why.empty() ? "" : " (" + why + ")"));
  }
  [[noreturn]] void fail_av(const std::string& what, int err) { fail(what, av_error_text(err)); }
  [[noreturn]] void fail_errno(const std::string& what, int e) { fail(what, std::strerror(e)); }

  void release() noexcept {
    sws_freeContext(sws);
    sws = nullptr;
    av_frame_free(&frame);
    av_packet_free(&pkt);
    avcodec_free_context(&enc);
    if (fmt) {
      if (fmt->pb) avio_closep(&fmt->pb);
      avformat_free_context(fmt);
      fmt = nullptr;
    }
  }
  // Frees everything and removes the temporary file; PATH is never touched.
  void discard() noexcept {
    dead = true;
    release();
    if (tmp_exists) ::unlink(tmp.c_str());
    tmp_exists = false;
  }

  void open_encoder() {
    // Candidates: the requested name, libx264, then every other H.264 encoder.
    std::vector<const AVCodec*> cands;
    auto push = [&](const AVCodec* c) {
      if (!c) return;
      for (const AVCodec* o : cands)
        if (o == c) return;
      cands.push_back(c);
    };
    if (!opt.codec.empty()) {
      const AVCodec* c = avcodec_find_encoder_by_name(opt.codec.c_str());
      if (c && c->id != AV_CODEC_ID_H264)
        fail("encoder '" + opt.codec + "' is not an H.264 encoder", "");
      push(c);
    }
    push(avcodec_find_encoder_by_name("libx264"));
    void* it = nullptr;
    while (const AVCodec* c = av_codec_iterate(&it))
      if (av_codec_is_encoder(c) && c->id == AV_CODEC_ID_H264) push(c);

    std::string tried;
    for (const AVCodec* c : cands) {
      if (!supports_yuv420p(c)) {
        tried += std::string(tried.empty() ? "" : "; ") + c->name + ": no yuv420p";
        continue;
      }
      AVCodecContext* ctx = avcodec_alloc_context3(c);
      if (!ctx) fail("cannot allocate the encoder context", av_error_text(AVERROR(ENOMEM)));
      ctx->width = width;
      ctx->height = height;
      ctx->pix_fmt = AV_PIX_FMT_YUV420P;
      ctx->time_base = av_inv_q(rate);
      ctx->framerate = rate;
      ctx->sample_aspect_ratio = AVRational{1, 1};
      ctx->gop_size = std::max(1, static_cast<int>(std::lround(opt.keyframe_interval_s * av_q2d(rate))));
      ctx->thread_count = opt.threads;
      ctx->color_range = AVCOL_RANGE_MPEG;
      ctx->colorspace = AVCOL_SPC_BT709;
      ctx->color_primaries = AVCOL_PRI_BT709;
      ctx->color_trc = AVCOL_TRC_BT709;
      if (fmt->oformat->flags & AVFMT_GLOBALHEADER) ctx->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
      AVDictionary* d = nullptr;
      const bool x264 = std::strcmp(c->name, "libx264") == 0;
      if (x264) {
        av_dict_set(&d, "preset", opt.preset.c_str(), 0);
        if (opt.bitrate_bps > 0) ctx->bit_rate = opt.bitrate_bps;
        else av_dict_set_int(&d, "crf", opt.crf, 0);
      } else {
        ctx->bit_rate = opt.bitrate_bps > 0
                            ? opt.bitrate_bps
                            : static_cast<int64_t>(0.1 * width * height * av_q2d(rate));
      }
      int r = avcodec_open2(ctx, c, &d);
      av_dict_free(&d);
      if (r >= 0) {
        enc = ctx;
        encoder = c->name;
        return;
      }
      tried += std::string(tried.empty() ? "" : "; ") + c->name + ": " + av_error_text(r);
      avcodec_free_context(&ctx);
      // An explicitly requested libx264 that fails to open is a configuration error (bad
      // preset, ...), not a missing encoder: report it rather than silently degrading.
      if (x264) fail("cannot open encoder libx264 (preset '" + opt.preset + "', crf " + std::to_string(opt.crf) + ")", av_error_text(r));
    }
    fail("no usable H.264 encoder", tried.empty() ? "libavcodec has none" : tried);
  }

  void write_packets() {
    for (;;) {
      int r = avcodec_receive_packet(enc, pkt);
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      if (r < 0) fail_av("encoding failed", r);
      av_packet_rescale_ts(pkt, enc->time_base, st->time_base);
      pkt->stream_index = st->index;
      r = av_interleaved_write_frame(fmt, pkt);  // takes the packet's reference
      if (r < 0) fail_av("writing '" + tmp + "' failed", r);
      if (fmt->pb && fmt->pb->error < 0) fail_av("writing '" + tmp + "' failed", fmt->pb->error);
    }
  }
};

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps, VideoOptions opt)
    : impl_(std::make_unique<Impl>()) {
  init_av_log();
  Impl& m = *impl_;
  m.path = path;
  m.tmp = path + ".tmp.mp4";
  m.width = width;
  m.height = height;
  m.opt = std::move(opt);
  m.uncaught_at_birth = std::uncaught_exceptions();
  m.dead = true;  // until fully open

  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  if (width <= 0 || height <= 0) m.fail("invalid frame size " + size, "");
  if (width % 2 != 0 || height % 2 != 0)
    m.fail("frame size " + size + " is odd; H.264 yuv420p needs an even width and height (render at an even size)", "");
  if (!(fps > 0) || !std::isfinite(fps) || fps > 1000)
    m.fail("invalid frame rate " + std::to_string(fps) + " (must be in (0, 1000])", "");
  m.rate = av_d2q(fps, 100000);
  if (m.rate.num <= 0 || m.rate.den <= 0) m.fail("invalid frame rate " + std::to_string(fps), "");
  if (m.opt.bitrate_bps < 0) m.fail("negative bitrate", "");
  if (m.opt.bitrate_bps == 0 && (m.opt.crf < 0 || m.opt.crf > 51))
    m.fail("crf " + std::to_string(m.opt.crf) + " out of range 0..51", "");
  if (!(m.opt.keyframe_interval_s > 0)) m.fail("keyframe_interval_s must be > 0", "");
  if (m.opt.threads < 0) m.fail("threads must be >= 0", "");

  int r = avformat_alloc_output_context2(&m.fmt, nullptr, "mp4", m.tmp.c_str());
  if (r < 0 || !m.fmt) m.fail_av("cannot create the MP4 muxer", r < 0 ? r : AVERROR(ENOMEM));
  m.open_encoder();

  m.st = avformat_new_stream(m.fmt, nullptr);
  if (!m.st) m.fail_av("cannot create the video stream", AVERROR(ENOMEM));
  m.st->time_base = m.enc->time_base;  // a hint; the muxer may choose a finer one
  m.st->avg_frame_rate = m.rate;
  m.st->r_frame_rate = m.rate;
  m.st->sample_aspect_ratio = m.enc->sample_aspect_ratio;
  r = avcodec_parameters_from_context(m.st->codecpar, m.enc);
  if (r < 0) m.fail_av("cannot copy the encoder parameters", r);

  r = avio_open(&m.fmt->pb, m.tmp.c_str(), AVIO_FLAG_WRITE);
  if (r < 0) m.fail_av("cannot create '" + m.tmp + "'", r);
  m.tmp_exists = true;

  AVDictionary* mux_opts = nullptr;
  av_dict_set(&mux_opts, "movflags", "+faststart", 0);
  r = avformat_write_header(m.fmt, &mux_opts);
  av_dict_free(&mux_opts);
  if (r < 0) m.fail_av("cannot write the MP4 header to '" + m.tmp + "'", r);
  m.header_written = true;

  m.frame = av_frame_alloc();
  m.pkt = av_packet_alloc();
  if (!m.frame || !m.pkt) m.fail_av("cannot allocate frame/packet", AVERROR(ENOMEM));
  m.frame->format = AV_PIX_FMT_YUV420P;
  m.frame->width = width;
  m.frame->height = height;
  m.frame->color_range = AVCOL_RANGE_MPEG;
  m.frame->colorspace = AVCOL_SPC_BT709;
  m.frame->color_primaries = AVCOL_PRI_BT709;
  m.frame->color_trc = AVCOL_TRC_BT709;
  r = av_frame_get_buffer(m.frame, 0);
  if (r < 0) m.fail_av("cannot allocate the frame buffer", r);

  m.sws = sws_getContext(width, height, AV_PIX_FMT_RGBA, width, height, AV_PIX_FMT_YUV420P,
                         SWS_BICUBIC | SWS_ACCURATE_RND, nullptr, nullptr, nullptr);
  if (!m.sws) m.fail("cannot create the RGBA -> yuv420p converter (libswscale)", "");
  // RGB is full range; YUV limited range, BT.709 matrix both ways (matches the stream tags).
  const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
  sws_setColorspaceDetails(m.sws, bt709, 1, bt709, 0, 0, 1 << 16, 1 << 16);
  m.dead = false;
}

VideoWriter::~VideoWriter() {
  if (!impl_) return;
  if (std::uncaught_exceptions() > impl_->uncaught_at_birth) {
    impl_->discard();
    return;
  }
  try {
    finish();
  } catch (...) {
    // finish() already removed the temporary file; a destructor must not throw.
  }
}

VideoWriter::VideoWriter(VideoWriter&&) noexcept = default;
VideoWriter& VideoWriter::operator=(VideoWriter&& o) noexcept {
  if (this != &o) {
    if (impl_) {
      try { finish(); } catch (...) {}
    }
    impl_ = std::move(o.impl_);
  }
  return *this;
}

void VideoWriter::add(const Image& img) {
  if (!impl_) throw VideoError("VideoWriter::add on a moved-from writer");
  Impl& m = *impl_;
  if (m.finished) throw VideoError("cannot write video '" + m.path + "': add() after finish()");
  if (m.dead) throw VideoError("cannot write video '" + m.path + "': the writer failed earlier or was aborted");
  if (img.width != m.width || img.height != m.height ||
      img.rgba.size() != static_cast<size_t>(m.width) * m.height * 4)
    m.fail("frame " + std::to_string(m.n_frames) + " is " + std::to_string(img.width) + "x" +
               std::to_string(img.height) + ", the video is " + std::to_string(m.width) + "x" +
               std::to_string(m.height),
           "");
  int r = av_frame_make_writable(m.frame);  // the encoder may still reference the last buffer
  if (r < 0) m.fail_av("cannot make the frame writable", r);
  const uint8_t* src[4] = {img.rgba.data(), nullptr, nullptr, nullptr};
  const int src_stride[4] = {m.width * 4, 0, 0, 0};
  sws_scale(m.sws, src, src_stride, 0, m.height, m.frame->data, m.frame->linesize);
  m.frame->pts = m.n_frames;
  r = avcodec_send_frame(m.enc, m.frame);
  if (r < 0) m.fail_av("encoding frame " + std::to_string(m.n_frames) + " failed", r);
  ++m.n_frames;
  m.write_packets();
}

void VideoWriter::finish() {
  if (!impl_) return;
  Impl& m = *impl_;
  if (m.finished) return;
  if (m.dead) throw VideoError("cannot write video '" + m.path + "': the writer failed earlier or was aborted");
  if (m.n_frames == 0) m.fail("no frame was added", "");

  int r = avcodec_send_frame(m.enc, nullptr);  // drain: no frame is left in the encoder
  if (r < 0 && r != AVERROR_EOF) m.fail_av("flushing the encoder failed", r);
  m.write_packets();
  r = av_write_trailer(m.fmt);
  if (r < 0) m.fail_av("writing the MP4 trailer to '" + m.tmp + "' failed", r);
  if (m.fmt->pb->error < 0) m.fail_av("writing '" + m.tmp + "' failed", m.fmt->pb->error);
  r = avio_closep(&m.fmt->pb);  // flushes: a late write error (full disk) shows up here
  if (r < 0) m.fail_av("closing '" + m.tmp + "' failed", r);

  // fsync the data, then rename into place, then make the rename durable.
  int fd = ::open(m.tmp.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) m.fail_errno("reopening '" + m.tmp + "' for fsync failed", errno);
  if (::fsync(fd) != 0) {
    int e = errno;
    ::close(fd);
    m.fail_errno("fsync of '" + m.tmp + "' failed", e);
  }
  ::close(fd);
  if (::rename(m.tmp.c_str(), m.path.c_str()) != 0) m.fail_errno("rename of '" + m.tmp + "' failed", errno);
  m.tmp_exists = false;
  const std::filesystem::path parent = std::filesystem::path(m.path).parent_path();
  const std::string dir = parent.empty() ? std::string(".") : parent.string();
  int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
  m.release();
  m.finished = true;
}

void VideoWriter::abort() noexcept {
  if (impl_ && !impl_->finished) impl_->discard();
}

int VideoWriter::frames() const { return impl_ ? static_cast<int>(impl_->n_frames) : 0; }
bool VideoWriter::finished() const { return impl_ && impl_->finished; }
const std::string& VideoWriter::path() const { return impl_->path; }
const std::string& VideoWriter::temp_path() const { return impl_->tmp; }
const std::string& VideoWriter::encoder_name() const { return impl_->encoder; }

}  // namespace ss
