#include "render/frame_averages.h"

#include "render/layer.h"

namespace ss {

void FrameAverages::reset(const std::set<std::string>& layers, const FlowFieldParams& flow_params) {
  const unsigned a = layer_averages(layers);
  flow_.reset();
  if (a & kFlowAverage) flow_ = std::make_unique<FlowField>(flow_params);
  forces_.clear();
  forces_on_ = (a & kToolForceAverage) != 0;
  frames_ = 0;
}

void FrameAverages::add(const FrameSnapshot& s) {
  if (!needed()) return;
  if (flow_) flow_->accumulate(s);
  if (forces_on_) forces_.accumulate(s);
  ++frames_;
}

}  // namespace ss
