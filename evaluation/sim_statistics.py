#!/usr/bin/python3
"""Roll statistics and dead-reckoning drift of Wheel-INS DR files, real or simulated.

Compares `wheelslam simulate` output with the real file (../shared/data/wheelslam-seq1): roll mean
and std, the distance lags where the roll autocorrelation falls to 0.9, 0.5 and 1/e, the lap-to-lap
pointwise roll difference, the DR heading drift per 100 m and the DR position error at revisits as a
percentage of the distance travelled between the two visits.

Revisits (pairs of rows j > i at the same place, heading within 30 deg, more than 60 s apart; i is
on the most recent earlier pass) come from the ground truth when there is one (a simulate output
folder), otherwise from the DR itself refined by roll correlation (the real file has no ground
truth): candidate pairs within 25 m in the DR, then the lag that maximises the Pearson correlation
of +-50 m of roll, kept above 0.8. --no-gt applies that second method to simulated files too.

Usage:
  sim_statistics.py ../shared/data/wheelslam-seq1/wheel-ins_DR.bin sim_out/ [--json stats.json]
                    [--plot acf.png] [--no-gt]
Each INPUT is a DR file (binary .bin, or text .csv/.txt) or a folder holding dr.bin and optionally
ground_truth.csv. Exit codes: 0 success, 2 usage, 3 unreadable or invalid input.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy.ndimage import median_filter, uniform_filter1d
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wheelslam_io as io  # noqa: E402

MIN_GAP_S = 60.0
MAX_HEADING_DIFF = math.radians(30.0)


InputError = io.DataFileError  # unreadable or invalid input (exit code 3)


@dataclass
class Run:
    name: str
    time: np.ndarray
    distance: np.ndarray
    dphi: np.ndarray
    roll: np.ndarray
    gt: Optional[Dict[str, np.ndarray]] = None
    # Reference dead reckoning (frontend-reference.md).
    north: np.ndarray = field(default_factory=lambda: np.zeros(0))
    east: np.ndarray = field(default_factory=lambda: np.zeros(0))
    heading: np.ndarray = field(default_factory=lambda: np.zeros(0))  # unwrapped


def read_dr(path: str) -> np.ndarray:
    if not os.path.isfile(path):
        raise InputError(f"{path}: cannot open DR file")
    if path.lower().endswith((".csv", ".txt")):
        rows: List[List[float]] = []
        for number, line in enumerate(io.read_text_lines(path), start=1):
            text = line.strip()
            if not text or text.startswith("#"):
                continue
            fields = [f for f in text.replace(";", ",").replace(",", " ").split()]
            try:
                values = [float(f) for f in fields]
            except ValueError:
                if not rows and number == 1:
                    continue  # header line
                raise InputError(f"{path}: line {number}: not numeric: {text!r}") from None
            if len(values) != 4:
                raise InputError(f"{path}: line {number}: expected 4 columns, got {len(values)}")
            rows.append(values)
        data = np.array(rows, dtype=float).reshape(-1, 4)
    else:
        size = os.path.getsize(path)
        if size == 0 or size % 32:
            raise InputError(f"{path}: size {size} bytes is not a positive multiple of 32 (4 float64 per row)")
        data = np.fromfile(path, dtype="<f8").reshape(-1, 4)
    if len(data) < 3:
        raise InputError(f"{path}: {len(data)} rows, expected at least 3")
    bad = ~np.isfinite(data).all(axis=1)
    if bad.any():
        raise InputError(f"{path}: row {int(np.argmax(bad))}: non-finite value")
    if (np.diff(data[:, 0]) < 0).any():
        raise InputError(f"{path}: row {int(np.argmax(np.diff(data[:, 0]) < 0)) + 1}: time goes backwards")
    return data


def read_ground_truth(path: str, rows: int) -> Dict[str, np.ndarray]:
    reader = csv.reader(io.read_text_lines(path))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise InputError(f"{path}: empty file") from None
    for column in ("time", "north", "east", "heading"):
        if column not in header:
            raise InputError(f"{path}: missing column '{column}' (header: {','.join(header)})")
    values: List[List[float]] = []
    for number, record in enumerate(reader, start=2):
        try:
            values.append([float(v) for v in record])
        except ValueError:
            raise InputError(f"{path}: line {number}: not numeric") from None
        if len(record) != len(header):
            raise InputError(f"{path}: line {number}: {len(record)} fields, header has {len(header)}")
    table = np.array(values, dtype=float).reshape(-1, len(header))
    if len(table) != rows:
        raise InputError(f"{path}: {len(table)} rows, the DR file has {rows} (one per DR row expected)")
    return {name: table[:, k] for k, name in enumerate(header)}


def load(path: str, use_gt: bool) -> Run:
    gt_path = None
    if os.path.isdir(path):
        dr_path = os.path.join(path, "dr.bin")
        candidate = os.path.join(path, "ground_truth.csv")
        gt_path = candidate if os.path.isfile(candidate) else None
        name = os.path.basename(os.path.normpath(path))
    else:
        dr_path = path
        candidate = os.path.join(os.path.dirname(path), "ground_truth.csv")
        gt_path = candidate if os.path.isfile(candidate) else None
        name = os.path.basename(path)
    data = read_dr(dr_path)
    run = Run(name, data[:, 0], data[:, 1], data[:, 2], data[:, 3])
    if use_gt and gt_path:
        run.gt = read_ground_truth(gt_path, len(data))
        run.gt["heading_unwrapped"] = np.unwrap(run.gt["heading"])
        run.gt["s"] = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(run.gt["north"]), np.diff(run.gt["east"])))])
    integrate(run)
    if run.gt is not None:  # the DR starts where the truth does (a later drive: not the origin)
        run.north += run.gt["north"][0]
        run.east += run.gt["east"][0]
    return run


def integrate(run: Run) -> None:
    """The reference dead reckoning: phi = h + dphi/2; north += d cos(phi); east += d sin(phi)."""
    n = len(run.time)
    h = np.empty(n)
    h[0] = run.dphi[0]
    h[1:] = run.dphi[0] + np.cumsum(run.dphi[1:])
    phi = h[:-1] + run.dphi[1:] / 2.0
    run.north = np.concatenate([[0.0], np.cumsum(run.distance[1:] * np.cos(phi))])
    run.east = np.concatenate([[0.0], np.cumsum(run.distance[1:] * np.sin(phi))])
    run.heading = h


def autocorrelation(x: np.ndarray, max_lag: int) -> np.ndarray:
    x = x - x.mean()
    n = len(x)
    spectrum = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(spectrum * np.conj(spectrum))[:max_lag]
    acf /= n - np.arange(max_lag)
    return acf / acf[0]


def crossing_lag(acf: np.ndarray, level: float, step: float) -> float:
    below = np.nonzero(acf < level)[0]
    if len(below) == 0:
        return float("nan")
    k = int(below[0])
    a, b = acf[k - 1], acf[k]
    return step * (k - 1 + (a - level) / (a - b))


def wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def most_recent_pass(candidates: np.ndarray, distances: np.ndarray) -> int:
    """Among earlier rows near a place, the nearest one on the latest pass (within 10 s of rows)."""
    latest = candidates.max()
    on_pass = candidates >= latest - 40
    return int(candidates[on_pass][np.argmin(distances[on_pass])])


def revisits_from_truth(run: Run, radius: float = 1.5) -> Tuple[np.ndarray, np.ndarray]:
    gt = run.gt
    assert gt is not None
    points = np.column_stack([gt["north"], gt["east"]])
    tree = cKDTree(points)
    heading = gt["heading"]
    pairs_i, pairs_j = [], []
    for j, near in enumerate(tree.query_ball_point(points, radius)):
        near = np.asarray(near, dtype=int)
        near = near[(run.time[j] - run.time[near] > MIN_GAP_S)]
        if len(near) == 0:
            continue
        near = near[np.abs(wrap(heading[near] - heading[j])) < MAX_HEADING_DIFF]
        if len(near) == 0:
            continue
        d = np.hypot(points[near, 0] - points[j, 0], points[near, 1] - points[j, 1])
        pairs_i.append(most_recent_pass(near, d))
        pairs_j.append(j)
    return np.array(pairs_i, dtype=int), np.array(pairs_j, dtype=int)


def revisits_from_roll(run: Run, radius: float = 25.0, half_window: int = 100,
                       search: int = 70, stride: int = 10) -> Tuple[np.ndarray, np.ndarray]:
    """Revisits without ground truth: DR proximity, refined by the roll correlation."""
    n = len(run.time)
    points = np.column_stack([run.north, run.east])
    tree = cKDTree(points)
    roll = run.roll
    anchors_j, anchors_i = [], []
    for j in range(half_window, n - half_window, stride):
        near = np.asarray(tree.query_ball_point(points[j], radius), dtype=int)
        near = near[(run.time[j] - run.time[near] > MIN_GAP_S)]
        near = near[np.abs(wrap(run.heading[near] - run.heading[j])) < MAX_HEADING_DIFF]
        if len(near) == 0:
            continue
        d = np.hypot(points[near, 0] - points[j, 0], points[near, 1] - points[j, 1])
        guess = most_recent_pass(near, d)
        a = roll[j - half_window:j + half_window]
        a = (a - a.mean()) / (a.std() + 1e-15)
        best, best_i = -2.0, -1
        for i in range(max(half_window, guess - search), min(n - half_window, guess + search + 1)):
            if run.time[j] - run.time[i] <= MIN_GAP_S:
                continue
            b = roll[i - half_window:i + half_window]
            c = float(np.mean(a * (b - b.mean())) / (b.std() + 1e-15))
            if c > best:
                best, best_i = c, i
        if best > 0.8:
            anchors_j.append(j)
            anchors_i.append(best_i)
    if len(anchors_j) < 3:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    aj, ai = np.array(anchors_j), np.array(anchors_i)
    lag = aj - ai
    steady = np.abs(lag - median_filter(lag, size=15, mode="nearest")) <= 4
    aj, ai = aj[steady], ai[steady]
    pairs_j, pairs_i = [], []
    for k in range(len(aj) - 1):
        if aj[k + 1] - aj[k] > 3 * stride or abs((aj[k + 1] - ai[k + 1]) - (aj[k] - ai[k])) > 6:
            continue  # not one continuous pass: do not interpolate across
        for j in range(aj[k], aj[k + 1]):
            f = (j - aj[k]) / (aj[k + 1] - aj[k])
            pairs_j.append(j)
            pairs_i.append(int(round(ai[k] + f * (ai[k + 1] - ai[k]))))
    return np.array(pairs_i, dtype=int), np.array(pairs_j, dtype=int)


def opposite_direction_correlation(run: Run) -> Tuple[float, int]:
    """Correlation of the roll read at the same place in opposite directions (heading > 150 deg
    apart, within 10 m; from the DR within 15 m and 200 s when there is no ground truth)."""
    if run.gt is not None:
        points = np.column_stack([run.gt["north"], run.gt["east"]])
        heading, radius, max_gap = run.gt["heading"], 10.0, float("inf")
    else:
        points = np.column_stack([run.north, run.east])
        heading, radius, max_gap = run.heading, 15.0, 200.0
    tree = cKDTree(points)
    a, b = [], []
    for j, near in enumerate(tree.query_ball_point(points, radius)):
        near = np.asarray(near, dtype=int)
        near = near[np.abs(wrap(heading[near] - heading[j])) > math.radians(150.0)]
        near = near[np.abs(run.time[near] - run.time[j]) < max_gap]
        if len(near) == 0:
            continue
        d = np.hypot(points[near, 0] - points[j, 0], points[near, 1] - points[j, 1])
        a.append(j)
        b.append(int(near[np.argmin(d)]))
    if len(a) < 50:
        return float("nan"), len(a)
    return float(np.corrcoef(run.roll[a], run.roll[b])[0, 1]), len(a)


def statistics(run: Run) -> Dict[str, float]:
    step = float(np.mean(run.distance[1:]))
    out: Dict[str, float] = {
        "rows": float(len(run.time)),
        "distance_km": float(np.sum(run.distance[1:]) / 1000.0),
        "duration_s": float(run.time[-1] - run.time[0]),
        "roll_mean_deg": math.degrees(float(np.mean(run.roll))),
        "roll_std_deg": math.degrees(float(np.std(run.roll))),
    }
    acf = autocorrelation(run.roll, min(len(run.roll) // 2, int(400.0 / step)))
    for label, level in (("acf_0.9_m", 0.9), ("acf_0.5_m", 0.5), ("acf_1e_m", 1.0 / math.e)):
        out[label] = crossing_lag(acf, level, step)
    out["opposite_direction_corr"], out["opposite_direction_pairs"] = opposite_direction_correlation(run)
    if run.gt is not None:
        pairs_i, pairs_j = revisits_from_truth(run)
        out["revisit_method"] = "truth"
    else:
        pairs_i, pairs_j = revisits_from_roll(run)
        out["revisit_method"] = "roll"
    out["revisit_pairs"] = float(len(pairs_j))
    if len(pairs_j) > 10:
        diff = np.degrees(run.roll[pairs_j] - run.roll[pairs_i])
        out["lap_diff_std_deg"] = float(np.std(diff))
        # The slow part: the difference averaged over 100 m of consecutive pairs.
        slow = uniform_filter1d(diff, size=max(3, int(100.0 / step)), mode="nearest")
        out["lap_diff_slow_std_deg"] = float(np.std(slow))
        # Distance travelled between the two visits (true where known, else measured).
        if run.gt is not None:
            s = run.gt["s"]
            true_dn = run.gt["north"][pairs_j] - run.gt["north"][pairs_i]
            true_de = run.gt["east"][pairs_j] - run.gt["east"][pairs_i]
            true_dh = run.gt["heading_unwrapped"][pairs_j] - run.gt["heading_unwrapped"][pairs_i]
            bank_diff = np.degrees(run.gt["bank"][pairs_j] - run.gt["bank"][pairs_i]) if "bank" in run.gt else None
            if bank_diff is not None:
                out["lap_diff_bank_std_deg"] = float(np.std(bank_diff))
        else:
            s = np.concatenate([[0.0], np.cumsum(run.distance[1:])])
            true_dn = np.zeros(len(pairs_j))
            true_de = np.zeros(len(pairs_j))
            dh = run.heading[pairs_j] - run.heading[pairs_i]
            true_dh = 2.0 * np.pi * np.round(dh / (2.0 * np.pi))
        travelled = s[pairs_j] - s[pairs_i]
        err = np.hypot(run.north[pairs_j] - run.north[pairs_i] - true_dn,
                       run.east[pairs_j] - run.east[pairs_i] - true_de)
        ratio = 100.0 * err / travelled
        out["revisit_distance_m"] = float(np.median(travelled))
        out["revisit_error_median_pct"] = float(np.median(ratio))
        out["revisit_error_p95_pct"] = float(np.percentile(ratio, 95))
        out["revisit_error_max_pct"] = float(np.max(ratio))
        heading_change = run.heading[pairs_j] - run.heading[pairs_i] - true_dh
        out["heading_drift_deg_per_100m"] = float(np.degrees(np.median(heading_change / travelled)) * 100.0)
    if run.gt is not None:
        herr = run.heading - run.gt["heading_unwrapped"]
        herr -= 2.0 * np.pi * np.round((herr[0]) / (2.0 * np.pi))
        s = run.gt["s"]
        slope = np.polyfit(s, herr, 1)[0]
        out["heading_error_slope_deg_per_100m"] = math.degrees(slope) * 100.0
        pos_err = np.hypot(run.north - run.gt["north"], run.east - run.gt["east"])
        out["dr_rmse_m"] = float(np.sqrt(np.mean(pos_err ** 2)))
        out["dr_max_error_m"] = float(np.max(pos_err))
        out["dr_final_error_pct"] = float(100.0 * pos_err[-1] / s[-1])
        out["heading_rmse_deg"] = math.degrees(float(np.sqrt(np.mean(wrap(herr) ** 2))))
    return out


COLUMNS: Sequence[Tuple[str, str, str]] = (
    ("input", "name", "{}"),
    ("km", "distance_km", "{:.2f}"),
    ("roll mean [deg]", "roll_mean_deg", "{:.2f}"),
    ("roll std [deg]", "roll_std_deg", "{:.2f}"),
    ("ACF 0.9 [m]", "acf_0.9_m", "{:.1f}"),
    ("ACF 0.5 [m]", "acf_0.5_m", "{:.1f}"),
    ("ACF 1/e [m]", "acf_1e_m", "{:.1f}"),
    ("opposite dir. corr", "opposite_direction_corr", "{:+.2f}"),
    ("lap diff std [deg]", "lap_diff_std_deg", "{:.3f}"),
    ("slow part [deg]", "lap_diff_slow_std_deg", "{:.3f}"),
    ("heading drift [deg/100 m]", "heading_drift_deg_per_100m", "{:+.3f}"),
    ("revisit err median [%]", "revisit_error_median_pct", "{:.2f}"),
    ("revisit err p95 [%]", "revisit_error_p95_pct", "{:.2f}"),
    ("between visits [m]", "revisit_distance_m", "{:.0f}"),
    ("revisits from", "revisit_method", "{}"),
    ("DR RMSE [m]", "dr_rmse_m", "{:.2f}"),
)


def markdown_table(results: List[Dict[str, object]]) -> str:
    head = "| " + " | ".join(c[0] for c in COLUMNS) + " |"
    rule = "|" + "|".join("---" for _ in COLUMNS) + "|"
    lines = [head, rule]
    for r in results:
        cells = []
        for _, key, fmt in COLUMNS:
            value = r.get(key)
            if value is None or (isinstance(value, float) and math.isnan(value)):
                cells.append("-")
            else:
                cells.append(fmt.format(value))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot(runs: List[Run], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    for run in runs:
        step = float(np.mean(run.distance[1:]))
        acf = autocorrelation(run.roll, min(len(run.roll) // 2, int(300.0 / step)))
        ax[0].plot(np.arange(len(acf)) * step, acf, label=run.name)
        ax[1].hist(np.degrees(run.roll), bins=80, histtype="step", density=True, label=run.name)
    for level in (0.9, 0.5, 1.0 / math.e):
        ax[0].axhline(level, color="0.7", lw=0.8)
    ax[0].set_xlabel("distance lag [m]")
    ax[0].set_ylabel("roll autocorrelation")
    ax[0].legend(fontsize=8)
    ax[1].set_xlabel("roll [deg]")
    ax[1].set_ylabel("density")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = io.ArgumentParser(description=__doc__.split("\n\n")[0],
                               formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("inputs", nargs="+", help="DR files or simulate output folders")
    parser.add_argument("--no-gt", action="store_true",
                        help="ignore ground truth: find revisits from the DR and the roll, as for real data")
    parser.add_argument("--json", help="also write the figures as JSON here")
    parser.add_argument("--plot", help="write the roll autocorrelation and histogram plot here (PNG)")
    args = parser.parse_args(argv)
    runs = [load(path, not args.no_gt) for path in args.inputs]
    results: List[Dict[str, object]] = []
    for run in runs:
        r: Dict[str, object] = {"name": run.name}
        r.update(statistics(run))
        results.append(r)
    print(markdown_table(results))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as stream:
            json.dump(results, stream, indent=2)
    if args.plot:
        plot(runs, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(io.run_main(main))
