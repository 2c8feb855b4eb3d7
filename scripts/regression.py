#!/usr/bin/python3
"""Byte-for-byte regression of a build against a recorded set of outputs.

A restructuring must not change what the program computes. `record` runs a build over a fixed
set of jobs and keeps every output file; `compare` runs another build over the same jobs and
compares each file with its record, byte for byte (after the normalization below), and prints one
line per file that differs, with the largest numeric difference where the file is a table.

The jobs (each skipped with a message where its data is absent):
- `wheelslam simulate` of the 9 scenarios of config/scenarios/ x seeds 1-3, and `wheelslam run
  --config config/default.yaml --seed S` on each;
- real Seq. 1 (config/seq1.yaml, ../shared/data/wheelslam-seq1) seeds 1-10, with and without
  `--trace`;
- the 32-lap campus drive (seed 3, the run of scripts/benchmark_backend.py);
- `wheelslam posegraph` on the four benchmark graphs of ../shared/data/posegraph;
- `wheelslam ins` on the WID trials (../shared/data/wid, IMU1 and IMU3 of trials 02, 04, 08).

Normalization: every file has the output folder's own path replaced by `<out>`; summary.json and the posegraph summaries lose what is not a result of the
computation: timings (`timings_s`, `timing_s`, every key ending in `seconds`), `provenance`, `version`, the
effective `config` (its own file is compared as an informational one), and the per-solve arrays
that moved to solves.csv (`solve_rows`, `solve_iterations`, `solve_seconds`), and the keys
retired with their experiments (RETIRED_KEYS: always 0 before they went). solves.csv keeps its
row, iteration, node and window columns (not seconds). config_effective.yaml is reported apart
("info"): retiring a key changes it by design. Files that exist in only one side are reported.

Usage:
  scripts/regression.py record DIR [--exe build/wheelslam] [--only PREFIX]
  scripts/regression.py compare DIR [--exe build/wheelslam] [--only PREFIX] [--work WORK]
Exit 0 when everything matches (info lines aside), 1 when a file differs, 2 for bad usage.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import csv
import io
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared" / "data"
SCENARIOS = ["default", "parallel_roads", "circuit", "robot", "robot_route", "parallel_lowdrift",
             "blocks", "campus", "car_route"]
DROPPED_KEYS = {"timings_s", "timing_s", "provenance", "version", "config", "solve_rows", "solve_iterations",
                "solve_seconds"}
# Keys of summary.json that issue 22 removed with the experiments they reported, always 0 since
# (the Gauss-Markov bias state's RMS; the distance scale error, a consider parameter held at 0).
RETIRED_KEYS = {"heading_bias_rms_deg_per_100m", "distance_scale_error"}
DROPPED_KEYS |= RETIRED_KEYS
INFO_FILES = {"config_effective.yaml"}


def jobs() -> list[tuple[str, list[list[str]]]]:
    """(name, commands) per job; '{exe}' and '{out}' (the job's folder) are filled in later."""
    out: list[tuple[str, list[list[str]]]] = []
    for scenario in SCENARIOS:
        for seed in (1, 2, 3):
            cfg = ROOT / "config" / "scenarios" / f"{scenario}.yaml"
            out.append((f"sim/{scenario}-{seed}", [
                ["{exe}", "simulate", "--scenario", str(cfg), "--output", "{out}/sim",
                 "--seed", str(seed)],
                ["{exe}", "run", "--config", str(ROOT / "config" / "default.yaml"), "--input",
                 "{out}/sim/dr.bin", "--output", "{out}/run", "--seed", str(seed), "--quiet"]]))
    if (SHARED / "wheelslam-seq1" / "wheel-ins_DR.bin").exists():
        for seed in range(1, 11):
            for trace in (False, True):
                out.append((f"seq1/{seed}{'-trace' if trace else ''}", [
                    ["{exe}", "run", "--config", str(ROOT / "config" / "seq1.yaml"), "--output",
                     "{out}/run", "--seed", str(seed), "--quiet", *(["--trace"] if trace else [])]]))
    else:
        print(f"regression.py: {SHARED / 'wheelslam-seq1'} absent: Seq. 1 skipped", file=sys.stderr)
    out.append(("campus32/3", [
        ["{exe}", "simulate", "--scenario", str(ROOT / "config" / "scenarios" / "campus.yaml"),
         "--output", "{out}/sim", "--seed", "3", "--set", "plan.laps=32"],
        ["{exe}", "run", "--config", str(ROOT / "config" / "default.yaml"), "--input",
         "{out}/sim/dr.bin", "--output", "{out}/run", "--seed", "3", "--quiet"]]))
    graphs = SHARED / "posegraph"
    for name in ("manhattanOlson3500", "intel", "city10000", "ringCity"):
        if (graphs / f"{name}.g2o").exists():
            out.append((f"posegraph/{name}", [
                ["{exe}", "posegraph", "--input", str(graphs / f"{name}.g2o"), "--output",
                 "{out}/solution.g2o", "--summary", "{out}/summary.json", "--quiet"]]))
        else:
            print(f"regression.py: {graphs / name}.g2o absent: skipped", file=sys.stderr)
    wid = SHARED / "wid"
    for trial in ("trial02", "trial04", "trial08"):
        for imu in ("IMU1", "IMU3"):
            if (wid / trial / f"{imu}.csv").exists():
                out.append((f"ins/{trial}-{imu}", [
                    ["{exe}", "ins", "--config", str(ROOT / "config" / "ins" / f"wid_{imu.lower()}.yaml"),
                     "--imu", str(wid / trial / f"{imu}.csv"), "--output", "{out}/ins", "--quiet"]]))
            else:
                print(f"regression.py: {wid / trial / imu}.csv absent: skipped", file=sys.stderr)
    return out


def run_job(exe: Path, folder: Path, commands: list[list[str]]) -> str:
    """Runs a job's commands into folder (emptied first); returns '' or the failure."""
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    for command in commands:
        argv = [a.replace("{exe}", str(exe)).replace("{out}", str(folder)) for a in command]
        proc = subprocess.run(argv, capture_output=True, text=True)
        if proc.returncode != 0:
            return f"{' '.join(argv)}: exit {proc.returncode}: {proc.stderr.strip()[-300:]}"
    return ""


def strip(value):
    """summary.json without what is not a computed result (DROPPED_KEYS, *seconds)."""
    if isinstance(value, dict):
        return {k: strip(v) for k, v in value.items()
                if k not in DROPPED_KEYS and not k.endswith("seconds")}
    if isinstance(value, list):
        return [strip(v) for v in value]
    return value


def normalized(path: Path, root: Path) -> bytes:
    """The file's bytes as compared: the output folder's own path replaced by '<out>'."""
    data = path.read_bytes().replace(str(root).encode(), b"<out>")
    if path.suffix == ".json":
        return json.dumps(strip(json.loads(data)), indent=1, sort_keys=True).encode()
    if path.name == "solves.csv":
        rows = list(csv.DictReader(io.StringIO(data.decode())))
        return json.dumps([{k: v for k, v in r.items() if k != "seconds"} for r in rows]).encode()
    return data


def largest_difference(a: bytes, b: bytes) -> str:
    """For two tables of numbers: the largest absolute difference of a field and where."""
    la, lb = a.decode(errors="replace").splitlines(), b.decode(errors="replace").splitlines()
    if len(la) != len(lb):
        return f"{len(la)} lines recorded, {len(lb)} now"
    worst, where = 0.0, ""
    for n, (x, y) in enumerate(zip(la, lb)):
        if x == y:
            continue
        fx, fy = x.replace(",", " ").split(), y.replace(",", " ").split()
        if len(fx) != len(fy):
            return f"line {n + 1}: {len(fx)} fields recorded, {len(fy)} now"
        for k, (u, v) in enumerate(zip(fx, fy)):
            if u == v:
                continue
            try:
                d = abs(float(u) - float(v))
            except ValueError:
                return f"line {n + 1} field {k + 1}: '{u}' recorded, '{v}' now"
            if not d <= worst:
                worst, where = d, f"line {n + 1} field {k + 1} ({u} -> {v})"
    return f"largest difference {worst:.3g} at {where}" if where else "whitespace only"


def files_of(folder: Path) -> dict[str, Path]:
    return {str(p.relative_to(folder)): p for p in sorted(folder.rglob("*")) if p.is_file()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=["record", "compare"])
    parser.add_argument("record", type=Path, help="folder of the record")
    parser.add_argument("--exe", type=Path, default=ROOT / "build" / "wheelslam")
    parser.add_argument("--only", default="", help="jobs whose name starts with this")
    parser.add_argument("--work", type=Path, help="compare: folder for the new outputs (kept)")
    parser.add_argument("--jobs", type=int, default=2, help="jobs run at once")
    args = parser.parse_args()
    args.record = args.record.resolve()
    if not args.exe.exists():
        print(f"regression.py: {args.exe} not found (build first)", file=sys.stderr)
        return 2
    selected = [j for j in jobs() if j[0].startswith(args.only)]
    if args.mode == "record":
        target = args.record
    else:
        if not args.record.is_dir():
            print(f"regression.py: no record at {args.record}", file=sys.stderr)
            return 2
        target = (args.work or Path(tempfile.mkdtemp(prefix="wheelslam-regression-"))).resolve()
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        failures = dict(zip([n for n, _ in selected], pool.map(
            lambda job: run_job(args.exe.resolve(), target / job[0], job[1]), selected)))
    status = 0
    for name, failure in failures.items():
        if failure:
            print(f"FAIL {name}: {failure}")
            status = 1
    if args.mode == "record":
        print(f"regression.py: recorded {len(selected)} jobs in {target}")
        return status
    same = 0
    for name, _ in selected:
        if failures[name] or not (args.record / name).is_dir():
            if not failures[name]:
                print(f"MISSING {name}: not in the record")
            continue
        old, new = files_of(args.record / name), files_of(target / name)
        for rel in sorted(set(old) | set(new)):
            label = f"{name}/{rel}"
            if rel not in new:
                print(f"GONE {label}")
                status = 1
            elif rel not in old:
                print(f"NEW  {label}")
            else:
                a, b = normalized(old[rel], args.record), normalized(new[rel], target)
                if a == b:
                    same += 1
                elif Path(rel).name in INFO_FILES:
                    print(f"info {label}: differs")
                else:
                    print(f"DIFF {label}: {largest_difference(a, b)}")
                    status = 1
    print(f"regression.py: {same} files identical, {'no' if status == 0 else 'some'} differences"
          f" ({target})")
    return status


if __name__ == "__main__":
    sys.exit(main())
