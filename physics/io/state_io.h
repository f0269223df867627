// The versioned binary state file (beds and checkpoints): everything needed to continue a run
// exactly — grain state, forces of the current step, reference positions of the neighbour list,
// every tangential history, wall histories, time and step. Layout (little-endian):
//
//   magic "SANDSLIDER-STATE" (16 bytes) | u32 format version | u32 header length | header JSON
//   then sections: u32 tag | u64 payload bytes | payload | u64 FNV-1a of the payload
//
// Sections: "GRNS" grain arrays, "NREF" reference positions + active flags + the region now and
// at the last list build, "HIST" pair histories, "WALL" wall histories, "TOOL" each tool's own
// state (its Tool::save bytes, in order), "ROLL" (only when a rolling spring is stretched:
// contact.rolling_friction > 0) the rolling springs of the HIST and WALL records in their order,
// "TIME" time and step, "END " (empty).
// A history record keeps the 40-byte layout of DiskHistory whatever PairHistory grows into, so
// that the beds and checkpoints written before rolling resistance existed still load.
// A truncated or corrupted file is reported with the file, the section and the byte offset.
#pragma once

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "physics/io/printable.h"
#include "physics/io/hash.h"
#include "physics/laws/history_record.h"  // DiskHistory, put_history, get_history

namespace ss {

class World;

constexpr uint32_t kStateFormatVersion = 2;

struct StateFileError : std::runtime_error {
  // one line whatever the file held: control bytes quoted from it show as \xNN
  explicit StateFileError(const std::string& what) : std::runtime_error(printable(what)) {}
};
// A state file that could not be written (disk full, file too large, permissions): an output
// error (exit 4), where a StateFileError on reading is bad input (exit 2).
struct StateWriteError : StateFileError {
  using StateFileError::StateFileError;
};

// fnv1a (section checksums, bed hashes): physics/io/hash.h

// Writes atomically (path.tmp.<pid>, fsync, rename). Throws StateWriteError (with errno text)
// on failure; the file at `path`, if any, is then left as it was and no temporary file remains.
void save_state(const World& w, const std::string& path, const nlohmann::json& header);
// Loads into a world built from the same scene; returns the header. The world is ready to step:
// the neighbour list is the saved run's (rebuilt from its reference positions) and the forces are
// the saved ones, so the continuation is bitwise identical. Do not call init() after it.
// Every value is checked before the world is touched: a file that passes its checksums but holds
// impossible values (non-finite or far-away positions, non-positive radii or masses, histories
// naming missing grains) is refused with a StateFileError.
nlohmann::json load_state(World& w, const std::string& path);
// The same from the file's bytes; `origin` names it in messages (the fuzz target uses it).
nlohmann::json load_state_bytes(World& w, const std::string& bytes, const std::string& origin);
// Reads only the header (for cache checks and `bed.json`).
nlohmann::json read_state_header(const std::string& path);

}  // namespace ss
