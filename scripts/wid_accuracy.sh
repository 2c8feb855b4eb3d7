#!/usr/bin/env bash
# Wheel-INS on the WID trials 02, 04, 08 (IMU1, IMU3) against the RTK track: with the README's
# nominal 0.29 m radius, and with a radius per wheel calibrated on trial 08 (0.29 x the similarity
# scale wid_evaluate.py reports there) and validated on 02 and 04. The antenna is not over the
# wheel: the wheel's lateral offset from the antenna is estimated from the speeds (wid_evaluate.py,
# wheel speed - antenna speed = offset x yaw rate; no position fit), averaged over the three
# trials per wheel, and the SE(2) figure repeated with the ins track moved to the antenna by it
# (the forward offset is unknown and taken as 0). Third, leave-one-out: each trial with a radius
# per wheel calibrated on the other two trials (0.29 x the mean of their similarity scales with the
# nominal radius), so no trial's figure uses its own GNSS track.
# Usage: scripts/wid_accuracy.sh OUT_DIR   (needs ../shared/data/wid)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
exe="$root/build/wheelslam"
wid="$root/../shared/data/wid"
out="${1:?usage: wid_accuracy.sh OUT_DIR}"
[[ -d $wid ]] || { echo "wid_accuracy.sh: $wid is absent" >&2; exit 2; }
mkdir -p "$out"
py=/usr/bin/python3
declare -A radius lateral
# ins_runs DIR RADIUS TRIAL IMU: the ins run into DIR (initial heading 0, fitted by the
# evaluation) and into DIR-auto (heading auto from the trial's GNSS track).
ins_runs() {
  local dir=$1 r=$2 trial=$3 imu=$4
  local common=(--config "$root/config/ins/wid_${imu,,}.yaml" --imu "$wid/$trial/$imu.csv" --quiet
                --set ins.mounting.wheel_radius_m="$r")
  "$exe" ins "${common[@]}" --output "$dir"
  "$exe" ins "${common[@]}" --output "$dir-auto" \
    --set ins.alignment.initial_heading_deg=auto \
    --set "ins.alignment.heading_track.file=$wid/$trial/GNSS.csv" \
    --set ins.alignment.heading_track.latitude_column=Lat_GNSS \
    --set ins.alignment.heading_track.longitude_column=Long_GNSS
}
for imu in IMU1 IMU3; do
  cfg="$root/config/ins/wid_${imu,,}.yaml"
  "$exe" ins --config "$cfg" --imu "$wid/trial08/$imu.csv" --output "$out/cal-$imu" --quiet
  $py "$root/evaluation/wid_evaluate.py" --gnss "$wid/trial08/GNSS.csv" \
    --ins "$out/cal-$imu" --json "$out/cal-$imu.json" > /dev/null
  radius[$imu]=$($py -c "import json; print(round(0.29 * json.load(open('$out/cal-$imu.json'))['similarity_scale'], 4))")
done
# The ins runs: nominal and calibrated radius, initial heading 0 (fitted) and auto.
for kind in nominal calibrated; do
  for trial in trial02 trial04 trial08; do
    for imu in IMU1 IMU3; do
      r=0.29
      [[ $kind == calibrated ]] && r=${radius[$imu]}
      dir="$out/$kind-$trial-$imu"
      ins_runs "$dir" "$r" "$trial" "$imu"
      $py "$root/evaluation/wid_evaluate.py" --gnss "$wid/$trial/GNSS.csv" \
        --ins "$dir" --json "$dir.json" > /dev/null
    done
  done
done
# Leave-one-out: the radius of each trial from the other two trials' nominal runs.
declare -A loo
for trial in trial02 trial04 trial08; do
  for imu in IMU1 IMU3; do
    loo[$trial-$imu]=$($py -c "
import json
s = [json.load(open(f'$out/nominal-{t}-$imu.json'))['similarity_scale']
     for t in ('trial02', 'trial04', 'trial08') if t != '$trial']
print(round(0.29 * sum(s) / len(s), 4))")
    ins_runs "$out/loo-$trial-$imu" "${loo[$trial-$imu]}" "$trial" "$imu"
  done
done
# The lateral offset per wheel: the mean over the trials of the nominal runs.
for imu in IMU1 IMU3; do
  lateral[$imu]=$($py -c "
import json, sys
v = [json.load(open(f'$out/nominal-{t}-$imu.json'))['wheel_left_of_antenna_m'] for t in ('trial02', 'trial04', 'trial08')]
print(round(sum(v) / len(v), 2))")
  echo "$imu: wheel ${lateral[$imu]} m left of the antenna (mean of trials 02, 04, 08, from the speeds)"
done
echo
echo "| trial | IMU | radius [m] | offset [s] | corr. | SE(2) final | wheel left of antenna, this trial [m] | SE(2), antenna at the wheel (mean lateral offset) | SE(2) + fitted offset fwd / right [m] | raw, fitted heading | raw, heading auto (GNSS track; fit would add) |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for kind in nominal calibrated loo; do
  for trial in trial02 trial04 trial08; do
    for imu in IMU1 IMU3; do
      r=0.29
      [[ $kind == calibrated ]] && r=${radius[$imu]}
      [[ $kind == loo ]] && r=${loo[$trial-$imu]}
      dir="$out/$kind-$trial-$imu"
      right=${lateral[$imu]}  # the wheel L m left of the antenna: the antenna L m right of it
      $py "$root/evaluation/wid_evaluate.py" --gnss "$wid/$trial/GNSS.csv" \
        --ins "$dir" --json "$dir.json" --antenna-offset-m 0 "$right" > /dev/null
      $py "$root/evaluation/wid_evaluate.py" --gnss "$wid/$trial/GNSS.csv" \
        --ins "$dir-auto" --json "$dir-auto.json" > /dev/null
      $py - "$dir.json" "$trial" "$imu" "$r" "$kind" "$dir-auto.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
a = json.load(open(sys.argv[6]))
note = {"calibrated": " (calibration trial)" if sys.argv[2] == "trial08" else "",
        "loo": " (radius from " + " and ".join(t for t in ("02", "04", "08") if t != sys.argv[2][5:]) +
               ")"}.get(sys.argv[5], "")
fo = r["antenna_offset_forward_right_m"]
print(f"| {sys.argv[2][5:]}{note} | {sys.argv[3]} | {sys.argv[4]} | {r['clock_offset_s']:.2f} | "
      f"{r['speed_correlation']:.3f} | {r['aligned_final_error_percent']:.2f} % | "
      f"{r['wheel_left_of_antenna_m']:+.2f} | {r['given_offset_final_error_percent']:.2f} % | "
      f"{r['offset_final_error_percent']:.2f} % ({fo[0]:+.1f} / {fo[1]:+.1f}) | "
      f"{r['raw_final_error_percent']:.2f} % "
      f"({r['fitted_heading_deg']:.1f} deg) | {a['own_heading_final_error_percent']:.2f} % "
      f"({a['fitted_heading_deg']:+.2f} deg) |")
PY
    done
  done
done
