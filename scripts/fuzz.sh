#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/) with clang, ASan and UBSan in build-fuzz/: the three
# readers of user files (scene parser, state reader for beds and checkpoints, recording reader),
# the world build and deposit of an accepted scene (world), the sweep TOML reader (sweep) and
# render's value parsers --frames, --camera and --size (options); and fuzzes each for SECONDS (default 25). New inputs go to build-fuzz/corpus/<t>/,
# a crash to build-fuzz/crash-<t>-*: make it a regression test by copying it into
# tests/fuzz/regressions/<t>/ (test_fuzz_regressions runs those in the ordinary suite).
# Without clang the step is skipped with a message (scripts/install-deps.sh installs clang).
#
# Two ways to run it:
# - exploring (the default): SECONDS per reader, a random libFuzzer seed, new inputs kept in
#   build-fuzz/corpus/ for the next run. Run it for minutes when a reader changes.
# - reproducible (what scripts/test.sh and CI run): SANDSLIDER_FUZZ_RUNS=N inputs per reader from
#   seed SANDSLIDER_FUZZ_SEED (default 1), starting from the checked-in corpora only, so that every
#   machine tries the same inputs and a CI verdict does not depend on luck or on machine speed.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
SECS=${1:-25}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(scene state recording world sweep options)
if ! command -v clang++ >/dev/null 2>&1 || ! command -v clang >/dev/null 2>&1; then
  echo "fuzz: clang/clang++ not found: skipping the fuzzing step (scripts/install-deps.sh installs clang)" >&2
  exit 0
fi
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DSANDSLIDER_FUZZ=ON -DSANDSLIDER_TESTS=OFF >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target "${TARGETS[@]/#/fuzz_}"
RUNS=${SANDSLIDER_FUZZ_RUNS:-}
SEED=${SANDSLIDER_FUZZ_SEED:-1}
for t in "${TARGETS[@]}"; do
  if [ -n "$RUNS" ]; then
    # a fresh output corpus each time: what earlier runs found here must not change the inputs
    out="build-fuzz/repro/$t"
    rm -rf "$out"
    limits=(-runs="$RUNS" -seed="$SEED")
    echo "fuzz: $t, $RUNS inputs from seed $SEED" >&2
  else
    out="build-fuzz/corpus/$t"
    limits=(-max_total_time="$SECS")
    echo "fuzz: $t for $SECS s" >&2
  fi
  mkdir -p "$out"
  "./build-fuzz/tests/fuzz/fuzz_$t" "${limits[@]}" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="build-fuzz/crash-$t-" "$out" "tests/fuzz/corpus/$t" "tests/fuzz/regressions/$t" \
    2> "build-fuzz/fuzz-$t.log" || { tail -60 "build-fuzz/fuzz-$t.log" >&2; echo "fuzz: $t FAILED (log: build-fuzz/fuzz-$t.log)" >&2; exit 1; }
  grep -E "^stat::number_of_executed_units|^stat::new_units_added" "build-fuzz/fuzz-$t.log" | tr '\n' ' ' >&2
  echo >&2
done
