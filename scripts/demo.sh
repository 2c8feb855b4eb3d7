#!/usr/bin/env bash
# The README's main command: set up (packages, build: scripts/setup.sh), then simulate the `default` scenario (seed 1), run
# wheelslam on its DR with config/default.yaml, evaluate against the ground truth (prints the
# RMSE table, writes metrics.json and plots) and report the lap consistency.
#
# Usage: scripts/demo.sh [OUTPUT_DIR]
#   OUTPUT_DIR      default runs/demo; gets sim/ (simulation) and run/ (with run/evaluation/)
#   WHEELSLAM_EXE   the executable (default build/wheelslam, built by the set-up script)
#   WHEELSLAM_CONFIG  the run config (default config/default.yaml)
# Exits non-zero, naming the failed step, when any step fails.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
exe="${WHEELSLAM_EXE:-$root/build/wheelslam}"
python=/usr/bin/python3
config="${WHEELSLAM_CONFIG:-$root/config/default.yaml}"
out="${1:-$root/runs/demo}"
scenario=default
seed=1

fail() { echo "demo.sh: error: $*" >&2; exit 2; }
[[ $# -le 1 ]] || fail "usage: scripts/demo.sh [OUTPUT_DIR]"
if [[ -z "${WHEELSLAM_EXE:-}" ]]; then
  "$root/scripts/setup.sh" || fail "set-up failed"
fi
[[ -x "$exe" ]] || fail "$exe not found or not executable: build first (the set-up script, or cmake -S . -B build && cmake --build build)"
[[ -f "$config" ]] || fail "$config not found"
"$python" -c 'import numpy, scipy, matplotlib' 2>/dev/null ||
  fail "$python lacks numpy/scipy/matplotlib (Debian: apt-get install python3-numpy python3-scipy python3-matplotlib)"

step=""
trap 'status=$?; [[ $status -ne 0 ]] && echo "demo.sh: step \"$step\" failed (exit $status)" >&2' EXIT
run_step() {
  step="$1"; shift
  echo "== $step" >&2
  local start=$SECONDS
  "$@"
  echo "   ($((SECONDS - start)) s)" >&2
}

mkdir -p "$out"
# Only the two folders this script owns are replaced, so no stale file from an earlier run
# (e.g. a smoothed trajectory from a run with the back-end on) is evaluated by mistake.
rm -rf -- "$out/sim" "$out/run"

run_step "simulate scenario '$scenario' (seed $seed) -> $out/sim" \
  "$exe" simulate --scenario "$scenario" --output "$out/sim" --seed "$seed"
run_step "run $config -> $out/run" \
  "$exe" run --config "$config" --input "$out/sim/dr.bin" --output "$out/run" --seed "$seed"
run_step "evaluate against ground truth -> $out/run/evaluation" \
  "$python" "$root/evaluation/evaluate.py" --gt "$out/sim/ground_truth.csv" --run "$out/run"
run_step "lap consistency" \
  "$python" "$root/evaluation/lap_consistency.py" "$out/run"
step=""
echo "Done: plots in $out/run/evaluation/ (trajectories.png, errors.png, terrain_map.png, closures.png)" >&2
