"""wheelslam: Wheel-SLAM with one wheel-mounted IMU, from Python.

The C++ pipeline of ``wheelslam run`` (the Wheel-SLAM particle filter and the pose-graph
back-end) on a DR file or a numpy array, with the same config keys and the same output folder::

    import pathlib, wheelslam
    options = wheelslam.Options(pathlib.Path("config/seq1.yaml"), {"frontend.particles": 200})
    result = wheelslam.run(options)            # Ctrl-C interrupts it (KeyboardInterrupt)
    result.filter.north, result.filter.x       # north/east/heading and the ENU view by name
    result.write("runs/seq1_python")           # the files of `wheelslam run`, byte for byte

Frames: a :class:`Trajectory` holds north/east/heading (heading clockwise from north, as
trajectories.csv) and offers the ENU view of the TUM files as ``x`` (east), ``y`` (north) and
``yaw`` (counter-clockwise from east = pi/2 - heading).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import pathlib
import warnings
from typing import Any, Dict, Iterable, Iterator, List, Mapping, Optional, Tuple, Union

import numpy as np

from . import _core
from ._core import ConfigError, DataError

ConfigError.__module__ = DataError.__module__ = "wheelslam"
__version__: str = _core.__version__
__all__ = ["Options", "Result", "Trajectory", "Pipeline", "run", "read_dr", "ConfigError",
           "DataError", "__version__"]

PathLike = Union[str, "os.PathLike[str]"]
#: Config overrides: a mapping of dotted keys (or nested mappings) to values, or KEY=VALUE
#: strings as ``wheelslam run --set`` takes them.
Overrides = Union[Mapping[str, Any], Iterable[str], None]

#: The fields of :attr:`Trajectory.records`.
TRAJECTORY_DTYPE = np.dtype([("time", "f8"), ("north", "f8"), ("east", "f8"), ("heading", "f8")])
#: The fields of :meth:`Trajectory.enu`.
ENU_DTYPE = np.dtype([("time", "f8"), ("x", "f8"), ("y", "f8"), ("yaw", "f8")])


def _yaml_value(value: Any) -> str:
    """A Python value as the YAML scalar (or flow sequence) of a --set assignment."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return ""
    if isinstance(value, (int, float, np.integer, np.floating)):
        return repr(float(value)) if isinstance(value, (float, np.floating)) else str(int(value))
    if isinstance(value, os.PathLike):  # a path object: relative to the current folder
        value = os.path.abspath(os.fspath(value))
    if isinstance(value, str):
        return json.dumps(value)  # a double-quoted YAML scalar: spaces, ':' and '#' stay text
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_yaml_value(v) for v in value) + "]"
    raise TypeError(f"override value {value!r}: expected bool, int, float, str, a path or a list")


def _flatten(mapping: Mapping[str, Any], prefix: str = "") -> Iterator[Tuple[str, Any]]:
    for key, value in mapping.items():
        if not isinstance(key, str):
            raise TypeError(f"override key {key!r}: expected a str")
        if isinstance(value, Mapping):
            yield from _flatten(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def _assignments(overrides: Overrides) -> list:
    """KEY=VALUE strings, in order, from a mapping or from strings."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [f"{key}={_yaml_value(value)}" for key, value in _flatten(overrides)]
    if isinstance(overrides, (str, bytes)):
        raise TypeError("overrides: expected a mapping or a list of KEY=VALUE strings, got a "
                        "single string")
    out = []
    for item in overrides:
        if not isinstance(item, str):
            raise TypeError(f"override {item!r}: expected a KEY=VALUE str")
        out.append(item)
    return out


def _fspath(path: PathLike, what: str) -> str:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{what}: expected a str or os.PathLike, got {type(path).__name__}")
    path = os.fspath(path)
    if not isinstance(path, str):
        raise TypeError(f"{what}: expected a text path, got bytes")
    return path


class Options:
    """The options of a run: a config file and overrides, as ``wheelslam run --config FILE
    --set KEY=VALUE``.

    Args:
        config: the YAML config file (str or path); None for every key's default (as
            ``wheelslam run`` without ``--config``).
        overrides: ``{"frontend.particles": 200, "input": {"spacing": "resample"}}`` (values
            typed as in YAML; nested mappings read as dotted keys; a path object is relative
            to the current folder, a relative str path to the config file's folder as with
            ``--set``) or ``["KEY=VALUE", ...]``; applied after the file, in order.
        set: the same as ``overrides`` (deprecated: the name shadows the builtin).

    Raises:
        ConfigError: an unknown key, a value out of range, malformed YAML (the program's
            one-line message naming the file and key).
    """

    __slots__ = ("_core",)

    def __init__(self, config: Optional[PathLike] = None, overrides: Overrides = None, *,
                 set: Optional[Iterable[str]] = None) -> None:  # noqa: A002
        if set is not None:
            warnings.warn("Options(set=...) is deprecated: pass overrides (a dict or a list of "
                          "KEY=VALUE)", DeprecationWarning, stacklevel=2)
            if overrides is not None:
                raise TypeError("Options: give overrides or set, not both")
            overrides = set
        assignments = _assignments(overrides)
        if config is None:
            self._core = _core.Options.from_yaml("", assignments)
        else:
            self._core = _core.Options(_fspath(config, "config"), assignments)

    @classmethod
    def from_yaml(cls, yaml: str, overrides: Overrides = None) -> "Options":
        """Options from YAML text instead of a file (relative paths: the current folder)."""
        self = cls.__new__(cls)
        self._core = _core.Options.from_yaml(yaml, _assignments(overrides))
        return self

    @property
    def config(self) -> Dict[str, Any]:
        """The effective config (defaults and overrides applied) as a nested dict."""
        return self._core.config

    @property
    def yaml(self) -> str:
        """The effective config as YAML: what ``config_effective.yaml`` holds."""
        return self._core.yaml

    @property
    def input_path(self) -> Optional[pathlib.Path]:
        """``input.path`` resolved against the config file's folder; None when unset."""
        path = self._core.input_path
        return pathlib.Path(path) if path else None

    def rows_to_process(self, rows_in_file: int) -> int:
        """The rows a run processes of a file of ``rows_in_file`` rows (``input.data_fraction``,
        then ``input.max_rows``)."""
        return self._core.rows_to_process(rows_in_file)

    def __repr__(self) -> str:
        return f"wheelslam.Options(input_path={self.input_path!r})"


class Trajectory:
    """One pose per processed row, in both frames by name.

    North/east/heading (trajectories.csv's frame): :attr:`time` [s], :attr:`north`,
    :attr:`east` [m], :attr:`heading` [rad, clockwise from north]. ENU (the TUM files' frame):
    :attr:`x` (east), :attr:`y` (north) [m], :attr:`yaw` [rad, counter-clockwise from east,
    pi/2 - heading wrapped to [-pi, pi]]. Indexing and ``numpy.asarray`` give the (N, 4) array
    ``time, north, east, heading``; :attr:`records` and :meth:`enu` structured arrays.
    """

    __slots__ = ("_array",)

    def __init__(self, array: np.ndarray) -> None:
        array = np.asarray(array, dtype=float)
        if array.ndim != 2 or array.shape[1] != 4:
            raise ValueError(f"Trajectory: expected an (N, 4) array, got shape {array.shape}")
        array.flags.writeable = False
        self._array = array

    @property
    def time(self) -> np.ndarray:
        """Time of each row [s]."""
        return self._array[:, 0]

    @property
    def north(self) -> np.ndarray:
        """North of the start point [m]."""
        return self._array[:, 1]

    @property
    def east(self) -> np.ndarray:
        """East of the start point [m]."""
        return self._array[:, 2]

    @property
    def heading(self) -> np.ndarray:
        """Heading [rad], clockwise from north (towards east), in [-pi, pi]."""
        return self._array[:, 3]

    @property
    def x(self) -> np.ndarray:
        """ENU x = east [m]."""
        return self._array[:, 2]

    @property
    def y(self) -> np.ndarray:
        """ENU y = north [m]."""
        return self._array[:, 1]

    @property
    def yaw(self) -> np.ndarray:
        """ENU yaw [rad], counter-clockwise from east: pi/2 - heading, wrapped to [-pi, pi]."""
        return np.mod(0.5 * math.pi - self._array[:, 3] + math.pi, 2.0 * math.pi) - math.pi

    @property
    def records(self) -> np.ndarray:
        """A structured array with fields time, north, east, heading (TRAJECTORY_DTYPE)."""
        out = np.empty(len(self), dtype=TRAJECTORY_DTYPE)
        for i, name in enumerate(TRAJECTORY_DTYPE.names):
            out[name] = self._array[:, i]
        return out

    def enu(self) -> np.ndarray:
        """A structured array with fields time, x, y, yaw (ENU_DTYPE), as the TUM files."""
        out = np.empty(len(self), dtype=ENU_DTYPE)
        out["time"], out["x"], out["y"], out["yaw"] = self.time, self.x, self.y, self.yaw
        return out

    @property
    def shape(self) -> Tuple[int, int]:
        """(N, 4)."""
        return self._array.shape

    def __len__(self) -> int:
        return self._array.shape[0]

    def __getitem__(self, index: Any) -> Any:
        return self._array[index]

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        return self._array if dtype is None else self._array.astype(dtype)

    def __repr__(self) -> str:
        return f"wheelslam.Trajectory({len(self)} poses, time, north, east, heading / x, y, yaw)"


def _records(columns: Mapping[str, Any]) -> np.recarray:
    """A dict of equal-length columns as a numpy record array (names kept, ``r.row`` or
    ``r["row"]``)."""
    arrays = [np.asarray(v) for v in columns.values()]
    if not arrays:
        return np.rec.array(np.empty(0, dtype=[]))
    return np.rec.fromarrays(arrays, names=list(columns.keys()))


def _sha256(path: str) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


class Result:
    """A finished run: the trajectories, the closures, the terrain map and the counts.

    Made by :func:`run` or :meth:`Pipeline.finish`; :meth:`write` writes the output folder of
    ``wheelslam run``.
    """

    __slots__ = ("_core", "_input")

    def __init__(self, core: Any, input_path: Optional[str] = None) -> None:
        self._core = core
        self._input = input_path

    @property
    def dead_reckoning(self) -> Trajectory:
        """The DR rows integrated (the Wheel-INS baseline)."""
        return Trajectory(self._core.dead_reckoning)

    @property
    def filter(self) -> Trajectory:
        """The particles' weighted mean, row by row."""
        return Trajectory(self._core.filter)

    @property
    def best(self) -> Trajectory:
        """The final best particle's whole lineage."""
        return Trajectory(self._core.best)

    @property
    def smoothed(self) -> Optional[Trajectory]:
        """The pose graph's solution; None with ``backend.enabled: false``."""
        array = self._core.smoothed
        return None if array is None else Trajectory(array)

    @property
    def joint_map(self) -> List[Trajectory]:
        """With ``input.joint_prior_maps``: each prior map's drive with its poses from the joint
        solve, in the order given (``write()`` puts them in joint_map/1, 2, ...); else empty."""
        return [Trajectory(array) for array in self._core.joint_map]

    @property
    def closures(self) -> np.recarray:
        """The closures of the best lineage, a record array named as loops.csv's columns
        (``row, time, matched_row, matched_time, correlation, n_above`` and, with the back-end,
        ``revisit, weight, rejected, status``)."""
        return _records(self._core.closures)

    @property
    def terrain(self) -> np.recarray:
        """The best particle's terrain map, a record array named as terrain_map.csv's columns
        (``cell_north, cell_east, center_north, center_east, bank, visits, first_row``)."""
        return _records(self._core.terrain)

    @property
    def counts(self) -> Dict[str, Any]:
        """Rows, resamplings, evaluations, accepted closures, final Neff, best particle and,
        with the back-end, optimisations and loop constraints."""
        return self._core.counts

    def summary(self) -> Dict[str, Any]:
        """The summary.json that :meth:`write` puts in the folder: the effective config, the
        counts and the input (path, SHA-256) as the program's records them (no timings)."""
        counts = dict(self.counts)
        options = self._core.options
        summary: Dict[str, Any] = {
            "command": "run",  # the output folder's kind, as the program's
            "written_by": "wheelslam Python module",
            "version": __version__,
            "config": options.config,
            "counts": counts,
            "final_neff": counts.get("final_neff"),
            "seed": options.config.get("frontend", {}).get("seed"),
            "input": {"path": self._input or "rows", "rows_processed": counts.get("rows")},
        }
        if self._input:
            summary["provenance"] = {"version": __version__, "input": self._input,
                                     "input_sha256": _sha256(self._input)}
        return summary

    def write(self, directory: PathLike) -> pathlib.Path:
        """Writes the output folder of ``wheelslam run`` into ``directory``: the TUM files,
        trajectories.csv, loops.csv, terrain_map.csv, the back-end's files, with
        ``input.origin`` trajectories.kml and the GeoJSON files, config_effective.yaml and
        :meth:`summary` as summary.json; byte-identical to the program's except summary.json.

        The folder is replaced as a whole or not at all, under the program's rule: an existing
        folder must be empty or hold a previous output of a run (the program's or this module's),
        else ConfigError.
        Returns the folder as a path.
        """
        path = _fspath(directory, "directory")
        self._core.write(path, json.dumps(self.summary(), indent=2, sort_keys=True) + "\n")
        return pathlib.Path(path)

    def __repr__(self) -> str:
        return f"wheelslam.Result({self.counts.get('rows')} rows)"


def run(options: Options, rows: Optional[np.ndarray] = None) -> Result:
    """Runs the pipeline as ``wheelslam run`` does.

    Args:
        options: the run's :class:`Options`.
        rows: an (N, 4) float array (time [s], distance increment [m], heading increment [rad],
            roll [rad]), or None for the config's ``input.path`` (``input.data_fraction`` and
            ``input.max_rows`` apply as in ``wheelslam run``).

    Raises:
        DataError: invalid rows or an unreadable DR file (naming the row).
        ConfigError: no rows and no ``input.path``.
        KeyboardInterrupt: Ctrl-C during the run (checked every 64 rows).
    """
    if not isinstance(options, Options):
        raise TypeError(f"options: expected wheelslam.Options, got {type(options).__name__}")
    core = _core.run(options._core, rows)
    return Result(core, None if rows is not None else options._core.input_path)


def read_dr(path: PathLike) -> np.ndarray:
    """A DR file (binary or text, told apart by content) as an (N, 4) array: time,
    distance increment, heading increment, roll; validated (DataError naming the row)."""
    return _core.read_dr(_fspath(path, "path"))


class Pipeline:
    """Rows as they arrive: :meth:`add_row` / :meth:`add_rows`, the live poses, then
    :meth:`finish`. ``input.data_fraction`` and ``input.max_rows`` are the caller's."""

    __slots__ = ("_core",)

    def __init__(self, options: Options) -> None:
        if not isinstance(options, Options):
            raise TypeError(f"options: expected wheelslam.Options, got {type(options).__name__}")
        self._core = _core.Pipeline(options._core)

    def add_row(self, time: float, distance: float, heading_increment: float,
                roll: float) -> None:
        """Processes one row (time [s], distance increment [m], heading increment [rad],
        roll [rad]); DataError when it breaks the DR file's rules."""
        self._core.add_row(time, distance, heading_increment, roll)

    def add_rows(self, rows: np.ndarray) -> None:
        """Processes an (N, 4) array of rows."""
        self._core.add_rows(rows)

    @property
    def rows(self) -> int:
        """Rows processed so far."""
        return self._core.rows

    @property
    def filter_pose(self) -> Tuple[float, float, float]:
        """The filter's pose of the newest row: (north, east, heading)."""
        return self._core.filter_pose

    @property
    def best_pose(self) -> Tuple[float, float, float]:
        """The current best particle's pose: (north, east, heading)."""
        return self._core.best_pose

    @property
    def smoothed_pose(self) -> Tuple[float, float, float]:
        """The back-end's estimate of the newest row (the DR without it): (north, east,
        heading)."""
        return self._core.smoothed_pose

    @property
    def dead_reckoning_pose(self) -> Tuple[float, float, float]:
        """The dead reckoning of the newest row: (north, east, heading)."""
        return self._core.dead_reckoning_pose

    def finish(self) -> Result:
        """The final solve; the :class:`Result`. The pipeline takes no rows after it."""
        return Result(self._core.finish())
