// The names of the render layers, for the scene's output.layers key (physics reads no render
// code). The layers themselves are render/layers/*.cpp, listed in render/layers/registry.cpp in
// this order; the registry checks at its first use (and tests/render/test_layers.cpp) that the
// two lists are the same, so a layer added to one and not the other is an error, not a gap.
#pragma once

#include <string_view>

namespace ss {

inline constexpr std::string_view kLayerNames[] = {"grains",      "slider",        "forces", "heap",   "speed",
                                                   "streamlines", "slider_forces", "grid",   "overlay"};

// The sequential colour maps of the speed layer (output.colour_map, render --colour-map); the
// renderer's colormap_names() holds them (tests/render/test_layers.cpp checks it).
inline constexpr std::string_view kSpeedColourMaps[] = {"viridis", "grey"};

}  // namespace ss
