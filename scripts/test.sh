#!/usr/bin/env bash
# The whole test suite (docs/testing.md): installs what is missing (idempotent), builds (Release),
# runs ctest; then the same suite under AddressSanitizer + UndefinedBehaviorSanitizer (CMake preset
# "asan", without its slowest whole-run tests, below), the unit tests under clang's UBSan with
# float-cast-overflow (which GCC's UBSan lacks), and a short fuzzing run of each reader and parser
# of user input (scripts/fuzz.sh, reproducible mode: the same inputs on every machine).
# Each stage prints its wall time. SANDSLIDER_FUZZ_RUNS (default 20000) sets the inputs per reader.
set -euo pipefail
cd "$(dirname "$0")/.."
stage() { printf '\n== test.sh: %s (%s)\n' "$1" "$(date -u +%H:%M:%S)"; }
t0=$(date +%s)
./scripts/install-deps.sh

stage "Release build and suite"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)"
t1=$(date +%s)

stage "ASan + UBSan build and suite (preset asan, build-asan/)"
cmake --preset asan
cmake --build --preset asan -j"$(nproc)"
# Not here (the Release suite above runs them): the two whole physics runs of tests/emergent, and
# the six sweep tests that only launch and stop many runs of the same binary (461 s of the 1716 s
# of test time measured under the sanitizers on 13 Dec, docs/testing.md).
# Not the full-filesystem tests either (tests/app/test_full_disk.cpp: whole runs too).
ctest --preset asan -j"$(nproc)" -LE emergent -E 'Sweep\.(Killed|CtrlC|Rows|Collect|AFailing|Slurm)|FullDisk\.'
t2=$(date +%s)

stage "clang UBSan with float-cast-overflow: the unit tests (build-ubsan/)"
# GCC's -fsanitize=undefined has no float-cast-overflow: a double too large for the integer it is
# cast to (D8 of issue 23: drive.speed_mm_s=1e-300 gave 0 steps and "stable") passes the asan
# stage unseen. This stage builds test_physics and test_app (and the binary they run) with clang
# at -O1 and runs the tests that do not step whole runs; tests/physics/test_ubsan_canary.cpp
# checks that the flag is really on (the pre-fix cast of D8 must stop the process).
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
t2u=$(date +%s)

stage "fuzzing the readers and parsers of user input (build-fuzz/)"
# A fixed number of inputs from a fixed seed, not a time: a CI verdict must not depend on machine
# speed or luck. Exploring for new crashes is `scripts/fuzz.sh SECONDS` (docs/testing.md).
SANDSLIDER_FUZZ_RUNS="${SANDSLIDER_FUZZ_RUNS:-20000}" SANDSLIDER_FUZZ_SEED=1 ./scripts/fuzz.sh
t3=$(date +%s)

printf '\n== test.sh: all passed: Release %d s, sanitizers %d s, UBSan float-cast %d s, fuzzing %d s, total %d s\n' \
  $((t1 - t0)) $((t2 - t1)) $((t2u - t2)) $((t3 - t2u)) $((t3 - t0))
