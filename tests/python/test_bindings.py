#!/usr/bin/env python3
"""The Python module `wheelslam` against `wheelslam run`: the same result files byte for byte
(the example script on a simulated drive, and Seq. 1 when ../shared/data has it), numpy arrays
equal to trajectories.csv, rows from numpy and row by row equal to the file run, the config as a
dict, and bad input raising ConfigError / DataError.

Usage: test_bindings.py WHEELSLAM_EXE SOURCE_DIR SHARED_DATA_DIR (PYTHONPATH holds the module).
"""
import filecmp
import inspect
import math
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest
import warnings

import numpy as np

import wheelslam

EXE, SOURCE, SHARED = sys.argv[1:4]
EXAMPLE = os.path.join(SOURCE, "python", "example_seq1.py")
RESULT_FILES = ["trajectory_dr.tum", "trajectory_filter.tum", "trajectory_best.tum",
                "trajectory_smoothed.tum", "trajectories.csv", "loops.csv",
                "loop_constraints.csv", "revisits.csv", "terrain_map.csv",
                "config_effective.yaml"]
GEO_FILES = ["trajectories.kml", "trajectories.geojson", "terrain_map.geojson"]


def run_program(config, output, *sets, check=True):
    args = [EXE, "run", "--config", config, "--output", output, "--quiet"]
    for s in sets:
        args += ["--set", s]
    return subprocess.run(args, check=check, stderr=subprocess.PIPE, text=True)


class BindingsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="wheelslam_python_")
        cls.dir = cls.tmp.name
        subprocess.run([EXE, "simulate", "--scenario", "default", "--set", "plan.laps=2",
                        "--seed", "5", "--output", os.path.join(cls.dir, "sim")], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        cls.dr = os.path.join(cls.dir, "sim", "dr.bin")
        cls.sets = [f"input.path={cls.dr}", "frontend.particles=40"]
        cls.config = os.path.join(SOURCE, "config", "default.yaml")
        run_program(cls.config, os.path.join(cls.dir, "run"), *cls.sets)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def assert_same_files(self, a, b, names=RESULT_FILES):
        for name in names:
            self.assertTrue(filecmp.cmp(os.path.join(a, name), os.path.join(b, name), shallow=False),
                            f"{name} differs between {a} and {b}")

    def test_example_script_writes_the_files_of_wheelslam_run(self):
        out = os.path.join(self.dir, "example")
        subprocess.run([sys.executable, EXAMPLE, self.config, out, *self.sets], check=True,
                       stdout=subprocess.DEVNULL)
        self.assert_same_files(os.path.join(self.dir, "run"), out)

    def test_seq1(self):
        if not os.path.exists(os.path.join(SHARED, "wheelslam-seq1", "wheel-ins_DR.bin")):
            self.skipTest(f"Seq. 1 absent from {SHARED}")
        config = os.path.join(SOURCE, "config", "seq1.yaml")
        run_program(config, os.path.join(self.dir, "seq1_run"))
        result = wheelslam.run(wheelslam.Options(pathlib.Path(config)))
        result.write(pathlib.Path(self.dir, "seq1_py"))
        self.assert_same_files(os.path.join(self.dir, "seq1_run"), os.path.join(self.dir, "seq1_py"))
        self.assertEqual(len(result.filter), 5848)

    def test_arrays_equal_the_csv(self):
        result = wheelslam.run(wheelslam.Options(self.config, self.sets))
        csv = np.genfromtxt(os.path.join(self.dir, "run", "trajectories.csv"), delimiter=",",
                            names=True)
        for name, prefix in [("dead_reckoning", "dr"), ("filter", "filter"), ("best", "best"),
                             ("smoothed", "smoothed")]:
            t = getattr(result, name)
            self.assertEqual(t.shape, (len(csv), 4))
            np.testing.assert_allclose(t[:, 0], csv["time"], atol=5e-7, rtol=0)
            np.testing.assert_allclose(t[:, 1], csv[f"{prefix}_north"], atol=1e-9, rtol=0)
            np.testing.assert_allclose(t[:, 2], csv[f"{prefix}_east"], atol=1e-9, rtol=0)
            np.testing.assert_allclose(t[:, 3], csv[f"{prefix}_heading"], atol=1e-12, rtol=0)
        loops = np.genfromtxt(os.path.join(self.dir, "run", "loops.csv"), delimiter=",",
                              names=True, dtype=None, encoding="utf-8")
        np.testing.assert_array_equal(result.closures["row"], loops["row"])
        np.testing.assert_array_equal(result.closures["matched_row"], loops["matched_row"])
        self.assertEqual(list(result.closures["status"]), list(loops["status"]))
        self.assertGreater(len(loops), 10)
        terrain = result.terrain
        self.assertEqual(len(terrain["bank"]), len(np.genfromtxt(
            os.path.join(self.dir, "run", "terrain_map.csv"), delimiter=",", skip_header=1)))

    def test_a_prior_map_as_the_program_takes_it(self):
        # The simulated drive's run folder is a map; the same drive localized in it from Python
        # (input.prior_maps, input.initial_pose as overrides) writes the program's files.
        prior = {"input.prior_maps": [os.path.join(self.dir, "run")],
                 "input.initial_pose": {"north_std_m": 1.0, "east_std_m": 1.0,
                                        "heading_std_deg": 2.0}}
        sets = self.sets + [f"input.prior_maps=[{os.path.join(self.dir, 'run')}]",
                            "input.initial_pose.north_std_m=1", "input.initial_pose.east_std_m=1",
                            "input.initial_pose.heading_std_deg=2"]
        out = os.path.join(self.dir, "in_map_program")
        run_program(self.config, out, *sets)
        options = wheelslam.Options(self.config, dict(prior, **dict(s.split("=", 1)
                                                                    for s in self.sets)))
        result = wheelslam.run(options)
        result.write(os.path.join(self.dir, "in_map_python"))
        self.assert_same_files(out, os.path.join(self.dir, "in_map_python"),
                               [n for n in RESULT_FILES if n != "config_effective.yaml"])
        self.assertLess(int(np.min(result.closures["matched_row"])), 0)  # against the map
        # ... and jointly (input.joint_prior_maps): the new map the same too.
        run_program(self.config, out + "_joint", *sets, "input.joint_prior_maps=true")
        joint = wheelslam.run(wheelslam.Options(self.config, dict(
            prior, **{"input.joint_prior_maps": True}, **dict(s.split("=", 1) for s in self.sets))))
        joint.write(os.path.join(self.dir, "joint_python"))
        self.assertEqual(len(joint.joint_map), 1)
        new_map = np.genfromtxt(os.path.join(out + "_joint", "joint_map", "1", "map_rows.csv"),
                                delimiter=",", skip_header=1)
        np.testing.assert_allclose(joint.joint_map[0].north, new_map[:, 5], atol=1e-9)
        self.assertEqual(len(result.joint_map), 0)
        new_map = [os.path.join("joint_map", "1", name)
                   for name in ("map_rows.csv", "loops.csv", "config_effective.yaml")]
        self.assert_same_files(out + "_joint", os.path.join(self.dir, "joint_python"),
                               [n for n in RESULT_FILES if n != "config_effective.yaml"] + new_map)

    def test_rows_from_numpy_and_row_by_row(self):
        options = wheelslam.Options(self.config, self.sets)
        rows = wheelslam.read_dr(self.dr)
        self.assertEqual(rows.shape[1], 4)
        from_file = wheelslam.run(options)
        from_array = wheelslam.run(options, rows)
        pipeline = wheelslam.Pipeline(options)
        live = []
        for r in rows:
            pipeline.add_row(*r)
            live.append(pipeline.smoothed_pose)
        streamed = pipeline.finish()
        for name in ("dead_reckoning", "filter", "best", "smoothed"):
            np.testing.assert_array_equal(getattr(from_array, name), getattr(from_file, name))
            np.testing.assert_array_equal(getattr(streamed, name), getattr(from_file, name))
        self.assertEqual(live[0], tuple(from_file.dead_reckoning[0, 1:]))
        self.assertEqual(pipeline.rows, len(rows))

    def test_config_as_dict(self):
        options = wheelslam.Options(self.config, {"frontend": {"particles": 7}, "backend.enabled": False})
        config = options.config
        self.assertEqual(config["frontend"]["particles"], 7)
        self.assertIs(config["backend"]["enabled"], False)
        self.assertEqual(config["frontend"]["map"]["cell_size_m"], 1.5)
        self.assertIn("particles: 7", options.yaml)
        self.assertEqual(options.rows_to_process(1000), 1000)
        result = wheelslam.run(options, wheelslam.read_dr(self.dr)[:300])
        self.assertIsNone(result.smoothed)
        self.assertEqual(result.filter.shape, (300, 4))
        self.assertEqual(result.counts["rows"], 300)

    def test_paths_dict_overrides_signatures_docstrings_and_version(self):
        by_dict = wheelslam.Options(pathlib.Path(self.config),
                                    {"input.path": pathlib.Path(self.dr), "frontend.particles": 40})
        self.assertEqual(by_dict.yaml, wheelslam.Options(self.config, self.sets).yaml)
        self.assertEqual(by_dict.input_path, pathlib.Path(self.dr))
        with self.assertWarns(DeprecationWarning):
            old = wheelslam.Options(self.config, set=self.sets)
        self.assertEqual(old.yaml, by_dict.yaml)
        with self.assertRaises(TypeError):
            wheelslam.Options(42)
        with self.assertRaises(TypeError):
            wheelslam.Options(self.config, "frontend.particles=3")
        # Every key's default without a config file, as `wheelslam run` without --config.
        self.assertEqual(wheelslam.Options().config["frontend"]["particles"], 100)
        self.assertEqual(list(inspect.signature(wheelslam.Options).parameters),
                         ["config", "overrides", "set"])
        self.assertEqual(list(inspect.signature(wheelslam.run).parameters), ["options", "rows"])
        for cls in (wheelslam.Options, wheelslam.Result, wheelslam.Trajectory, wheelslam.Pipeline):
            self.assertTrue(cls.__doc__, cls)
            for name, member in vars(cls).items():
                if not name.startswith("_") and (callable(member) or isinstance(member, property)):
                    self.assertTrue(inspect.getdoc(member), f"{cls.__name__}.{name}")
        version = subprocess.run([EXE, "--version"], stdout=subprocess.PIPE, text=True).stdout
        self.assertRegex(wheelslam.__version__, r"^\d+\.\d+\.\d+$")
        self.assertIn(wheelslam.__version__, version.splitlines()[0])
        package = pathlib.Path(wheelslam.__file__).parent
        for stub in ("_core.pyi", "py.typed"):
            self.assertTrue((package / stub).exists(), stub)

    def test_trajectories_by_name_in_both_frames(self):
        result = wheelslam.run(wheelslam.Options(self.config, self.sets))
        t = result.smoothed
        np.testing.assert_array_equal(t.x, t.east)
        np.testing.assert_array_equal(t.y, t.north)
        wrapped = np.mod(0.5 * math.pi - t.heading + math.pi, 2 * math.pi) - math.pi
        np.testing.assert_allclose(t.yaw, wrapped, atol=1e-15, rtol=0)
        self.assertEqual(t.records.dtype.names, ("time", "north", "east", "heading"))
        self.assertEqual(t.enu().dtype.names, ("time", "x", "y", "yaw"))
        # The ENU view is the TUM file's: x, y and the yaw of its quaternion.
        tum = np.loadtxt(os.path.join(self.dir, "run", "trajectory_smoothed.tum"))
        np.testing.assert_allclose(t.x, tum[:, 1], atol=1e-9, rtol=0)
        np.testing.assert_allclose(t.y, tum[:, 2], atol=1e-9, rtol=0)
        yaw = 2.0 * np.arctan2(tum[:, 6], tum[:, 7])
        np.testing.assert_allclose(np.mod(t.yaw - yaw + math.pi, 2 * math.pi) - math.pi, 0.0,
                                   atol=1e-9)
        self.assertEqual(result.closures.row.tolist(), result.closures["row"].tolist())
        self.assertEqual(result.terrain.dtype.names[:2], ("cell_north", "cell_east"))

    def test_write_with_an_origin_and_the_folder_rules_of_the_program(self):
        origin = ["input.origin.latitude_deg=30.528", "input.origin.longitude_deg=114.357"]
        run_program(self.config, os.path.join(self.dir, "geo_run"), *self.sets, *origin)
        options = wheelslam.Options(self.config, {
            "input.path": self.dr, "frontend.particles": 40,
            "input": {"origin": {"latitude_deg": 30.528, "longitude_deg": 114.357}}})
        result = wheelslam.run(options)
        folder = result.write(pathlib.Path(self.dir, "geo_py"))
        self.assertIsInstance(folder, pathlib.Path)
        self.assert_same_files(os.path.join(self.dir, "geo_run"), str(folder),
                               RESULT_FILES + GEO_FILES)
        # The program's output folder is replaced by Python's and back, summary.json kept.
        result.write(os.path.join(self.dir, "geo_run"))
        self.assertTrue(os.path.exists(os.path.join(self.dir, "geo_run", "summary.json")))
        self.assertEqual(run_program(self.config, str(folder), *self.sets).returncode, 0)
        import json
        with open(os.path.join(self.dir, "geo_run", "summary.json")) as stream:
            summary = json.load(stream)
        self.assertEqual(summary["provenance"]["input"], self.dr)
        self.assertEqual(summary["counts"]["rows"], len(result.filter))
        # Any other folder is refused, as by `wheelslam run`, and left as it was.
        other = os.path.join(self.dir, "mine")
        os.makedirs(other)
        pathlib.Path(other, "notes.txt").write_text("keep")
        with self.assertRaisesRegex(wheelslam.ConfigError, "notes.txt|not a previous|summary"):
            result.write(other)
        self.assertEqual(os.listdir(other), ["notes.txt"])
        self.assertNotEqual(run_program(self.config, other, *self.sets, check=False).returncode, 0)

    def test_ctrl_c_interrupts_a_run(self):
        # A long straight drive: 1000 particles x 30000 rows on one thread, about 2.6 s.
        n = 30000
        rows = np.zeros((n, 4))
        rows[:, 0] = np.arange(n) * 0.1
        rows[1:, 1] = 0.5
        rows[:, 3] = 0.01 * np.sin(np.arange(n) / 17.0)
        options = wheelslam.Options(self.config, {"frontend.particles": 1000,
                                                  "frontend.threads": 1,
                                                  "backend.enabled": False})
        start = time.monotonic()
        wheelslam.run(options, rows)
        full = time.monotonic() - start
        timer = threading.Timer(0.2, lambda: os.kill(os.getpid(), signal.SIGINT))
        start = time.monotonic()
        timer.start()
        with self.assertRaises(KeyboardInterrupt):
            wheelslam.run(options, rows)
        interrupted = time.monotonic() - start
        timer.join()
        self.assertGreater(full, 1.0)
        self.assertLess(interrupted, 0.2 + 0.25 * full, f"full run {full:.2f} s")

    def test_bad_input(self):
        with self.assertRaisesRegex(wheelslam.ConfigError, "frontend.no_such_key"):
            wheelslam.Options(self.config, {"frontend.no_such_key": 1})
        with self.assertRaisesRegex(wheelslam.ConfigError, "particles"):
            wheelslam.Options.from_yaml("frontend:\n  particles: -3\n")
        options = wheelslam.Options.from_yaml("frontend:\n  particles: 5\n")
        with self.assertRaisesRegex(wheelslam.DataError, r"\(N, 4\)"):
            wheelslam.run(options, np.zeros((10, 3)))
        rows = wheelslam.read_dr(self.dr)[:100].copy()
        rows[50, 0] = rows[49, 0] - 1.0
        with self.assertRaisesRegex(wheelslam.DataError, "row 50: time goes backwards"):
            wheelslam.run(options, rows)
        with self.assertRaisesRegex(wheelslam.ConfigError, "input.path"):
            wheelslam.run(options)
        with self.assertRaisesRegex(wheelslam.DataError, "cannot open"):
            wheelslam.read_dr(os.path.join(self.dir, "missing.bin"))


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
