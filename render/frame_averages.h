// The averages over frames that some layers draw (streamlines: the coarse-grained flow;
// slider_forces: the force on each slider disk), kept in one place for every caller that renders
// a run of frames (the run's frames, `render`, the shell, the viewer). Which averages are kept
// follows the layers' LayerInfo::averages (render/layer.h).
#pragma once

#include <memory>
#include <set>
#include <string>

#include "physics/analysis/coarse_grain.h"
#include "physics/snapshot/snapshot.h"

namespace ss {

class FrameAverages {
 public:
  FrameAverages() = default;
  // Keeps what `layers` need; the flow field on the grid of flow_params.
  FrameAverages(const std::set<std::string>& layers, const FlowFieldParams& flow_params) {
    reset(layers, flow_params);
  }
  // Starts over, for these layers.
  void reset(const std::set<std::string>& layers, const FlowFieldParams& flow_params);
  // Nothing to average for these layers: add() does nothing.
  bool needed() const { return flow_ || forces_on_; }
  void add(const FrameSnapshot& s);
  int frames() const { return frames_; }
  const FlowField* flow() const { return flow_.get(); }                 // null when no layer needs it
  const SliderForceProfile* tool_forces() const { return &forces_; }  // empty when no layer needs it

 private:
  std::unique_ptr<FlowField> flow_;
  SliderForceProfile forces_;
  bool forces_on_ = false;
  int frames_ = 0;
};

}  // namespace ss
