#!/usr/bin/python3
"""A hostile-input campaign: mutated inputs of every command, each run classified.

From one simulated drive (`wheelslam simulate --scenario robot --imu --seed 1`) and its
`wheelslam ins` and `wheelslam run` results, --count mutated inputs per target are made at random
(--seed) and each is run with a time limit:

  ins-imu      `ins` on a mutated imu.bin (truncated, bytes flipped, a value NaN / inf / 1e300,
               two records' times swapped, empty)
  ins-config   `ins` with a mutated ins.yaml (a value replaced by a hostile one, an unknown key,
               broken YAML)
  convert-nav  `convert` on a mutated navigation.csv (fields dropped or added, NaN, inf, 1e308,
               garbage, a 0xff byte, a truncated line, two lines swapped, header only, empty)
  run-dr       `run` on a mutated dr.bin (as ins-imu)
  run-config   `run` with a mutated config (as ins-config)
  evaluate-gt  `evaluation/evaluate.py --gt` a mutated ground_truth.csv (as convert-nav)

Each run falls in one class; all but `ok` and `refused` are findings:

  ok           exit 0
  refused      exit 2 or 3, one error line naming the mutated file or a key, no output left
  crash        killed by a signal, an exit code outside the table (0, 2, 3; 1 is the program's
               own failure, not the input's), or a sanitizer report
  hang         over --timeout seconds
  no-name      exit 2 or 3 with an error line that names neither the file nor a key
  partial      exit 2 or 3 with the output folder left behind
  traceback    a Python traceback (evaluate.py)

Usage: hostile_inputs.py [--exe build/wheelslam] [--count 40] [--seed 1] [--timeout 10]
                         [--work DIR] [--targets a,b,...] [--json FILE]
Exit codes: 0 no findings, 1 findings, 2 usage, 3 the base drive failed.
A build with sanitizers (`cmake -DWHEELSLAM_SANITIZE=ON`) is the stronger test: pass its binary
with --exe and a longer --timeout.
"""
from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional, Tuple

ROOT = Path(__file__).resolve().parent.parent
HOSTILE_VALUES = ["-1", "0", "1e300", "-1e300", "1e-300", ".nan", ".inf", "abc", "[1, 2]", "{a: 1}",
                  "''", "99999999999999999999", "true"]
HOSTILE_NUMBERS = [float("nan"), float("inf"), -float("inf"), 1e300, -1e300, 0.0, -1.0]


class Case:
    def __init__(self, target: str, what: str, cmd: List[str], named: List[str], output: Path):
        self.target, self.what, self.cmd, self.named, self.output = target, what, cmd, named, output


def mutate_binary(data: bytes, record: int, rng: random.Random) -> Tuple[bytes, str]:
    """One mutation of a file of float64 records of `record` bytes."""
    n = len(data) // record
    kind = rng.choice(["truncate", "flip", "value", "swap", "empty"])
    if kind == "truncate":
        cut = rng.randrange(0, len(data))
        return data[:cut], f"truncated at byte {cut}"
    if kind == "flip":
        b = bytearray(data)
        for _ in range(rng.randint(1, 8)):
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        return bytes(b), "bytes flipped"
    if kind == "value":
        b = bytearray(data)
        i = rng.randrange(n) * record + 8 * rng.randrange(record // 8)
        v = rng.choice(HOSTILE_NUMBERS)
        b[i:i + 8] = struct.pack("<d", v)
        return bytes(b), f"value at byte {i} = {v}"
    if kind == "swap":
        b = bytearray(data)
        i, j = sorted(rng.sample(range(n), 2))
        ti, tj = b[i * record:i * record + 8], b[j * record:j * record + 8]
        b[i * record:i * record + 8], b[j * record:j * record + 8] = tj, ti
        return bytes(b), f"times of records {i} and {j} swapped"
    return b"", "empty"


def mutate_text(text: bytes, rng: random.Random) -> Tuple[bytes, str]:
    """One mutation of a CSV table with a header line."""
    lines = text.split(b"\n")
    data_lines = [k for k in range(1, len(lines)) if lines[k]]
    k = rng.choice(data_lines)
    fields = lines[k].split(b",")
    kind = rng.choice(["drop", "add", "nan", "inf", "huge", "garbage", "byte", "truncate", "swap",
                       "header", "empty"])
    if kind == "drop" and len(fields) > 1:
        del fields[rng.randrange(len(fields))]
    elif kind in ("add", "drop", "swap"):  # (drop, swap: where they would change nothing)
        fields.append(b"1")
    elif kind in ("nan", "inf", "huge", "garbage", "byte"):
        value = {"nan": b"nan", "inf": b"-inf", "huge": b"1e308", "garbage": b"x1.2.3",
                 "byte": b"\xff1"}[kind]
        fields[rng.randrange(len(fields))] = value
    elif kind == "truncate":
        cut = rng.randrange(1, max(len(lines[k]), 2))
        return b"\n".join(lines[:k] + [lines[k][:cut]]), f"truncated in line {k + 1}"
    elif kind == "swap" and len(set(lines[j] for j in data_lines)) > 1:
        j = rng.choice([j for j in data_lines if lines[j] != lines[k]])
        lines[k], lines[j] = lines[j], lines[k]
        return b"\n".join(lines), f"lines {k + 1} and {j + 1} swapped"
    elif kind == "header":
        return lines[0] + b"\n", "header only"
    elif kind == "empty":
        return b"", "empty"
    lines[k] = b",".join(fields)
    return b"\n".join(lines), f"{kind} in line {k + 1}"


def mutate_yaml(text: str, rng: random.Random) -> Tuple[str, str]:
    """One mutation of a YAML config: a leaf value replaced, an unknown key, or broken YAML."""
    lines = text.split("\n")
    leaves = [k for k, l in enumerate(lines)
              if ":" in l and not l.strip().startswith("#") and l.split(":", 1)[1].strip()
              and not l.split(":", 1)[1].strip().startswith("#")]
    kind = rng.choice(["value"] * 6 + ["unknown", "broken"])
    if kind == "unknown" or not leaves:
        indent = "  " if len(lines) > 1 and lines[1].startswith("  ") else ""
        lines.insert(1, f"{indent}no_such_key_{rng.randrange(100)}: 1")
        return "\n".join(lines), "an unknown key"
    if kind == "broken":
        k = rng.randrange(len(lines))
        lines[k] = lines[k] + rng.choice([" : :", " [", " {", "\t", " &a", " *a"])
        return "\n".join(lines), f"broken YAML in line {k + 1}"
    k = rng.choice(leaves)
    key, _ = lines[k].split(":", 1)
    value = rng.choice(HOSTILE_VALUES)
    lines[k] = f"{key}: {value}"
    return "\n".join(lines), f"{key.strip()}: {value}"


def classify(case: Case, timeout: float) -> Tuple[str, str, float]:
    start = time.perf_counter()
    try:
        p = subprocess.run(case.cmd, capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "hang", "", time.perf_counter() - start
    seconds = time.perf_counter() - start
    err = p.stderr.decode("utf-8", "replace")
    last = next((l for l in reversed(err.splitlines()) if l.strip()), "")
    if "Traceback" in err:
        return "traceback", last, seconds
    if p.returncode < 0 or p.returncode not in (0, 2, 3) or "Sanitizer" in err \
            or "runtime error:" in err:
        return "crash", f"exit {p.returncode}: {last}", seconds
    if p.returncode == 0:
        return "ok", "", seconds
    if case.output.exists():
        return "partial", last, seconds
    if not any(n in last for n in case.named) and "key " not in last:
        return "no-name", last, seconds
    return "refused", last, seconds


def base_drive(exe: str, work: Path) -> Dict[str, Path]:
    def sh(cmd: List[str]) -> None:
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"hostile_inputs.py: {' '.join(cmd)}: exit {p.returncode}: {p.stderr.strip()}")
    sim, ins, run = work / "sim", work / "ins", work / "run"
    sh([exe, "simulate", "--scenario", "robot", "--imu", "--seed", "1", "--output", str(sim),
        "--quiet"])
    sh([exe, "ins", "--config", str(sim / "ins.yaml"), "--imu", str(sim / "imu.bin"), "--output",
        str(ins), "--quiet"])
    sh([exe, "run", "--config", str(ROOT / "config" / "default.yaml"), "--input",
        str(sim / "dr.bin"), "--output", str(run), "--quiet"])
    return {"sim": sim, "ins": ins, "run": run}


def make_cases(exe: str, base: Dict[str, Path], work: Path, targets: List[str], count: int,
               rng: random.Random) -> List[Case]:
    sim, ins, run = base["sim"], base["ins"], base["run"]
    imu, dr = (sim / "imu.bin").read_bytes(), (sim / "dr.bin").read_bytes()
    nav, gt = (ins / "navigation.csv").read_bytes(), (sim / "ground_truth.csv").read_bytes()
    ins_yaml = (sim / "ins.yaml").read_text()
    run_yaml = (ROOT / "config" / "default.yaml").read_text()
    evaluate = [sys.executable, str(ROOT / "evaluation" / "evaluate.py")]

    def yaml(text: str) -> Tuple[bytes, str]:
        mutated, what = mutate_yaml(text, rng)
        return mutated.encode(), what

    # target -> (the file it mutates, one mutation of it, the command on the mutated file)
    makers: Dict[str, Tuple[str, Callable[[], Tuple[bytes, str]],
                            Callable[[Path, Path], List[str]]]] = {
        "ins-imu": ("imu.bin", lambda: mutate_binary(imu, 56, rng), lambda p, out: [
            exe, "ins", "--config", str(sim / "ins.yaml"), "--imu", str(p), "--output", str(out),
            "--quiet"]),
        "ins-config": ("ins.yaml", lambda: yaml(ins_yaml), lambda p, out: [
            exe, "ins", "--config", str(p), "--imu", str(sim / "imu.bin"), "--output", str(out),
            "--quiet"]),
        "convert-nav": ("navigation.csv", lambda: mutate_text(nav, rng), lambda p, out: [
            exe, "convert", "--nav", str(p), "--output", str(out), "--quiet"]),
        "run-dr": ("dr.bin", lambda: mutate_binary(dr, 32, rng), lambda p, out: [
            exe, "run", "--config", str(ROOT / "config" / "default.yaml"), "--input", str(p),
            "--output", str(out), "--quiet"]),
        "run-config": ("default.yaml", lambda: yaml(run_yaml), lambda p, out: [
            exe, "run", "--config", str(p), "--input", str(sim / "dr.bin"), "--output", str(out),
            "--quiet"]),
        "evaluate-gt": ("ground_truth.csv", lambda: mutate_text(gt, rng), lambda p, out: (
            evaluate + ["--gt", str(p), "--run", str(run), "--output", str(out), "--no-plots"])),
    }
    cases = []
    for target in targets:
        for i in range(count):
            d = work / "cases" / f"{target}-{i:03d}"
            d.mkdir(parents=True)
            out = d / "out"
            name, mutate, command = makers[target]
            data, what = mutate()
            (d / name).write_bytes(data)
            cases.append(Case(target, what, command(d / name, out), [name], out))
    return cases


TARGETS = ["ins-imu", "ins-config", "convert-nav", "run-dr", "run-config", "evaluate-gt"]
CLASSES = ["ok", "refused", "crash", "hang", "no-name", "partial", "traceback"]


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--exe", default=str(ROOT / "build" / "wheelslam"))
    parser.add_argument("--count", type=int, default=40, help="mutated inputs per target")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds per run")
    parser.add_argument("--work", help="keep the inputs here (default: a temporary folder)")
    parser.add_argument("--targets", default=",".join(TARGETS))
    parser.add_argument("--json", help="write the classified runs to FILE")
    args = parser.parse_args(argv)
    targets = [t for t in args.targets.split(",") if t]
    unknown = [t for t in targets if t not in TARGETS]
    if unknown or args.count < 1 or not args.timeout > 0:
        parser.error(f"--targets from {','.join(TARGETS)}; --count >= 1; --timeout > 0")
    if not os.access(args.exe, os.X_OK):
        parser.error(f"--exe {args.exe}: not an executable")
    work = Path(args.work) if args.work else Path(tempfile.mkdtemp(prefix="wheelslam-hostile-"))
    if work.exists() and any(work.iterdir()):
        parser.error(f"--work {work}: exists and is not empty")
    work.mkdir(parents=True, exist_ok=True)
    rng = random.Random(args.seed)
    base = base_drive(args.exe, work)
    cases = make_cases(args.exe, base, work, targets, args.count, rng)
    results = []
    tally = {t: {c: 0 for c in CLASSES} for t in targets}
    slowest = {t: 0.0 for t in targets}
    for case in cases:
        cls, line, seconds = classify(case, args.timeout)
        tally[case.target][cls] += 1
        slowest[case.target] = max(slowest[case.target], seconds)
        results.append({"target": case.target, "mutation": case.what, "class": cls,
                        "seconds": round(seconds, 3), "message": line, "command": case.cmd})
    print(f"| target | runs | {' | '.join(CLASSES)} | slowest [s] |")
    print(f"|---|---:|{'---:|' * len(CLASSES)}---:|")
    for t in targets:
        print(f"| {t} | {sum(tally[t].values())} | "
              + " | ".join(str(tally[t][c]) for c in CLASSES) + f" | {slowest[t]:.2f} |")
    findings = [r for r in results if r["class"] not in ("ok", "refused")]
    for r in findings:
        print(f"{r['class']}: {r['target']}, {r['mutation']}: {r['message']}")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n")
    if not args.work:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
