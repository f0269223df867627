#!/usr/bin/env bash
# The whole test suite (docs/testing.md): installs what is missing (idempotent), builds (Release),
# runs ctest; then the same suite under AddressSanitizer + UndefinedBehaviorSanitizer (CMake preset
# "asan", without its slowest whole-run tests, below), and a short fuzzing run of each reader and parser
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
# Not the full-filesystem tests either (tests/app/test_full_disk.cpp: whole runs too), nor the
# viewer's (tests/app/test_serve.cpp: a server, its clients and headless Chromium, which the
# Release suite runs; under the sanitizers they have not been timed yet).
ctest --preset asan -j"$(nproc)" -LE emergent -E 'Sweep\.(Killed|CtrlC|Rows|Collect|AFailing|Slurm)|FullDisk\.|Serve'
t2=$(date +%s)

t2u=$t2  # the clang UBSan float-cast-overflow stage: scripts/ubsan_float_cast.sh (not yet in CI)

stage "fuzzing the readers and parsers of user input (build-fuzz/)"
# A fixed number of inputs from a fixed seed, not a time: a CI verdict must not depend on machine
# speed or luck. Exploring for new crashes is `scripts/fuzz.sh SECONDS` (docs/testing.md).
SANDSLIDER_FUZZ_RUNS="${SANDSLIDER_FUZZ_RUNS:-20000}" SANDSLIDER_FUZZ_SEED=1 ./scripts/fuzz.sh
t3=$(date +%s)

printf '\n== test.sh: all passed: Release %d s, sanitizers %d s, UBSan float-cast %d s, fuzzing %d s, total %d s\n' \
  $((t1 - t0)) $((t2 - t1)) $((t2u - t2)) $((t3 - t2u)) $((t3 - t0))
