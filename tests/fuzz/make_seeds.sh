#!/usr/bin/env bash
# Writes the seed corpora of the state and recording targets from a real bed, partial bed,
# checkpoint and recording of the scene in fuzz_targets.h (kStateScene), made by BIN.
# Usage: tests/fuzz/make_seeds.sh build/sandslider
# Each seed is one mode byte (see fuzz_targets.h) followed by the file.
set -euo pipefail
BIN=$(realpath "$1")
HERE=$(cd "$(dirname "$0")" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
cd "$T"
# the same text as kStateScene
printf '[bed]\nlength_mm = 14\nthickness_mm = 1\n[contact]\nkn_N_per_m = 100\n[slider]\nlength_mm = 2\nmass_g = 0.002\n[run]\ndistance_mm = 1\nrest_time_s = 0.002\n[window]\nahead_mm = 1.5\nbehind_mm = 1.5\n[output]\nrecording_every_mm = 0.25\n' > s.toml
SANDSLIDER_BED_STOP_AT_STEP=600 "$BIN" bed s.toml --cache c -q 2>/dev/null || test $? = 130
cp c/*.partial.state partial.state
"$BIN" bed s.toml --cache c --out b -q >/dev/null
SANDSLIDER_STOP_AT_STEP=300 "$BIN" run s.toml --cache c --out r -q 2>/dev/null || test $? = 130
seed() { { printf "\\x$1"; cat "$2"; } > "$3"; }
S="$HERE/corpus/state" R="$HERE/corpus/recording"
mkdir -p "$S" "$R"
seed 00 b/bed.state "$S/bed_as_is"
seed 01 b/bed.state "$S/bed_fixed_sums"
seed 01 partial.state "$S/partial_bed"
seed 03 r/checkpoint.state "$S/checkpoint"
seed 02 r/checkpoint.state "$S/checkpoint_as_is"
seed 01 r/recording.ssrec "$R/unfinished"
seed 03 r/recording.ssrec "$R/unfinished_verified"
head -c 600 r/recording.ssrec > cut.ssrec
seed 00 cut.ssrec "$R/truncated"
ls -l "$S" "$R"
