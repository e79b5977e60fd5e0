#!/usr/bin/env bash
# Fuzzes the file readers (C3D, TRC, markers.csv, BVH) with libFuzzer: builds io/fuzz/ with
# clang (-fsanitize=fuzzer,address,undefined) in build-fuzz, runs each reader for SECONDS
# (default 20) over its seed corpus (io/fuzz/corpus/<reader>, read only; new inputs go to
# build-fuzz/corpus/<reader>), and exits non-zero if any reader crashed, leaked, hung or
# tripped a sanitizer (the input is saved as build-fuzz/crash/<reader>-*).
#   scripts/fuzz-readers.sh [SECONDS]
#   FUZZ_MERGE=1 scripts/fuzz-readers.sh 60   # then merge new coverage into io/fuzz/corpus
# Needs clang-14 and libclang-rt-14-dev (Debian 12).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-20}"
cxx="${FUZZ_CXX:-$(command -v clang++-14 || command -v clang++ || true)}"
if [[ -z "$cxx" ]]; then
  echo "fuzz-readers: clang++ not found (apt-get install clang-14 libclang-rt-14-dev)" >&2
  exit 1
fi
cmake -S io/fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build-fuzz -j"$(nproc)"
mkdir -p build-fuzz/crash
# One reader's run; its exit status says whether it found anything.
fuzz_one() {
  local reader="$1"
  mkdir -p "build-fuzz/corpus/$reader"
  # -timeout: one input taking 10 s is a hang; -rss_limit_mb: a reader that sizes memory from a
  # corrupt count fails here.
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "build-fuzz/${reader}_reader_fuzz" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len=16384 -dict="io/fuzz/$reader.dict" -artifact_prefix="build-fuzz/crash/$reader-" \
    -print_final_stats=1 "build-fuzz/corpus/$reader" "io/fuzz/corpus/$reader" \
    >"build-fuzz/$reader.log" 2>&1
}
# libFuzzer runs on one core: as many readers at once as there are cores.
readers=(c3d trc markers_csv bvh)
jobs="$(nproc)"
failed=()
for ((i = 0; i < ${#readers[@]}; i += jobs)); do
  batch=("${readers[@]:i:jobs}")
  pids=()
  for reader in "${batch[@]}"; do
    echo "fuzz-readers: $reader for ${seconds} s"
    fuzz_one "$reader" &
    pids+=($!)
  done
  for k in "${!batch[@]}"; do
    reader="${batch[$k]}"
    if ! wait "${pids[$k]}"; then
      failed+=("$reader")
      tail -n 40 "build-fuzz/$reader.log" >&2
    else
      grep -E "^stat::number_of_executed_units|^#[0-9]+.*DONE" "build-fuzz/$reader.log" | tail -n 2
    fi
  done
done
if [[ "${FUZZ_MERGE:-0}" == 1 ]]; then
  for reader in "${readers[@]}"; do
    # Inputs that add coverage, cut to a small size so that the checked-in corpus stays small
    # (a C3D file of a few frames is 1.5-2 KB).
    max_len=300
    [[ "$reader" == c3d || "$reader" == bvh ]] && max_len=1536
    "build-fuzz/${reader}_reader_fuzz" -merge=1 -max_len="$max_len" "io/fuzz/corpus/$reader" "build-fuzz/corpus/$reader" \
      >>"build-fuzz/$reader.log" 2>&1
  done
fi
if ((${#failed[@]})); then
  echo "fuzz-readers: FAILED: ${failed[*]} (logs in build-fuzz/, inputs in build-fuzz/crash/)" >&2
  exit 1
fi
echo "fuzz-readers: ok (${seconds} s per reader)"
