// Writers of the run's outputs: signals.csv, topography.csv, and the frames a scene asks for.
#pragma once

#include <string>
#include <vector>

#include "physics/experiment.h"

namespace ss::app {

void write_signals_csv(const std::string& path, const std::vector<SignalRow>& rows);
void write_topography_csv(const std::string& path, const Signal& topo, const Signal& floor);

// Frames every output.frames_every_mm (PNG through the renderer).
class FrameWriter {
 public:
  FrameWriter(const Scene& s, std::string out_dir);
  ~FrameWriter();
  void frame(const World& w, const Slider& s, double x_m);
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
