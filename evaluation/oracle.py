#!/usr/bin/python3
"""The oracle floor of a run: what its own closures would give if each were measured perfectly.

A pose graph over EVERY DR row of the run, with the back-end's own odometry model (the per-row
increment covariance of backend/odometry.h, with the noise keys of the run's summary.json and the
back-end's floors, and its constant heading-rate bias state with the same prior), plus the run's
own loop constraints (loop_constraints.csv: the same row pairs, the same information as the
graph used them, rejected ones left out) each carrying the TRUE relative pose of its two rows
(from the simulator's ground truth) instead of its estimate. Runs without loop_constraints.csv
(older outputs, the closure model's loops.csv only) get one edge per distinct (row, matched_row)
closure with stds 0.6 m / 0.75 m / 2 deg. The first row is held at the DR's first pose, as in the
back-end. The gap between the smoothed output and the oracle is what the estimates of the
relative poses lose against the truth; the gap between the oracle and zero is what the closures
themselves (where, how many, how much weight) and the odometry allow.

The solver is an independent Levenberg-Marquardt over SE(2) with a sparse direct solve
(SuperLU through scipy.sparse.linalg), started from the linear approximation of the minimum (headings,
then positions; LAGO), not the Ceres back-end, so the floor is not tied to the back-end's code.
It reports whether it converged.

Usage: oracle.py --gt GT.csv --run RUN_DIR [--output FILE.csv] [--json FILE]
Prints the oracle's horizontal and heading RMSE beside the run's own trajectories. Exit codes:
0 ok, 2 usage, 3 invalid or missing data file.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import metrics  # noqa: E402
import wheelslam_io as wio  # noqa: E402

#: Largest difference of a row's time between the run and the ground truth for the rows to be
#: the same (the simulator writes both from one clock).
ROW_TIME_TOLERANCE_S = 0.01

#: Stds of the loop edges when the run has no loop_constraints.csv (the closure model's defaults).
ORACLE_STD = (0.6, 0.75, math.radians(2.0))

# The back-end's odometry floors, constants of backend/odometry.h (they were the keys
# backend.odometry.min_distance_std_m, min_heading_increment_std_deg and lateral_std_m; how they
# were chosen: docs/experiments/backend-calibration.md).
#: Floor of the per-row distance std [m]; mirrors kMinDistanceStdM.
MIN_DISTANCE_STD_M = 0.01
#: Floor of the per-row heading std [deg]; mirrors kMinHeadingIncrementStdDeg.
MIN_HEADING_INCREMENT_STD_DEG = 0.02
#: Lateral std per row [m]; mirrors kLateralStdM.
LATERAL_STD_M = 0.002


class OdometryModel:
    """backend/odometry.h's RowIncrement covariance, with the keys of the run's config."""

    def __init__(self, config: Dict[str, object], heading_variance_factor: float = 1.0):
        """`heading_variance_factor`: the factor the run's final solve applied to the heading
        variances (summary.json `backend.heading_noise.factor_applied`; 1: the config's)."""
        try:
            motion = config["frontend"]["motion"]
            odometry = config["backend"]["odometry"]
            # backend.odometry.* may override the front-end's motion noise ("frontend": not).
            ratio = odometry.get("distance_std_ratio", "frontend")
            heading = odometry.get("heading_increment_std_deg", "frontend")
            self.distance_std_ratio = float(motion["distance_std_ratio"] if ratio == "frontend"
                                            else ratio)
            self.heading_std = math.radians(float(motion["heading_increment_std_deg"]
                                                  if heading == "frontend" else heading))
            self.min_distance_std = MIN_DISTANCE_STD_M
            self.min_heading_std = math.radians(MIN_HEADING_INCREMENT_STD_DEG)
            scale = math.sqrt(heading_variance_factor)
            self.heading_std *= scale
            self.min_heading_std *= scale
            self.lateral_std = LATERAL_STD_M
            # The constant heading-rate bias state [rad/m] (its prior std; 0: off).
            self.heading_drift_std = math.radians(
                float(odometry.get("heading_drift_std_deg_per_100m", 0.0))) / 100.0 * scale
        except (KeyError, TypeError, ValueError) as error:
            raise wio.DataFileError(f"summary.json: config lacks the odometry keys ({error})")

    def covariances(self, distance: np.ndarray, dphi: np.ndarray) -> np.ndarray:
        """(n, 3, 3) covariance of each row's increment (north/east/heading of the relative pose)."""
        c, s = np.cos(0.5 * dphi), np.sin(0.5 * dphi)
        sd = np.maximum(self.distance_std_ratio * distance, self.min_distance_std)
        sh2 = np.full(distance.size, max(self.heading_std, self.min_heading_std) ** 2)
        vd, vl = sd * sd, self.lateral_std ** 2
        cov = np.zeros((distance.size, 3, 3))
        cov[:, 0, 0] = c * c * vd
        cov[:, 0, 1] = cov[:, 1, 0] = c * s * vd
        cov[:, 1, 1] = s * s * vd + vl
        cov[:, 2, 2] = sh2
        return cov

    @staticmethod
    def heading_rate_jacobians(distance: np.ndarray, dphi: np.ndarray) -> np.ndarray:
        """(n, 3) d(increment)/db of each row for a heading-rate bias b [rad/m], each heading
        increment read as dphi - b d (backend/odometry.h's ChainBiasJacobians for one row)."""
        half = 0.5 * dphi
        dphi_db = -0.5 * distance
        return np.column_stack([-distance * np.sin(half) * dphi_db,
                                distance * np.cos(half) * dphi_db, -distance])


def between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pose of b in the frame of a, rows of (north, east, heading) (vectorised)."""
    dn, de = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    return np.column_stack([c * dn + s * de, -s * dn + c * de, wio.wrap_angle(b[:, 2] - a[:, 2])])


def edge_jacobian(a: np.ndarray, b: np.ndarray, ja: np.ndarray, jb: np.ndarray, n: int):
    """The sparse Jacobian of m edge residuals ((m, w) each) over n nodes of w unknowns, edge k
    depending on node a[k] through ja[k] and on node b[k] through jb[k] ((m, w, w) each), with
    node 0's columns left out (it is held)."""
    from scipy.sparse import coo_matrix

    m, w = ja.shape[0], ja.shape[1]
    rows = np.repeat(np.arange(w * m).reshape(m, w, 1), w, axis=2)
    cols_a = np.repeat((w * a[:, None] + np.arange(w)[None, :])[:, None, :], w, axis=1)
    cols_b = np.repeat((w * b[:, None] + np.arange(w)[None, :])[:, None, :], w, axis=1)
    data = np.concatenate([ja.ravel(), jb.ravel()])
    jr = np.concatenate([rows.ravel(), rows.ravel()])
    jc = np.concatenate([cols_a.ravel(), cols_b.ravel()])
    return coo_matrix((data, (jr, jc)), shape=(w * m, w * n)).tocsc()[:, w:]


def linear_initialization(initial: np.ndarray, edges_from: np.ndarray, edges_to: np.ndarray,
                          measurements: np.ndarray, sqrt_information: np.ndarray,
                          max_rounds: int = 10) -> np.ndarray:
    """The linear approximation of the graph's minimum, node 0 held (after LAGO: Carlone et al.,
    IJRR 2014): headings first, each relative heading unwrapped by 2 pi k, k chosen against the
    current headings (the guess's unwrapped turning first, then the solved headings until no k
    changes); then positions given the headings, each edge's translation information rotated by
    the solved heading of its first node. The heading-translation correlation is dropped.

    Why: from a guess whose heading has drifted by tens of degrees (32 campus laps: DR 366 m)
    Gauss-Newton on SE(2) goes to another minimum or stops far from one; the positions given
    the headings are linear, so the non-linear solve then starts next to the minimum.
    """
    from scipy.sparse.linalg import spsolve

    n = initial.shape[0]
    a, b = edges_from, edges_to
    m = a.size
    # Marginal covariance of each edge (heading std, translation block).
    information = np.einsum("kji,kjl->kil", sqrt_information, sqrt_information)
    covariance = np.linalg.inv(information)
    heading_weight = 1.0 / covariance[:, 2, 2]
    # Unwrapped headings of the guess along the chain of consecutive nodes (odometry edges).
    theta = initial[0, 2] + np.concatenate(
        [[0.0], np.cumsum(wio.wrap_angle(np.diff(initial[:, 2])))])
    def solve(blocks, rhs):
        """Weighted linear least squares x_b - x_a = rhs over the free nodes (node 0's known
        value already moved to rhs), U^T U = blocks' weights: (n - 1, w)."""
        jac = edge_jacobian(a, b, -blocks, blocks, n)
        whitened = np.einsum("kij,kj->ki", blocks, rhs).ravel()
        step = spsolve((jac.T @ jac).tocsc(), jac.T @ whitened)
        return np.asarray(step).reshape(n - 1, -1)

    h_sqrt = np.sqrt(heading_weight)[:, None, None]
    k = None
    for _ in range(max_rounds):
        turn = theta[b] - theta[a]
        new_k = np.round((turn - measurements[:, 2]) / (2.0 * math.pi))
        if k is not None and np.array_equal(new_k, k):
            break
        k = new_k
        target = measurements[:, 2] + 2.0 * math.pi * k
        # Offsets from node 0's heading: the rows of node 0 move its known value to the rhs.
        rhs = target - np.where(a == 0, -theta[0], 0.0) - np.where(b == 0, theta[0], 0.0)
        solved = solve(h_sqrt, rhs[:, None])[:, 0]
        theta = np.concatenate([[theta[0]], solved])
    # Positions: p_b - p_a = R(theta_a) z_p with the translation information rotated likewise.
    c, s = np.cos(theta[a]), np.sin(theta[a])
    rotation = np.zeros((m, 2, 2))
    rotation[:, 0, 0], rotation[:, 0, 1], rotation[:, 1, 0], rotation[:, 1, 1] = c, -s, s, c
    world = np.einsum("kij,kj->ki", rotation, measurements[:, :2])
    translation_information = np.linalg.inv(covariance[:, :2, :2])
    rotated = np.einsum("kij,kjl,kml->kim", rotation, translation_information, rotation)
    blocks = np.transpose(np.linalg.cholesky(rotated), (0, 2, 1))  # U^T U = rotated
    p0 = initial[0, :2]
    rhs = world - np.where((a == 0)[:, None], -p0, 0.0) - np.where((b == 0)[:, None], p0, 0.0)
    positions = solve(blocks, rhs)
    out = np.empty_like(initial)
    out[0] = initial[0]
    out[1:, :2] = positions
    out[1:, 2] = theta[1:]
    out[:, 2] = wio.wrap_angle(out[:, 2])
    return out


def solve_pose_graph(initial: np.ndarray, edges_from: np.ndarray, edges_to: np.ndarray,
                     measurements: np.ndarray, sqrt_information: np.ndarray,
                     max_iterations: int = 200, bias_jacobian: Optional[np.ndarray] = None,
                     bias_prior_std: float = 0.0) -> Tuple[np.ndarray, int, bool]:
    """Levenberg-Marquardt on an SE(2) pose graph, node 0 fixed. Returns (poses, iterations,
    converged): converged when the relative cost decrease or the largest step fell below its
    tolerance before max_iterations (or the damping gave up).

    Residual of edge (a, b): U [R(h_a)^T (p_b - p_a) - z_p ; wrap(h_b - h_a - z_h)], U upper
    triangular with U^T U = information (the back-end's residual, relative_pose_cost.h).
    With `bias_jacobian` ((m, 3)) and `bias_prior_std` > 0 a constant bias state c joins the
    solve, as the back-end's constant heading-rate bias (backend/odometry.h): edge k's
    measurement is z_k + bias_jacobian[k] c, with a zero-mean prior c / bias_prior_std.
    """
    from scipy.sparse import diags
    from scipy.sparse.linalg import splu

    x = initial.copy()
    n = x.shape[0]
    m = edges_from.size
    a, b = edges_from, edges_to
    biased = bias_jacobian is not None and bias_prior_std > 0.0

    def residuals_and_jacobian(x: np.ndarray, c: float, with_jacobian: bool = True):
        z = measurements + bias_jacobian * c if biased else measurements
        pa, pb = x[a], x[b]
        cos, sin = np.cos(pa[:, 2]), np.sin(pa[:, 2])
        dn, de = pb[:, 0] - pa[:, 0], pb[:, 1] - pa[:, 1]
        e = np.column_stack([cos * dn + sin * de - z[:, 0],
                             -sin * dn + cos * de - z[:, 1],
                             wio.wrap_angle(pb[:, 2] - pa[:, 2] - z[:, 2])])
        r = np.einsum("kij,kj->ki", sqrt_information, e).ravel()
        if biased:
            r = np.concatenate([r, [c / bias_prior_std]])
        if not with_jacobian:
            return r, None
        ja = np.zeros((m, 3, 3))
        jb = np.zeros((m, 3, 3))
        ja[:, 0, 0], ja[:, 0, 1] = -cos, -sin
        ja[:, 1, 0], ja[:, 1, 1] = sin, -cos
        ja[:, 0, 2] = -sin * dn + cos * de
        ja[:, 1, 2] = -cos * dn - sin * de
        ja[:, 2, 2] = -1.0
        jb[:, 0, 0], jb[:, 0, 1] = cos, sin
        jb[:, 1, 0], jb[:, 1, 1] = -sin, cos
        jb[:, 2, 2] = 1.0
        ja = np.einsum("kij,kjl->kil", sqrt_information, ja)
        jb = np.einsum("kij,kjl->kil", sqrt_information, jb)
        jacobian = edge_jacobian(a, b, ja, jb, n)
        # The bias state's column (dense: every odometry edge), kept apart from the sparse part.
        column = None
        if biased:
            column = np.concatenate([
                -np.einsum("kij,kj->ki", sqrt_information, bias_jacobian).ravel(),
                [1.0 / bias_prior_std]])
        return r, (jacobian, column)

    def lm_step(jac, r, lam):
        """The damped Gauss-Newton step; with the bias state by the Schur complement of its
        dense row and column (a sparse factorization of the poses' block only)."""
        sparse, column = jac
        poses_r = r[:3 * m]
        h = (sparse.T @ sparse).tocsc()
        g = sparse.T @ poses_r
        factor = splu((h + diags(lam * h.diagonal() + 1e-12)).tocsc())
        if column is None:
            return factor.solve(-g)
        u = sparse.T @ column[:3 * m]
        d = float(column @ column)
        gb = float(column @ r)
        y1, y2 = factor.solve(-g), factor.solve(u)
        step_b = (-gb - u @ y1) / (d * (1.0 + lam) + 1e-300 - u @ y2)
        return np.concatenate([y1 - y2 * step_b, [step_b]])

    lam = 1e-6
    bias = 0.0
    r, jac = residuals_and_jacobian(x, bias)
    cost = float(np.sum(r * r))
    iterations = 0
    converged = False
    for iterations in range(1, max_iterations + 1):
        step = lm_step(jac, r, lam)
        candidate = x.copy()
        candidate[1:] += step[:3 * (n - 1)].reshape(-1, 3)
        candidate[:, 2] = wio.wrap_angle(candidate[:, 2])
        candidate_bias = bias + (float(step[-1]) if biased else 0.0)
        r_new, _ = residuals_and_jacobian(candidate, candidate_bias, with_jacobian=False)
        new_cost = float(np.sum(r_new * r_new))
        if new_cost < cost:
            x, bias = candidate, candidate_bias
            decrease = (cost - new_cost) / max(cost, 1e-300)
            cost = new_cost
            lam = max(lam / 10.0, 1e-12)
            r, jac = residuals_and_jacobian(x, bias)
            if decrease < 1e-10 or np.max(np.abs(step)) < 1e-9:
                converged = True
                break
        else:
            lam *= 10.0
            if lam > 1e8:
                converged = True  # no step decreases the cost: at a minimum to rounding
                break
    return x, iterations, converged


def loop_measurements(truth: np.ndarray, pairs: np.ndarray, lateral: str = "true",
                      lane_width_m: float = 0.0) -> np.ndarray:
    """The loop edges' measurements: the true relative pose of row pairs[:, 0] in the frame of
    row pairs[:, 1]. With lateral "model" its lateral part is what the revisit model can
    represent: a pass on the old pass's own line (advancing x along an arc that turns theta:
    x tan(theta / 2)) or on a neighbouring lane's, +-lane_width_m (the lane hypothesis nearest
    the truth; none where lane_width_m is 0)."""
    if not pairs.size:
        return np.zeros((0, 3))
    z = between(truth[pairs[:, 1]], truth[pairs[:, 0]])
    if lateral == "model":
        line = z[:, 0] * np.tan(0.5 * z[:, 2])
        lane = (np.clip(np.round((z[:, 1] - line) / lane_width_m), -1, 1) * lane_width_m
                if lane_width_m > 0.0 else 0.0)
        z[:, 1] = line + lane
    return z


def oracle_trajectory(run_dir: str, gt_path: str, lateral: str = "true"
                      ) -> Tuple[wio.Trajectory, Dict[str, object]]:
    """The oracle over a run folder: (trajectory, info dict). lateral "model": each loop edge's
    lateral offset is the one the revisit model can represent (loop_measurements), its along
    advance and heading the truth's."""
    trajectories_path = os.path.join(run_dir, "trajectories.csv")
    table = wio.read_csv_table(trajectories_path, required=("row", "time", "dr_north", "dr_east",
                                                           "dr_heading"))
    summary_path = os.path.join(run_dir, "summary.json")
    wio._check_readable(summary_path)
    try:
        with open(summary_path, encoding="utf-8") as stream:
            summary = json.load(stream)
        config = summary["config"]
    except (OSError, ValueError, KeyError, TypeError, UnicodeDecodeError) as error:
        raise wio.DataFileError(f"{summary_path}: cannot read the run's config: {error}") from None
    model = OdometryModel(config, wio.heading_noise_factor(summary, summary_path))
    rows = table.get("row").astype(np.int64)
    time = table.get("time")
    dr = np.column_stack([table.get("dr_north"), table.get("dr_east"), table.get("dr_heading")])
    n = rows.size
    truth_table = wio.read_csv_table(gt_path, required=("time", "north", "east", "heading", "row"))
    gt_rows = truth_table.get("row").astype(np.int64)
    if (gt_rows.size < n or np.any(gt_rows[:n] != rows) or
            np.max(np.abs(truth_table.get("time")[:n] - time)) > ROW_TIME_TOLERANCE_S):
        raise wio.DataFileError(f"{gt_path}: its rows do not match {trajectories_path}'s in "
                                f"number and time (is it the ground truth of this run's DR "
                                f"file? a DR file made by `wheelslam ins` has rows of its own)")
    truth = np.column_stack([truth_table.get("north")[:n], truth_table.get("east")[:n],
                             truth_table.get("heading")[:n]])
    # Odometry: the DR increments (recovered exactly from the DR poses) with the model's covariance.
    inc = between(dr[:-1], dr[1:])
    distance = np.hypot(inc[:, 0], inc[:, 1])
    cov = model.covariances(distance, inc[:, 2])
    information = np.linalg.inv(cov)
    information = 0.5 * (information + np.transpose(information, (0, 2, 1)))
    # Upper Cholesky factor U (I = U^T U): transpose of the lower factor of I.
    odo_sqrt = np.transpose(np.linalg.cholesky(information), (0, 2, 1))
    constraints_path = os.path.join(run_dir, "loop_constraints.csv")
    if os.path.exists(constraints_path):
        table = wio.read_csv_table(constraints_path, required=(
            "from_row", "to_row", "std_along", "std_cross", "std_heading", "share", "rejected"))
        keep = (table.get("rejected") == 0) & (table.get("to_row") < n)
        pairs = np.column_stack([table.get("to_row")[keep], table.get("from_row")[keep]]
                                ).astype(np.int64)
        share = table.get("share")[keep]
        # The graph's information: the shared along/cross error carried with share x the
        # variance (an unlocated revisit's along error: its pass pair's along_share).
        along_share = table.get("along_share")[keep] if table.has("along_share") else share
        std = np.column_stack([table.get("std_along")[keep] * np.sqrt(along_share),
                               table.get("std_cross")[keep] * np.sqrt(share),
                               table.get("std_heading")[keep]])
        source = "loop_constraints.csv"
    else:
        loops = wio.read_loops(os.path.join(run_dir, "loops.csv"))
        pairs = np.zeros((0, 2), dtype=np.int64)
        if loops is not None and loops.get("row").size:
            pairs = np.unique(np.column_stack([loops.get("row"), loops.get("matched_row")])
                              .astype(np.int64), axis=0)
            pairs = pairs[(pairs[:, 0] < n) & (pairs[:, 1] >= 0)]
        std = np.tile(np.asarray(ORACLE_STD), (pairs.shape[0], 1))
        source = "loops.csv"
    lane_width = float(config.get("backend", {}).get("revisit", {}).get("lane_width_m", 0.0))
    loop_z = loop_measurements(truth, pairs, lateral, lane_width)
    loop_sqrt = np.zeros((pairs.shape[0], 3, 3))
    for axis in range(3):
        loop_sqrt[:, axis, axis] = 1.0 / std[:, axis]
    edges_from = np.concatenate([np.arange(n - 1), pairs[:, 1]])
    edges_to = np.concatenate([np.arange(1, n), pairs[:, 0]])
    z = np.vstack([inc, loop_z])
    sqrt_information = np.concatenate([odo_sqrt, loop_sqrt])
    start = linear_initialization(dr, edges_from, edges_to, z, sqrt_information)
    # The back-end's constant heading-rate bias state, on the odometry edges.
    bias_jacobian = np.vstack([model.heading_rate_jacobians(distance, inc[:, 2]),
                               np.zeros((pairs.shape[0], 3))])
    poses, iterations, converged = solve_pose_graph(
        start, edges_from, edges_to, z, sqrt_information, bias_jacobian=bias_jacobian,
        bias_prior_std=model.heading_drift_std)
    trajectory = wio.Trajectory("oracle", time, poses[:, 0], poses[:, 1], poses[:, 2],
                                trajectories_path, rows)
    return trajectory, {"loop_edges": int(pairs.shape[0]), "iterations": iterations,
                        "converged": bool(converged), "rows": int(n), "loop_source": source,
                        "heading_drift_state": model.heading_drift_std > 0.0}


def parse_args(argv: Optional[Sequence[str]]) -> argparse.Namespace:
    parser = wio.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--gt", required=True, help="ground_truth.csv of wheelslam simulate")
    parser.add_argument("--run", required=True, help="wheelslam run output folder")
    parser.add_argument("--output", help="write the oracle trajectory (row,time,north,east,heading)")
    parser.add_argument("--json", help="write the figures as JSON")
    parser.add_argument("--lateral", choices=("true", "model"), default="true",
                        help="the loop edges' lateral offsets: the truth's (default), or "
                             "'model': what the revisit model can represent, the old pass's "
                             "line or a neighbouring lane's (backend.revisit.lane_width_m), "
                             "the one nearest the truth (the floor where the offsets within a "
                             "lane cannot be seen in the roll)")
    return parser.parse_args(argv)


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = parse_args(argv)
    truth = wio.read_ground_truth(args.gt).trajectory
    oracle, info = oracle_trajectory(args.run, args.gt, args.lateral)
    result = {"oracle": metrics.trajectory_metrics(oracle, truth), **info}
    trajectories = wio.read_run_trajectories(args.run)
    print(f"Oracle floor of {args.run}: {info['loop_edges']} true-pose loop edges "
          f"({info['loop_source']}) over "
          f"{info['rows']} rows ({info['iterations']} iterations"
          + ("" if info["converged"] else ", NOT converged: the floor is not a minimum") + ")")
    print("| trajectory | pos RMSE [m] | heading RMSE [deg] | / oracle |")
    print("|---|---:|---:|---:|")
    floor = result["oracle"]["position_rmse_m"]
    for name, trajectory in list(trajectories.items()) + [("oracle", oracle)]:
        m = result["oracle"] if name == "oracle" else metrics.trajectory_metrics(trajectory, truth)
        ratio = m["position_rmse_m"] / floor if floor > 0 else float("nan")
        print(f"| {name} | {m['position_rmse_m']:.2f} | {m['heading_rmse_deg']:.2f} | {ratio:.2f} |")
    if args.output:
        lines = ["row,time,north,east,heading"] + [
            f"{r},{t:.6f},{x:.9f},{y:.9f},{h:.12f}" for r, t, x, y, h in
            zip(oracle.row, oracle.time, oracle.north, oracle.east, oracle.heading)]
        wio.write_text_atomic(args.output, "\n".join(lines) + "\n")
    if args.json:
        wio.write_text_atomic(args.json, json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(wio.run_main(main))
