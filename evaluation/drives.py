#!/usr/bin/python3
"""The drives of a multi-drive world (`wheelslam simulate --drives N`), each run evaluated
against its own drive's ground truth exactly as evaluate.py evaluates a run folder: one table, a
row per drive with its true start pose and plan (drives.csv), the DR / filter / smoothed RMSE and
the first lap (the rows before the run's first closure: DR and smoothed RMSE).

Usage: drives.py --sim SIM_DIR --run RUN_1 [RUN_2 ...] [--json FILE] [--force]

RUN_k is the run folder of drive k (`wheelslam run` on SIM_DIR/drive_k/dr.bin, started at
drives.csv's start pose where the run takes one); fewer runs than drives evaluate the first ones.
Each ground truth must belong to its run (ground_truth.json against the run's summary.json, as
evaluate.py checks; --force skips the check). A joint run's new map is evaluated the same way: its
folders joint_map/K are runs of drive K (their rows' poses the smoothed trajectory), e.g.
`drives.py --sim W --run OUT/joint_map/1 OUT/joint_map/2 OUT` for drive 3's joint run OUT.
"""

from __future__ import annotations

import json
import math
import os
import sys
from typing import Dict, List, Optional, Sequence

import evaluate
import wheelslam_io as wio

COLUMNS = ("drive", "start_north", "start_east", "start_heading", "rows", "reverse", "start_leg")


def read_drives(sim_dir: str) -> List[Dict[str, object]]:
    """The rows of SIM_DIR/drives.csv, each with its folder's ground_truth.csv."""
    path = os.path.join(sim_dir, "drives.csv")
    table = wio.read_csv_table(path, required=COLUMNS, text_columns=("folder",))
    drives = []
    for i, drive in enumerate(table.get("drive").astype(int).tolist()):
        folder = os.path.join(sim_dir, f"drive_{drive}")
        drives.append({"drive": drive, "ground_truth": os.path.join(folder, "ground_truth.csv"),
                       "start": [float(table.get(c)[i]) for c in COLUMNS[1:4]],
                       "rows": int(table.get("rows")[i]),
                       "reverse": bool(table.get("reverse")[i]),
                       "start_leg": int(table.get("start_leg")[i])})
    return drives


def evaluate_drives(sim_dir: str, runs: Sequence[str], force: bool = False
                    ) -> List[Dict[str, object]]:
    """evaluate.evaluate_run of each run against its drive's truth, with the drive's start."""
    drives = read_drives(sim_dir)
    if len(runs) > len(drives):
        raise wio.UsageError(f"{len(runs)} runs for the {len(drives)} drives of "
                             f"{os.path.join(sim_dir, 'drives.csv')}")
    results = []
    for drive, run in zip(drives, runs):
        gt = str(drive["ground_truth"])
        if not force:
            wio.check_ground_truth_matches(
                gt, run, [t.time for t in wio.read_run_trajectories(run).values()])
        results.append(dict(drive, run=os.path.abspath(run),
                            evaluation=evaluate.evaluate_run(gt, run)))
    return results


def _rmse(evaluation: Dict[str, object], name: str) -> Optional[float]:
    trajectory = evaluation["trajectories"].get(name)  # type: ignore[union-attr]
    return None if trajectory is None else trajectory["position_rmse_m"]


def _fmt(value: Optional[float], digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def markdown_table(results: Sequence[Dict[str, object]]) -> str:
    """A row per drive: its start, rows, position RMSEs and the first lap's."""
    lines = ["| drive | start north [m] | start east [m] | start heading [deg] | legs | rows "
             "| DR RMSE [m] | filter RMSE [m] | smoothed RMSE [m] | first lap rows "
             "| first lap DR [m] | first lap smoothed [m] |",
             "|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in results:
        e: Dict[str, object] = r["evaluation"]  # type: ignore[assignment]
        first: Dict[str, float] = e.get("first_lap", {})  # type: ignore[assignment]
        north, east, heading = r["start"]  # type: ignore[misc]
        lines.append(
            f"| {r['drive']} | {north:.2f} | {east:.2f} | {math.degrees(heading):.2f} "
            f"| {'reversed, ' if r['reverse'] else ''}from leg {r['start_leg']} | {r['rows']} | {_fmt(_rmse(e, 'dr'))} | {_fmt(_rmse(e, 'filter'))} "
            f"| {_fmt(_rmse(e, 'smoothed'))} | {first.get('rows', '-')} "
            f"| {_fmt(first.get('dr_rmse_m'))} | {_fmt(first.get('smoothed_rmse_m'))} |")
    return "\n".join(lines) + "\n"


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = wio.ArgumentParser(
        description="Evaluate one run per drive of a multi-drive world (`wheelslam simulate "
                    "--drives N`) against each drive's own ground truth: one table.")
    parser.add_argument("--sim", required=True, metavar="SIM_DIR",
                        help="output folder of `wheelslam simulate --drives N` (drives.csv)")
    parser.add_argument("--run", required=True, nargs="+", metavar="RUN_DIR",
                        help="the run folder of drive 1, 2, ... in order")
    parser.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    parser.add_argument("--force", action="store_true",
                        help="evaluate even when a ground truth does not belong to its run")
    args = parser.parse_args(argv)
    results = evaluate_drives(args.sim, args.run, args.force)
    print(markdown_table(results), end="")
    if args.json:
        wio.write_text_atomic(args.json, json.dumps(results, indent=2) + "\n")
    return wio.EXIT_OK


if __name__ == "__main__":
    sys.exit(wio.run_main(main))
