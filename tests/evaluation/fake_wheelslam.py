#!/usr/bin/python3
"""A stand-in for the `wheelslam` executable, for testing montecarlo.py's process plumbing.

`simulate` writes fake_run's route (ground_truth.csv, dr.bin); `run` writes a fake run folder
whose errors shrink with the particle count (it reads the ground truth next to the DR file: a
test double, not an estimator). `--set fake.fail=1` makes `run` fail with exit 3.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import fake_run  # noqa: E402
import numpy as np  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(prog="wheelslam")
    sub = parser.add_subparsers(dest="command", required=True)
    sim = sub.add_parser("simulate")
    sim.add_argument("--scenario", required=True)
    sim.add_argument("--output", required=True)
    sim.add_argument("--seed", type=int, default=1)
    sim.add_argument("--set", action="append", default=[])
    run = sub.add_parser("run")
    run.add_argument("--config", required=True)
    run.add_argument("--input", required=True)
    run.add_argument("--output", required=True)
    run.add_argument("--seed", type=int, default=1)
    run.add_argument("--particles", type=int, default=100)
    run.add_argument("--quiet", action="store_true")
    run.add_argument("--set", action="append", default=[])
    args = parser.parse_args()
    if args.command == "simulate":
        if args.scenario not in ("default", "tiny"):
            print(f"wheelslam: error: unknown scenario '{args.scenario}'", file=sys.stderr)
            return 2
        truth = fake_run.parallel_roads(laps=3, leg_m=100.0 + 5.0 * args.seed)
        os.makedirs(args.output, exist_ok=True)
        fake_run.write_ground_truth(os.path.join(args.output, "ground_truth.csv"), truth)
        fake_run.write_dr_bin(os.path.join(args.output, "dr.bin"), truth)
        return 0
    if "fake.fail=1" in args.set:
        print(f"wheelslam: error: {args.input}: row 7: injected failure", file=sys.stderr)
        return 3
    gt_path = os.path.join(os.path.dirname(args.input), "ground_truth.csv")
    data = np.genfromtxt(gt_path, delimiter=",", names=True)
    truth = {k: data[k] for k in ("time", "north", "east", "heading", "bank")}
    steps = np.hypot(np.diff(truth["north"]), np.diff(truth["east"]))
    truth["distance"] = np.concatenate(([0.0], np.cumsum(steps)))
    fake_run.write_run(args.output, truth, args.seed, args.particles)
    return 0


if __name__ == "__main__":
    sys.exit(main())
