// Writers of the run's outputs: signals.csv, topography.csv, and the frames a scene asks for.
#pragma once

#include <string>
#include <vector>

#include "physics/experiment/experiment.h"

namespace ss::app {

void write_signals_csv(const std::string& path, const std::vector<SignalRow>& rows);
void write_topography_csv(const std::string& path, const Signal& topo, const Signal& floor);

// What a scene asks for along the track: PNG frames every output.frames_every_mm (through the
// renderer; frame k is frames/frame_<k>.png with k = x / frames_every, so a resumed run continues
// the numbering), a recording every output.recording_every_mm, and at the end an MP4 of the PNG
// frames (encoded from the files, so that a resumed run's video has every frame).
class FrameWriter {
 public:
  FrameWriter(const Scene& s, std::string out_dir, const std::string& scene_text,
              const std::vector<std::string>& overrides, bool resumed);
  ~FrameWriter();
  // the interval at which frame() wants to be called (0 = never)
  double every_m() const;
  // x_m: the slider's travel; due_m: the drive distance this call is scheduled for. A frame's
  // PNG is written on a thread while the run goes on; a failed write (ImageIoError, naming the
  // file) is thrown by the next frame(), flush() or finish().
  void frame(const World& w, const Slider& s, double x_m, double due_m);
  // Waits until every frame handed over is on disk; throws the first unreported write error.
  void flush();
  void finish();
  int count() const { return count_; }

 private:
  struct Impl;
  Impl* impl_ = nullptr;
  const Scene& scene_;
  std::string out_;
  int count_ = 0;
};

}  // namespace ss::app
