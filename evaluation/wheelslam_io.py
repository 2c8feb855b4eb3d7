#!/usr/bin/python3
"""Readers for wheelslam's files (../shared/docs/interfaces.md) shared by the evaluation scripts.

Everything here reads only documented files: the output folder of `wheelslam run`
(trajectories.csv, trajectory_*.tum, loops.csv, revisits.csv, terrain_map.csv), the ground truth
written by `wheelslam simulate` (ground_truth.csv or ground_truth.tum) and the DR file (binary or
text). Every problem with a file raises DataFileError (exit code 3) with one line naming the file,
the row and the column; bad command lines raise UsageError (exit code 2). `run_main` maps them to
exit codes.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import subprocess
import sys
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Sequence

import numpy as np

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2
EXIT_DATA = 3

#: The trajectories a run may hold, in the order tables list them.
TRAJECTORY_NAMES: tuple = ("dr", "filter", "best", "smoothed", "oracle")
#: Display names for tables and plot legends.
TRAJECTORY_LABELS: Dict[str, str] = {
    "dr": "DR (Wheel-INS)",
    "filter": "filter (weighted mean)",
    "best": "best particle",
    "smoothed": "smoothed (pose graph)",
    "oracle": "oracle floor (true loop poses)",
}


class UsageError(Exception):
    """A bad command line or option value (exit code 2)."""


class DataFileError(Exception):
    """A missing, unreadable or invalid data file (exit code 3)."""


def _wrap_scalar(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def wrap_angle(angle):
    """Wraps angles (rad, scalar or array) to [-pi, pi)."""
    return np.mod(np.asarray(angle, dtype=float) + math.pi, 2.0 * math.pi) - math.pi


@dataclass
class Trajectory:
    """A planar trajectory: time [s], north [m], east [m], heading [rad, from north towards east]."""

    name: str
    time: np.ndarray
    north: np.ndarray
    east: np.ndarray
    heading: np.ndarray
    source: str = ""
    #: DR row numbers of the poses when the file has them (0-based), else None.
    row: Optional[np.ndarray] = None

    def __len__(self) -> int:
        return int(self.time.shape[0])

    def head(self, n: int) -> "Trajectory":
        """The first n poses."""
        return Trajectory(self.name, self.time[:n], self.north[:n], self.east[:n],
                          self.heading[:n], self.source,
                          None if self.row is None else self.row[:n])


@dataclass
class CsvTable:
    """A numeric CSV file: its path, header and columns as float arrays."""

    path: str
    header: List[str]
    columns: Dict[str, np.ndarray] = field(default_factory=dict)

    def has(self, name: str) -> bool:
        return name in self.columns

    def get(self, name: str) -> np.ndarray:
        if name not in self.columns:
            raise DataFileError(f"{self.path}: missing column '{name}' "
                                f"(header: {','.join(self.header)})")
        return self.columns[name]

    def select(self, keep: np.ndarray) -> "CsvTable":
        """The rows where `keep` is true (a boolean mask), every column."""
        return CsvTable(self.path, self.header,
                        {name: column[keep] for name, column in self.columns.items()})


def _check_readable(path: str) -> None:
    if not os.path.exists(path):
        raise DataFileError(f"{path}: file not found")
    if os.path.isdir(path):
        raise DataFileError(f"{path}: is a directory, expected a file")
    if not os.access(path, os.R_OK):
        raise DataFileError(f"{path}: not readable")


def read_text_lines(path: str) -> List[str]:
    """The lines of a text file (UTF-8, line ends kept). A byte that is not UTF-8 (a binary or
    corrupted file) is a DataFileError naming the file and the line, not a UnicodeDecodeError
    traceback: every script reads text files through here."""
    _check_readable(path)
    try:
        with open(path, "rb") as stream:
            data = stream.read()
    except OSError as error:
        raise DataFileError(f"{path}: cannot read: {error.strerror or error}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        raise DataFileError(f"{path}: line {line}: byte 0x{data[error.start]:02X} is not UTF-8 "
                            f"text (a binary or corrupted file?)") from None
    return text.splitlines(keepends=True)


def require_finite(table: "CsvTable", columns: Sequence[str]) -> None:
    """DataFileError naming the first data row and column of `columns` holding NaN, infinity or
    an empty field."""
    for name in columns:
        _check_finite(table.path, name, table.get(name))


class ArgumentParser(argparse.ArgumentParser):
    """argparse for the scripts: an error is one line (UsageError: exit 2 through run_main)
    instead of the usage over several lines, and an unknown option is named before a missing
    required one (argparse reports `--bogus` as "the following arguments are required")."""

    def parse_known_args(self, args=None, namespace=None):
        argv = list(sys.argv[1:] if args is None else args)
        for token in argv:
            if token == "--":
                break
            name = token.split("=", 1)[0]
            if (name.startswith("-") and len(name) > 1 and not _is_number(name)
                    and not any(option.startswith(name) for option in self._option_string_actions)):
                self.error(f"unrecognized argument {token}")
        return super().parse_known_args(args, namespace)

    def error(self, message: str):
        raise UsageError(f"{message} (see {self.prog} --help)")


def read_csv_table(path: str, required: Sequence[str] = (),
                   text_columns: Sequence[str] = ()) -> CsvTable:
    """Reads a CSV file with a header line into float columns.

    `required` columns must exist. Columns named in `text_columns` are skipped (not converted);
    any other non-numeric field is an error naming row (1-based data row, as an editor shows
    line number - 1) and column. Empty fields read as NaN. Lines starting with '#' are comments.
    """
    lines = [line for line in read_text_lines(path)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise DataFileError(f"{path}: empty file, expected a header line")
    reader = csv.reader(lines)
    header = [name.strip() for name in next(reader)]
    try:
        float(header[0])
        numeric_first = True
    except ValueError:
        numeric_first = False
    if numeric_first:
        raise DataFileError(f"{path}: no header line (first line is numeric: {lines[0].strip()})")
    if len(set(header)) != len(header):
        raise DataFileError(f"{path}: duplicate column names in header: {','.join(header)}")
    for name in required:
        if name not in header:
            raise DataFileError(f"{path}: missing column '{name}' (header: {','.join(header)})")
    numeric = [i for i, name in enumerate(header) if name not in text_columns]
    values: List[List[float]] = [[] for _ in header]
    for row_number, fields in enumerate(reader, start=1):
        if len(fields) != len(header):
            raise DataFileError(f"{path}: data row {row_number} has {len(fields)} fields, "
                                f"the header has {len(header)}")
        for i in numeric:
            text = fields[i].strip()
            if text == "":
                values[i].append(math.nan)
                continue
            try:
                values[i].append(float(text))
            except ValueError:
                raise DataFileError(f"{path}: data row {row_number}, column '{header[i]}': "
                                    f"not a number: '{text}'") from None
    table = CsvTable(path, header)
    for i in numeric:
        table.columns[header[i]] = np.asarray(values[i], dtype=float)
    return table


def _check_finite(path: str, name: str, values: np.ndarray) -> None:
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise DataFileError(f"{path}: data row {bad[0] + 1}, column '{name}': "
                            f"not a finite number ({values[bad[0]]})")


#: Magnitudes no drive reaches, refused as data errors before the metrics overflow (the bounds
#: of `wheelslam posegraph`'s g2o reader).
MAX_POSITION_M = 1e9
MAX_ANGLE_RAD = 1e6


def _check_magnitude(path: str, name: str, values: np.ndarray, limit: float, unit: str) -> None:
    bad = np.flatnonzero(np.abs(values) > limit)
    if bad.size:
        raise DataFileError(f"{path}: data row {bad[0] + 1}, column '{name}': "
                            f"{values[bad[0]]:g} {unit} is beyond any drive (|.| <= {limit:g})")


def _check_time(path: str, time: np.ndarray, column: str = "time") -> None:
    if time.size == 0:
        raise DataFileError(f"{path}: no data rows")
    _check_finite(path, column, time)
    back = np.flatnonzero(np.diff(time) < 0.0)
    if back.size:
        raise DataFileError(f"{path}: data row {back[0] + 2}, column '{column}': time goes "
                            f"backwards ({time[back[0] + 1]} after {time[back[0]]})")


def _trajectory_from_table(table: CsvTable, name: str, prefix: str = "") -> Trajectory:
    time = table.get("time")
    _check_time(table.path, time)
    north = table.get(prefix + "north")
    east = table.get(prefix + "east")
    heading = table.get(prefix + "heading")
    for column, values, limit, unit in ((prefix + "north", north, MAX_POSITION_M, "m"),
                                        (prefix + "east", east, MAX_POSITION_M, "m"),
                                        (prefix + "heading", heading, MAX_ANGLE_RAD, "rad")):
        _check_finite(table.path, column, values)
        _check_magnitude(table.path, column, values, limit, unit)
    row = table.columns.get("row")
    if row is not None:
        _check_finite(table.path, "row", row)
        bad = np.flatnonzero((row < 0) | (row > 2**31) | (row != np.round(row)))
        if bad.size:
            raise DataFileError(f"{table.path}: data row {bad[0] + 1}, column 'row': "
                                f"{row[bad[0]]:g} is not a row number (an integer >= 0)")
    return Trajectory(name, time, north, east, heading, table.path,
                      None if row is None else row.astype(np.int64))


@dataclass
class GroundTruth:
    """ground_truth.csv of `wheelslam simulate`: the true trajectory plus the optional bank."""

    trajectory: Trajectory
    bank: Optional[np.ndarray] = None


def _looks_like_tum(path: str) -> bool:
    """True when the first content line has 8 space-separated fields and no comma (TUM)."""
    _check_readable(path)
    try:
        with open(path, encoding="utf-8", errors="replace") as stream:
            for line in stream:
                text = line.strip()
                if text and not text.startswith("#"):
                    return "," not in text and len(text.split()) == 8
    except OSError as error:
        raise DataFileError(f"{path}: cannot read: {error}") from None
    return False


def read_ground_truth(path: str) -> GroundTruth:
    """Reads the ground truth: ground_truth.csv (header with time,north,east,heading [s, m, m,
    rad], optional bank, row) or a TUM file such as ground_truth.tum (ENU, no bank or rows),
    told apart by the content."""
    if _looks_like_tum(path):
        return GroundTruth(read_tum(path, "ground truth"), None)
    table = read_csv_table(path, required=("time", "north", "east", "heading"))
    trajectory = _trajectory_from_table(table, "ground truth")
    bank = table.columns.get("bank")
    if bank is not None:
        _check_finite(path, "bank", bank)
        _check_magnitude(path, "bank", bank, MAX_ANGLE_RAD, "rad")
    return GroundTruth(trajectory, bank)


class GroundTruthMismatch(DataFileError):
    """A ground truth that belongs to another run's input (exit code 3; --force skips it)."""


#: How far (s) a run's trajectories may reach beyond the ground truth's time span without
#: counting as outside, and the share of the run's span that must lie inside it (a DR file of
#: `wheelslam ins` starts with the static seconds before the drive).
TIME_SPAN_TOLERANCE_S = 1.0
MIN_TIME_OVERLAP = 0.9


def _read_json(path: str) -> Optional[dict]:
    """A JSON object file, or None when absent; DataFileError when it is not valid JSON."""
    if not os.path.exists(path):
        return None
    import json
    try:
        with open(path, encoding="utf-8") as stream:
            value = json.load(stream)
    except (OSError, UnicodeDecodeError, ValueError) as error:
        raise DataFileError(f"{path}: cannot read: {error}") from None
    if not isinstance(value, dict):
        raise DataFileError(f"{path}: expected a JSON object")
    return value


def _input_sha256(summary: Optional[dict]) -> tuple:
    """(input path, SHA-256) a summary.json's provenance records, ("", "") when absent."""
    provenance = summary.get("provenance", {}) if summary else {}
    if not isinstance(provenance, dict):
        return "", ""
    return str(provenance.get("input", "")), str(provenance.get("input_sha256", ""))


def check_ground_truth_matches(gt_path: str, run_dir: str,
                               run_times: Sequence[np.ndarray]) -> None:
    """Raises GroundTruthMismatch when the ground truth cannot belong to the run.

    Two checks. (1) `wheelslam simulate` writes ground_truth.json beside the ground truth with
    the SHA-256 of its dr.bin (and imu.bin with --imu); the run's summary.json records the
    SHA-256 of the file it read. The run must have read one of them, directly or through
    `wheelslam ins` (whose output folder's summary.json records the imu.bin it read). (2) Where
    (1) cannot tell (no ground_truth.json or no summary.json), at least MIN_TIME_OVERLAP of the
    run's time span (`run_times`, one array per trajectory) must lie within the ground truth's,
    widened by TIME_SPAN_TOLERANCE_S.
    """
    truth = read_ground_truth(gt_path).trajectory
    provenance = _read_json(os.path.join(os.path.dirname(os.path.abspath(gt_path)),
                                         "ground_truth.json"))
    summary_path = os.path.join(run_dir, "summary.json")
    input_path, input_sha = _input_sha256(_read_json(summary_path))
    if provenance is not None and input_sha:
        files = {}
        for kind in ("dr", "imu"):
            entry = provenance.get(kind)
            if isinstance(entry, dict) and entry.get("sha256"):
                files[str(entry["sha256"])] = str(entry.get("file", kind))
        _, upstream_sha = _input_sha256(_read_json(
            os.path.join(os.path.dirname(input_path), "summary.json"))) if input_path else ("", "")
        if files and input_sha not in files and upstream_sha not in files:
            dr = provenance.get("dr", {}) if isinstance(provenance.get("dr"), dict) else {}
            raise GroundTruthMismatch(
                f"{gt_path}: not the ground truth of this run: {summary_path} read "
                f"{input_path or 'its input'} (SHA-256 {input_sha[:12]}...), but the ground truth "
                f"belongs to the simulation {provenance.get('scenario', '?')} seed "
                f"{provenance.get('seed', '?')} whose dr.bin has SHA-256 "
                f"{str(dr.get('sha256', '?'))[:12]}... (ground_truth.json); was the simulation "
                f"folder overwritten? --force evaluates anyway")
        dr = provenance.get("dr")
        if (input_sha in files and files[input_sha] == "dr.bin" and truth.row is not None
                and isinstance(dr, dict) and dr.get("rows") not in (None, len(truth))):
            raise GroundTruthMismatch(
                f"{gt_path}: {len(truth)} rows, but ground_truth.json beside it says the "
                f"simulation wrote {dr.get('rows')}; --force evaluates anyway")
        if files:
            return  # the run read this simulation's data: nothing left to doubt
    t0, t1 = float(truth.time[0]), float(truth.time[-1])
    for times in run_times:
        if times.size < 2:
            continue
        first, last = float(np.min(times)), float(np.max(times))
        inside = max(0.0, min(last, t1 + TIME_SPAN_TOLERANCE_S)
                     - max(first, t0 - TIME_SPAN_TOLERANCE_S))
        if inside < MIN_TIME_OVERLAP * (last - first):
            raise GroundTruthMismatch(
                f"{gt_path}: not the ground truth of this run: it spans {t0:.3f} to {t1:.3f} s, "
                f"the run's trajectories {first:.3f} to {last:.3f} s "
                f"({100.0 * inside / (last - first):.0f} % inside); --force evaluates anyway")


def tum_text(trajectory: Trajectory) -> str:
    """A trajectory as TUM text in ENU, as `wheelslam run` writes it: x = east, y = north, z = 0,
    q = rotation about z by the yaw counter-clockwise from east, yaw = pi/2 - heading."""
    lines = ["# time x(east) y(north) z(up) qx qy qz qw; ENU: yaw about z counter-clockwise "
             "from east = pi/2 - heading\n"]
    yaw = wrap_angle(0.5 * math.pi - np.asarray(trajectory.heading, dtype=float))
    for i in range(len(trajectory)):
        lines.append(f"{trajectory.time[i]:.6f} {trajectory.east[i]:.9f} "
                     f"{trajectory.north[i]:.9f} 0 0 0 {math.sin(0.5 * yaw[i]):.12f} "
                     f"{math.cos(0.5 * yaw[i]):.12f}\n")
    return "".join(lines)


def read_tum(path: str, name: str = "") -> Trajectory:
    """Reads a TUM file `time x y z qx qy qz qw` in ENU (x = east, y = north, yaw counter-clockwise
    from east): north = y, east = x, heading = pi/2 - yaw."""
    _check_readable(path)
    times: List[float] = []
    rows: List[List[float]] = []
    try:
        with open(path, encoding="utf-8") as stream:
            for line_number, line in enumerate(stream, start=1):
                text = line.strip()
                if not text or text.startswith("#"):
                    continue
                fields = text.replace(",", " ").split()
                if len(fields) != 8:
                    raise DataFileError(f"{path}: line {line_number}: expected 8 fields "
                                        f"(time x y z qx qy qz qw), found {len(fields)}")
                try:
                    numbers = [float(f) for f in fields]
                except ValueError:
                    raise DataFileError(f"{path}: line {line_number}: not a number in "
                                        f"'{text}'") from None
                if not all(math.isfinite(v) for v in numbers):
                    raise DataFileError(f"{path}: line {line_number}: non-finite value")
                if max(abs(v) for v in numbers[1:4]) > MAX_POSITION_M:
                    raise DataFileError(f"{path}: line {line_number}: a position beyond any "
                                        f"drive (|.| <= {MAX_POSITION_M:g} m)")
                times.append(numbers[0])
                rows.append(numbers[1:])
    except (OSError, UnicodeDecodeError) as error:
        raise DataFileError(f"{path}: cannot read: {error}") from None
    data = np.asarray(rows, dtype=float).reshape(-1, 7)
    time = np.asarray(times, dtype=float)
    _check_time(path, time)
    qx, qy, qz, qw = data[:, 3], data[:, 4], data[:, 5], data[:, 6]
    # Yaw of a general unit quaternion (it reduces to 2 atan2(qz, qw) for rotations about z).
    yaw = np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    heading = wrap_angle(0.5 * math.pi - yaw)
    return Trajectory(name or os.path.basename(path), time, data[:, 1], data[:, 0], heading, path)


def read_trajectory_file(path: str) -> Dict[str, Trajectory]:
    """Reads one trajectory file: TUM (.tum/.txt) or CSV.

    A CSV either has `time,north,east,heading` (one trajectory named after the file) or
    `<name>_north,<name>_east,<name>_heading` groups as in trajectories.csv (one per group).
    """
    lower = path.lower()
    stem = os.path.splitext(os.path.basename(path))[0]
    if not lower.endswith(".csv"):
        return {stem: read_tum(path, stem)}
    table = read_csv_table(path, required=("time",))
    if all(table.has(c) for c in ("north", "east", "heading")):
        return {stem: _trajectory_from_table(table, stem)}
    prefixes = [c[:-len("_north")] for c in table.header if c.endswith("_north")]
    result: Dict[str, Trajectory] = {}
    for prefix in prefixes:
        if table.has(prefix + "_east") and table.has(prefix + "_heading"):
            result[prefix] = _trajectory_from_table(table, prefix, prefix + "_")
    if not result:
        raise DataFileError(f"{path}: missing columns: expected north,east,heading or "
                            f"<name>_north,<name>_east,<name>_heading "
                            f"(header: {','.join(table.header)})")
    return result


def read_run_trajectories(run_dir: str) -> Dict[str, Trajectory]:
    """The trajectories of a run folder, among dr, filter, best, smoothed, in that order.

    Reads trajectories.csv when it exists (a group of columns that is only partly present is an
    error); otherwise falls back to the trajectory_<name>.tum files.
    """
    if not os.path.isdir(run_dir):
        raise DataFileError(f"{run_dir}: run folder not found")
    csv_path = os.path.join(run_dir, "trajectories.csv")
    result: Dict[str, Trajectory] = {}
    if os.path.exists(csv_path):
        table = read_csv_table(csv_path, required=("time",))
        for name in TRAJECTORY_NAMES:
            columns = [f"{name}_{c}" for c in ("north", "east", "heading")]
            present = [c for c in columns if table.has(c)]
            if not present:
                continue
            if len(present) != 3:
                missing = [c for c in columns if not table.has(c)][0]
                raise DataFileError(f"{csv_path}: missing column '{missing}' "
                                    f"(the file has {','.join(present)})")
            result[name] = _trajectory_from_table(table, name, name + "_")
    else:
        for name in TRAJECTORY_NAMES:
            tum_path = os.path.join(run_dir, f"trajectory_{name}.tum")
            if os.path.exists(tum_path):
                result[name] = read_tum(tum_path, name)
    if not result and os.path.exists(os.path.join(run_dir, "map_rows.csv")):
        # A map folder alone (a joint run's joint_map/K): its rows' poses are its smoothed ones.
        smoothed = read_map_rows(run_dir)
        smoothed.name = "smoothed"
        result["smoothed"] = smoothed
    if not result:
        raise DataFileError(f"{run_dir}: no trajectories found (expected trajectories.csv, "
                            f"trajectory_{{dr,filter,best,smoothed}}.tum or map_rows.csv)")
    return result


def read_map_rows(folder: str) -> Trajectory:
    """A map folder's rows (map_rows.csv: a run's, or a joint run's joint_map/K) as a trajectory
    of their smoothed poses."""
    path = os.path.join(folder, "map_rows.csv")
    if not os.path.exists(path):
        raise DataFileError(f"{path}: not found (a run with the back-end writes it)")
    table = read_csv_table(path, required=("row", "time", "north", "east", "heading"))
    return _trajectory_from_table(table, "map")


def read_loops(path: str) -> Optional[CsvTable]:
    """loops.csv (row,time,matched_row,matched_time,correlation,n_above,...), None when absent."""
    if not os.path.exists(path):
        return None
    _check_readable(path)
    # The back-end may add non-numeric columns (e.g. a status word); keep those as text.
    try:
        with open(path, newline="", encoding="utf-8") as stream:
            header = next(csv.reader(stream), [])
            first = next(csv.reader(stream), None)
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise DataFileError(f"{path}: cannot read: {error}") from None
    text_columns = []
    if first is not None and len(first) == len(header):
        for name, value in zip(header, first):
            try:
                float(value)
            except ValueError:
                if name.strip() not in ("row", "time", "matched_row", "matched_time"):
                    text_columns.append(name.strip())
    table = read_csv_table(path, required=("row", "time", "matched_row", "matched_time"),
                           text_columns=text_columns)
    return table


#: revisits.csv (backend/README.md, "Outputs"): its columns, the words of its text columns.
REVISIT_COLUMNS = ("revisit", "first_row", "last_row", "old_first_row", "old_last_row",
                   "closures", "offset_rows", "along_offset_m", "along_std_m", "offset_source",
                   "roll_correlation", "curvature_rms_deg", "lane_offset_m", "constraints",
                   "in_graph", "rejected", "downweighted", "weight", "max_residual", "status",
                   "reason")
REVISIT_STATUSES = ("used", "downweighted", "rejected", "inconsistent", "unused")
REVISIT_OFFSET_SOURCES = ("located", "pass pair", "fallback")


@dataclass
class Revisits:
    """revisits.csv: the numeric columns (`table`) and the text ones, one entry per revisit."""

    table: CsvTable
    offset_source: List[str]
    status: List[str]
    reason: List[str]

    def __len__(self) -> int:
        return len(self.status)


def read_revisits(path: str) -> Optional[Revisits]:
    """revisits.csv of a run with the back-end, None when absent (older runs, no back-end)."""
    if not os.path.exists(path):
        return None
    text = ("offset_source", "status", "reason")
    table = read_csv_table(path, required=REVISIT_COLUMNS, text_columns=text)
    with open(path, newline="", encoding="utf-8") as stream:
        rows = list(csv.DictReader(line for line in stream
                                   if line.strip() and not line.lstrip().startswith("#")))
    words = {name: [str(r[name]).strip() for r in rows] for name in text}
    for name, allowed in (("status", REVISIT_STATUSES),
                          ("offset_source", REVISIT_OFFSET_SOURCES), ("reason", None)):
        for number, word in enumerate(words[name], start=1):
            if (allowed is not None and word not in allowed) or not word:
                expected = " | ".join(allowed) if allowed else "a reason"
                raise DataFileError(f"{path}: data row {number}, column '{name}': '{word}' is not "
                                    f"{expected}")
    for name in ("revisit", "first_row", "last_row", "offset_rows", "closures", "constraints"):
        bad = np.flatnonzero(~np.isfinite(table.get(name)))
        if bad.size:
            raise DataFileError(f"{path}: data row {bad[0] + 1}, column '{name}': not a number")
    return Revisits(table, words["offset_source"], words["status"], words["reason"])


def read_terrain_map(path: str) -> Optional[CsvTable]:
    """terrain_map.csv (cell_north,cell_east,center_north,center_east,bank,visits,first_row)."""
    if not os.path.exists(path):
        return None
    table = read_csv_table(path, required=("center_north", "center_east", "bank"))
    return table


#: Header names of a text DR file's columns (common/dr_io.h; case-insensitive, spaces and '-'
#: as '_', an optional unit as `_UNIT`, `[UNIT]` or `(UNIT)`), and the units each takes.
DR_COLUMN_ALIASES: Dict[str, tuple] = {
    "time": ("time", "t", "timestamp", "stamp", "gps_time"),
    "distance": ("distance", "distance_increment", "d", "dd", "ds", "dist", "delta_distance",
                 "distance_delta", "step"),
    "heading_increment": ("heading_increment", "dphi", "dheading", "d_heading", "dyaw",
                          "delta_heading", "heading_delta", "yaw_increment", "dpsi"),
    "roll": ("roll", "bank", "roll_angle"),
}
DR_COLUMN_UNITS: Dict[str, Dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3},
    "distance": {"m": 1.0},
    "heading_increment": {"rad": 1.0, "deg": math.pi / 180.0},
    "roll": {"rad": 1.0, "deg": math.pi / 180.0},
}
DR_ROLES = ("time", "distance", "heading_increment", "roll")


def _normalize_column(raw: str) -> str:
    out = ""
    for ch in raw.lower():
        if ch in " -\t_":
            if out and not out.endswith("_"):
                out += "_"
        else:
            out += ch
    return out.rstrip("_")


def dr_column(raw: str, path: str = "") -> Optional[tuple]:
    """(role, SI factor) of a DR header name, None for a column that is not one of the four."""
    text, unit = raw.strip(), None
    for open_, close in ("[]", "()"):
        start = text.find(open_)
        if start >= 0 and text.endswith(close):
            unit = _normalize_column(text[start + 1:-1])
            text = text[:start]
            break
    name = _normalize_column(text)
    role = next((r for r, names in DR_COLUMN_ALIASES.items() if name in names), None)
    if role is None and unit is None and "_" in name:
        base, suffix = name.rsplit("_", 1)
        role = next((r for r, names in DR_COLUMN_ALIASES.items() if base in names), None)
        unit = suffix if role else None
    if role is None:
        return None
    if unit is None:
        return role, 1.0
    if unit not in DR_COLUMN_UNITS[role]:
        raise DataFileError(f"{path}: column '{raw}': unit '{unit}' is not one of "
                            f"{', '.join(DR_COLUMN_UNITS[role])} ({role})")
    return role, DR_COLUMN_UNITS[role][unit]


def is_text_dr_file(path: str) -> bool:
    """The DR format from the content, as the program decides it: text when the first 4 KiB hold
    no NUL byte (row 0's zero distance is eight of them in a binary file) and at most 10 %
    other control bytes."""
    with open(path, "rb") as stream:
        sample = stream.read(4096)
    if not sample or b"\0" in sample:
        return False
    control = sum(1 for b in sample if (b < 0x20 and b not in b"\t\n\r\f\v") or b == 0x7F)
    return control * 10 <= len(sample)


def read_dr_file(path: str, columns: Optional[Sequence[str]] = None) -> np.ndarray:
    """Reads a DR file into an (n, 4) array: time, distance increment, heading increment, roll.

    The format is told from the content (is_text_dr_file): binary (little-endian float64, 4 per
    row) or text (comma, semicolon, tab or space separated) with a header line naming the
    columns (DR_COLUMN_ALIASES, units converted to SI; other columns ignored), or `columns`
    naming them in file order ("-" to skip one; a header line is then skipped), as the
    program's --columns.
    """
    given: Optional[List[Optional[tuple]]] = None
    if columns:
        given = []
        for name in columns:
            column = None if name.strip() in ("-", "skip") else dr_column(name, "--columns")
            if column is None and name.strip() not in ("-", "skip"):
                raise UsageError(f"--columns: unknown column name '{name}' (time, distance, "
                                 f"heading_increment, roll or an alias, '-' to skip)")
            given.append(column)
        roles = [c[0] for c in given if c]
        for role in DR_ROLES:
            if roles.count(role) != 1:
                raise UsageError(f"--columns {','.join(columns)}: needs one {role} column")
    _check_readable(path)
    if is_text_dr_file(path):
        rows: List[List[float]] = []
        columns: Optional[List[Optional[tuple]]] = None
        separator: Optional[str] = None
        with open(path, encoding="utf-8-sig", errors="replace") as stream:
            for line_number, line in enumerate(stream, start=1):
                text = line.strip()
                if not text or text.startswith("#"):
                    continue
                if separator is None:
                    separator = next((c for c in ",;\t" if c in text), None) or " "
                # Names may hold spaces in a tab-separated header; numbers never do: data
                # lines of a tab or space separated file split on any blanks.
                blank = separator == " " or (separator == "\t" and columns is not None)
                fields = [f.strip() for f in (text.split() if blank else text.split(separator))]
                if columns is None and given is not None:
                    columns = given
                    if not any(_is_number(f) for f in fields):
                        continue  # a header line: the given names win
                if columns is None:
                    if any(_is_number(f) for f in fields):
                        raise DataFileError(f"{path}: line {line_number}: no header line naming "
                                            f"the columns ({', '.join(DR_ROLES)})")
                    columns = [dr_column(f, path) for f in fields]
                    roles = [c[0] for c in columns if c]
                    for role in DR_ROLES:
                        if roles.count(role) != 1:
                            raise DataFileError(
                                f"{path}: line {line_number}: {'no' if not roles.count(role) else 'more than one'} "
                                f"{role} column (header: {','.join(fields)})")
                    continue
                if len(fields) != len(columns):
                    raise DataFileError(f"{path}: line {line_number}: expected {len(columns)} "
                                        f"columns, found {len(fields)}")
                values = [0.0] * 4
                for field_text, column in zip(fields, columns):
                    if column is None:
                        continue
                    try:
                        values[DR_ROLES.index(column[0])] = float(field_text) * column[1]
                    except ValueError:
                        raise DataFileError(f"{path}: line {line_number}: not a number: "
                                            f"'{field_text}' ({column[0]})") from None
                rows.append(values)
        data = np.asarray(rows, dtype=float).reshape(-1, 4)
    else:
        size = os.path.getsize(path)
        if size == 0 or size % 32:
            raise DataFileError(f"{path}: size {size} bytes is not a positive multiple of 32 "
                                f"(4 little-endian float64 per row)")
        data = np.fromfile(path, dtype="<f8").reshape(-1, 4)
    if data.shape[0] == 0:
        raise DataFileError(f"{path}: no data rows")
    bad = np.argwhere(~np.isfinite(data))
    if bad.size:
        raise DataFileError(f"{path}: row {bad[0][0]}: non-finite value in column {bad[0][1]}")
    return data


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def integrate_dr(dr: np.ndarray, initial_heading: Optional[float] = None,
                 name: str = "dr") -> Trajectory:
    """Integrates DR rows into a trajectory exactly as interfaces.md and the reference do.

    Row 0 sits at the origin with heading h0 (`initial_heading`, default row 0's heading column);
    for rows i >= 1: phi = wrap(h + dphi_i / 2); north += d_i cos(phi); east += d_i sin(phi);
    h = wrap(h + dphi_i). This is a check on the run's own DR output, not an estimator.
    """
    n = dr.shape[0]
    north = np.zeros(n)
    east = np.zeros(n)
    heading = np.zeros(n)
    h = float(dr[0, 2]) if initial_heading is None else float(initial_heading)
    h = _wrap_scalar(h)
    heading[0] = h
    x = y = 0.0
    distance = dr[:, 1].tolist()
    increment = dr[:, 2].tolist()
    for i in range(1, n):
        phi = _wrap_scalar(h + 0.5 * increment[i])
        x += distance[i] * math.cos(phi)
        y += distance[i] * math.sin(phi)
        h = _wrap_scalar(h + increment[i])
        north[i] = x
        east[i] = y
        heading[i] = h
    return Trajectory(name, dr[:, 0].copy(), north, east, heading, "")


def data_fraction_rows(n_rows: int, fraction: float) -> int:
    """Rows processed for a data fraction in (0, 1]: floor(n * fraction), at least 1."""
    if not 0.0 < fraction <= 1.0:
        raise UsageError(f"data fraction {fraction}: expected a value in (0, 1]")
    return max(1, int(math.floor(n_rows * fraction)))


def printable(text: str) -> str:
    """One printable line: control characters and undecodable bytes (surrogate escapes of a
    non-UTF-8 path) written as \\xNN, as the C++ program does."""
    out = []
    for ch in str(text):
        code = ord(ch)
        if 0xDC80 <= code <= 0xDCFF:  # a byte that was not UTF-8 (surrogateescape)
            out.append(f"\\x{code - 0xDC00:02X}")
        elif code < 0x20 or 0x7F <= code < 0xA0 or 0xD800 <= code <= 0xDFFF:
            out.append(f"\\x{code:02X}" if code < 0x100 else f"\\u{code:04X}")
        else:
            out.append(ch)
    return "".join(out)


def heading_noise_factor(summary: object, path: str) -> float:
    """The variance factor a run's back-end applied to its odometry's heading noise, from its
    parsed summary.json (`backend.heading_noise.factor_applied`; 1 where absent: the config's
    noise). DataFileError naming `path` where it is not a positive number."""
    try:
        value = float(summary.get("backend", {}).get("heading_noise", {})
                      .get("factor_applied", 1.0))
    except (ValueError, TypeError, AttributeError) as error:
        raise DataFileError(f"{path}: cannot read backend.heading_noise: {error}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise DataFileError(f"{path}: backend.heading_noise.factor_applied {value}: not a "
                            f"positive number")
    return value


def run_wheelslam(exe: str, args: Sequence[str]) -> None:
    """`exe ARGS --quiet`; a failure is a DataFileError naming the command and its error line."""
    try:
        done = subprocess.run([exe, *args, "--quiet"], capture_output=True, text=True)
    except OSError as error:
        raise DataFileError(f"{exe}: cannot run: {error.strerror or error}") from None
    if done.returncode != 0:
        raise DataFileError(f"wheelslam {' '.join(args)}: {done.stderr.strip()}")


def run_main(main: Callable[[Optional[Sequence[str]]], int],
             argv: Optional[Sequence[str]] = None) -> int:
    """Runs a script's main and maps errors to one line on stderr and an exit code."""
    program = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else "evaluation"
    try:
        return main(argv)
    except UsageError as error:
        print(f"{program}: error: {printable(error)}", file=sys.stderr)
        return EXIT_USAGE
    except DataFileError as error:
        print(f"{program}: error: {printable(error)}", file=sys.stderr)
        return EXIT_DATA
    except OSError as error:  # inputs are checked as DataFileError: this is an output path
        where = f"{error.filename}: " if error.filename else ""
        print(printable(f"{program}: error: {where}cannot write: {error.strerror or error}"),
              file=sys.stderr)
        return EXIT_USAGE
    except MemoryError:
        print(f"{program}: error: out of memory", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print(f"{program}: interrupted", file=sys.stderr)
        return EXIT_FAILURE


def write_text_atomic(path: str, text: str) -> None:
    """Writes a text file under a temporary name and renames it, so readers never see half."""
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    temporary = f"{path}.tmp{os.getpid()}"
    try:
        with open(temporary, "w", encoding="utf-8") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.remove(temporary)
        raise
