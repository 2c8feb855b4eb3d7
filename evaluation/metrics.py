#!/usr/bin/python3
"""Accuracy metrics for wheelslam trajectories against ground truth, and lap consistency.

Absolute errors follow the paper (Wu et al., RA-L 2022, Sec. IV, Table III): estimate and truth
are interpolated to a common 10 Hz time grid over the span both cover; the horizontal position
error is the planar distance, the heading error is wrap(estimate - truth) in (-180, 180] deg, and
each is summarised by its RMSE (plus max, final and mean).

Relative errors (RPE-style, as in Sturm et al. 2012 / KITTI, but with segments chosen by
travelled distance): segment starts are taken every `step` metres of the truth's travelled
distance; a segment runs from grid sample i to the first grid sample j whose travelled distance
is at least L metres further. With the truth displacement d_gt = R(-h_gt,i) (p_gt,j - p_gt,i)
expressed in the truth's frame at i, and the estimate's d_est = R(-h_est,i) (p_est,j - p_est,i)
in its own frame at i, the translation error is |d_est - d_gt| (the translation of the SE(2)
error (Q_i^-1 Q_j)^-1 (P_i^-1 P_j)) and the heading error is
wrap((h_est,j - h_est,i) - (h_gt,j - h_gt,i)). A constant offset or a constant rotation of the
whole estimate gives zero relative error; drift within the segment does not.

Lap consistency (no ground truth needed, for data that repeats a circuit): for each pose after
the first lap, the distance to the nearest pose that is older by more than `min_age` seconds and
whose heading differs by less than `max_heading_diff`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence

import numpy as np
from scipy.spatial import cKDTree

from wheelslam_io import DataFileError, Trajectory, wrap_angle

GRID_RATE_HZ = 10.0
RELATIVE_LENGTHS_M: tuple = (50.0, 100.0, 200.0)
RELATIVE_STEP_M = 1.0


@dataclass
class Aligned:
    """An estimate and the truth sampled on the same time grid."""

    time: np.ndarray
    est_north: np.ndarray
    est_east: np.ndarray
    est_heading: np.ndarray
    gt_north: np.ndarray
    gt_east: np.ndarray
    gt_heading: np.ndarray
    #: Truth's travelled distance [m] at each grid time, 0 at the first truth sample.
    distance: np.ndarray

    def position_error(self) -> np.ndarray:
        return np.hypot(self.est_north - self.gt_north, self.est_east - self.gt_east)

    def heading_error(self) -> np.ndarray:
        """Signed heading error wrap(est - truth) [rad]."""
        return wrap_angle(self.est_heading - self.gt_heading)


def time_grid(start: float, end: float, rate_hz: float = GRID_RATE_HZ) -> np.ndarray:
    """Samples start, start + 1/rate, ... up to end (inclusive within 1e-9 s)."""
    step = 1.0 / rate_hz
    count = int(math.floor((end - start) / step + 1e-9)) + 1
    return start + step * np.arange(count)


def interpolate_heading(time: np.ndarray, sample_time: np.ndarray,
                        heading: np.ndarray) -> np.ndarray:
    """Linear interpolation of an angle along the shorter way between samples; result wrapped."""
    return wrap_angle(np.interp(time, sample_time, np.unwrap(heading)))


def travelled_distance(trajectory: Trajectory) -> np.ndarray:
    """Cumulative planar path length [m] at each pose."""
    steps = np.hypot(np.diff(trajectory.north), np.diff(trajectory.east))
    return np.concatenate(([0.0], np.cumsum(steps)))


def align(estimate: Trajectory, truth: Trajectory, rate_hz: float = GRID_RATE_HZ) -> Aligned:
    """Interpolates both trajectories to a common grid over the span they both cover."""
    if len(estimate) < 2 or len(truth) < 2:
        raise DataFileError(f"{estimate.source or estimate.name}: need at least 2 poses in the "
                            f"estimate and in the truth to interpolate")
    start = max(estimate.time[0], truth.time[0])
    end = min(estimate.time[-1], truth.time[-1])
    if end <= start:
        raise DataFileError(
            f"{estimate.source or estimate.name}: trajectory '{estimate.name}' "
            f"[{estimate.time[0]:.3f}, {estimate.time[-1]:.3f}] s does not overlap the ground "
            f"truth [{truth.time[0]:.3f}, {truth.time[-1]:.3f}] s in time")
    grid = time_grid(start, end, rate_hz)
    truth_distance = travelled_distance(truth)
    return Aligned(
        time=grid,
        est_north=np.interp(grid, estimate.time, estimate.north),
        est_east=np.interp(grid, estimate.time, estimate.east),
        est_heading=interpolate_heading(grid, estimate.time, estimate.heading),
        gt_north=np.interp(grid, truth.time, truth.north),
        gt_east=np.interp(grid, truth.time, truth.east),
        gt_heading=interpolate_heading(grid, truth.time, truth.heading),
        distance=np.interp(grid, truth.time, truth_distance),
    )


def rms(values: np.ndarray) -> float:
    values = np.asarray(values, dtype=float)
    return float(math.sqrt(np.mean(values * values))) if values.size else math.nan


def relative_error(aligned: Aligned, length: float,
                   step: float = RELATIVE_STEP_M) -> Dict[str, Optional[float]]:
    """RPE-style error over segments of `length` metres of travelled distance (module docstring)."""
    distance = aligned.distance - aligned.distance[0]
    starts_at = np.arange(0.0, distance[-1] - length + 1e-9, step) if distance[-1] >= length \
        else np.empty(0)
    first = np.unique(np.searchsorted(distance, starts_at, side="left"))
    last = np.searchsorted(distance, distance[first] + length, side="left")
    keep = last < distance.size
    i, j = first[keep], last[keep]
    result: Dict[str, Optional[float]] = {"length_m": float(length), "segments": int(i.size)}
    if i.size == 0:
        result.update(translation_rmse_m=None, translation_mean_m=None,
                      translation_max_m=None, translation_rmse_percent=None,
                      heading_rmse_deg=None)
        return result

    def local(north: np.ndarray, east: np.ndarray, heading: np.ndarray):
        dn, de = north[j] - north[i], east[j] - east[i]
        c, s = np.cos(heading[i]), np.sin(heading[i])
        # R(-h) (dn, de): coordinates along and across the heading at the segment start.
        return c * dn + s * de, -s * dn + c * de

    gt_forward, gt_left = local(aligned.gt_north, aligned.gt_east, aligned.gt_heading)
    est_forward, est_left = local(aligned.est_north, aligned.est_east, aligned.est_heading)
    translation = np.hypot(est_forward - gt_forward, est_left - gt_left)
    rotation = wrap_angle((aligned.est_heading[j] - aligned.est_heading[i])
                          - (aligned.gt_heading[j] - aligned.gt_heading[i]))
    translation_rmse = rms(translation)
    result.update(
        translation_rmse_m=translation_rmse,
        translation_mean_m=float(np.mean(translation)),
        translation_max_m=float(np.max(translation)),
        translation_rmse_percent=100.0 * translation_rmse / length,
        heading_rmse_deg=math.degrees(rms(rotation)),
    )
    return result


def trajectory_metrics(estimate: Trajectory, truth: Trajectory,
                       lengths: Sequence[float] = RELATIVE_LENGTHS_M,
                       rate_hz: float = GRID_RATE_HZ) -> Dict[str, object]:
    """All metrics of one estimate against the truth (see the module docstring)."""
    aligned = align(estimate, truth, rate_hz)
    position = aligned.position_error()
    heading = aligned.heading_error()
    distance = float(aligned.distance[-1] - aligned.distance[0])
    final = float(position[-1])
    return {
        "samples": int(aligned.time.size),
        "start_time_s": float(aligned.time[0]),
        "duration_s": float(aligned.time[-1] - aligned.time[0]),
        "distance_m": distance,
        "position_rmse_m": rms(position),
        "position_mean_m": float(np.mean(position)),
        "position_max_m": float(np.max(position)),
        "position_final_m": final,
        "final_error_percent_of_distance": 100.0 * final / distance if distance > 0 else None,
        "heading_rmse_deg": math.degrees(rms(heading)),
        "heading_mean_abs_deg": math.degrees(float(np.mean(np.abs(heading)))),
        "heading_max_abs_deg": math.degrees(float(np.max(np.abs(heading)))),
        "heading_final_deg": math.degrees(float(heading[-1])),
        "relative": [relative_error(aligned, length) for length in lengths],
    }


def closure_separation(truth: Trajectory, time: np.ndarray,
                       matched_time: np.ndarray) -> np.ndarray:
    """True distance [m] between the places of a closure's two rows (0 for a perfect closure)."""
    north = np.interp(time, truth.time, truth.north) - np.interp(matched_time, truth.time,
                                                                 truth.north)
    east = np.interp(time, truth.time, truth.east) - np.interp(matched_time, truth.time,
                                                               truth.east)
    return np.hypot(north, east)


# ----------------------------------------------------------------------------------------------
# Lap consistency


@dataclass
class LapConsistency:
    """Per-query nearest distances of one trajectory (NaN where no older pose qualified)."""

    name: str
    query_time: np.ndarray
    distance: np.ndarray
    matched_index: np.ndarray

    def summary(self) -> Dict[str, Optional[float]]:
        found = self.distance[np.isfinite(self.distance)]
        stats: Dict[str, Optional[float]] = {
            "queries": int(self.distance.size),
            "matched": int(found.size),
        }
        if found.size:
            stats.update(rms_m=rms(found), median_m=float(np.median(found)),
                         p95_m=float(np.percentile(found, 95.0)), mean_m=float(np.mean(found)),
                         max_m=float(np.max(found)))
        else:
            stats.update(rms_m=None, median_m=None, p95_m=None, mean_m=None, max_m=None)
        return stats


def lap_consistency(trajectory: Trajectory, laps_after: float = 160.0, min_age: float = 60.0,
                    max_heading_diff_deg: float = 30.0) -> LapConsistency:
    """For each pose with time > t0 + laps_after: distance to the nearest pose j with
    time_j < time_i - min_age and |wrap(h_i - h_j)| < max_heading_diff.

    Exact and fast: a k-d tree gives each query its k nearest poses in order of distance; the
    first that passes the age and heading filters is the answer. Queries with no qualifying pose
    among their k neighbours are asked again with 4k, until k covers every pose.
    """
    time, north, east, heading = (trajectory.time, trajectory.north, trajectory.east,
                                  trajectory.heading)
    points = np.column_stack((north, east))
    queries = np.flatnonzero(time > time[0] + laps_after)
    distance = np.full(queries.size, np.nan)
    matched = np.full(queries.size, -1, dtype=np.int64)
    n = len(trajectory)
    if queries.size == 0 or n < 2:
        return LapConsistency(trajectory.name, time[queries], distance, matched)
    tree = cKDTree(points)
    limit = math.radians(max_heading_diff_deg)
    pending = np.arange(queries.size)
    k = min(64, n)
    while pending.size:
        # Bound memory: at most about 4 million neighbour entries per k-d tree call.
        chunk = max(1, 4_000_000 // k)
        unresolved = []
        for begin in range(0, pending.size, chunk):
            part = pending[begin:begin + chunk]
            q = queries[part]
            dist, index = tree.query(points[q], k=k)
            dist = dist.reshape(q.size, -1)
            index = index.reshape(q.size, -1)
            valid = index < n
            safe = np.where(valid, index, 0)
            ok = valid & (time[safe] < (time[q] - min_age)[:, None]) & \
                (np.abs(wrap_angle(heading[q][:, None] - heading[safe])) < limit)
            has = ok.any(axis=1)
            first = np.argmax(ok, axis=1)
            rows = np.flatnonzero(has)
            distance[part[rows]] = dist[rows, first[rows]]
            matched[part[rows]] = index[rows, first[rows]]
            unresolved.append(part[~has])
        if k >= n:
            break
        pending = np.concatenate(unresolved)
        k = min(4 * k, n)
    return LapConsistency(trajectory.name, time[queries], distance, matched)


def lap_consistency_bruteforce(trajectory: Trajectory, laps_after: float = 160.0,
                               min_age: float = 60.0,
                               max_heading_diff_deg: float = 30.0) -> np.ndarray:
    """The same definition by exhaustive search (O(n^2)); for tests on small inputs."""
    time, north, east, heading = (trajectory.time, trajectory.north, trajectory.east,
                                  trajectory.heading)
    limit = math.radians(max_heading_diff_deg)
    out: List[float] = []
    for i in np.flatnonzero(time > time[0] + laps_after):
        ok = (time < time[i] - min_age) & (np.abs(wrap_angle(heading[i] - heading)) < limit)
        if ok.any():
            out.append(float(np.min(np.hypot(north[ok] - north[i], east[ok] - east[i]))))
        else:
            out.append(math.nan)
    return np.asarray(out)


# ----------------------------------------------------------------------------------------------
# evo's absolute pose error (evo_ape, translation part), beside the paper's grid metric above.
#
# Defined as evo (github.com/MichaelGrupp/evo, core/sync.py and core/metrics.py) computes it for
# `evo_ape tum REF EST [--align]`:
#   association: the trajectory with fewer poses (the reference when equal) is walked in order;
#     each of its stamps is paired with the stamp of the other nearest to it (the first such on a
#     tie) when the two differ by at most max_diff (0.01 s by default); unpaired poses are
#     dropped. Poses are not interpolated.
#   alignment (--align): the rigid motion (R, t) minimising sum |p_ref - (R p_est + t)|^2 over
#     the pairs (Umeyama 1991 without scale: R = U S V^T from the SVD of the cross-covariance
#     sum (p_ref - mean_ref)(p_est - mean_est)^T / n, S = diag(1, det(U V^T)); t = mean_ref -
#     R mean_est). evo does this in 3-D; for planar trajectories (z = 0) its rotation is the
#     rotation about z found here in 2-D.
#   error: e_i = |p_est,i - p_ref,i| (the translation part); RMSE = sqrt(mean(e_i^2)), with
#     mean, median, max, min and std as evo prints them.


def associate_poses(reference_time: np.ndarray, estimate_time: np.ndarray,
                    max_diff: float = 0.01) -> tuple:
    """Index pairs (ref, est) matched as evo's associate_trajectories does (see above)."""
    ref = np.asarray(reference_time, dtype=float)
    est = np.asarray(estimate_time, dtype=float)
    est_longer = est.size > ref.size
    short, long_ = (ref, est) if est_longer else (est, ref)
    if long_.size == 0 or short.size == 0:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    # The nearest stamp of the (sorted) longer trajectory, the earlier one on a tie, as argmin.
    order = np.argsort(long_, kind="stable")
    sorted_long = long_[order]
    right = np.clip(np.searchsorted(sorted_long, short, side="left"), 0, long_.size - 1)
    left = np.clip(right - 1, 0, long_.size - 1)
    d_left = np.abs(sorted_long[left] - short)
    d_right = np.abs(sorted_long[right] - short)
    pick = np.where(d_left <= d_right, left, right)
    nearest = order[pick]
    if np.any(np.diff(long_) < 0):  # unsorted: exactly argmin's first minimum
        nearest = np.array([int(np.argmin(np.abs(long_ - s))) for s in short], dtype=np.int64)
    ok = np.abs(long_[nearest] - short) <= max_diff
    short_index = np.flatnonzero(ok)
    long_index = nearest[ok].astype(np.int64)
    return (short_index, long_index) if est_longer else (long_index, short_index)


def umeyama_se2(estimate_xy: np.ndarray, reference_xy: np.ndarray) -> tuple:
    """(R 2x2, t 2) minimising sum |ref - (R est + t)|^2 (Umeyama without scale)."""
    x = np.asarray(estimate_xy, dtype=float)
    y = np.asarray(reference_xy, dtype=float)
    mean_x, mean_y = x.mean(axis=0), y.mean(axis=0)
    covariance = (y - mean_y).T @ (x - mean_x) / x.shape[0]
    u, _, vt = np.linalg.svd(covariance)
    s = np.eye(2)
    if np.linalg.det(u) * np.linalg.det(vt) < 0.0:
        s[1, 1] = -1.0
    rotation = u @ s @ vt
    return rotation, mean_y - rotation @ mean_x


def evo_ape(estimate: Trajectory, reference: Trajectory, align: bool = False,
            max_diff: float = 0.01) -> Dict[str, Optional[float]]:
    """evo_ape's translation error statistics of `estimate` against `reference` (see above).

    Positions are taken as ENU (x = east, y = north), as in the TUM files; the distances do not
    depend on that choice."""
    ref_index, est_index = associate_poses(reference.time, estimate.time, max_diff)
    result: Dict[str, Optional[float]] = {"pairs": int(ref_index.size), "aligned": bool(align),
                                          "max_diff_s": float(max_diff)}
    if ref_index.size == 0:
        raise DataFileError(f"{estimate.source or estimate.name}: no pose of '{estimate.name}' "
                            f"within {max_diff:g} s of a ground-truth pose (evo's association)")
    est_xy = np.column_stack((estimate.east[est_index], estimate.north[est_index]))
    ref_xy = np.column_stack((reference.east[ref_index], reference.north[ref_index]))
    if align:
        if ref_index.size < 2:
            raise DataFileError(f"{estimate.source or estimate.name}: alignment needs at least "
                                f"2 associated poses, found {ref_index.size}")
        rotation, translation = umeyama_se2(est_xy, ref_xy)
        est_xy = est_xy @ rotation.T + translation
        result["rotation_deg"] = float(math.degrees(math.atan2(rotation[1, 0], rotation[0, 0])))
        result["translation_m"] = [float(translation[0]), float(translation[1])]
    error = np.linalg.norm(est_xy - ref_xy, axis=1)
    result.update(rmse_m=rms(error), mean_m=float(np.mean(error)),
                  median_m=float(np.median(error)), max_m=float(np.max(error)),
                  min_m=float(np.min(error)), std_m=float(np.std(error)))
    return result
