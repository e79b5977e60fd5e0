#!/usr/bin/env bash
# The README's second command (and CI's): install what is missing, build, run every test:
# the release build's whole suite, then the unit tests again under ASan + UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
jobs="$(nproc)"
# Each stage's wall time, for the suite's 20-minute budget on 2 cores.
stage() { echo "mocap: $1 done at ${SECONDS} s"; }
# Style first, in seconds: every C++ file as clang-format 14 writes it (.clang-format; other
# versions lay some lines out otherwise), no function over 100 lines, a test beside every unit.
if ! git ls-files -z '*.cc' '*.h' | xargs -0 clang-format-14 --dry-run -Werror; then
  echo "mocap: the files above differ from clang-format's layout (clang-format-14 -i FILE fixes one)"
  exit 1
fi
python3 scripts/long-functions.py
python3 scripts/units-without-tests.py
stage "style"
# -g1: line tables only (backtraces keep file and line); full -g made every object 8x larger and
# cost a third more compile time (measured on ik/subject.cc and recon/any_pose_labeler.cc).
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG"
cmake --build build -j"$jobs"
stage "release build"
# Sanitizers: unit tests only (the render tests run llvmpipe, which ASan slows tenfold).
# -O1: the usual for sanitized builds (asserts stay on); -O0 made the Ceres-based tests crawl.
# Clang (installed for the fuzzers): it built the sanitized tests in 266 s (172 steps) where GCC took 406 s (149)
# on 2 cores, and a second compiler checks the code (its warnings found four unused fields).
# The sanitized build runs beside the release tests at the lowest priority: it takes the CPU
# time they leave idle (replays paced in real time, cameras timing out, a browser waiting on a
# page) and yields the rest to them (measured on 2 cores: the tests 422 s instead of 378 s, the
# sanitizer build done 332 s after them instead of 406 s). Not in a session of its own: Linux's autogroups share the
# CPU between sessions equally, whatever their nice (a setsid build slowed the tests twofold).
# Job control gives it a process group, so that a failing test stops it too.
set -m
nice -n 19 bash -c '
  CC=clang-14 CXX=clang++-14 cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g1 -O1" \
    -DMOCAP_SANITIZE=ON -DMOCAP_BUILD_BENCH=OFF &&
  cmake --build build-asan -j"$1" --target unit_tests' _ "$jobs" > build/sanitizer-build.log 2>&1 &
asan_build=$!
set +m
trap 'kill -- -"$asan_build" 2> /dev/null || true' EXIT
(cd build && ctest -j"$jobs" --output-on-failure --timeout 900)
stage "release tests"
if ! wait "$asan_build"; then
  cat build/sanitizer-build.log
  echo "mocap: the sanitizer build failed (its log above)"
  exit 1
fi
tail -n 1 build/sanitizer-build.log
stage "sanitizer build"
(cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest -j"$jobs" -L unit --output-on-failure --timeout 900)
stage "sanitizer tests"

# libFuzzer on the marker file readers (clang, ASan + UBSan), each from its checked-in corpus.
scripts/fuzz-readers.sh 10
stage "fuzzers"
