#!/usr/bin/python3
"""Evaluates a `wheelslam run` output folder, against ground truth when there is one.

With ground truth (--gt: the ground_truth.csv or ground_truth.tum of `wheelslam simulate`), for
each of the DR, filter, best-particle and smoothed trajectories the run holds: horizontal
position RMSE on the paper's 10 Hz grid, heading RMSE (deg, wrap-around handled), max / final
errors, final error as % of the distance travelled, relative errors over 50/100/200 m of
travel (see metrics.py for the exact definitions), and evo's per-pose APE (evo_ape's
translation RMSE over the poses associated by time stamp; with --align also after the rigid
SE(2) Umeyama alignment, as `evo_ape --align`). Plots:
  trajectories   estimates against ground truth (Fig. 6 a), with a zoom on the end
  errors         horizontal and heading error against time (Fig. 6 b)
  terrain_map    the best particle's terrain map coloured by bank angle (Fig. 7)
  closures       accepted closures on the trajectory and their true separation

Without ground truth (real data such as Seq. 1): the lap consistency of every trajectory
(metrics.lap_consistency) and the plots trajectories (the overlay), terrain_map, closures (with
their correlation) and lap_consistency (distance to the earlier lap against time, and its
distribution).

Both: the back-end's revisits (revisits.csv) counted by status and by reason; with ground truth
also how many of each status were true revisits (the true places the revisit matched, s of the
new pass and s - D of the old one with the chosen lane offset, within 2 m, median over its rows)
and how many drove the same road (the nearest place of the old pass within 2 m, whatever the
offset).

Prints markdown tables, writes metrics.json and the plots (--format png, pdf or svg).

A ground truth that cannot belong to the run is refused (exit 3) before any metric:
the simulation's ground_truth.json records its dr.bin's SHA-256, the run's summary.json the
input's, and the run's time stamps must lie within the ground truth's span
(wheelslam_io.check_ground_truth_matches); --force evaluates anyway.

Usage: evaluate.py --run RUN_DIR [--gt GT.csv|GT.tum [--force]] [--align] [--output DIR]
                   [--no-plots] [--format png|pdf|svg] [--laps-after S] [--min-age S]
Exit codes: 0 ok, 2 usage, 3 missing or invalid data file, or a ground truth of another input.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from typing import Dict, List, Optional, Sequence

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import metrics  # noqa: E402
import wheelslam_io as wio  # noqa: E402

COLORS: Dict[str, str] = {
    "truth": "black",
    "dr": "tab:red",
    "filter": "tab:blue",
    "best": "tab:orange",
    "smoothed": "tab:green",
}
CLOSURE_TOLERANCE_M = 2.0


def evaluate_run(gt_path: str, run_dir: str, align: bool = False) -> Dict[str, object]:
    """All metrics of a run folder against a ground-truth file, as a JSON-ready dict."""
    truth = wio.read_ground_truth(gt_path).trajectory
    trajectories = wio.read_run_trajectories(run_dir)
    per_trajectory: Dict[str, dict] = {}
    for name, trajectory in trajectories.items():
        m = metrics.trajectory_metrics(trajectory, truth)
        m["ape"] = metrics.evo_ape(trajectory, truth)
        if align:
            m["ape_aligned"] = metrics.evo_ape(trajectory, truth, align=True)
        per_trajectory[name] = m
    loops = wio.read_loops(os.path.join(run_dir, "loops.csv"))
    # A drive localized in a prior map (`run --prior-map`): its rows below 0 are the map's, whose
    # truth is another drive's; the checks that pair rows with this drive's truth leave them out.
    map_rows = loops is not None and bool(np.any(loops.get("matched_row") < 0))
    result: Dict[str, object] = {
        "ground_truth": os.path.abspath(gt_path),
        "run": os.path.abspath(run_dir),
        "grid_rate_hz": metrics.GRID_RATE_HZ,
        "relative_step_m": metrics.RELATIVE_STEP_M,
        "trajectories": per_trajectory,
        "closures": closure_metrics(truth, loops),
    }
    if map_rows:
        result["row_checks_skipped"] = (
            "closures against a prior map (rows below 0): their truth is the map drive's")
    else:
        result.update(smoothing_checks(gt_path, run_dir, truth, trajectories))
    result["revisits"] = revisit_summary(
        wio.read_revisits(os.path.join(run_dir, "revisits.csv")),
        None if map_rows else paired_truth_by_row(gt_path, truth, trajectories))
    if "oracle" in result:
        result["trajectories"]["oracle"] = result.pop("oracle")
    return result


LAPS_AFTER_S, MIN_AGE_S, MAX_HEADING_DIFF_DEG = 160.0, 60.0, 30.0


def evaluate_run_without_truth(run_dir: str, laps_after: float = LAPS_AFTER_S,
                               min_age: float = MIN_AGE_S,
                               max_heading_diff: float = MAX_HEADING_DIFF_DEG) -> Dict[str, object]:
    """What a run on real data tells without ground truth: lap consistency and closures."""
    trajectories = wio.read_run_trajectories(run_dir)
    loops = wio.read_loops(os.path.join(run_dir, "loops.csv"))
    closures = None
    if loops is not None:
        fate = closure_fates(loops) if loops.get("time").size else np.empty(0, dtype=int)
        correlation = loops.columns.get("correlation", np.empty(0))
        closures = {"count": int(loops.get("time").size), "used": int(np.sum(fate == USED)),
                    "downweighted": int(np.sum(fate == DOWNWEIGHTED)),
                    "rejected": int(np.sum(fate == REJECTED)),
                    "correlation_median": float(np.median(correlation)) if correlation.size
                    else None}
    return {
        "ground_truth": None,
        "run": os.path.abspath(run_dir),
        "lap_consistency": {"laps_after_s": laps_after, "min_age_s": min_age,
                            "max_heading_diff_deg": max_heading_diff},
        "trajectories": {name: dict(poses=len(t), **metrics.lap_consistency(
            t, laps_after, min_age, max_heading_diff).summary())
            for name, t in trajectories.items()},
        "closures": closures,
        "revisits": revisit_summary(wio.read_revisits(os.path.join(run_dir, "revisits.csv"))),
    }


def markdown_without_truth(result: Dict[str, object]) -> str:
    """The lap-consistency table and the closure counts of a run without ground truth."""
    lap = result["lap_consistency"]
    lines = [f"Run: {result['run']} (no ground truth)", "",
             f"Lap consistency: poses after t0 + {lap['laps_after_s']:g} s, distance to the "
             f"nearest pose older than {lap['min_age_s']:g} s heading within "
             f"{lap['max_heading_diff_deg']:g} deg", "",
             "| trajectory | poses | matched | RMS [m] | median [m] | p95 [m] | max [m] |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for name, m in result["trajectories"].items():  # type: ignore[union-attr]
        lines.append(f"| {wio.TRAJECTORY_LABELS.get(name, name)} | {m['poses']} "
                     f"| {m['matched']} | {_fmt(m['rms_m'], 3)} | {_fmt(m['median_m'], 3)} "
                     f"| {_fmt(m['p95_m'], 3)} | {_fmt(m['max_m'], 3)} |")
    closures = result.get("closures")
    if closures:
        lines += ["", f"Closures (loops.csv): {closures['count']}"
                  + (f"; back-end: {closures['used']} used, {closures['downweighted']} "
                     f"down-weighted, {closures['rejected']} rejected" if closures["count"] else "")]
    lines += revisit_lines(result.get("revisits"))
    return "\n".join(lines) + "\n"


def smoothing_checks(gt_path: str, run_dir: str, truth: wio.Trajectory,
                     trajectories: Dict[str, wio.Trajectory]) -> Dict[str, object]:
    """For simulated runs with a back-end: the oracle floor (oracle.py), the loop residuals
    against the true relative poses, the position NEES of covariance_smoothed.csv and the first
    lap (rows before the first accepted closure) against DR. Absent parts are left out."""
    import closure_study
    import oracle
    out: Dict[str, object] = {}
    if "smoothed" not in trajectories or truth.row is None:
        return out
    try:
        floor, info = oracle.oracle_trajectory(run_dir, gt_path)
        out["oracle"] = metrics.trajectory_metrics(floor, truth)
        out["oracle"]["converged"] = info["converged"]
        out["oracle"]["iterations"] = info["iterations"]
    except wio.DataFileError as error:
        # Not the simulator's own rows (e.g. a DR file made by `wheelslam ins`): the checks
        # that pair rows with the truth do not apply.
        out["row_checks_skipped"] = str(error)
        return out
    by_row = closure_study.truth_by_row(gt_path)
    constraints_path = os.path.join(run_dir, "loop_constraints.csv")
    if os.path.exists(constraints_path):
        table = wio.read_csv_table(constraints_path)
        if table.has("from_row") and table.get("from_row").size:
            e = closure_study.constraint_errors(by_row, table)
            used = ~e["rejected"]
            if np.any(used):
                out["loop_consistency"] = {
                    "constraints": int(np.count_nonzero(used)),
                    "mean_chi2": float(np.mean(e["chi2"][used])),
                    "median_chi2": float(np.median(e["chi2"][used])),
                    "whitened_rms": [float(np.sqrt(np.mean(e["whitened"][used, a] ** 2)))
                                     for a in range(3)]}
    smoothed = trajectories["smoothed"]
    rows = smoothed.row
    if rows is not None:
        rows = rows.astype(np.int64)
        gt = by_row[rows]
        error = np.hypot(smoothed.north - gt[:, 0], smoothed.east - gt[:, 1])
        cov_path = os.path.join(run_dir, "covariance_smoothed.csv")
        if os.path.exists(cov_path):
            cov = wio.read_csv_table(cov_path, required=("row", "cov_nn", "cov_ne", "cov_ee"))
            c_rows = cov.get("row").astype(np.int64)
            index = {r: i for i, r in enumerate(rows.tolist())}
            take = np.array([index.get(r, -1) for r in c_rows.tolist()])
            ok = (take >= 0) & (c_rows > 0)
            dn = smoothed.north[take[ok]] - gt[take[ok], 0]
            de = smoothed.east[take[ok]] - gt[take[ok], 1]
            a, b, d = cov.get("cov_nn")[ok], cov.get("cov_ne")[ok], cov.get("cov_ee")[ok]
            det = a * d - b * b
            good = det > 0
            nees = (d * dn * dn - 2 * b * dn * de + a * de * de)[good] / det[good]
            if nees.size:
                out["position_nees"] = {"mean": float(np.mean(nees)),
                                        "median": float(np.median(nees)), "rows": int(nees.size)}
        loops = wio.read_loops(os.path.join(run_dir, "loops.csv"))
        own = loops.get("row")[loops.get("row") >= 0] if loops is not None else np.array([])
        if own.size and "dr" in trajectories:  # (rows below 0: a joint run's maps' own)
            first = int(np.min(own))
            dr = trajectories["dr"]
            before = rows < first
            if np.count_nonzero(before) > 1:
                dr_error = np.hypot(dr.north[before] - gt[before, 0], dr.east[before] - gt[before, 1])
                out["first_lap"] = {
                    "rows": int(np.count_nonzero(before)), "first_closure_row": first,
                    "dr_rmse_m": float(np.sqrt(np.mean(dr_error ** 2))),
                    "smoothed_rmse_m": float(np.sqrt(np.mean(error[before] ** 2)))}
    return out


def closure_metrics(truth: wio.Trajectory, loops: Optional[wio.CsvTable]) -> Optional[dict]:
    """How far apart, in truth, the two places of each accepted closure are."""
    if loops is None:
        return None
    count = int(loops.get("time").size)
    stats: Dict[str, object] = {"count": count, "tolerance_m": CLOSURE_TOLERANCE_M}
    fate = closure_fates(loops)
    # Against a prior map (matched row below 0): another drive's truth; a joint run's maps' own
    # closures (their row below 0 too) are left out as well.
    on_map = loops.get("matched_row") < 0
    maps_own = loops.get("row") < 0
    if np.any(on_map):
        stats["against_prior_map"] = int(np.count_nonzero(on_map & ~maps_own))
        if np.any(maps_own):
            stats["prior_maps_own"] = int(np.count_nonzero(maps_own))
        loops, fate = loops.select(~on_map), fate[~on_map]
        count = int(loops.get("time").size)
    if count == 0:
        stats.update(used=0, downweighted=0, rejected=0, used_true_separation_p95_m=None,
                     true_separation_median_m=None, true_separation_p95_m=None,
                     true_separation_max_m=None, within_tolerance=0)
        return stats
    separation = metrics.closure_separation(truth, loops.get("time"), loops.get("matched_time"))
    stats.update(used=int(np.sum(fate == USED)), downweighted=int(np.sum(fate == DOWNWEIGHTED)),
                 rejected=int(np.sum(fate == REJECTED)))
    used = separation[fate == USED]
    stats.update(used_true_separation_p95_m=float(np.percentile(used, 95.0)) if used.size
                 else None)
    stats.update(true_separation_median_m=float(np.median(separation)),
                 true_separation_p95_m=float(np.percentile(separation, 95.0)),
                 true_separation_max_m=float(np.max(separation)),
                 within_tolerance=int(np.sum(separation <= CLOSURE_TOLERANCE_M)))
    return stats


def _interpolated(truth: np.ndarray, position: np.ndarray) -> np.ndarray:
    """True (north, east, heading) at fractional rows (heading of the row before); NaN outside."""
    out = np.full((position.size, 3), np.nan)
    ok = np.isfinite(position) & (position >= 0) & (position <= truth.shape[0] - 1)
    base = np.minimum(np.floor(position[ok]).astype(np.int64), truth.shape[0] - 2)
    frac = (position[ok] - base)[:, None]
    out[ok, :2] = (1 - frac) * truth[base, :2] + frac * truth[base + 1, :2]
    out[ok, 2] = truth[base, 2]
    return out


def _claim_error(new: np.ndarray, old: np.ndarray, lane_offset_m: float) -> np.ndarray:
    """How far the new pass's true place is from where the revisit puts it: in the old pass's
    frame, along 0 and cross `lane_offset_m` [m]."""
    dn, de = new[..., 0] - old[..., 0], new[..., 1] - old[..., 1]
    c, s = np.cos(old[..., 2]), np.sin(old[..., 2])
    return np.hypot(c * dn + s * de, -s * dn + c * de - lane_offset_m)


def revisit_truth(truth: np.ndarray, revisits: "wio.Revisits",
                  search_rows: int = 200) -> Dict[str, np.ndarray]:
    """Per revisit, median over the new pass's rows s in [first_row, last_row]: `separation`, the
    true distance between s and the old pass's place it was matched to (fractional row s - D,
    the chosen lane offset aside), and `road`, the same to the nearest old row within
    +-search_rows of it, and within D / 2 (so never the new pass itself): the passes drove the
    same road, whatever the offset."""
    table = revisits.table
    separation = np.full(len(revisits), np.nan)
    road = np.full(len(revisits), np.nan)
    for j in range(len(revisits)):
        first, last = int(table.get("first_row")[j]), int(table.get("last_row")[j])
        d, lane = table.get("offset_rows")[j], table.get("lane_offset_m")[j]
        rows = np.arange(first, min(last, truth.shape[0] - 1) + 1)
        if rows.size == 0:
            continue
        new = truth[rows]
        separation[j] = np.nanmedian(_claim_error(new, _interpolated(truth, rows - d), lane))
        reach = int(min(search_rows, max(d / 2.0, 0.0)))
        shifts = np.arange(-reach, reach + 1)
        old_rows = np.clip(np.rint(rows[:, None] - d + shifts[None, :]).astype(np.int64), 0,
                           truth.shape[0] - 1)
        nearest = np.nanmin(_claim_error(new[:, None, :], truth[old_rows], lane), axis=1)
        road[j] = np.nanmedian(nearest)
    return {"separation": separation, "road": road}


def _counts(words: Sequence[str], order: Sequence[str] = ()) -> Dict[str, int]:
    """How often each word occurs: those of `order` first (when present), then by count."""
    counts: Dict[str, int] = {}
    for w in words:
        counts[w] = counts.get(w, 0) + 1
    return {w: counts[w] for w in [w for w in order if w in counts]
            + sorted((w for w in counts if w not in order), key=lambda w: (-counts[w], w))}


def paired_truth_by_row(gt_path: str, truth: wio.Trajectory,
                        trajectories: Dict[str, wio.Trajectory]) -> Optional[np.ndarray]:
    """The truth by row (closure_study.truth_by_row) where the run's rows are the truth's: the
    ground truth has rows and the run's row times are the truth's of the same rows (not so for a
    DR file made by `wheelslam ins`, for one); else None."""
    import closure_study
    track = next(iter(trajectories.values()))
    if truth.row is None or track.row is None:
        return None
    by_row = closure_study.truth_by_row(gt_path)
    time_by_row = np.full(by_row.shape[0], np.nan)
    time_by_row[truth.row.astype(np.int64)] = truth.time
    rows = track.row.astype(np.int64)
    inside = rows < time_by_row.size
    if not np.any(inside) or not np.all(np.abs(time_by_row[rows[inside]] -
                                               track.time[inside]) <= 1e-3):
        return None
    return by_row


def revisit_summary(revisits: Optional["wio.Revisits"],
                    truth: Optional[np.ndarray] = None) -> Optional[dict]:
    """revisits.csv counted by status and by reason; with the truth by row also how many of each
    status were true revisits (their matched places within CLOSURE_TOLERANCE_M) and on the same
    road (the nearest place of the old pass within it)."""
    if revisits is None:
        return None
    out: Dict[str, object] = {
        "count": len(revisits),
        "by_status": _counts(revisits.status, wio.REVISIT_STATUSES),
        "by_reason": _counts(revisits.reason),
        "by_status_and_reason": {status: _counts([r for s, r in zip(revisits.status,
                                                                    revisits.reason)
                                                  if s == status])
                                 for status in _counts(revisits.status, wio.REVISIT_STATUSES)},
        "located": int(sum(s in ("located", "pass pair") for s in revisits.offset_source)),
        "pass_pair": int(sum(s == "pass pair" for s in revisits.offset_source))}
    if truth is not None and len(revisits):
        t = revisit_truth(truth, revisits)
        status, reason = np.asarray(revisits.status), np.asarray(revisits.reason)
        true = t["separation"] <= CLOSURE_TOLERANCE_M
        same_road = t["road"] <= CLOSURE_TOLERANCE_M
        out["truth"] = {
            "tolerance_m": CLOSURE_TOLERANCE_M,
            "true_by_status": {s: int(np.sum(true[status == s])) for s in out["by_status"]},
            "same_road_by_status": {s: int(np.sum(same_road[status == s]))
                                    for s in out["by_status"]},
            "true_by_status_and_reason": {
                s: {r: int(np.sum(true[(status == s) & (reason == r)]))
                    for r in out["by_status_and_reason"][s]} for s in out["by_status"]},
            "separation_median_m_by_status": {
                s: float(np.nanmedian(t["separation"][status == s]))
                if np.any(np.isfinite(t["separation"][status == s])) else None
                for s in out["by_status"]},
            "true": int(np.sum(true)), "same_road": int(np.sum(same_road))}
    return out


def revisit_lines(summary: Optional[dict]) -> List[str]:
    """The markdown lines of revisit_summary (none without revisits.csv)."""
    if summary is None:
        return []
    lines = ["", f"Revisits (revisits.csv): {summary['count']}, {summary['located']} located"]
    if summary.get("pass_pair"):
        lines[-1] += f" ({summary['pass_pair']} of them about their pass pair's offset)"
    if not summary["count"]:
        return lines
    lines[-1] += "; by status: " + ", ".join(f"{n} {s}" for s, n in summary["by_status"].items())
    lines.append("By reason: " + ", ".join(f"{n} {r}" for r, n in summary["by_reason"].items()))
    truth = summary.get("truth")
    header = "| status | revisits | reasons |"
    if truth:
        header += (f" true (matched places within {truth['tolerance_m']:g} m) | same road "
                   "| median separation [m] |")
    lines += ["", header, "|---|---:|---|" + ("---:|---:|---:|" if truth else "")]
    for status, n in summary["by_status"].items():
        reasons = ", ".join(
            f"{k} {r}" + (f" ({truth['true_by_status_and_reason'][status][r]} true)" if truth
                          else "")
            for r, k in summary["by_status_and_reason"][status].items())
        row = f"| {status} | {n} | {reasons} |"
        if truth:
            row += (f" {truth['true_by_status'][status]} | {truth['same_road_by_status'][status]} "
                    f"| {_fmt(truth['separation_median_m_by_status'][status])} |")
        lines.append(row)
    return lines


def _fmt(value: Optional[float], digits: int = 2) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) \
        else f"{value:.{digits}f}"


def markdown_tables(result: Dict[str, object]) -> str:
    """The absolute-error table (the paper's Table III layout) and the relative-error table."""
    trajectories: Dict[str, dict] = result["trajectories"]  # type: ignore[assignment]
    any_metrics = next(iter(trajectories.values()))
    lines: List[str] = [
        f"Ground truth: {result['ground_truth']}",
        f"Run: {result['run']}",
        f"Common {result['grid_rate_hz']:g} Hz grid: {any_metrics['samples']} samples, "
        f"{any_metrics['duration_s']:.1f} s, {any_metrics['distance_m']:.1f} m travelled",
        "",
        "| trajectory | pos RMSE [m] | pos max [m] | pos final [m] | final/dist [%] "
        "| heading RMSE [deg] | heading max [deg] | heading final [deg] |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, m in trajectories.items():
        lines.append(
            f"| {wio.TRAJECTORY_LABELS.get(name, name)} | {_fmt(m['position_rmse_m'])} "
            f"| {_fmt(m['position_max_m'])} | {_fmt(m['position_final_m'])} "
            f"| {_fmt(m['final_error_percent_of_distance'])} | {_fmt(m['heading_rmse_deg'])} "
            f"| {_fmt(m['heading_max_abs_deg'])} | {_fmt(m['heading_final_deg'])} |")
    if "ape" in any_metrics:
        aligned = "ape_aligned" in any_metrics
        lines += ["", "evo's APE (evo_ape, translation part: every pose paired with the truth's "
                  "pose of the same time stamp within "
                  f"{any_metrics['ape']['max_diff_s']:g} s, {any_metrics['ape']['pairs']} pairs)"
                  + (" and after the rigid SE(2) Umeyama alignment (evo_ape --align)"
                     if aligned else "") + ", beside the paper's 10 Hz grid RMSE", "",
                  "| trajectory | paper RMSE [m] | APE RMSE [m] | APE mean [m] | APE max [m] "
                  "| APE / paper |" + (" aligned APE RMSE [m] | alignment [deg] |" if aligned
                                       else ""),
                  "|---|---:|---:|---:|---:|---:|" + ("---:|---:|" if aligned else "")]
        for name, m in trajectories.items():
            if "ape" not in m:
                continue
            a = m["ape"]
            ratio = a["rmse_m"] / m["position_rmse_m"] if m["position_rmse_m"] else math.nan
            row = (f"| {wio.TRAJECTORY_LABELS.get(name, name)} | {_fmt(m['position_rmse_m'], 3)} "
                   f"| {_fmt(a['rmse_m'], 3)} | {_fmt(a['mean_m'], 3)} | {_fmt(a['max_m'], 3)} "
                   f"| {_fmt(ratio, 4)} |")
            if aligned:
                row += (f" {_fmt(m['ape_aligned']['rmse_m'], 3)} "
                        f"| {_fmt(m['ape_aligned']['rotation_deg'], 3)} |")
            lines.append(row)
    lengths = [r["length_m"] for r in any_metrics["relative"]]
    lines += ["", "Relative error (RPE over segments of travelled distance): translation RMSE "
              "[m] (% of length) / heading RMSE [deg]", "",
              "| trajectory | " + " | ".join(f"{length:g} m" for length in lengths) + " |",
              "|---|" + "---:|" * len(lengths)]
    for name, m in trajectories.items():
        cells = []
        for r in m["relative"]:
            if r["segments"] == 0:
                cells.append("- (too short)")
            else:
                cells.append(f"{_fmt(r['translation_rmse_m'])} ({_fmt(r['translation_rmse_percent'])}"
                             f" %) / {_fmt(r['heading_rmse_deg'])}")
        lines.append(f"| {wio.TRAJECTORY_LABELS.get(name, name)} | " + " | ".join(cells) + " |")
    checks = []
    if "loop_consistency" in result:
        c = result["loop_consistency"]
        checks.append(f"loop residuals against the true relative poses: mean r^T r "
                      f"{_fmt(c['mean_chi2'])} (3 if the stds are honest), median "
                      f"{_fmt(c['median_chi2'])}, whitened RMS along/cross/heading "
                      + " / ".join(_fmt(v) for v in c["whitened_rms"])
                      + f" over {c['constraints']} constraints")
    if "position_nees" in result:
        c = result["position_nees"]
        checks.append(f"smoothed position NEES mean {_fmt(c['mean'])} (2 if the covariance is "
                      f"honest), median {_fmt(c['median'])}")
    if "first_lap" in result:
        c = result["first_lap"]
        checks.append(f"first lap (rows before the first closure, {c['rows']}): smoothed RMSE "
                      f"{_fmt(c['smoothed_rmse_m'])} m against DR {_fmt(c['dr_rmse_m'])} m")
    if "oracle" in trajectories:
        checks.append(f"oracle floor (the run's own constraints with true relative poses): "
                      f"{_fmt(trajectories['oracle']['position_rmse_m'])} m; smoothed / oracle "
                      + _fmt(trajectories.get("smoothed", {}).get("position_rmse_m", math.nan) /
                             max(trajectories["oracle"]["position_rmse_m"], 1e-9))
                      + ("" if trajectories["oracle"].get("converged", True) else
                         " (the oracle's solve did NOT converge: not a floor)"))
    if "row_checks_skipped" in result:
        checks.append("oracle, loop residuals and first lap not computed: "
                      + str(result["row_checks_skipped"]))
    if checks:
        lines += [""] + [f"- {c}" for c in checks]
    closures = result.get("closures")
    if closures:
        if closures["count"]:
            lines += ["", f"Closures (loops.csv): {closures['count']}, true separation of the "
                      f"matched places median {_fmt(closures['true_separation_median_m'])} m, "
                      f"95th percentile {_fmt(closures['true_separation_p95_m'])} m, max "
                      f"{_fmt(closures['true_separation_max_m'])} m; "
                      f"{closures['within_tolerance']} within {closures['tolerance_m']:g} m"]
            if closures["downweighted"] or closures["rejected"]:
                lines[-1] += (f"; back-end: {closures['used']} used, "
                              f"{closures['downweighted']} down-weighted, "
                              f"{closures['rejected']} rejected (95th percentile of the used: "
                              f"{_fmt(closures['used_true_separation_p95_m'])} m)")
        else:
            lines += ["", "Closures (loops.csv): none"]
    lines += revisit_lines(result.get("revisits"))
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------------------------
# Plots


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"font.size": 10, "axes.grid": True, "grid.alpha": 0.3,
                         "savefig.dpi": 130})
    return plt


def plot_trajectories(path: str, truth: Optional[wio.Trajectory],
                      trajectories: Dict[str, wio.Trajectory]) -> None:
    """Estimates (against ground truth when given), east to the right and north up, equal axes;
    the zoom is on the final poses (of the truth, or of the smoothed or best estimate)."""
    plt = _pyplot()
    fig, (full, zoom) = plt.subplots(1, 2, figsize=(14, 6.5),
                                     gridspec_kw={"width_ratios": [1.6, 1]})
    for ax in (full, zoom):
        if truth is not None:
            ax.plot(truth.east, truth.north, color=COLORS["truth"], lw=2.2, label="ground truth",
                    zorder=1)
        for name, t in trajectories.items():
            ax.plot(t.east, t.north, color=COLORS.get(name), lw=1.0,
                    label=wio.TRAJECTORY_LABELS.get(name, name), zorder=2)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("east [m]")
        ax.set_ylabel("north [m]")
    anchor = truth if truth is not None else next(
        (trajectories[k] for k in ("smoothed", "best", "filter") if k in trajectories),
        next(iter(trajectories.values())))
    full.plot(anchor.east[0], anchor.north[0], "k^", ms=9, label="start")
    full.set_title("Estimated trajectories against ground truth" if truth is not None
                   else "Estimated trajectories (no ground truth)")
    full.legend(loc="best", fontsize=9)
    # Zoom on the end of the run, where the DR has drifted the most.
    ends = [(t.east[-1], t.north[-1]) for t in trajectories.values()]
    spread = max(math.hypot(e - anchor.east[-1], n - anchor.north[-1]) for e, n in ends)
    half = max(15.0, 1.5 * spread)
    zoom.set_xlim(anchor.east[-1] - half, anchor.east[-1] + half)
    zoom.set_ylim(anchor.north[-1] - half, anchor.north[-1] + half)
    zoom.set_aspect("equal", adjustable="box")
    for (e, n), name in zip(ends, trajectories):
        zoom.plot(e, n, "o", color=COLORS.get(name), ms=6)
    if truth is not None:
        zoom.plot(truth.east[-1], truth.north[-1], "ks", ms=7)
    zoom.set_title("Zoom on the final poses (markers)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_lap_consistency(path: str, trajectories: Dict[str, wio.Trajectory],
                         laps_after: float = LAPS_AFTER_S, min_age: float = MIN_AGE_S,
                         max_heading_diff: float = MAX_HEADING_DIFF_DEG) -> bool:
    """Lap consistency without ground truth: for each pose after the first lap, the distance to
    the nearest older pose heading the same way, against time, and its distribution. False when
    no trajectory has a matched pose (nothing drawn)."""
    results = {name: metrics.lap_consistency(t, laps_after, min_age, max_heading_diff)
               for name, t in trajectories.items()}
    if not any(np.isfinite(r.distance).any() for r in results.values()):
        return False
    plt = _pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(12, 7.5))
    t0 = next(iter(trajectories.values())).time[0]
    for name, r in results.items():
        ok = np.isfinite(r.distance)
        if not ok.any():
            continue
        label = (f"{wio.TRAJECTORY_LABELS.get(name, name)} (RMS "
                 f"{metrics.rms(r.distance[ok]):.2f} m)")
        top.plot(r.query_time[ok] - t0, r.distance[ok], color=COLORS.get(name), lw=0.9, label=label)
        values = np.sort(r.distance[ok])
        bottom.plot(values, np.arange(1, values.size + 1) / values.size, color=COLORS.get(name),
                    lw=1.3, label=label)
    top.set_ylabel("distance to the earlier lap [m]")
    top.set_xlabel("time since start [s]")
    top.set_ylim(bottom=0.0)
    top.set_title(f"Lap consistency: nearest pose older than {min_age:g} s heading within "
                  f"{max_heading_diff:g} deg (poses after {laps_after:g} s)")
    top.legend(loc="upper left", fontsize=9)
    bottom.set_xlabel("distance to the earlier lap [m]")
    bottom.set_ylabel("fraction of poses")
    bottom.set_xscale("log")
    bottom.legend(loc="lower right", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return True


def plot_errors(path: str, truth: wio.Trajectory,
                trajectories: Dict[str, wio.Trajectory]) -> None:
    """Horizontal position error and heading error against time (the paper's Fig. 6 b)."""
    plt = _pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(12, 7), sharex=True)
    for name, t in trajectories.items():
        aligned = metrics.align(t, truth)
        elapsed = aligned.time - truth.time[0]
        label = wio.TRAJECTORY_LABELS.get(name, name)
        position, heading = aligned.position_error(), np.degrees(aligned.heading_error())
        top.plot(elapsed, position, color=COLORS.get(name), lw=1.1,
                 label=f"{label} (RMS {metrics.rms(position):.2f} m)")
        bottom.plot(elapsed, heading, color=COLORS.get(name), lw=1.1,
                    label=f"{label} (RMS {metrics.rms(heading):.2f} deg)")
    top.set_ylabel("horizontal error [m]")
    top.set_ylim(bottom=0.0)
    top.set_title("Horizontal positioning and heading errors")
    top.legend(loc="upper left", fontsize=9)
    bottom.axhline(0.0, color="gray", lw=0.8)
    bottom.legend(loc="best", fontsize=9)
    bottom.set_ylabel("heading error [deg]")
    bottom.set_xlabel("time since start [s]")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


MAX_MAP_PIXELS = 2000


def _map_image(table: wio.CsvTable):
    """The terrain map as an image of square cells (NaN where no cell), with its extent."""
    cell_n = table.get("cell_north").astype(np.int64)
    cell_e = table.get("cell_east").astype(np.int64)
    center_n, center_e = table.get("center_north"), table.get("center_east")
    bank = np.degrees(table.get("bank"))
    # center = size * cell + offset; recover size and offset from the file itself.
    def fit(cell: np.ndarray, center: np.ndarray):
        if np.ptp(cell) == 0:
            return 1.0, float(center[0] - cell[0])
        size, offset = np.polyfit(cell.astype(float), center, 1)
        return float(size), float(offset)
    size_n, offset_n = fit(cell_n, center_n)
    size_e, offset_e = fit(cell_e, center_e)
    n0, e0 = cell_n.min(), cell_e.min()
    # At most MAX_MAP_PIXELS per side: a far-away cell (index 1e8) bins the cells into coarser
    # pixels instead of allocating petabytes.
    stride = max(1, -(-int(max(cell_n.max() - n0, cell_e.max() - e0) + 1) // MAX_MAP_PIXELS))
    rows_n = int((cell_n.max() - n0) // stride) + 1
    rows_e = int((cell_e.max() - e0) // stride) + 1
    image = np.full((rows_n, rows_e), np.nan)
    image[(cell_n - n0) // stride, (cell_e - e0) // stride] = bank
    extent = (size_e * (e0 - 0.5) + offset_e, size_e * (e0 + rows_e * stride - 0.5) + offset_e,
              size_n * (n0 - 0.5) + offset_n, size_n * (n0 + rows_n * stride - 0.5) + offset_n)
    return image, extent


def plot_terrain_map(path: str, table: wio.CsvTable, truth: Optional[wio.GroundTruth]) -> None:
    """The best particle's terrain map coloured by bank angle (the paper's Fig. 7): a diverging
    colour map centred on 0 deg (the bank is signed: positive with the left side lower), and with
    the simulated bank beside it, two panels of the same size over the same area."""
    plt = _pyplot()
    image, extent = _map_image(table)
    bank = np.degrees(table.get("bank"))
    low, high = np.percentile(bank, [2.0, 98.0])
    limit = float(max(abs(low), abs(high)))
    if limit <= 0.0:
        limit = 0.5
    width = extent[1] - extent[0]
    height = extent[3] - extent[2]
    panels = 2 if truth is not None and truth.bank is not None else 1
    aspect = height / max(width, 1e-9)
    fig_w = 12.0
    fig_h = float(np.clip(fig_w / panels * aspect + 1.5, 3.5, 10.0))
    fig, axes = plt.subplots(1, panels, figsize=(fig_w, fig_h), squeeze=False, sharex=True,
                             sharey=True)
    style = {"cmap": "RdBu_r", "vmin": -limit, "vmax": limit}
    ax = axes[0][0]
    shown = ax.imshow(image, origin="lower", extent=extent, interpolation="nearest", **style)
    ax.set_title(f"Terrain map of the best particle ({table.get('bank').size} cells)")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.grid(False)
    if panels == 2:
        ax2 = axes[0][1]
        t = truth.trajectory
        ax2.scatter(t.east, t.north, c=np.degrees(truth.bank), s=3, linewidths=0, **style)
        ax2.set_xlim(extent[0], extent[1])
        ax2.set_ylim(extent[2], extent[3])
        ax2.set_aspect("equal", adjustable="box")
        ax2.set_title("Simulated road bank along the true path")
        ax2.set_xlabel("east [m]")
        ax2.grid(False)
    fig.colorbar(shown, ax=axes.ravel().tolist(),
                 label="bank angle [deg] (positive: left side lower)", shrink=0.9)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)


def _text_column(loops: wio.CsvTable, name: str) -> List[str]:
    """A non-numeric column of loops.csv, as text."""
    import csv
    with open(loops.path, newline="", encoding="utf-8") as stream:
        rows = list(csv.DictReader(line for line in stream
                                   if line.strip() and not line.lstrip().startswith("#")))
    return [str(r.get(name, "")).strip().lower() for r in rows]


#: Fates of a closure in the back-end, as loops.csv may spell them.
USED, DOWNWEIGHTED, REJECTED = 0, 1, 2
DOWNWEIGHT_BELOW = 0.5


def closure_fates(loops: wio.CsvTable) -> np.ndarray:
    """USED / DOWNWEIGHTED / REJECTED per closure, from whatever the back-end added to loops.csv.

    Understood: a `rejected` or `outlier` column (0/1 or true/false), a `status`/`state` word
    (containing "reject", "outlier" or "down"), and a robust `weight` (< 0.5: down-weighted).
    Without any of them every closure counts as used.
    """
    count = loops.get("time").size
    fate = np.full(count, USED, dtype=int)
    truthy = ("1", "true", "yes", "y")
    if "weight" in loops.columns:
        fate[loops.columns["weight"] < DOWNWEIGHT_BELOW] = DOWNWEIGHTED
    for name in ("downweighted", "down_weighted"):
        if name in loops.columns:
            fate[(loops.columns[name] != 0) & (fate == USED)] = DOWNWEIGHTED
        elif name in loops.header:
            flags = np.array([v in truthy for v in _text_column(loops, name)])
            fate[flags & (fate == USED)] = DOWNWEIGHTED
    for name in ("status", "state"):
        if name in loops.header and name not in loops.columns:
            words = _text_column(loops, name)
            fate[np.array(["down" in w for w in words], dtype=bool)] = DOWNWEIGHTED
            fate[np.array([("reject" in w or "outlier" in w) for w in words],
                          dtype=bool)] = REJECTED
    for name in ("rejected", "outlier"):
        if name in loops.columns:
            fate[loops.columns[name] != 0] = REJECTED
        elif name in loops.header:
            fate[np.array([v in truthy for v in _text_column(loops, name)], dtype=bool)] = REJECTED
    return fate


def plot_closures(path: str, loops: wio.CsvTable, trajectories: Dict[str, wio.Trajectory],
                  truth: Optional[wio.Trajectory]) -> None:
    """Closures on the trajectory they belong to (best particle) and their true separation."""
    plt = _pyplot()
    from matplotlib.collections import LineCollection
    name = "best" if "best" in trajectories else next(iter(trajectories))
    track = trajectories[name]
    label = wio.TRAJECTORY_LABELS.get(name, name)
    time, matched_time = loops.get("time"), loops.get("matched_time")
    correlation = loops.columns.get("correlation", np.full(time.size, np.nan))
    fate = closure_fates(loops)
    fig, (ax, right) = plt.subplots(1, 2, figsize=(14, 6.2),
                                    gridspec_kw={"width_ratios": [1.4, 1]})
    ax.plot(track.east, track.north, color="0.6", lw=0.8, label=label)
    e1, n1 = np.interp(time, track.time, track.east), np.interp(time, track.time, track.north)
    e0 = np.interp(matched_time, track.time, track.east)
    n0 = np.interp(matched_time, track.time, track.north)
    segments = np.stack((np.column_stack((e0, n0)), np.column_stack((e1, n1))), axis=1)
    ax.add_collection(LineCollection(segments, colors=np.where(fate == REJECTED, "tab:red",
                                                               "tab:purple"), linewidths=0.8))
    used = fate == USED
    finite = correlation[np.isfinite(correlation)]
    dots = ax.scatter(e1[used], n1[used], c=correlation[used], cmap="plasma", s=16, zorder=3,
                      vmin=float(np.min(finite)) if finite.size else 0.0, vmax=1.0,
                      label="closure (current row)")
    styles = {DOWNWEIGHTED: ("^", "tab:orange", "down-weighted"),
              REJECTED: ("x", "tab:red", "rejected")}
    for kind, (marker, color, text) in styles.items():
        if np.any(fate == kind):
            ax.scatter(e1[fate == kind], n1[fate == kind], marker=marker, color=color, s=30,
                       zorder=4, label=f"{text} ({int(np.sum(fate == kind))})")
    fig.colorbar(dots, ax=ax, label="correlation", shrink=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_title(f"{time.size} closures (loops.csv) on the {label} trajectory")
    ax.legend(loc="best", fontsize=9)
    elapsed0 = track.time[0]
    if truth is not None:
        separation = metrics.closure_separation(truth, time, matched_time)
        right.scatter(time[used] - elapsed0, separation[used], s=12, color="tab:purple",
                      label=f"used ({int(np.sum(used))})")
        for kind, (marker, color, text) in styles.items():
            if np.any(fate == kind):
                right.scatter(time[fate == kind] - elapsed0, separation[fate == kind],
                              marker=marker, s=26, color=color, label=text)
        right.axhline(CLOSURE_TOLERANCE_M, color="gray", ls="--", lw=0.8,
                      label=f"{CLOSURE_TOLERANCE_M:g} m")
        right.set_ylabel("true distance between the two matched places [m]")
        right.set_ylim(bottom=0.0)
        right.legend(loc="best", fontsize=9)
        right.set_title("Closure correctness (from ground truth)")
    else:
        right.scatter(time - elapsed0, correlation, s=12, color="tab:purple")
        right.set_ylabel("correlation")
        right.set_title("Closure correlation")
    right.set_xlabel("time since start [s]")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


PLOT_FORMATS = ("png", "pdf", "svg")


def write_plots(output: str, gt_path: Optional[str], run_dir: str, fmt: str = "png",
                laps_after: float = LAPS_AFTER_S, min_age: float = MIN_AGE_S) -> List[str]:
    """Writes every plot the run's files allow (without ground truth: trajectories, terrain
    map, closures and lap consistency); returns the paths written."""
    truth_full = wio.read_ground_truth(gt_path) if gt_path else None
    truth = truth_full.trajectory if truth_full is not None else None
    trajectories = wio.read_run_trajectories(run_dir)
    written = []
    path = os.path.join(output, f"trajectories.{fmt}")
    plot_trajectories(path, truth, trajectories)
    written.append(path)
    if truth is not None:
        path = os.path.join(output, f"errors.{fmt}")
        plot_errors(path, truth, trajectories)
        written.append(path)
    terrain = wio.read_terrain_map(os.path.join(run_dir, "terrain_map.csv"))
    if terrain is not None and terrain.get("bank").size:
        path = os.path.join(output, f"terrain_map.{fmt}")
        plot_terrain_map(path, terrain, truth_full)
        written.append(path)
    loops = wio.read_loops(os.path.join(run_dir, "loops.csv"))
    if loops is not None and loops.get("time").size:
        path = os.path.join(output, f"closures.{fmt}")
        plot_closures(path, loops, trajectories, truth)
        written.append(path)
    if truth is None:
        path = os.path.join(output, f"lap_consistency.{fmt}")
        if plot_lap_consistency(path, trajectories, laps_after, min_age):
            written.append(path)
    return written


def parse_args(argv: Optional[Sequence[str]]) -> argparse.Namespace:
    parser = wio.ArgumentParser(
        description="Evaluate a wheelslam run folder: against ground truth (RMSE tables with "
                    "evo's APE beside the paper's metric), or without it (lap consistency); "
                    "metrics.json and plots.")
    parser.add_argument("--gt", metavar="GT",
                        help="ground truth: the ground_truth.csv (time,north,east,heading[,bank,"
                             "row]) or ground_truth.tum (TUM, ENU) of `wheelslam simulate`; "
                             "without it, the lap consistency and the plots real data allows")
    parser.add_argument("--run", required=True, metavar="RUN_DIR",
                        help="output folder of `wheelslam run`")
    parser.add_argument("--align", action="store_true",
                        help="with --gt: also evo's APE after the rigid SE(2) Umeyama alignment "
                             "(as evo_ape --align)")
    parser.add_argument("--force", action="store_true",
                        help="with --gt: evaluate even when the ground truth does not belong to "
                             "the run (another simulation's dr.bin, another time span)")
    parser.add_argument("--output", metavar="DIR",
                        help="where metrics.json and the plots go (default RUN_DIR/evaluation)")
    parser.add_argument("--no-plots", action="store_true", help="skip the plots")
    parser.add_argument("--format", choices=PLOT_FORMATS, default="png",
                        help="file format of the plots (default png)")
    parser.add_argument("--laps-after", type=float, default=LAPS_AFTER_S, metavar="S",
                        help="without --gt: lap consistency of the poses later than t0 + S "
                             f"seconds (default {LAPS_AFTER_S:g})")
    parser.add_argument("--min-age", type=float, default=MIN_AGE_S, metavar="S",
                        help="without --gt: a lap match must be more than S seconds older "
                             f"(default {MIN_AGE_S:g})")
    args = parser.parse_args(argv)
    if args.align and not args.gt:
        parser.error("--align needs --gt")
    if args.force and not args.gt:
        parser.error("--force needs --gt")
    if not (args.laps_after >= 0 and args.min_age >= 0):
        parser.error("--laps-after and --min-age must be >= 0")
    return args


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = parse_args(argv)
    output = args.output or os.path.join(args.run, "evaluation")
    if args.gt:
        if not args.force:
            wio.check_ground_truth_matches(
                args.gt, args.run, [t.time for t in wio.read_run_trajectories(args.run).values()])
        result = evaluate_run(args.gt, args.run, align=args.align)
    else:
        result = evaluate_run_without_truth(args.run, args.laps_after, args.min_age)
    if os.path.exists(output) and not os.path.isdir(output):
        raise wio.UsageError(f"--output {output}: exists and is not a folder")
    os.makedirs(output, exist_ok=True)
    print(markdown_tables(result) if args.gt else markdown_without_truth(result), end="")
    wio.write_text_atomic(os.path.join(output, "metrics.json"),
                          json.dumps(result, indent=2) + "\n")
    written = [os.path.join(output, "metrics.json")]
    if not args.no_plots:
        written += write_plots(output, args.gt, args.run, args.format, args.laps_after,
                               args.min_age)
    print("\nWrote " + ", ".join(written))
    return wio.EXIT_OK


if __name__ == "__main__":
    sys.exit(wio.run_main(main))
