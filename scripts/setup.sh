#!/usr/bin/env bash
# One command for a fresh Debian 12 machine: installs what is missing (apt-get, idempotent),
# builds sandslider (CMake, Release) and runs the main job on the default scene.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
SCENE=${SANDSLIDER_SCENE:-assets/scenes/demo.toml}
OUT=${SANDSLIDER_OUT:-out/demo}
echo "setup: running the main job: build/sandslider run $SCENE --out $OUT" >&2
./build/sandslider run "$SCENE" --out "$OUT"
echo "setup: done; see $OUT/ (summary.json, signals.csv, topography.csv, frames and video when the scene asks)" >&2
