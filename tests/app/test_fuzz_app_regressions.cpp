// The app's libFuzzer targets (tests/fuzz/fuzz_app_targets.h: the world build, the sweep reader,
// render's option values) over their seed corpora and every input that once broke one of them:
// each is refused with a one-line message of the parser's own error type, or accepted.
#include <gtest/gtest.h>

#include "tests/fuzz/fuzz_app_targets.h"
#include "tests/fuzz/regression_inputs.h"

namespace {

using sandslider_fuzz::replay_all;

TEST(FuzzAppRegressions, World) { replay_all("world", sandslider_fuzz::world, 2); }
TEST(FuzzAppRegressions, Sweep) { replay_all("sweep", sandslider_fuzz::sweep, 5); }
TEST(FuzzAppRegressions, RenderOptions) { replay_all("options", sandslider_fuzz::options, 5); }

// A value that holds a newline (the first regression: "--size" of "\n,-1,=_mm") is quoted back in
// one line, its control bytes shown as \xNN.
TEST(FuzzAppRegressions, ControlBytesAreShownNotPrinted) {
  try {
    int w = 0, h = 0;
    ss::app::parse_size("\n,-1,=_mm", w, h);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    EXPECT_NE(m.find("--size \\x0a,-1,=_mm:"), std::string::npos) << m;
  }
}

}  // namespace
