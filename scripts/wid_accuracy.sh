#!/usr/bin/env bash
# Wheel-INS on the WID trials 02, 04, 08 (IMU1, IMU3) against the RTK track: with the README's
# nominal 0.29 m radius, and with a radius per wheel calibrated on trial 08 (0.29 x the similarity
# scale wid_evaluate.py reports there) and validated on 02 and 04.
# Usage: scripts/wid_accuracy.sh OUT_DIR   (needs ../shared/data/wid)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
exe="$root/build/wheelslam"
wid="$root/../shared/data/wid"
out="${1:?usage: wid_accuracy.sh OUT_DIR}"
[[ -d $wid ]] || { echo "wid_accuracy.sh: $wid is absent" >&2; exit 2; }
mkdir -p "$out"
declare -A radius
for imu in IMU1 IMU3; do
  cfg="$root/config/ins/wid_${imu,,}.yaml"
  "$exe" ins --config "$cfg" --imu "$wid/trial08/$imu.csv" --output "$out/cal-$imu" --quiet
  /usr/bin/python3 "$root/evaluation/wid_evaluate.py" --gnss "$wid/trial08/GNSS.csv" \
    --ins "$out/cal-$imu" --json "$out/cal-$imu.json" > /dev/null
  radius[$imu]=$(/usr/bin/python3 -c "import json; print(round(0.29 * json.load(open('$out/cal-$imu.json'))['similarity_scale'], 4))")
done
echo "| trial | IMU | radius [m] | offset [s] | corr. | SE(2) final | SE(2) + antenna offset | raw, fitted heading | raw, heading auto (GNSS track; fit would add) |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---:|"
for kind in nominal calibrated; do
  for trial in trial02 trial04 trial08; do
    for imu in IMU1 IMU3; do
      r=0.29
      [[ $kind == calibrated ]] && r=${radius[$imu]}
      dir="$out/$kind-$trial-$imu"
      "$exe" ins --config "$root/config/ins/wid_${imu,,}.yaml" --imu "$wid/$trial/$imu.csv" \
        --output "$dir" --quiet --set ins.mounting.wheel_radius_m=$r
      /usr/bin/python3 "$root/evaluation/wid_evaluate.py" --gnss "$wid/$trial/GNSS.csv" \
        --ins "$dir" --json "$dir.json" > /dev/null
      # The same with initial_heading_deg: auto from the trial's GNSS track.
      "$exe" ins --config "$root/config/ins/wid_${imu,,}.yaml" --imu "$wid/$trial/$imu.csv" \
        --output "$dir-auto" --quiet --set ins.mounting.wheel_radius_m=$r \
        --set ins.alignment.initial_heading_deg=auto \
        --set "ins.alignment.heading_track.file=$wid/$trial/GNSS.csv" \
        --set ins.alignment.heading_track.latitude_column=Lat_GNSS \
        --set ins.alignment.heading_track.longitude_column=Long_GNSS
      /usr/bin/python3 "$root/evaluation/wid_evaluate.py" --gnss "$wid/$trial/GNSS.csv" \
        --ins "$dir-auto" --json "$dir-auto.json" > /dev/null
      /usr/bin/python3 - "$dir.json" "$trial" "$imu" "$r" "$kind" "$dir-auto.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
a = json.load(open(sys.argv[6]))
note = " (calibration trial)" if sys.argv[5] == "calibrated" and sys.argv[2] == "trial08" else ""
print(f"| {sys.argv[2][5:]}{note} | {sys.argv[3]} | {sys.argv[4]} | {r['clock_offset_s']:.2f} | "
      f"{r['speed_correlation']:.3f} | {r['aligned_final_error_percent']:.2f} % | "
      f"{r['offset_final_error_percent']:.2f} % | {r['raw_final_error_percent']:.2f} % "
      f"({r['fitted_heading_deg']:.1f} deg) | {a['own_heading_final_error_percent']:.2f} % "
      f"({a['fitted_heading_deg']:+.2f} deg) |")
PY
    done
  done
done
