#!/usr/bin/env bash
# The whole chain from raw wheel IMU on every simulated scenario: simulate --imu (default noise),
# then `ins` -> `run` -> evaluate.py, beside `run` -> evaluate.py on the simulator's own dr.bin.
# Prints position RMSE [m] of the DR, filter and smoothed trajectories for both starts.
# Usage: scripts/ins_chain.sh OUT_DIR [SEEDS...]   (default seeds 1 2 3)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
exe="$root/build/wheelslam"
out="${1:?usage: ins_chain.sh OUT_DIR [SEEDS...]}"
shift
seeds=("$@")
[[ ${#seeds[@]} -eq 0 ]] && seeds=(1 2 3)
mkdir -p "$out"
printf '| scenario | seed | start | DR RMSE [m] | filter RMSE [m] | smoothed RMSE [m] | DR heading RMSE [deg] |\n'
printf '|---|---:|---|---:|---:|---:|---:|\n'
for scenario_file in "$root"/config/scenarios/*.yaml; do
  scenario="$(basename "$scenario_file" .yaml)"
  for seed in "${seeds[@]}"; do
    dir="$out/$scenario-$seed"
    "$exe" simulate --scenario "$scenario" --seed "$seed" --output "$dir/sim" --imu 2>/dev/null
    "$exe" ins --config "$dir/sim/ins.yaml" --imu "$dir/sim/imu.bin" --output "$dir/ins" --quiet
    for start in sim ins; do
      input="$dir/sim/dr.bin"
      [[ $start == ins ]] && input="$dir/ins/dr.bin"
      "$exe" run --config "$root/config/default.yaml" --input "$input" --output "$dir/run_$start" \
        --quiet
      /usr/bin/python3 "$root/evaluation/evaluate.py" --gt "$dir/sim/ground_truth.csv" \
        --run "$dir/run_$start" --no-plots > "$dir/run_$start.evaluation.txt"
      /usr/bin/python3 - "$dir/run_$start/evaluation/metrics.json" "$scenario" "$seed" "$start" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["trajectories"]
cell = lambda k: f"{m[k]['position_rmse_m']:.2f}" if k in m else "-"
label = {"sim": "simulator dr.bin", "ins": "raw IMU -> ins"}[sys.argv[4]]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {label} | {cell('dr')} | {cell('filter')} | "
      f"{cell('smoothed')} | {m['dr']['heading_rmse_deg']:.2f} |")
PY
    done
  done
done
