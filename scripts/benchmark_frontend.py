#!/usr/bin/python3
"""Whole-process timing of `wheelslam run` on the real Seq. 1 file: wall time and peak memory.

The targets of the front-end (issue 2): 100 particles over Seq. 1 (5848 rows) in <= 70 ms for the
whole process; 10,000 particles over the full 11697-row file in <= 10 s with <= 2 GiB peak.
Each case runs --repeat times; the table gives the median and the best wall time and the peak
RSS of the child (getrusage). Exits 2 when the shared data is absent.
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def run_once(exe: Path, args: list[str]) -> tuple[float, float]:
    """Returns (wall seconds, peak RSS in MiB) of one run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    start = time.perf_counter()
    proc = subprocess.run([str(exe), *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"benchmark_frontend.py: {exe} {' '.join(args)} failed: {proc.stderr.strip()}")
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    # ru_maxrss of RUSAGE_CHILDREN is the largest child so far; runs go smallest first.
    return wall, max(peak, before) / 1024.0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--exe", type=Path, default=ROOT / "build" / "wheelslam")
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data" / "wheelslam-seq1" / "wheel-ins_DR.bin")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--threads", type=int, default=0, help="frontend.threads (0: one per core)")
    parser.add_argument("--backend", action="store_true", help="keep the back-end on (default: front-end only)")
    parser.add_argument("--cases", default="100:0.5,1000:0.5,10000:1.0", help="particles:data_fraction,...")
    args = parser.parse_args()
    if not args.data.exists():
        print(f"benchmark_frontend.py: shared data absent: {args.data}", file=sys.stderr)
        return 2
    # The targets, by (particles, data fraction): wall seconds (median), peak MiB.
    targets = {("100", "0.5"): (0.070, None), ("10000", "1.0"): (10.0, 2048.0)}
    file_rows = args.data.stat().st_size // 32 if args.data.suffix == ".bin" else None
    print(f"| particles | rows | wall median [s] | wall best [s] | peak RSS [MiB] | runs | target |")
    print(f"|---:|---:|---:|---:|---:|---:|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.cases.split(","):
            particles, fraction = case.split(":")
            repeat = args.repeat if int(particles) <= 1000 else max(1, min(args.repeat, 3))
            walls, peaks = [], []
            for _ in range(repeat):
                wall, peak = run_once(args.exe, [
                    "run", "--config", str(ROOT / "config" / "seq1.yaml"), "--input", str(args.data),
                    "--particles", particles, "--set", f"input.data_fraction={fraction}",
                    "--set", f"frontend.threads={args.threads}",
                    "--set", f"backend.enabled={'true' if args.backend else 'false'}",
                    "--output", os.path.join(tmp, f"run{particles}"), "--quiet"])
                walls.append(wall)
                peaks.append(peak)
            rows = int(file_rows * float(fraction)) if file_rows is not None else "?"
            median, peak = statistics.median(walls), max(peaks)
            target = ""
            if (particles, fraction) in targets:
                wall_target, peak_target = targets[(particles, fraction)]
                met = median <= wall_target and (peak_target is None or peak <= peak_target)
                target = f"<= {wall_target:g} s" + (f", <= {peak_target:g} MiB" if peak_target else "")
                target += ": met" if met else ": MISSED"
            print(f"| {particles} | {rows} | {median:.3f} | {min(walls):.3f} | {peak:.0f} | {repeat} | {target} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
