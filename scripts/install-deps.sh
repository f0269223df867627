#!/usr/bin/env bash
# Installs the Debian 12 packages sandslider needs. Idempotent: installs only what is missing,
# and does nothing (no apt-get update) when everything is already there.
set -euo pipefail
PKGS=(
  build-essential cmake pkg-config
  libbox2d-dev libeigen3-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  libosmesa6-dev libegl-dev libgl-dev libpng-dev
  libavcodec-dev libavformat-dev libswscale-dev libavutil-dev ffmpeg
  libfreetype-dev fonts-dejavu-core
  libplplot-dev libhdf5-dev libreadline-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  lammps
  gnuplot-nox  # the study figures of scripts/instability and scripts/stability
  clang libclang-rt-dev  # libFuzzer targets (scripts/fuzz.sh); libclang-rt-dev holds the libFuzzer runtime
  python3-vtk9  # VTK's own readers check the .vtp/.pvd/.vti files of export and flow (tests/app; skipped without it)
  libcpp-httplib-dev  # the HTTP server of `sandslider serve` (app/serve.cpp)
  chromium  # the headless browser of the viewer's end-to-end test (tests/app/test_serve.cpp; skipped without it)
  munge slurmctld slurmd slurm-client  # the single-node Slurm of scripts/slurm_local.sh (ctest Sweep.SlurmCluster; skipped without it)
)
missing=()
for p in "${PKGS[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present" >&2
  exit 0
fi
echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
