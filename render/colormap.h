// Named colour maps. t in [0, 1] (cyclic maps wrap any t).
//   "viridis"      perceptual sequential map (a degree-6 polynomial fit of matplotlib's viridis,
//                  within about 2 % of it)
//   "grey"         black to white
//   "oklch_cyclic" perceptual cyclic map: constant OKLab lightness and chroma, hue going round;
//                  t = 0 is red (used for flow direction: t = angle / 2 pi, 0 = +x)
#pragma once

#include <string>
#include <vector>

#include "render/image.h"

namespace ss {

struct Rgbf {
  float r = 0, g = 0, b = 0;
};

// Throws std::invalid_argument naming the map and the known ones.
Rgbf colormap(const std::string& name, double t);
bool colormap_is_cyclic(const std::string& name);
const std::vector<std::string>& colormap_names();
Rgba to_rgba8(Rgbf c, float alpha = 1.0f);

}  // namespace ss
