#!/bin/bash
# The slider against LAMMPS on the growth-rate map's scene (assets/scenes/stability_small.toml, the
# paper's slider at l = 12 mm): a 100 mm bed integrated whole by both codes, 3 l of drive with a kick
# at 1 l, on three beds, with the paper's slider and with the frictionless one.
#   scripts/stability/slider_vs_lammps.sh BIN OUT_ROOT
set -euo pipefail
BIN=${1:-build/sandslider}
OUT=${2:-out/slider_vs_lammps}
for seed in 1 2 3; do
  for surf in paper f0; do
    extra=()
    [ "$surf" = f0 ] && extra=(--set slider.friction=0)
    nice -n 10 "$BIN" bench slider-lammps assets/scenes/stability_small.toml --set bed.length_mm=100 \
      --set bed.seed=$seed --set kick.at_mm=[12] "${extra[@]}" --distance-mm 36 --from-mm 6 -q \
      --out "$OUT/${surf}_s$seed" > "$OUT/${surf}_s$seed.txt" 2>&1 || echo "exit $? for ${surf}_s$seed" >> "$OUT/${surf}_s$seed.txt"
  done
done
