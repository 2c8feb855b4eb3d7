#!/usr/bin/env bash
# The wheel-radius scale state on the WID trials 02, 04, 08 (IMU1, IMU3), nominal radius 0.29 m:
# without it (today's 21-state filter), with a prior std of 2 % and 1 %, each with and without
# the alignment's tilt / accelerometer-bias correlation. Per run: the SE(2) final error and RMS,
# the raw final error with the fitted heading, the speed scale against the GNSS speeds
# (wid_evaluate.py), the estimated radius scale with its std, and the axle gyro's scale factor
# with its std. The radius scale the GNSS speeds imply is about 1 / speed scale - 1 of the run
# without the state (docs/experiments/ins-wheel-radius-scale.md).
# Usage: scripts/wid_radius_scale.sh OUT_DIR
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
exe="$root/build/wheelslam"
wid="$root/../shared/data/wid"
out="${1:?usage: wid_radius_scale.sh OUT_DIR}"
[[ -d $wid ]] || { echo "wid_radius_scale.sh: $wid is absent" >&2; exit 2; }
mkdir -p "$out"
py=/usr/bin/python3
echo "| variant | trial | IMU | SE(2) final | SE(2) RMS [m] | raw, fitted heading | speed scale | radius scale (std) | axle gyro scale (std) |"
echo "|---|---|---|---:|---:|---:|---:|---:|---:|"
for variant in "off 0 false" "2% 0.02 false" "2%+tilt 0.02 true" "1% 0.01 false" "1%+tilt 0.01 true"; do
  read -r name std tilt <<< "$variant"
  for trial in 02 04 08; do
    for imu in IMU1 IMU3; do
      dir="$out/${name//%/pc}-$trial-$imu"
      "$exe" ins --config "$root/config/ins/wid_${imu,,}.yaml" --imu "$wid/trial$trial/$imu.csv" \
        --output "$dir" --quiet --set ins.mounting.wheel_radius_scale_std=$std \
        --set ins.alignment.tilt_from_accel_bias=$tilt
      $py "$root/evaluation/wid_evaluate.py" --gnss "$wid/trial$trial/GNSS.csv" --ins "$dir" \
        --json "$dir.json" > /dev/null
      $py - "$dir" "$name" "$trial" "$imu" <<'PY'
import json, sys
d, name, trial, imu = sys.argv[1:]
r = json.load(open(d + ".json"))
f = json.load(open(d + "/summary.json"))["final"]
print(f"| {name} | {trial} | {imu} | {r['aligned_final_error_percent']:.2f} % | "
      f"{r['aligned_rms_m']:.2f} | {r['raw_final_error_percent']:.2f} % "
      f"({r['fitted_heading_deg']:.1f} deg) | {r['speed_scale']:.4f} | "
      f"{100 * f['wheel_radius_scale']:+.2f} % ({100 * f['wheel_radius_scale_std']:.2f} %) | "
      f"{1e6 * f['gyro_scale'][2]:+.0f} ({1e6 * f['gyro_scale_std'][2]:.0f}) ppm |")
PY
    done
  done
done
