#!/usr/bin/env bash
# ctest's blender_import (label blender), opt-in: skipped (exit 77) unless MOCAP_BLENDER=1, as
# scripts/test-blender.sh sets it. Writes the sample figure files with TOOL
# (figure_sample_files) into a temporary folder and has Blender import and check them.
#   tests/blender/run_import_check.sh TOOL
set -euo pipefail
if [[ "${MOCAP_BLENDER:-0}" != 1 ]]; then
  echo "blender_import: skipped (opt-in: scripts/test-blender.sh, or MOCAP_BLENDER=1 ctest -L blender)"
  exit 77
fi
if (($# != 1)); then
  echo "usage: tests/blender/run_import_check.sh FIGURE_SAMPLE_FILES_TOOL" >&2
  exit 2
fi
root="$(cd "$(dirname "$0")/../.." && pwd)"
if ! command -v blender >/dev/null; then
  echo "blender_import: blender is not installed (apt-get install --no-install-recommends blender)" >&2
  exit 1
fi
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
MOCAP_ROOT="$root" "$1" "$dir"
blender -b --factory-startup --python-exit-code 1 --python "$root/tests/blender/import_check.py" -- \
  "$dir/figure.bvh" "$dir/figure.glb" "$dir/expected.json"
