#!/usr/bin/env bash
# The README's first command: install what is missing, build, run the main job on the default
# scenario (writes out/default/metrics.json and prints the summary table).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG"
cmake --build build -j"$(nproc)"
build/bin/mocap run scenarios/default.yaml --out out/default
