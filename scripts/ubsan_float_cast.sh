#!/usr/bin/env bash
# The unit tests under clang's UBSan with float-cast-overflow (build-ubsan/): a double too large for
# the integer it is cast to is undefined, and GCC's -fsanitize=undefined does not include that check.
# Not yet a stage of scripts/test.sh: it adds a clang build of test_physics and test_app (about ten
# minutes on two cores) that has not been timed in CI. docs/testing.md.
set -euo pipefail
cd "$(dirname "$0")/.."
# GCC's -fsanitize=undefined has no float-cast-overflow: a double too large for the integer it is
# cast to (as drive.speed_mm_s=1e-300 once did: 0 steps and "stable", no error) passes the asan
# stage unseen. This stage builds test_physics and test_app (and the binary they run) with clang
# at -O1 and runs the tests that do not step whole runs; tests/physics/test_ubsan_canary.cpp
# checks that the flag is really on (the cast as it was before that fix must stop the process).
if command -v clang++ >/dev/null 2>&1; then
  UB="-O1 -g -fsanitize=undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer -DSANDSLIDER_UBSAN_FLOAT_CAST"
  cmake -S . -B build-ubsan -DCMAKE_BUILD_TYPE=UBSan -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_C_FLAGS_UBSAN="$UB" -DCMAKE_CXX_FLAGS_UBSAN="$UB" \
    -DCMAKE_EXE_LINKER_FLAGS_UBSAN="-fsanitize=undefined,float-cast-overflow" >/dev/null
  cmake --build build-ubsan -j"$(nproc)" --target test_physics test_app
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --test-dir build-ubsan --output-on-failure -j"$(nproc)" \
    -R '^(UBSanCanary|Scene[A-Za-z]*|Contact|NormalImpact[A-Za-z]*|ObliqueImpact|SlidingToRolling|RollingResistance|Incline|Recording[A-Za-z]*|Export|LammpsIo|FuzzRegressions|Analys[A-Za-z]*|Neighbors|PairLoop|RigidWorld|SliderGeometry|SettledBed|BlowUp|Precision|Isa|Errors|Analyze|Cli|RunFolder)\.'
else
  echo "test.sh: clang++ not found: skipping the UBSan float-cast-overflow stage (scripts/install-deps.sh installs clang)" >&2
fi
