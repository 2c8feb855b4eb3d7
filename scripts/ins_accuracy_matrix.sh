#!/usr/bin/env bash
# Wheel-INS on simulated raw IMU: every scenario x seeds, clean and with the default noise:
# simulate --imu, ins, evaluation/ins_accuracy.py (ins DR and navigation against the truth, beside
# the simulator's own dr.bin). Clean = no IMU errors and no simulator DR errors.
# Usage: scripts/ins_accuracy_matrix.sh OUT_DIR [SEEDS...]   (default seeds 1 2 3)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
exe="$root/build/wheelslam"
out="${1:?usage: ins_accuracy_matrix.sh OUT_DIR [SEEDS...]}"
shift
seeds=("${@:-1 2 3}")
[[ $# -eq 0 ]] && seeds=(1 2 3)
clean=(--set imu.gyro_arw_deg_per_sqrt_h=0 --set imu.accel_vrw_mps_per_sqrt_h=0
       --set imu.gyro_bias_deg_per_h=0 --set imu.accel_bias_mgal=0 --set imu.gyro_scale_ppm=0
       --set imu.accel_scale_ppm=0
       --set errors.distance_scale_std=0 --set errors.heading_drift_deg_per_100m=0
       --set errors.heading_bias_std_deg_per_100m=0 --set errors.angle_random_walk_deg_per_sqrt_h=0
       --set errors.heading_jitter_deg=0 --set errors.roll_slow_std_deg=0
       --set errors.roll_fast_std_deg=0 --set errors.roll_white_std_deg=0)
mkdir -p "$out"
for scenario_file in "$root"/config/scenarios/*.yaml; do
  scenario="$(basename "$scenario_file" .yaml)"
  for seed in "${seeds[@]}"; do
    for noise in clean noisy; do
      dir="$out/$scenario-$seed-$noise"
      extra=()
      [[ $noise == clean ]] && extra=("${clean[@]}")
      "$exe" simulate --scenario "$scenario" --seed "$seed" --output "$dir/sim" --imu "${extra[@]}" 2>/dev/null
      "$exe" ins --config "$dir/sim/ins.yaml" --imu "$dir/sim/imu.bin" --output "$dir/ins" --quiet
      /usr/bin/python3 "$root/evaluation/ins_accuracy.py" --sim "$dir/sim" --ins "$dir/ins" \
        --json "$dir/accuracy.json" > "$dir/accuracy.txt"
      echo "== $scenario seed $seed $noise"
      cat "$dir/accuracy.txt"
    done
  done
done
