// The libFuzzer targets' bodies (tests/fuzz/fuzz_targets.h) over their seed corpora and over every
// input that once crashed one of them (tests/fuzz/regressions/<target>/): each must be refused
// with the reader's own error, or read, and never crash. Under the asan preset this is also a
// sanitizer check of the three readers on those inputs.
#include <gtest/gtest.h>

#include "tests/fuzz/fuzz_targets.h"
#include "tests/fuzz/regression_inputs.h"

namespace {

using sandslider_fuzz::replay_all;

TEST(FuzzRegressions, SceneParser) { replay_all("scene", sandslider_fuzz::scene, 5); }
TEST(FuzzRegressions, StateReader) { replay_all("state", sandslider_fuzz::state, 3); }
TEST(FuzzRegressions, RecordingReader) { replay_all("recording", sandslider_fuzz::recording, 2); }

}  // namespace
