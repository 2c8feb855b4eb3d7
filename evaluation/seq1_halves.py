#!/usr/bin/python3
"""The real-data check of localization in a prior map: Seq. 1 split in two halves.

The first half of the shipped Wheel-INS file (the paper's Seq. 1, `config/seq1.yaml`) is run as
it is: its output folder is the map. The second half is a later drive: its DR rows from the
middle on, started from the first half's smoothed end pose plus an error (--start-error-m,
--start-error-deg; the start's stds --start-std-m, --start-std-deg), run once in the map
(`--prior-map`), once jointly with the map (`--joint`: the first half smoothed again with it, the
joint run's joint_map/1) and once alone from the same start. Without ground truth the judge is the map:
for every smoothed pose of the second half, the distance to the nearest smoothed pose of the
first half that heads the same way (within 30 deg), i.e. how well the later drive's laps lie on
the map's; beside it each run's own lap consistency (evaluation/lap_consistency.py's measure).

Usage: seq1_halves.py [--exe build/wheelslam] [--seeds 10] [--work DIR] [--json FILE]
Exit codes: 0 ok, 2 usage, 3 the Seq. 1 file is missing or invalid.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
from typing import Dict, Optional, Sequence

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import metrics  # noqa: E402
import wheelslam_io as wio  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SEQ1_CONFIG = os.path.join(ROOT, "config", "seq1.yaml")
SEQ1_DR = os.path.join(ROOT, "..", "shared", "data", "wheelslam-seq1", "wheel-ins_DR.bin")
SEQ1_INITIAL_HEADING_DEG = 27.58  # config/seq1.yaml
MAX_HEADING_DIFF_DEG = 30.0


def cross_consistency(later: wio.Trajectory, reference: wio.Trajectory) -> np.ndarray:
    """Per pose of `later`: the distance to the nearest pose of `reference` heading within
    MAX_HEADING_DIFF_DEG of it (NaN where none of its 64 nearest does)."""
    tree = cKDTree(np.column_stack((reference.north, reference.east)))
    k = min(64, len(reference))
    dist, index = tree.query(np.column_stack((later.north, later.east)), k=k)
    dist, index = dist.reshape(len(later), -1), index.reshape(len(later), -1)
    ok = np.abs(wio.wrap_angle(later.heading[:, None] - reference.heading[index])) < \
        math.radians(MAX_HEADING_DIFF_DEG)
    out = np.where(ok.any(axis=1), dist[np.arange(len(later)), np.argmax(ok, axis=1)], np.nan)
    return out


def summary(values: np.ndarray) -> Dict[str, float]:
    v = values[np.isfinite(values)]
    return {"rms": metrics.rms(v), "median": float(np.median(v)),
            "p95": float(np.percentile(v, 95.0)), "poses": int(v.size)}


def second_half(dr: np.ndarray, first_rows: int) -> np.ndarray:
    """The rows from `first_rows` on as a DR file of their own: row 0 without motion, its heading
    column the DR's absolute heading there."""
    half = dr[first_rows:].copy()
    heading = math.radians(SEQ1_INITIAL_HEADING_DEG) + float(np.sum(dr[1:first_rows + 1, 2]))
    half[0, 1] = 0.0
    half[0, 2] = wio.wrap_angle(heading)
    return half


def one_seed(exe: str, work: str, seed: int, dr: np.ndarray, first_rows: int,
             error_m: float, error_deg: float, std_m: float, std_deg: float) -> Dict[str, object]:
    first = os.path.join(work, f"first_{seed}")
    wio.run_wheelslam(exe, ["run", "--config", SEQ1_CONFIG, "--seed", str(seed),
                            "--output", first])
    first_run = wio.read_run_trajectories(first)["smoothed"]
    # The start: the map's smoothed end pose, one DR row on, then the error (half of it north,
    # half east; the heading turned by error_deg).
    end = first_run.head(len(first_run))
    h = float(end.heading[-1]) + 0.5 * float(dr[first_rows, 2])
    start_n = float(end.north[-1]) + dr[first_rows, 1] * math.cos(h) + error_m / math.sqrt(2.0)
    start_e = float(end.east[-1]) + dr[first_rows, 1] * math.sin(h) - error_m / math.sqrt(2.0)
    start_h = math.degrees(float(end.heading[-1]) + float(dr[first_rows, 2])) + error_deg
    half_path = os.path.join(work, "second_half.bin")
    second_half(dr, first_rows).astype("<f8").tofile(half_path)
    common = ["--config", SEQ1_CONFIG, "--input", half_path, "--seed", str(seed),
              "--set", "input.data_fraction=1", "--set", f"input.initial_heading_deg={start_h!r}",
              "--set", f"input.initial_pose.north_m={start_n!r}",
              "--set", f"input.initial_pose.east_m={start_e!r}"]
    in_map = os.path.join(work, f"in_map_{seed}")
    wio.run_wheelslam(exe, ["run"] + common + ["--prior-map", first, "--output", in_map,
                       "--set", f"input.initial_pose.north_std_m={std_m}",
                       "--set", f"input.initial_pose.east_std_m={std_m}",
                       "--set", f"input.initial_pose.heading_std_deg={std_deg}"])
    joint = os.path.join(work, f"joint_{seed}")
    wio.run_wheelslam(exe, ["run"] + common + ["--prior-map", first, "--joint", "--output", joint,
                       "--set", f"input.initial_pose.north_std_m={std_m}",
                       "--set", f"input.initial_pose.east_std_m={std_m}",
                       "--set", f"input.initial_pose.heading_std_deg={std_deg}"])
    alone = os.path.join(work, f"alone_{seed}")
    wio.run_wheelslam(exe, ["run"] + common + ["--output", alone])
    first_laps = summary(metrics.lap_consistency(first_run).distance)
    joint_map = wio.read_map_rows(os.path.join(joint, "joint_map", "1"))
    out: Dict[str, object] = {
        "seed": seed, "first_half_laps": first_laps,
        "joint_first_half_laps": summary(metrics.lap_consistency(joint_map).distance)}
    for name, folder, reference in (("in_map", in_map, first_run), ("joint", joint, joint_map),
                                    ("alone", alone, first_run)):
        smoothed = wio.read_run_trajectories(folder)["smoothed"]
        out[name] = {"against_map": summary(cross_consistency(smoothed, reference)),
                     "own_laps": summary(metrics.lap_consistency(smoothed).distance)}
    return out


def markdown(results: Sequence[Dict[str, object]]) -> str:
    lines = ["| seed | first half laps | in map: against the map | in map: own laps "
             "| joint: first half laps | joint: against the joint map | joint: own laps "
             "| alone: against the map | alone: own laps |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in results:
        lines.append(f"| {r['seed']} | {r['first_half_laps']['rms']:.3f} "
                     f"| {r['in_map']['against_map']['rms']:.3f} "
                     f"| {r['in_map']['own_laps']['rms']:.3f} "
                     f"| {r['joint_first_half_laps']['rms']:.3f} "
                     f"| {r['joint']['against_map']['rms']:.3f} "
                     f"| {r['joint']['own_laps']['rms']:.3f} "
                     f"| {r['alone']['against_map']['rms']:.3f} "
                     f"| {r['alone']['own_laps']['rms']:.3f} |")
    lines.append("(RMS [m]; medians and 95th percentiles in the JSON)")
    return "\n".join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = wio.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--exe", default=os.path.join(ROOT, "build", "wheelslam"))
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--work", default=None, help="keep the runs here (default: temporary)")
    parser.add_argument("--start-error-m", type=float, default=2.0)
    parser.add_argument("--start-error-deg", type=float, default=2.0)
    parser.add_argument("--start-std-m", type=float, default=3.0)
    parser.add_argument("--start-std-deg", type=float, default=3.0)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    if args.seeds < 1:
        raise wio.UsageError("--seeds: at least 1")
    if not os.path.exists(SEQ1_DR):
        raise wio.DataFileError(f"{SEQ1_DR}: not found (the shared Seq. 1 data)")
    dr = wio.read_dr_file(SEQ1_DR)
    first_rows = wio.data_fraction_rows(dr.shape[0], 0.5)
    with tempfile.TemporaryDirectory() as temporary:
        work = args.work or temporary
        os.makedirs(work, exist_ok=True)
        results = [one_seed(args.exe, work, seed, dr, first_rows, args.start_error_m,
                            args.start_error_deg, args.start_std_m, args.start_std_deg)
                   for seed in range(1, args.seeds + 1)]
    print(markdown(results))
    if args.json:
        wio.write_text_atomic(args.json, json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(wio.run_main(main))
