// The inputs a libFuzzer target's body is replayed on in the ordinary suite: its seed corpus
// (tests/fuzz/corpus/<target>/) and every input that once made it fail
// (tests/fuzz/regressions/<target>/). A body that finds a broken contract aborts, so a regression
// fails the test whichever way it breaks.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace sandslider_fuzz {

inline std::vector<std::filesystem::path> replay_inputs(const std::string& target) {
  namespace fs = std::filesystem;
  std::vector<fs::path> v;
  for (const char* kind : {"corpus", "regressions"}) {
    const fs::path d = fs::path(SANDSLIDER_SOURCE_DIR) / "tests" / "fuzz" / kind / target;
    if (fs::exists(d))
      for (const auto& e : fs::directory_iterator(d))
        if (e.is_regular_file() && e.path().filename().string()[0] != '.') v.push_back(e.path());
  }
  std::sort(v.begin(), v.end());
  return v;
}

inline void replay_all(const std::string& target, int (*body)(const uint8_t*, size_t), size_t min_inputs) {
  const auto files = replay_inputs(target);
  EXPECT_GE(files.size(), min_inputs) << target;
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    std::ifstream in(f, std::ios::binary);
    std::ostringstream os;
    os << in.rdbuf();
    const std::string b = os.str();
    EXPECT_NO_THROW(body(reinterpret_cast<const uint8_t*>(b.data()), b.size()));
  }
}

}  // namespace sandslider_fuzz
