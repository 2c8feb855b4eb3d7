#!/usr/bin/python3
"""Whole-run cost of the back-end as the drive grows: the `campus` scenario driven N laps.

For each N (--laps, default 2,8,32): `wheelslam simulate --scenario campus --set plan.laps=N
--seed S`, then `wheelslam run --config config/default.yaml --seed S` on its DR, timed as a whole
process (wall time, peak RSS of the child from getrusage). From the run's summary.json: the
front-end and back-end seconds, the number of back-end solves and the final solve's time; from
its solves.csv (one line per solve): the median time of a re-solve (Smoother::Solve, bookkeeping
and graph construction included) over the first and the last tenth of the re-solves during the
run, and their ratio (the issue: the last tenth within 2x the first). `--check-batch` also runs
the same drive twice more: with `backend.check_final_batch: true` (the final constraint set,
i.e. the loops the final solve kept with their lane offsets, solved again from the dead
reckoning via the linear initialization: the distance says whether the final solve found that
set's minimum), and with
`backend.solve_every_update: false` (one batch solve from the dead reckoning that makes its own
rejection and lane decisions over the same final closures); it prints the largest distance
over rows between each and the timed run's smoothed trajectory.

Each drive is also run with `backend.enabled=false` (the front-end alone, same input and
seed), timed the same way, and the whole run's wall and CPU time are printed as a multiple of
its. The machine may be shared: the CPU columns (user + system time of the run) are the figures
that other processes' load does not inflate. The targets: 32 laps whole run at most 4x the
front-end alone (issue 23), peak RSS <= 1 GiB, last/first tenth <= 2.
With --prior-map-laps M every run (the front-end alone too) is localized in the map of the same
world driven M laps (that drive's run, made once in --work: for M = 32 a 125 km map), its start
known: the issue's "localization in a 125 km map at most the cost of plain Wheel-SLAM on the same
drive (plus loading the map)" is this table against the one without the option.
Simulations are cached in --work (default a temporary folder). 32 laps take about 20-30 s to
run and as long to simulate.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def run(cmd: list[str]) -> tuple[float, float, float]:
    """Runs cmd; returns (wall seconds, peak RSS of this child in MiB, its CPU seconds)."""
    # RUSAGE_CHILDREN's ru_maxrss is the largest child so far: each run goes in its own
    # Python child (a fresh process) so that the figure is this run's.
    probe = (
        "import resource, subprocess, sys, time\n"
        "t = time.perf_counter()\n"
        "p = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)\n"
        "w = time.perf_counter() - t\n"
        "sys.stderr.write(p.stderr[-2000:] if p.returncode else '')\n"
        "u = resource.getrusage(resource.RUSAGE_CHILDREN)\n"
        "print(w, u.ru_maxrss / 1024.0, u.ru_utime + u.ru_stime)\n"
        "sys.exit(p.returncode)\n"
    )
    proc = subprocess.run([sys.executable, "-c", probe, *cmd], capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"benchmark_backend.py: {' '.join(cmd)} failed: {proc.stderr.strip()}")
    wall, peak, cpu = proc.stdout.split()
    return float(wall), float(peak), float(cpu)


def max_distance(a: Path, b: Path) -> tuple[float, int]:
    """Largest horizontal distance between two TUM trajectories of the same rows [m], its row."""
    def read(path: Path) -> list[tuple[float, float]]:
        out = []
        for line in path.read_text().splitlines():
            if line.startswith("#") or not line.strip():
                continue
            f = line.split()
            out.append((float(f[1]), float(f[2])))
        return out
    pa, pb = read(a), read(b)
    if len(pa) != len(pb):
        sys.exit(f"benchmark_backend.py: {a} and {b} differ in length")
    worst, at = 0.0, 0
    for i, ((xa, ya), (xb, yb)) in enumerate(zip(pa, pb)):
        d = math.hypot(xa - xb, ya - yb)
        if d > worst:
            worst, at = d, i
    return worst, at


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--exe", type=Path, default=ROOT / "build" / "wheelslam")
    parser.add_argument("--config", type=Path, default=ROOT / "config" / "default.yaml")
    parser.add_argument("--laps", default="2,8,32", help="comma-separated lap counts")
    parser.add_argument("--seed", type=int, default=3, help="simulation and filter seed")
    parser.add_argument("--work", type=Path, help="folder for simulations and runs (kept)")
    parser.add_argument("--set", action="append", default=[], help="extra KEY=VALUE for the run")
    parser.add_argument("--prior-map-laps", type=int, default=0,
                        help="run every drive in the map of this many laps (0: no map)")
    parser.add_argument("--check-batch", action="store_true",
                        help="also solve once from DR over the final closures and compare")
    args = parser.parse_args()
    if not args.exe.exists():
        print(f"benchmark_backend.py: {args.exe} not found (build first)", file=sys.stderr)
        return 2
    laps = [int(x) for x in args.laps.split(",") if x]
    tmp = None
    if args.work is None:
        tmp = tempfile.TemporaryDirectory()
        work = Path(tmp.name)
    else:
        work = args.work
        work.mkdir(parents=True, exist_ok=True)
    scenario = ROOT / "config" / "scenarios" / "campus.yaml"
    sets = [x for kv in args.set for x in ("--set", kv)]

    def simulated(n: int) -> Path:
        sim = work / f"campus_{n}_seed{args.seed}"
        if not (sim / "dr.bin").exists():
            run([str(args.exe), "simulate", "--scenario", str(scenario), "--output", str(sim),
                 "--seed", str(args.seed), "--set", f"plan.laps={n}"])
        return sim

    if args.prior_map_laps > 0:
        prior = work / f"map_{args.prior_map_laps}"
        if not (prior / "map_rows.csv").exists():
            run([str(args.exe), "run", "--config", str(args.config), "--input",
                 str(simulated(args.prior_map_laps) / "dr.bin"), "--output", str(prior), "--seed",
                 str(args.seed), "--quiet", *sets])
        sets += ["--prior-map", str(prior)]
    header = ("| laps | km | rows | front-end [s] | back-end [s] | solves | median re-solve first / "
              "last tenth [ms] | last/first | final solve [s] | whole run [s] | CPU [s] | peak RSS [MiB] "
              "| front-end alone [s] | its CPU [s] | whole / alone, wall | CPU |")
    if args.check_batch:
        header += (" max distance to its final set from scratch [m] | output / scratch cost "
                   "| to a batch from DR [m] |")
    print(header)
    print("|" + "---:|" * (header.count("|") - 1))
    for n in laps:
        sim = simulated(n)
        out = work / f"run_{n}"
        wall, peak, cpu = run([str(args.exe), "run", "--config", str(args.config), "--input",
                          str(sim / "dr.bin"), "--output", str(out), "--seed", str(args.seed),
                          "--quiet", *sets])
        summary = json.loads((out / "summary.json").read_text())
        backend = summary["backend"]
        timings = summary["timings_s"]
        with (out / "solves.csv").open() as f:  # the re-solves during the run, not the final one
            resolves = [float(r["seconds"]) for r in csv.DictReader(f) if r["final"] == "0"]
        tenth = max(1, len(resolves) // 10)
        first = statistics.median(resolves[:tenth]) * 1e3 if resolves else float("nan")
        last = statistics.median(resolves[-tenth:]) * 1e3 if resolves else float("nan")
        km = float("nan")
        gt = sim / "ground_truth.csv"
        if gt.exists():
            with gt.open() as f:
                rows = list(csv.DictReader(f))
            km = sum(math.hypot(float(b["north"]) - float(a["north"]), float(b["east"]) - float(a["east"]))
                     for a, b in zip(rows, rows[1:])) / 1000.0
        alone_wall, _, alone_cpu = run([str(args.exe), "run", "--config", str(args.config), "--input",
                                        str(sim / "dr.bin"), "--output", str(work / f"alone_{n}"),
                                        "--seed", str(args.seed), "--quiet", *sets,
                                        "--set", "backend.enabled=false"])
        line = (f"| {n} | {km:.1f} | {summary['counts']['rows']:,} | {timings['frontend']:.2f} | "
                f"{timings['backend']:.2f} | {backend['solves']:,} | {first:.3f} / {last:.3f} | "
                f"{last / first:.2f} | {backend['final_solve_seconds']:.2f} | {wall:.2f} | {cpu:.2f} | "
                f"{peak:.0f} | {alone_wall:.2f} | {alone_cpu:.2f} | {wall / alone_wall:.1f} | "
                f"{cpu / alone_cpu:.1f} |")
        if args.check_batch:
            checked = work / f"checked_{n}"
            run([str(args.exe), "run", "--config", str(args.config), "--input", str(sim / "dr.bin"),
                 "--output", str(checked), "--seed", str(args.seed), "--quiet", *sets,
                 "--set", "backend.check_final_batch=true"])
            check = json.loads((checked / "summary.json").read_text())["backend"]
            line += (f" {check['batch_check_max_m']:.3f} (row {check['batch_check_row']}) | "
                     f"{check['batch_check_output_cost']:.6g} / {check['batch_check_cost']:.6g} |")
            batch = work / f"batch_{n}"
            run([str(args.exe), "run", "--config", str(args.config), "--input", str(sim / "dr.bin"),
                 "--output", str(batch), "--seed", str(args.seed), "--quiet", *sets,
                 "--set", "backend.solve_every_update=false"])
            worst, at = max_distance(out / "trajectory_smoothed.tum", batch / "trajectory_smoothed.tum")
            line += f" {worst:.3f} (row {at}) |"
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
