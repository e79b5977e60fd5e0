#!/usr/bin/env bash
# The live rig's latency benchmark: six fake GigE Vision cameras serve a recording of the
# default scenario at 262 fps (looped, frame ids going on), over the real protocol on loopback
# inside a private network namespace; `mocap live --rig` captures, detects, reconstructs,
# labels, solves and streams OSC. Prints each stage's median and p99 (live_metrics.json), the
# rate achieved and the frame sets lost per minute.
#
#   bench/live_latency.sh [SECONDS=60] [FPS=262] [QUEUE_FRAMES=2]
#
# The fake cameras share this machine's cores with the pipeline: on a small machine what they
# can serve, and their skew (a set is whole when its last camera delivers), are part of what
# is measured. "pipeline" is from a set being whole to its packet sent; "latency" from its
# first frame's arrival.
set -euo pipefail
seconds=${1:-60}
fps=${2:-262}
queue=${3:-2}
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${MOCAP_BIN:-$root/build/bin}"
work="${TMPDIR:-/tmp}/mocap_live_latency"
mkdir -p "$work"
if [[ ! -f "$work/rec/frames.bin" ]]; then
  echo "recording 2 s of the default scenario (once)..."
  "$bin/mocap" simulate "$root/scenarios/default.yaml" --frames 524 --out "$work/rec" > /dev/null
fi
frames=$(python3 -c "print(int($fps * $seconds))")
rm -rf "$work/run" "$work/rig.yaml"
namespace=(unshare -n)
[[ $(id -u) -eq 0 ]] || namespace=(unshare -rn)
"${namespace[@]}" bash -c "
  set -e
  ip link set lo up
  for k in 2 3 4 5 6 7; do ip addr add 127.0.0.\$k/8 dev lo; done
  '$bin/mocap' fake-cameras '$root/scenarios/default.yaml' --recording '$work/rec/frames.bin' --loop \
      --serve-fps $fps --queue-frames $queue --frames $frames --rig-out '$work/rig.yaml' > '$work/fake.log' 2>&1 &
  while [[ ! -f '$work/rig.yaml' ]]; do sleep 0.1; done
  '$bin/mocap' live --rig '$work/rig.yaml' --calib '$work/rec/calibration_true.yaml' --frames $frames \
      --osc 127.0.0.1:39539 --out '$work/run' > '$work/live.log' 2>&1 || true
  wait
"
cat "$work/live.log"
python3 - "$work/run/live_metrics.json" "$frames" "$fps" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
asked, fps = int(sys.argv[2]), float(sys.argv[3])
minutes = m["seconds"] / 60
src = m["source"]
lost = m["frame_ids_skipped"] + (asked - m["frames"] - m["frame_ids_skipped"])
print(f"asked {asked} sets at {fps:.0f} fps; handed on {m['frames']} in {m['seconds']:.1f} s ({m['fps']:.1f} sets/s)")
print(f"frame sets lost: {lost} ({lost / minutes:.1f} per minute); incomplete {src.get('incomplete_sets', 0)}; "
      f"camera losses {sum(c['losses'] for c in src.get('cameras', []))}; bad buffers {sum(c['bad_buffers'] for c in src.get('cameras', []))}")
PY
