#!/usr/bin/env python3
"""The Python module `wheelslam` against `wheelslam run`: the same result files byte for byte
(the example script on a simulated drive, and Seq. 1 when ../shared/data has it), numpy arrays
equal to trajectories.csv, rows from numpy and row by row equal to the file run, the config as a
dict, and bad input raising ConfigError / DataError.

Usage: test_bindings.py WHEELSLAM_EXE SOURCE_DIR SHARED_DATA_DIR (PYTHONPATH holds the module).
"""
import filecmp
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import wheelslam

EXE, SOURCE, SHARED = sys.argv[1:4]
EXAMPLE = os.path.join(SOURCE, "python", "example_seq1.py")
RESULT_FILES = ["trajectory_dr.tum", "trajectory_filter.tum", "trajectory_best.tum",
                "trajectory_smoothed.tum", "trajectories.csv", "loops.csv",
                "loop_constraints.csv", "revisits.csv", "terrain_map.csv"]


def run_program(config, output, *sets):
    args = [EXE, "run", "--config", config, "--output", output, "--quiet"]
    for s in sets:
        args += ["--set", s]
    subprocess.run(args, check=True)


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

    def assert_same_files(self, a, b):
        for name in RESULT_FILES:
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
        result = wheelslam.run(wheelslam.Options(config))
        result.write(os.path.join(self.dir, "seq1_py"))
        self.assert_same_files(os.path.join(self.dir, "seq1_run"), os.path.join(self.dir, "seq1_py"))
        self.assertEqual(len(result.filter), 5848)

    def test_arrays_equal_the_csv(self):
        result = wheelslam.run(wheelslam.Options(self.config, set=self.sets))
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

    def test_rows_from_numpy_and_row_by_row(self):
        options = wheelslam.Options(self.config, set=self.sets)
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
        options = wheelslam.Options(self.config, set=["frontend.particles=7", "backend.enabled=false"])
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

    def test_bad_input(self):
        with self.assertRaisesRegex(wheelslam.ConfigError, "frontend.no_such_key"):
            wheelslam.Options(self.config, set=["frontend.no_such_key=1"])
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
