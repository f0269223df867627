// Writers of the run's outputs: signals.csv, topography.csv, and the frames a scene asks for.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "physics/experiment/experiment.h"

namespace ss::app {

void write_signals_csv(const std::string& path, const std::vector<SignalRow>& rows);
void write_topography_csv(const std::string& path, const Signal& topo, const Signal& floor);

// An output folder belongs to one run. Before a new (not resumed) run writes into `dir`:
// claim_check() refuses a folder holding checkpoint.state (an interrupted run that can still be
// continued) unless `overwrite`; claim_clear() removes what an earlier run wrote there (its
// signals, topography, summary, checkpoint, last good state, recordings, frames and video; no
// other file) and returns how many files it removed.
void claim_check(const std::string& dir, bool overwrite);
int claim_clear(const std::string& dir);

// What a scene asks for along the track: PNG frames every output.frames_every_mm (through the
// renderer; frame k is frames/frame_<k>.png with k = x / frames_every, so a resumed run continues
// the numbering), a recording every output.recording_every_mm, and at the end an MP4 of the PNG
// frames (encoded from the files, so that a resumed run's video has every frame). A resumed run
// records into the first free name of recording.resumed.ssrec, recording.resumed.2.ssrec, ...:
// what earlier resumes recorded stays.
//
// Room for a run's results (signals.csv, topography.csv, the force profile, summary.json), taken
// in its folder before the run as a hidden file (RESERVE_NAME) and given back just before they
// are written: frames or a recording that fill the disk during the run cannot take the space the
// results need, so a finished run is not lost to its pictures. take() returns "" or why the room
// could not be taken (the run then goes on without it); the file is removed on release() and at
// any exit of the process.
class ResultsReserve {
 public:
  static constexpr const char* kName = ".results.reserve";
  std::string take(const std::string& dir, uint64_t bytes);
  void release();
  ~ResultsReserve() { release(); }
};

// An upper bound of the bytes a run of this scene writes as results (rows of signals.csv at
// their widest, one topography row per grain diameter of track, the summary and kick responses).
uint64_t results_bytes_bound(const Scene& s);

// The pictures never cost the simulation its results: a frame or recording that cannot be
// written (a full disk) stops the pictures, not the run; failure() then says what and where,
// and the run writes its results all the same (then exits 4).
class FrameWriter {
 public:
  FrameWriter(const Scene& s, std::string out_dir, const std::string& scene_text,
              const std::vector<std::string>& overrides, bool resumed);
  ~FrameWriter();
  // the interval at which frame() wants to be called (0 = never)
  double every_m() const;
  // x_m: the tool's travel; due_m: the drive distance this call is scheduled for. A frame's
  // PNG is written on a thread while the run goes on; a failed write (naming the file) stops the
  // pictures and is kept in failure().
  void frame(const World& w, const Tool& tool, double x_m, double due_m);
  // Waits until every frame handed over is on disk (a failed write goes to failure()).
  void flush();
  // flush(), closes the recording, then encodes the video (not after a failure); throws when
  // the video cannot be written.
  void finish();
  int count() const { return count_; }
  // "" while every picture was written; else the first failure, with the travel it happened at
  const std::string& failure() const { return failure_; }
  std::string recording_path() const { return recording_path_; }

 private:
  struct Impl;
  Impl* impl_ = nullptr;
  const Scene& scene_;
  std::string out_;
  int count_ = 0;
  std::string failure_, recording_path_;
  void failed(const std::string& what, double x_m);
};

}  // namespace ss::app
