#!/usr/bin/python3
"""Localization in a prior map on simulated multi-drive worlds, against the truth.

For each seed: `wheelslam simulate --drives 2` (3 with --off-map) makes one world driven by a map
drive (drive 1) and a later drive on its roads (drive 2: another start, the other way where the
roads allow); with --off-map a third drive keeps to roads the map drive never drove (the
scenario's `drives.3.legs` or --set's). Then:
- the map: drive 1 run as it is (its folder is the map);
- alone: drive 2 run by itself from its true start pose;
- in map: drive 2 with --prior-map, its start the true pose known to --std-m / --std-deg;
- off start: the same with the start 10 m and 10 deg off and stds of 10 m and 10 deg;
- off map (--off-map): drive 3 alone and in the map, both from its true start.
With --joint instead, three drives on the map's roads: drive 1 the map; drive 2 in it (its folder
the map's second drive); drive 3 alone, in both held, and with --joint, which smooths all three
again (joint_map/1, joint_map/2: the map's drives' new poses). Each drive's RMSE from the rows of
its map_rows.csv against its truth, row by row: alone (drives 2 and 3 from their true starts),
held (the map as it was made) and joint.
Each against its drive's truth (evaluate.py): smoothed RMSE, and the distance travelled before the
first closure against the map. The targets (issue "Map once, use it on every later drive"): in
map at most 1.3 x the map drive's smoothed RMSE; off map as good as alone.

Usage: prior_map_study.py --scenario S [--seeds 10] [--exe build/wheelslam] [--work DIR]
                          [--off-map | --joint] [--sim-set K=V]... [--json FILE]
Exit codes: 0 ok, 2 usage, 3 a run or an output that is missing or invalid.
"""

from __future__ import annotations

import csv
import json
import math
import os
import sys
import tempfile
from typing import Dict, List, Optional, Sequence

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import evaluate  # noqa: E402
import wheelslam_io as wio  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, "config", "default.yaml")
OFF_START_M, OFF_START_DEG = 10.0, 10.0


def read_drives(world: str) -> List[Dict[str, str]]:
    path = os.path.join(world, "drives.csv")
    if not os.path.exists(path):
        raise wio.DataFileError(f"{path}: not found (simulate --drives)")
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def start_sets(drive: Dict[str, str], dn: float = 0.0, de: float = 0.0, dh_deg: float = 0.0,
               std_m: float = 0.0, std_deg: float = 0.0) -> List[str]:
    """--set arguments for a start at the drive's true pose moved by (dn, de, dh_deg)."""
    heading = math.degrees(float(drive["start_heading"])) + dh_deg
    sets = {"input.initial_heading_deg": repr(heading),
            "input.initial_pose.north_m": repr(float(drive["start_north"]) + dn),
            "input.initial_pose.east_m": repr(float(drive["start_east"]) + de),
            "input.initial_pose.north_std_m": repr(std_m),
            "input.initial_pose.east_std_m": repr(std_m),
            "input.initial_pose.heading_std_deg": repr(std_deg)}
    out: List[str] = []
    for key, value in sets.items():
        out += ["--set", f"{key}={value}"]
    return out


def judged(sim: str, run: str) -> Dict[str, Optional[float]]:
    """The smoothed and filter RMSE against the drive's truth, and the distance travelled before
    the first closure against the map (None without one)."""
    gt = os.path.join(sim, "ground_truth.csv")
    result = evaluate.evaluate_run(gt, run)
    t = result["trajectories"]
    out: Dict[str, Optional[float]] = {
        "smoothed_m": t["smoothed"]["position_rmse_m"], "filter_m": t["filter"]["position_rmse_m"],
        "first_map_closure_m": None}
    loops = wio.read_loops(os.path.join(run, "loops.csv"))
    if loops is not None and np.any(loops.get("matched_row") < 0):
        first = int(loops.get("row")[np.argmax(loops.get("matched_row") < 0)])
        truth = wio.read_ground_truth(gt).trajectory
        steps = np.hypot(np.diff(truth.north[:first + 1]), np.diff(truth.east[:first + 1]))
        out["first_map_closure_m"] = float(np.sum(steps))
    return out


def one_seed(args, seed: int, work: str) -> Dict[str, object]:
    world = os.path.join(work, f"world_{seed}")
    drives = 3 if args.off_map else 2
    sim_sets: List[str] = []
    for assignment in args.sim_set:
        sim_sets += ["--set", assignment]
    wio.run_wheelslam(args.exe, ["simulate", "--scenario", args.scenario, "--seed", str(seed),
                         "--drives", str(drives), "--output", world] + sim_sets)
    info = read_drives(world)
    sim = [os.path.join(world, row["folder"]) for row in info]
    run = lambda name: os.path.join(work, f"{name}_{seed}")  # noqa: E731
    config = ["run", "--config", CONFIG, "--seed", str(seed)]
    wio.run_wheelslam(args.exe, config + ["--input", os.path.join(sim[0], "dr.bin"),
                                  "--output", run("map")])
    wio.run_wheelslam(args.exe, config + ["--input", os.path.join(sim[1], "dr.bin"),
                                  "--output", run("alone")] + start_sets(info[1]))
    wio.run_wheelslam(args.exe, config + ["--input", os.path.join(sim[1], "dr.bin"), "--prior-map",
                                  run("map"), "--output", run("in_map")] +
              start_sets(info[1], std_m=args.std_m, std_deg=args.std_deg))
    off = OFF_START_M / math.sqrt(2.0)
    wio.run_wheelslam(args.exe, config + ["--input", os.path.join(sim[1], "dr.bin"), "--prior-map",
                                  run("map"), "--output", run("off_start")] +
              start_sets(info[1], off, -off, OFF_START_DEG, OFF_START_M, OFF_START_DEG))
    out: Dict[str, object] = {"seed": seed,
                              "map": judged(sim[0], run("map")),
                              "alone": judged(sim[1], run("alone")),
                              "in_map": judged(sim[1], run("in_map")),
                              "off_start": judged(sim[1], run("off_start"))}
    if args.off_map:
        for name, prior in (("off_map_alone", []), ("off_map_in_map", ["--prior-map", run("map")])):
            wio.run_wheelslam(args.exe, config + ["--input", os.path.join(sim[2], "dr.bin"),
                                          "--output", run(name)] + prior + start_sets(info[2]))
            out[name] = judged(sim[2], run(name))
    return out


def rows_rmse(sim: str, folder: str) -> float:
    """The position RMSE of a map folder's rows (map_rows.csv) against the drive's truth."""
    truth = wio.read_ground_truth(os.path.join(sim, "ground_truth.csv")).trajectory
    rows = wio.read_map_rows(folder)
    if len(rows) != len(truth.north):
        raise wio.DataFileError(f"{folder}/map_rows.csv: {len(rows)} rows, the truth "
                                f"{len(truth.north)}")
    return float(np.sqrt(np.mean((rows.north - truth.north) ** 2 + (rows.east - truth.east) ** 2)))


def one_seed_joint(args, seed: int, work: str) -> Dict[str, object]:
    world = os.path.join(work, f"world_{seed}")
    sim_sets: List[str] = []
    for assignment in args.sim_set:
        sim_sets += ["--set", assignment]
    wio.run_wheelslam(args.exe, ["simulate", "--scenario", args.scenario, "--seed", str(seed),
                                 "--drives", "3", "--output", world] + sim_sets)
    info = read_drives(world)
    sim = [os.path.join(world, row["folder"]) for row in info]
    run = lambda name: os.path.join(work, f"{name}_{seed}")  # noqa: E731
    config = ["run", "--config", CONFIG, "--seed", str(seed)]
    known = lambda k: start_sets(info[k], std_m=args.std_m, std_deg=args.std_deg)  # noqa: E731
    runs = [("map", 0, []), ("alone_2", 1, start_sets(info[1])),
            ("alone_3", 2, start_sets(info[2])),
            ("in_map_2", 1, ["--prior-map", run("map")] + known(1)),
            ("held_3", 2, ["--prior-map", run("map"), "--prior-map", run("in_map_2")] + known(2)),
            ("joint_3", 2, ["--joint", "--prior-map", run("map"), "--prior-map", run("in_map_2")] +
             known(2))]
    for name, k, extra in runs:
        wio.run_wheelslam(args.exe, config + ["--input", os.path.join(sim[k], "dr.bin"),
                                              "--output", run(name)] + extra)
    joint = run("joint_3")
    return {"seed": seed,
            "alone": [rows_rmse(sim[0], run("map")), rows_rmse(sim[1], run("alone_2")),
                      rows_rmse(sim[2], run("alone_3"))],
            "held": [rows_rmse(sim[0], run("map")), rows_rmse(sim[1], run("in_map_2")),
                     rows_rmse(sim[2], run("held_3"))],
            "joint": [rows_rmse(sim[0], os.path.join(joint, "joint_map", "1")),
                      rows_rmse(sim[1], os.path.join(joint, "joint_map", "2")),
                      rows_rmse(sim[2], joint)]}


def markdown_joint(scenario: str, results: Sequence[Dict[str, object]]) -> str:
    head = ("| seed | drive 1 (the map): held / joint | drive 2: alone / in map / joint "
            "| drive 3: alone / held / joint | the map (drives 1, 2): held / joint |")
    lines = [f"`{scenario}`, three drives, RMSE of each drive's rows [m] against its truth:", "",
             head, "|---:|---:|---:|---:|---:|"]
    rows = []
    for r in results:
        a, h, j = r["alone"], r["held"], r["joint"]
        held_map = math.sqrt((h[0] ** 2 + h[1] ** 2) / 2.0)
        joint_map = math.sqrt((j[0] ** 2 + j[1] ** 2) / 2.0)
        rows.append([h[0], j[0], a[1], h[1], j[1], a[2], h[2], j[2], held_map, joint_map])
    for r, v in zip(results, rows):
        lines.append(f"| {r['seed']} | {v[0]:.2f} / {v[1]:.2f} | {v[2]:.2f} / {v[3]:.2f} / "
                     f"{v[4]:.2f} | {v[5]:.2f} / {v[6]:.2f} / {v[7]:.2f} | {v[8]:.2f} / {v[9]:.2f} |")
    m = np.mean(np.array(rows), axis=0)
    lines.append(f"| mean | {m[0]:.2f} / {m[1]:.2f} | {m[2]:.2f} / {m[3]:.2f} / {m[4]:.2f} "
                 f"| {m[5]:.2f} / {m[6]:.2f} / {m[7]:.2f} | {m[8]:.2f} / {m[9]:.2f} |")
    return "\n".join(lines)


def _m(value: Optional[float]) -> str:
    return "-" if value is None else f"{value:.2f}"


def markdown(scenario: str, results: Sequence[Dict[str, object]]) -> str:
    off_map = "off_map_alone" in results[0]
    head = ("| seed | map | alone | in map | in map / map | first map closure [m] "
            "| off start | its first map closure [m] |")
    if off_map:
        head += " off map: alone | off map: in map |"
    lines = [f"`{scenario}`, smoothed RMSE [m] against each drive's truth:", "", head,
             "|" + "---:|" * (head.count("|") - 1)]
    ratios = []
    for r in results:
        ratio = r["in_map"]["smoothed_m"] / r["map"]["smoothed_m"]
        ratios.append(ratio)
        line = (f"| {r['seed']} | {_m(r['map']['smoothed_m'])} | {_m(r['alone']['smoothed_m'])} "
                f"| {_m(r['in_map']['smoothed_m'])} | {ratio:.2f} "
                f"| {_m(r['in_map']['first_map_closure_m'])} | {_m(r['off_start']['smoothed_m'])} "
                f"| {_m(r['off_start']['first_map_closure_m'])} |")
        if off_map:
            line += (f" {_m(r['off_map_alone']['smoothed_m'])} "
                     f"| {_m(r['off_map_in_map']['smoothed_m'])} |")
        lines.append(line)
    mean = lambda key, sub="smoothed_m": float(np.mean([r[key][sub] for r in results]))  # noqa
    lines.append(f"| mean | {mean('map'):.2f} | {mean('alone'):.2f} | {mean('in_map'):.2f} "
                 f"| {float(np.mean(ratios)):.2f} (worst {max(ratios):.2f}) | | "
                 f"{mean('off_start'):.2f} | |" +
                 (f" {mean('off_map_alone'):.2f} | {mean('off_map_in_map'):.2f} |"
                  if off_map else ""))
    return "\n".join(lines)


def build_parser() -> wio.ArgumentParser:
    parser = wio.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", required=True)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--exe", default=os.path.join(ROOT, "build", "wheelslam"))
    parser.add_argument("--work", default=None, help="keep the runs here (default: temporary)")
    parser.add_argument("--off-map", action="store_true",
                        help="a third drive on roads the map drive never drove")
    parser.add_argument("--joint", action="store_true",
                        help="three drives on the map's roads, the third with --joint")
    parser.add_argument("--sim-set", action="append", default=[], metavar="K=V")
    parser.add_argument("--std-m", type=float, default=1.0, help="the known start's std [m]")
    parser.add_argument("--std-deg", type=float, default=1.0, help="... and heading's [deg]")
    parser.add_argument("--json", default=None)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    if args.seeds < 1:
        raise wio.UsageError("--seeds: at least 1")
    if args.joint and args.off_map:
        raise wio.UsageError("--joint and --off-map: one or the other")
    with tempfile.TemporaryDirectory() as temporary:
        work = args.work or temporary
        os.makedirs(work, exist_ok=True)
        one = one_seed_joint if args.joint else one_seed
        results = [one(args, seed, work) for seed in range(1, args.seeds + 1)]
    print((markdown_joint if args.joint else markdown)(args.scenario, results))
    if args.json:
        wio.write_text_atomic(args.json, json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(wio.run_main(main))
