#!/usr/bin/env bash
# Opt-in check (not part of test-all.sh): Blender 3.4 (Debian's) imports the figure files
# mocap writes (BVH and glTF binary) and must find every joint where Figure::Place puts it
# (tests/blender/import_check.py). Installs blender when missing, builds the sample writer and
# runs the ctest test labelled `blender`. MOCAP_BUILD_DIR picks the build folder (default build).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
if ! command -v blender >/dev/null; then
  echo "mocap: installing blender"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends blender
fi
build="${MOCAP_BUILD_DIR:-build}"
jobs="${MOCAP_JOBS:-$(nproc)}"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build "$build" -j"$jobs" --target figure_sample_files
(cd "$build" && MOCAP_BLENDER=1 ctest -L blender -V)
