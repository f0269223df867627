// Builds a FrameSnapshot from the live world (and its tool), for the renderer and the recorder.
#pragma once

#include "physics/snapshot/snapshot.h"

namespace ss {

class World;
class Tool;

// Grains with x in [xlo, xhi] (all when xlo > xhi), their contacts with forces, and the tool.
// Forces are evaluated at the current state without advancing any history.
FrameSnapshot make_snapshot(const World& w, const Tool* tool, double xlo_m = 1.0, double xhi_m = 0.0);

}  // namespace ss
