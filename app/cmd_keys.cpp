// sandslider keys: every scene key with its unit, default and meaning (the registry's table).
#include <cstdio>

#include "app/commands.h"
#include "physics/scene/scene.h"

namespace ss::app {

void add_keys_command(CLI::App& app) {
  CLI::App* c = app.add_subcommand("keys", "List every scene key with its unit, default and meaning");
  c->callback([] {
    for (const auto& k : scene_key_docs())
      std::printf("%-34s %-8s %-14s %s\n", k.key.c_str(), k.unit.c_str(), k.default_value.c_str(),
                  k.description.c_str());
  });
}

}  // namespace ss::app
