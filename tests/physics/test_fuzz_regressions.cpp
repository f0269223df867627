// The libFuzzer targets' bodies (tests/fuzz/fuzz_targets.h) over their seed corpora and over every
// input that once crashed one of them (tests/fuzz/regressions/<target>/): each must be refused
// with the reader's own error, or read, and never crash. Under the asan preset this is also a
// sanitizer check of the three readers on those inputs.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/fuzz/fuzz_targets.h"

namespace fs = std::filesystem;

namespace {

std::vector<fs::path> inputs(const std::string& target) {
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

std::string bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

void run_all(const std::string& target, int (*body)(const uint8_t*, size_t), size_t min_inputs) {
  const auto files = inputs(target);
  EXPECT_GE(files.size(), min_inputs) << target;
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    const std::string b = bytes(f);
    EXPECT_NO_THROW(body(reinterpret_cast<const uint8_t*>(b.data()), b.size()));
  }
}

TEST(FuzzRegressions, SceneParser) { run_all("scene", sandslider_fuzz::scene, 5); }
TEST(FuzzRegressions, StateReader) { run_all("state", sandslider_fuzz::state, 3); }
TEST(FuzzRegressions, RecordingReader) { run_all("recording", sandslider_fuzz::recording, 2); }

}  // namespace
