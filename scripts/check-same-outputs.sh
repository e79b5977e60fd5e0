#!/usr/bin/env bash
# Runs scenarios with two builds of mocap and compares what they write: markers.csv, joints.csv,
# joint_centres.csv, subject.yaml byte for byte, metrics.json with its timing block aside. For
# a change that must not change results (a refactoring): build before and after, then
#   scripts/check-same-outputs.sh BEFORE/bin/mocap AFTER/bin/mocap [scenarios/x.yaml ...]
# (default: every library scenario observed analytically, the others are rendered and slow).
# At the true calibration: the wand calibration's bundle adjustment runs on several threads and
# differs in the last bits from run to run (the same build's outputs differ), the tracking
# and the figure after it do not.
# Prints one line per scenario and exits 1 when any output differs.
set -euo pipefail
cd "$(dirname "$0")/.."
before="$1" after="$2"
shift 2
scenarios=("$@")
if [[ ${#scenarios[@]} -eq 0 ]]; then
  mapfile -t scenarios < <(grep -l "path: analytic" scenarios/*.yaml)
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
strip_timing='import json, sys; m = json.load(open(sys.argv[1])); m.pop("timing", None); print(json.dumps(m, sort_keys=True))'
status=0
for s in "${scenarios[@]}"; do
  name="$(basename "$s" .yaml)"
  declare -A code
  for side in before after; do
    bin="$before"; [[ "$side" == after ]] && bin="$after"
    code[$side]=0
    "$bin" run "$s" --out "$work/$side/$name" --calibration truth > "$work/$side-$name.log" 2>&1 || code[$side]=$?
  done
  # A scenario that is not a capture (a calibration session's) is refused by both: the same
  # exit status and the same last message is the same outcome.
  if [[ ${code[before]} -ne 0 && ${code[after]} -ne 0 ]] &&
     [[ ${code[before]} -eq ${code[after]} ]] &&
     [[ "$(tail -1 "$work/before-$name.log")" == "$(tail -1 "$work/after-$name.log")" ]]; then
    echo "same      $name (both refuse it, exit ${code[before]})"
    continue
  fi
  differing=()
  for f in markers.csv joints.csv joint_centres.csv subject.yaml; do
    a="$work/before/$name/$f" b="$work/after/$name/$f"
    if [[ -e "$a" || -e "$b" ]] && ! cmp -s "$a" "$b"; then differing+=("$f"); fi
  done
  if [[ "$(python3 -c "$strip_timing" "$work/before/$name/metrics.json")" != \
        "$(python3 -c "$strip_timing" "$work/after/$name/metrics.json")" ]]; then
    differing+=("metrics.json")
  fi
  if [[ ${#differing[@]} -eq 0 ]]; then
    echo "same      $name"
  else
    echo "DIFFERENT $name: ${differing[*]}"
    status=1
  fi
done
exit "$status"
