// libFuzzer target: see fuzz_app_targets.h. Built with -DSANDSLIDER_FUZZ=ON (clang).
#include "tests/fuzz/fuzz_app_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) { return sandslider_fuzz::sweep(data, size); }
