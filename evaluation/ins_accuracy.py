#!/usr/bin/python3
"""Accuracy of Wheel-INS on a simulated drive: `wheelslam ins` output against the truth of
`wheelslam simulate --imu`, side by side with the DR file the simulator writes directly.

    ins_accuracy.py --sim SIM_DIR [--ins INS_DIR] [--json FILE]

SIM_DIR holds dr.bin, ground_truth.csv and imu_truth.csv (simulate --imu); INS_DIR holds the
dr.bin and navigation.csv of `wheelslam ins --imu SIM_DIR/imu.bin`. For each DR file the rows are
dead-reckoned as interfaces.md defines (row 0 at the origin with its absolute heading) and
compared with the truth at the row times:
  drift     = max horizontal error / true distance travelled  [%]
  final     = horizontal error at the last row                 [m]
  heading   = RMS of the wrapped heading error                 [deg]
  bank      = RMS of roll column - true bank                   [deg]
navigation.csv (the filter's own wheel-centre track) gets the drift and heading figures too.
The table printed says what its columns and rows are (COLUMNS, ROWS below).
"""

from __future__ import annotations

import json
import math
import os
import sys
from typing import Dict, Optional, Sequence

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wheelslam_io as io  # noqa: E402


def _unwrap_interp(t: np.ndarray, tq: np.ndarray, angle: np.ndarray) -> np.ndarray:
    return io.wrap_angle(np.interp(t, tq, np.unwrap(angle)))


def _figures(north, east, heading, roll, t_north, t_east, t_heading, t_bank,
             distance: float) -> Dict[str, float]:
    err = np.hypot(north - t_north, east - t_east)
    out = {
        "drift_percent": 100.0 * float(np.max(err)) / distance,
        "final_error_m": float(err[-1]),
        "heading_rmse_deg": math.degrees(float(np.sqrt(np.mean(
            io.wrap_angle(heading - t_heading) ** 2)))),
        "distance_m": distance,
    }
    if roll is not None:
        out["bank_rms_deg"] = math.degrees(float(np.sqrt(np.mean((roll - t_bank) ** 2))))
    return out


def simulator_dr_figures(sim_dir: str) -> Dict[str, float]:
    dr = io.read_dr_file(os.path.join(sim_dir, "dr.bin"))
    gt = io.read_csv_table(os.path.join(sim_dir, "ground_truth.csv"),
                           required=("time", "north", "east", "heading", "bank"))
    io.require_finite(gt, ("time", "north", "east", "heading", "bank"))
    if gt.get("time").shape[0] != dr.shape[0]:
        raise io.DataFileError(f"{sim_dir}: ground_truth.csv and dr.bin differ in rows")
    traj = io.integrate_dr(dr)
    n, e = gt.get("north"), gt.get("east")
    distance = float(np.sum(np.hypot(np.diff(n), np.diff(e))))
    # The DR starts where the truth does (the origin, or a later drive's start in drive 1's frame).
    return _figures(traj.north + n[0], traj.east + e[0], traj.heading, dr[:, 3], n, e,
                    gt.get("heading"), gt.get("bank"), distance)


def ins_figures(sim_dir: str, ins_dir: str) -> Dict[str, Dict[str, float]]:
    truth = io.read_csv_table(os.path.join(sim_dir, "imu_truth.csv"),
                              required=("time", "north", "east", "heading", "bank", "distance"))
    io.require_finite(truth, ("time", "north", "east", "heading", "bank", "distance"))
    tt = truth.get("time")
    dr = io.read_dr_file(os.path.join(ins_dir, "dr.bin"))
    traj = io.integrate_dr(dr)
    t = np.clip(dr[:, 0], tt[0], tt[-1])
    distance = float(truth.get("distance")[-1])
    # `wheelslam ins` starts at the origin; the truth at the drive's start (see above).
    n0, e0 = float(truth.get("north")[0]), float(truth.get("east")[0])
    out = {"ins_dr": _figures(traj.north + n0, traj.east + e0, traj.heading, dr[:, 3],
                              np.interp(t, tt, truth.get("north")),
                              np.interp(t, tt, truth.get("east")),
                              _unwrap_interp(t, tt, truth.get("heading")),
                              np.interp(t, tt, truth.get("bank")), distance)}
    nav = io.read_csv_table(os.path.join(ins_dir, "navigation.csv"),
                            required=("time", "north", "east", "heading", "roll"))
    io.require_finite(nav, ("time", "north", "east", "heading", "roll"))
    tn = np.clip(nav.get("time"), tt[0], tt[-1])
    out["ins_navigation"] = _figures(
        nav.get("north") + n0, nav.get("east") + e0, nav.get("heading"), -nav.get("roll"),
        np.interp(tn, tt, truth.get("north")), np.interp(tn, tt, truth.get("east")),
        _unwrap_interp(tn, tt, truth.get("heading")), np.interp(tn, tt, truth.get("bank")),
        distance)
    return out


#: The printed table's columns, explained under it.
COLUMNS = (
    ("drift %", "largest horizontal error / true distance travelled"),
    ("final m", "horizontal error at the last row [m]"),
    ("heading deg", "RMS of the wrapped heading error [deg]"),
    ("bank deg", "RMS of the DR roll column (navigation.csv: -roll) - the true bank [deg]"),
)
#: Its rows.
ROWS = {
    "simulator_dr": "the dr.bin simulate writes directly (its DR error model)",
    "ins_dr": "the dr.bin of wheelslam ins, dead-reckoned from row 0",
    "ins_navigation": "navigation.csv of wheelslam ins (the filter's wheel-centre track)",
}


def table(result: Dict[str, Dict[str, float]]) -> str:
    """The figures as a text table, then what each column and row is."""
    lines = [f"{'source':16s} {'drift %':>9s} {'final m':>9s} {'heading deg':>12s} "
             f"{'bank deg':>9s}"]
    for name, f in result.items():
        bank = f.get("bank_rms_deg")
        lines.append(f"{name:16s} {f['drift_percent']:9.4f} {f['final_error_m']:9.3f} "
                     f"{f['heading_rmse_deg']:12.4f} "
                     f"{'' if bank is None else format(bank, '9.4f')}")
    distance = next(iter(result.values()))["distance_m"]
    lines.append("")
    lines.append(f"true distance travelled {distance:.1f} m; errors at the row times")
    lines.extend(f"  {name:12s} {text}" for name, text in COLUMNS)
    lines.extend(f"  {name:16s} {ROWS[name]}" for name in result if name in ROWS)
    return "\n".join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = io.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sim", required=True, help="output folder of wheelslam simulate --imu")
    parser.add_argument("--ins", help="output folder of wheelslam ins on SIM/imu.bin")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    result = {"simulator_dr": simulator_dr_figures(args.sim)}
    if args.ins:
        result.update(ins_figures(args.sim, args.ins))
    print(table(result))
    if args.json:
        io.write_text_atomic(args.json, json.dumps(result, indent=2) + "\n")
    return io.EXIT_OK


if __name__ == "__main__":
    sys.exit(io.run_main(main))
