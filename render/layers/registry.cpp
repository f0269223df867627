// The one list of render layers. To add a layer: write render/layers/NAME.cpp (a Layer and its
// LayerInfo), declare it below and put it in the table, and add NAME to
// physics/scene/layer_names.h at the same place (docs/architecture.md, "Add a render layer").
#include <algorithm>
#include <stdexcept>

#include "physics/scene/layer_names.h"
#include "render/layer.h"

namespace ss {

extern const LayerInfo kGrainsLayer, kSliderLayer, kForcesLayer, kHeapLayer, kSpeedLayer, kStreamlinesLayer,
    kSliderForcesLayer, kGridLayer, kOverlayLayer;

const std::vector<const LayerInfo*>& layer_table() {
  static const std::vector<const LayerInfo*> table = [] {
    std::vector<const LayerInfo*> t = {&kGrainsLayer, &kSliderLayer,      &kForcesLayer,        &kHeapLayer,
                                       &kSpeedLayer,  &kStreamlinesLayer, &kSliderForcesLayer, &kGridLayer,
                                       &kOverlayLayer};
    // the scene reads the names from physics/scene/layer_names.h: the same names in the same order
    bool same = std::size(kLayerNames) == t.size();
    for (size_t i = 0; same && i < t.size(); ++i) same = t[i]->name == kLayerNames[i] && t[i]->make;
    if (!same)
      throw std::logic_error(
          "render/layers/registry.cpp and physics/scene/layer_names.h list different layers (or a layer has no make)");
    return t;
  }();
  return table;
}

const LayerInfo* find_layer(std::string_view name) {
  for (const LayerInfo* l : layer_table())
    if (l->name == name) return l;
  return nullptr;
}

const std::vector<std::string>& layer_list() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const LayerInfo* l : layer_table()) v.emplace_back(l->name);
    return v;
  }();
  return names;
}

const std::set<std::string>& layer_names() {
  static const std::set<std::string> names(layer_list().begin(), layer_list().end());
  return names;
}

std::string layer_list_text(std::string_view sep) {
  std::string s;
  for (const auto& n : layer_list()) {
    if (!s.empty()) s += sep;
    s += n;
  }
  return s;
}

unsigned layer_averages(const std::set<std::string>& layers) {
  unsigned a = kNoAverage;
  for (const auto& n : layers)
    if (const LayerInfo* l = find_layer(n)) a |= l->averages;
  return a;
}

std::vector<std::string> layer_warnings(const std::set<std::string>& layers) {
  std::vector<std::string> w;
  for (const LayerInfo* l : layer_table())
    if (layers.count(std::string(l->name)) && !l->needs.empty() && !layers.count(std::string(l->needs)))
      w.push_back("layer " + std::string(l->name) + " " + std::string(l->summary) + ": without " +
                  std::string(l->needs) + " it draws nothing (add " + std::string(l->needs) + ")");
  return w;
}

bool Frame::on(std::string_view layer) const { return opt.layers.count(std::string(layer)) > 0; }

int Frame::font_px() const { return opt.font_px > 0 ? opt.font_px : std::max(11, H / 45); }

std::string Frame::font_path() const { return opt.font_path.empty() ? kDefaultFontPath : opt.font_path; }

}  // namespace ss
