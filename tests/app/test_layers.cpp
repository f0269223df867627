// The render layers are listed once (render/layers/registry.cpp, with the names the scene reads in
// physics/scene/layer_names.h). These tests fail when a layer is in one place and not in another:
// the scene's output.layers key, the render table, shell completion and help, `render --help`,
// the viewer's /api/info (layer_list), docs/rendering.md's layer table.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "app/shell.h"
#include "cli_run.h"
#include "physics/scene/layer_names.h"
#include "physics/scene/scene.h"
#include "render/frame_averages.h"
#include "render/layer.h"

namespace {

std::vector<std::string> scene_names() { return {std::begin(ss::kLayerNames), std::end(ss::kLayerNames)}; }

TEST(Layers, TheRenderTableHasTheScenesNamesInTheSameOrder) {
  EXPECT_EQ(ss::layer_list(), scene_names());
  std::set<std::string> unique;
  for (const ss::LayerInfo* l : ss::layer_table()) {
    EXPECT_TRUE(unique.insert(std::string(l->name)).second) << l->name << " is listed twice";
    EXPECT_FALSE(l->summary.empty()) << l->name << " has no summary (help texts show it)";
    ASSERT_NE(l->make, nullptr) << l->name;
    EXPECT_NE(l->make(), nullptr) << l->name;
    if (!l->needs.empty()) {
      EXPECT_NE(ss::find_layer(l->needs), nullptr) << l->name << " needs an unknown layer";
    }
  }
  EXPECT_EQ(ss::layer_names(), std::set<std::string>(unique.begin(), unique.end()));
}

TEST(Layers, TheScenesKeyAcceptsExactlyTheTablesLayers) {
  std::string valid;
  for (const auto& d : ss::scene_key_docs())
    if (d.key == "output.layers") valid = d.valid;
  std::string want = "array of ";
  for (size_t i = 0; i < ss::layer_list().size(); ++i) want += (i ? ", \"" : "\"") + ss::layer_list()[i] + "\"";
  EXPECT_EQ(valid, want);
  for (const auto& n : ss::layer_list())
    EXPECT_NO_THROW(ss::parse_scene("[output]\nlayers = [\"" + n + "\"]\n", "test", {})) << n;
  EXPECT_THROW(ss::parse_scene("[output]\nlayers = [\"sparkles\"]\n", "test", {}), std::exception);
}

TEST(Layers, ShellCompletionAndHelpNameEveryLayer) {
  EXPECT_EQ(ss::app::Shell::words_after("layers", 2), ss::layer_list());
  const auto h = cli_test::sh("render --help");
  for (const auto& n : ss::layer_list()) EXPECT_NE(h.out.find(n), std::string::npos) << "render --help lacks " << n;
}

TEST(Layers, DocsRenderingHasOneRowPerLayer) {
  const std::string doc = cli_test::slurp(std::filesystem::path(SANDSLIDER_SOURCE_DIR) / "docs" / "rendering.md");
  const size_t a = doc.find("## Layers");
  ASSERT_NE(a, std::string::npos);
  const size_t b = doc.find("\n\n", doc.find("|---|", a));
  const std::string table = doc.substr(a, b - a);
  std::vector<std::string> rows;
  for (size_t p = table.find("\n| `"); p != std::string::npos; p = table.find("\n| `", p + 1)) {
    const size_t q = p + 4, e = table.find('`', q);
    rows.push_back(table.substr(q, e - q));
  }
  EXPECT_EQ(rows, ss::layer_list()) << "docs/rendering.md's layer table: one row per layer, in the table's order";
}

TEST(Layers, ALayerThatOnlyRecoloursTheGrainsWarnsWithoutThem) {
  EXPECT_EQ(ss::layer_warnings({"heap"}).size(), 1u);
  EXPECT_EQ(ss::layer_warnings({"speed", "heap", "overlay"}).size(), 2u);
  EXPECT_TRUE(ss::layer_warnings({"grains", "speed", "heap"}).empty());
  const auto w = ss::layer_warnings({"heap"});
  ASSERT_FALSE(w.empty());
  EXPECT_NE(w[0].find("without grains"), std::string::npos) << w[0];
}

TEST(Layers, FrameAveragesKeepWhatTheLayersRead) {
  ss::FlowFieldParams fp;
  fp.x_min_m = -0.01, fp.x_max_m = 0.01, fp.y_min_m = 0, fp.y_max_m = 0.005, fp.cell_m = 0.5e-3, fp.kernel_width_m = 0.5e-3;
  EXPECT_FALSE(ss::FrameAverages({"grains", "heap", "overlay"}, fp).needed());
  ss::FrameAverages s({"streamlines"}, fp);
  EXPECT_TRUE(s.needed());
  EXPECT_NE(s.flow(), nullptr);
  ss::FrameAverages f({"slider_forces"}, fp);
  EXPECT_TRUE(f.needed());
  EXPECT_EQ(f.flow(), nullptr);
  EXPECT_NE(f.tool_forces(), nullptr);
}

}  // namespace
