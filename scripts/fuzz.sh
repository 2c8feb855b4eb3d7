#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) into build-fuzz/ and runs each for a fixed
# time from its seed corpus (fuzz/corpus/TARGET, working copy in build-fuzz/corpus/TARGET), after
# replaying the regression corpus (fuzz/regressions/TARGET: every bug of issue 9).
#   scripts/fuzz.sh [SECONDS per target, default 60] [TARGET ...]
#   scripts/fuzz.sh --regressions-only
# Limits per input: 10 s, 2 GiB RSS, 2 GiB per allocation. A crash, a sanitizer report, a hang or
# an allocation over the limit stops the target with its reproducer in build-fuzz/crashes/TARGET;
# the script exits 1 then. Prints executions and time per target.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build-fuzz"
seconds=60
regressions_only=0
targets=()
for a in "$@"; do
  case "$a" in
    --regressions-only) regressions_only=1 ;;
    [0-9]*) seconds="$a" ;;
    *) targets+=("$a") ;;
  esac
done
((${#targets[@]})) || targets=(fuzz_dr_binary fuzz_dr_text fuzz_config fuzz_scenario fuzz_g2o fuzz_imu_binary
                             fuzz_imu_csv fuzz_nav fuzz_map_rows)

CC=clang CXX=clang++ cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DWHEELSLAM_BUILD_FUZZERS=ON \
  -DWHEELSLAM_SANITIZE=address,undefined,fuzzer-no-link -DWHEELSLAM_BUILD_TESTS=OFF \
  -DWHEELSLAM_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j2 --target "${targets[@]}" >/dev/null

export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:allocator_may_return_null=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
limits=(-timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048)
status=0
for t in "${targets[@]}"; do
  exe="$build/fuzz/$t"
  regressions=("$root/fuzz/regressions/$t"/*)
  seeds=("$root/fuzz/corpus/$t"/*)
  # Every regression and seed input, once each.
  if ! "$exe" "${limits[@]}" "${regressions[@]}" "${seeds[@]}" >"$build/$t.replay.log" 2>&1; then
    echo "fuzz.sh: $t: a regression input fails; see $build/$t.replay.log" >&2
    status=1
    continue
  fi
  echo "fuzz.sh: $t: ${#regressions[@]} regression and ${#seeds[@]} seed inputs pass" >&2
  ((regressions_only)) && continue
  corpus="$build/corpus/$t"
  crashes="$build/crashes/$t"
  mkdir -p "$corpus" "$crashes"
  cp -n "$root/fuzz/corpus/$t"/* "$corpus"/ 2>/dev/null || true
  start=$(date +%s.%N)
  if ! "$exe" "${limits[@]}" -max_total_time="$seconds" -print_final_stats=1 \
       -artifact_prefix="$crashes/" "$corpus" >"$build/$t.log" 2>&1; then
    echo "fuzz.sh: $t: FAILED; reproducer in $crashes, log $build/$t.log" >&2
    status=1
  fi
  end=$(date +%s.%N)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$build/$t.log" | tail -1)
  units=$(ls "$corpus" | wc -l)
  printf 'fuzz.sh: %s: %s executions in %.1f s, corpus %s inputs\n' "$t" "${execs:-?}" \
    "$(awk -v a="$start" -v b="$end" 'BEGIN{print b-a}')" "$units" >&2
done
exit $status
