// The canary of scripts/test.sh's clang UBSan stage (build-ubsan/, compiled with
// -DSANDSLIDER_UBSAN_FLOAT_CAST): that build must stop at a double-to-integer conversion out of
// range (-fsanitize=float-cast-overflow, which GCC's UBSan lacks). The expression is the one
// behind a bug once found by a hostile test, before its fix: the drive's step count, ceil(t_end / dt), cast to
// uint64_t with drive.speed_mm_s = 1e-300 (t_end = 1e298 s): undefined, and 0 on x86, so the run
// had "steps": 0 and a verdict of stable. If the flag is dropped from the stage, this test fails.
// In other builds it is not compiled.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#if defined(SANDSLIDER_UBSAN_FLOAT_CAST)
namespace {
uint64_t pre_fix_drive_steps(double t, double dt) {
  volatile double t_end_s = t, dt_s = dt;  // not folded at compile time
  return static_cast<uint64_t>(std::ceil(t_end_s / dt_s));
}
}  // namespace

TEST(UBSanCanary, AStepCountPastUint64IsCaught) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  // 6 mm at 1e-300 mm/s, dt of a few microseconds
  EXPECT_DEATH((void)pre_fix_drive_steps(6e-3 / 1e-303, 2e-6), "outside the range of representable values");
  // a count in range is not an error
  EXPECT_EQ(pre_fix_drive_steps(1.0, 0.25), 4u);
}
#endif
