#!/usr/bin/env bash
# The test command of the README (CI runs it through .ci/run):
#   1. set up (packages, Release build in build/) and every test with ctest;
#   2. the same suite built with ASan + UBSan (gcc, -O1, no benchmarks) in build-asan/;
#   3. the fuzz targets (clang, build-fuzz/): the regression corpus of every input bug found so
#      far, then a short pass of WHEELSLAM_FUZZ_SECONDS (default 5) per target.
# WHEELSLAM_TEST_QUICK=1 runs step 1 only (for a quick local check; CI runs all three).
# Extra arguments go to both ctest runs (e.g. -R cli).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
start=$(date +%s)
stage() { echo "test.sh: $1 after $(( $(date +%s) - start )) s" >&2; }
"$root/scripts/setup.sh"
stage "Release build done"
(cd "$root/build" && ctest --output-on-failure -j2 "$@")
stage "Release suite passed"
if [[ "${WHEELSLAM_TEST_QUICK:-0}" == 1 ]]; then exit 0; fi

echo "test.sh: the suite under ASan + UBSan (build-asan/)" >&2
cmake -S "$root" -B "$root/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DWHEELSLAM_SANITIZE=address,undefined \
  -DWHEELSLAM_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$root/build-asan" -j2
stage "ASan+UBSan build done"
(cd "$root/build-asan" &&
  ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1" \
  UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
  ctest --output-on-failure -j2 "$@")
stage "ASan+UBSan suite passed"

echo "test.sh: fuzz targets: regression corpus and ${WHEELSLAM_FUZZ_SECONDS:-5} s each" >&2
"$root/scripts/fuzz.sh" "${WHEELSLAM_FUZZ_SECONDS:-5}"
echo "test.sh: all passed in $(( $(date +%s) - start )) s" >&2
