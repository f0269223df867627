// H.264 / MP4 video writer (libavcodec + libavformat + libswscale, FFmpeg 5 send/receive API).
//
//   ss::VideoWriter v("out.mp4", 1920, 1080, 30.0, {});
//   for (...) v.add(image);      // ss::Image, RGBA, rows top-down, same size every frame
//   v.finish();                  // drains the encoder, writes the trailer, renames into place
//
// Properties:
// - Even sizes only. yuv420p halves the chroma planes, so libx264 refuses odd widths/heights
//   ("width not divisible by 2" and an empty file). The writer does not pad: an odd size is refused in the constructor with
//   a VideoError that says so (the renderer produces even sizes for video; round the frame size
//   up to even before rendering).
// - Colour: RGBA -> yuv420p by libswscale with BT.709 coefficients, limited (TV) range, and the
//   stream is tagged BT.709 so players and ffmpeg convert back the same way. Alpha is dropped
//   (not composited); render video frames opaque.
// - Timing: encoder time_base = 1/fps as an exact rational (av_d2q: 25 -> 25/1, 29.97 ->
//   2997/100, 30000/1001.0 -> 30000/1001), pts = frame index, packets rescaled to the stream
//   time base. The container reports the requested fps and exactly frames() frames.
// - No frame is lost: finish() sends a NULL frame and receives every pending packet before
//   av_write_trailer.
// - Atomic: the file is encoded into PATH.tmp.mp4 (the MP4 muxer is chosen explicitly) and only
//   after the trailer is written, the file closed and fsync'ed is it renamed to PATH. A killed
//   run leaves at most a PATH.tmp.mp4 (without a moov atom, i.e. unplayable), never a
//   complete-looking PATH. On any error the temporary file is removed.
// - The moov atom is moved to the front (movflags=+faststart) so the file streams/seeks well.
// - Errors throw VideoError: "cannot write video 'PATH': <what> (<libav or errno text>)", e.g.
//   "No such file or directory" for a missing folder, "File too large"/"No space left on
//   device" for a full disk. After an error the writer is dead (add/finish throw again).
// - libav's log output is limited to AV_LOG_ERROR unless the environment variable
//   SANDSLIDER_AV_LOG is set (to a number, to one of quiet/panic/fatal/error/warning/info/
//   verbose/debug/trace, or to anything else for libav's default level "info").
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "render/image.h"

namespace ss {

struct VideoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct VideoOptions {
  // Quality: constant rate factor (libx264, 0..51, lower is better, ~18 visually lossless) used
  // when bitrate_bps == 0; otherwise an average bitrate in bits per second.
  int crf = 20;
  int64_t bitrate_bps = 0;
  // libx264 preset: ultrafast superfast veryfast faster fast medium slow slower veryslow.
  std::string preset = "medium";
  // Encoder name. If it is not available (or fails to open), libx264 and then every other H.264
  // encoder of this libavcodec is tried; encoder_name() tells which one is used. crf and preset
  // are libx264 options: a fallback encoder gets a bitrate instead (bitrate_bps, or
  // 0.1 bit/pixel/frame if it is 0). A name that exists but is not an H.264 encoder is refused.
  std::string codec = "libx264";
  double keyframe_interval_s = 2.0;  // GOP length (a keyframe at least every ... seconds)
  int threads = 0;                   // encoder threads, 0 = libav's choice
};

class VideoWriter {
 public:
  // Opens PATH.tmp.mp4 and the encoder; throws VideoError (odd or non-positive size, fps <= 0,
  // bad options, no H.264 encoder, cannot create the file).
  VideoWriter(const std::string& path, int width, int height, double fps, VideoOptions opt = {});
  // Finishes the video if finish() was not called, swallowing any error. Exception: if the
  // writer is destroyed during stack unwinding (an exception thrown after it was built), the
  // partial video is discarded instead (temporary removed, PATH untouched), so an aborted run
  // never publishes a truncated video that looks complete.
  ~VideoWriter();
  VideoWriter(VideoWriter&&) noexcept;
  VideoWriter& operator=(VideoWriter&&) noexcept;
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Encodes one frame. img must be width x height RGBA (rows top-down, as Image stores them).
  void add(const Image& rgba);
  // Drains the encoder, writes the trailer, fsyncs and renames PATH.tmp.mp4 to PATH. A video
  // with no frame is refused (VideoError, nothing written). Calling finish() again is a no-op.
  void finish();
  // Drops the video: removes the temporary file, PATH untouched. No-op after finish().
  void abort() noexcept;

  int frames() const;                       // frames added so far
  bool finished() const;
  const std::string& path() const;          // final path
  const std::string& temp_path() const;     // PATH.tmp.mp4
  const std::string& encoder_name() const;  // e.g. "libx264"

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ss
