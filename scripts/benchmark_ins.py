#!/usr/bin/python3
"""Whole-process timing of `wheelslam ins` on one hour of simulated 200 Hz wheel-IMU data.

The target (issue 11): one hour of 200 Hz IMU (720,000 samples, 40 MB of Wheel-INS binary)
through `ins` in <= 2.5 s on the 2-core machine. The data: `wheelslam simulate --imu` on the
campus scenario with enough laps for an hour (made once, in a temporary folder). `ins` then runs
--repeat times (reading, alignment, the filter, the DR resampling and writing every output); the
table gives the median and best wall time and says whether the target is met.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGET_S = 2.5


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--exe", default=str(ROOT / "build" / "wheelslam"))
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--laps", type=int, default=5, help="campus laps (5: about one hour)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="an ins config override, e.g. ins.mounting.wheel_radius_scale_std=0.02")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="wheelslam_ins_bench_") as tmp:
        sim = Path(tmp) / "sim"
        subprocess.run([args.exe, "simulate", "--scenario", "campus", "--imu", "--set",
                        f"plan.laps={args.laps}", "--output", str(sim)], check=True,
                       stderr=subprocess.DEVNULL)
        samples = (sim / "imu.bin").stat().st_size // 56
        hours = samples / 200.0 / 3600.0
        walls = []
        for i in range(args.repeat):
            start = time.perf_counter()
            subprocess.run([args.exe, "ins", "--config", str(sim / "ins.yaml"), "--imu",
                            str(sim / "imu.bin"), "--output", str(Path(tmp) / f"ins{i}"),
                            "--quiet"] + [x for kv in args.set for x in ("--set", kv)], check=True)
            walls.append(time.perf_counter() - start)
    median = statistics.median(walls)
    per_hour = median / hours
    print("| case | samples | hours | median [s] | best [s] | per hour of data [s] | target |")
    print("|---|---:|---:|---:|---:|---:|---|")
    case = f"ins, campus x{args.laps}" + "".join(f", {kv}" for kv in args.set)
    print(f"| {case} | {samples} | {hours:.2f} | {median:.3f} | {min(walls):.3f} "
          f"| {per_hour:.3f} | <= {TARGET_S} s per hour: {'met' if per_hour <= TARGET_S else 'MISSED'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
