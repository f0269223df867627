// Recordings: the frames of a run (FrameSnapshot: grains, contacts with forces, slider) in one
// file that grows as the run goes, with random access to any frame. docs/recording.md gives the
// layout byte by byte and a Python reader (standard library only).
//
// Why not HDF5: HDF5 1.10 refuses to open a file that is shorter than the end address in its
// superblock, so a recording cut anywhere (a killed run, a full disk, a partial copy) loses every
// frame, not only the last one; and a crash between two flushes can leave its metadata half
// written. This format is append-only instead:
//
//   file header : magic "SANDSLIDER-REC\r\n" (16 bytes) | u32 version | u32 n | n bytes of JSON
//                 metadata | u32 CRC-32 of (version, n, JSON)
//   frame record: 64-byte record header (tag "FRAM", flags, frame index, stored and raw payload
//                 lengths, time_s, step, travel_x_m, CRC-32 of the payload, CRC-32 of the header)
//                 | payload (zlib-compressed when flags bit 0 is set): named little-endian arrays
//   end record  : the same 64-byte header with tag "END " and the frame count, written by close()
//
// A frame counts once its whole record is in the file: each record goes to the file with one
// write() as soon as it is appended, so a run killed at any moment leaves every earlier frame
// readable. The reader walks the record headers (64 bytes each, the payloads are skipped), keeps
// the intact prefix and reports the first damage (file, frame, byte offset); a payload is checked
// against its CRC when it is read. Doubles are stored as their IEEE bits: a frame read back is
// bitwise the frame appended.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "physics/io/printable.h"
#include "physics/snapshot/snapshot.h"

namespace ss {

constexpr uint32_t kRecordingFormatVersion = 1;

// Every problem with a recording: the message names the file, and the frame where there is one.
struct RecordingError : std::runtime_error {
  // one line whatever the file held: control bytes quoted from it show as \xNN
  explicit RecordingError(const std::string& what) : std::runtime_error(printable(what)) {}
};

// What the record header of a frame says (read without decompressing the frame).
struct RecordingFrameInfo {
  uint64_t offset = 0;        // byte offset of the record header in the file
  uint64_t stored_bytes = 0;  // payload bytes in the file (compressed)
  uint64_t raw_bytes = 0;     // payload bytes once decompressed
  uint32_t flags = 0;         // bit 0: zlib
  uint32_t payload_crc = 0;
  double time_s = 0;
  uint64_t step = 0;
  double travel_x_m = std::numeric_limits<double>::quiet_NaN();  // NaN when not given
};

class RecordingWriter {
 public:
  struct Options {
    int zlib_level = 6;             // 0 = payloads stored uncompressed, 1..9 = zlib level
    bool fsync_each_frame = false;  // survive power loss too, not only a killed process (slower)
  };

  // Creates (or truncates) `path` and writes the header. `scene_text` is the scene as TOML (or a
  // JSON document of the parameters): it is stored verbatim in the metadata as "scene_text",
  // with "scene_text_format" "json" when it starts with '{', else "toml". `extra` (a JSON object)
  // is stored as "extra" (e.g. y0, the bed file, the command line). Throws RecordingError.
  RecordingWriter(const std::string& path, const std::string& scene_name, const std::string& scene_text,
                  const nlohmann::json& extra = nlohmann::json::object());
  RecordingWriter(const std::string& path, const std::string& scene_name, const std::string& scene_text,
                  const nlohmann::json& extra, Options opt);
  // Without close(), the file is left without the end marker: every appended frame stays
  // readable and the reader reports the recording as unfinished.
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  // Appends one frame (written to the file before this returns). `travel_x_m` is the slider's
  // travel x of the frame (Experiment's frame callback gives it), kept in the record header.
  // The grain arrays of `f` must all have the same length. Throws RecordingError; after a failed
  // write the file is cut back to the last complete frame (best effort).
  void append(const FrameSnapshot& f, double travel_x_m = std::numeric_limits<double>::quiet_NaN());
  // Writes the end marker, fsyncs and closes. Idempotent. Throws RecordingError.
  void close();

  uint64_t frames() const { return frames_; }
  const std::string& path() const { return path_; }

 private:
  void write_all(const void* data, size_t n, const char* what);
  std::string path_;
  Options opt_;
  int fd_ = -1;
  uint64_t frames_ = 0;
  uint64_t end_ = 0;  // bytes of the file up to the end of the last complete record
};

class RecordingReader {
 public:
  // Opens a recording and walks its record headers. A file that is not a recording, or whose
  // file header is damaged, throws RecordingError. Damage after the header does not throw: the
  // frames before it are readable, frames() counts them and damage() says what and where.
  // With verify_payloads, every payload's CRC is checked too (reads the whole file), so that
  // frames() stops before the first corrupted frame.
  explicit RecordingReader(const std::string& path, bool verify_payloads = false);
  ~RecordingReader();
  RecordingReader(const RecordingReader&) = delete;
  RecordingReader& operator=(const RecordingReader&) = delete;

  size_t frames() const { return index_.size(); }
  // Frame k (random access; thread-safe). Throws RecordingError naming the file and frame k
  // when k is out of range or the frame is corrupted (checksum, decompression, layout).
  FrameSnapshot read(size_t k) const;
  const RecordingFrameInfo& info(size_t k) const;
  // The header JSON: format, format_version, scene_name, scene_text, scene_text_format,
  // sandslider_version, created_utc, units, extra.
  const nlohmann::json& metadata() const { return meta_; }
  const std::string& path() const { return path_; }

  // The writer's close() marker is there: the run ended normally.
  bool finished() const { return finished_; }
  // Damage found after the intact prefix ("" when none): file, frame, byte offset, and how
  // many frames are readable. An unfinished file that ends at a record boundary is not damaged.
  bool damaged() const { return !damage_.empty(); }
  const std::string& damage() const { return damage_; }
  // Throws RecordingError(damage()) when damaged.
  void require_intact() const;
  // Reads and checks every frame; returns how many from the start decode (stops at the first
  // failure, whose message goes to *first_error when given).
  size_t verify(std::string* first_error = nullptr) const;
  // Picks up frames appended since the file was opened (a run still recording). Returns the
  // number of new frames.
  size_t refresh();

 private:
  void scan();
  std::string path_;
  int fd_ = -1;
  bool verify_payloads_ = false;
  nlohmann::json meta_;
  std::vector<RecordingFrameInfo> index_;
  uint64_t scan_pos_ = 0;  // where the next record header is expected
  bool finished_ = false;
  std::string damage_;
};

}  // namespace ss
