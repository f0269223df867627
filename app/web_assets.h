// The viewer's page (app/web/*), compiled into the binary by app/web_embed.cmake so that
// `sandslider serve` needs neither the source tree nor the network.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace ss::app {

struct WebAsset {
  const char* name;  // file name in app/web ("index.html")
  const char* mime;
  const unsigned char* data;
  size_t size;
};
const std::vector<WebAsset>& web_assets();

}  // namespace ss::app
