#!/usr/bin/python3
"""Localization in a prior map end to end (a simulated drive in the map of an earlier drive of
the same world, judged against the truth by evaluate.py), and seq1_halves.py's pieces: the second
half as a DR file of its own, and the distance of a trajectory's poses to a reference's."""

import json
import math
import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np

import support  # noqa: F401  (sets sys.path to evaluation/)
from support import trajectory, wio

import prior_map_study
import seq1_halves

CONFIG = os.path.join(support.SOURCE_DIR, "config", "default.yaml")


class PriorMapRunTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="wheelslam_prior_map_")

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def wheelslam(self, *args):
        done = subprocess.run([support.EXE, *args, "--quiet"], capture_output=True, text=True)
        self.assertEqual(done.returncode, 0, done.stderr)

    def evaluate(self, sim, run):
        out = os.path.join(self.dir, "eval_" + os.path.basename(run))
        done = subprocess.run([support.PYTHON, os.path.join(support.SOURCE_DIR, "evaluation",
                                                            "evaluate.py"),
                               "--gt", os.path.join(sim, "ground_truth.csv"), "--run", run,
                               "--no-plots", "--output", out], capture_output=True, text=True)
        self.assertEqual(done.returncode, 0, done.stderr)
        with open(os.path.join(out, "metrics.json"), encoding="utf-8") as f:
            return json.load(f)

    def test_a_later_drive_in_the_map_beats_the_same_drive_alone(self):
        if not os.access(support.EXE, os.X_OK):
            self.skipTest(f"{support.EXE} not built")
        # One world (the terrain seed pinned), two drives with their own errors and lanes.
        path = lambda name: os.path.join(self.dir, name)  # noqa: E731
        for seed, name in ((1, "sim1"), (2, "sim2")):
            self.wheelslam("simulate", "--scenario", "default", "--seed", str(seed),
                           "--set", "terrain.seed=77", "--output", path(name))
        self.wheelslam("run", "--config", CONFIG, "--input", path("sim1/dr.bin"),
                       "--output", path("map"))
        self.wheelslam("run", "--config", CONFIG, "--input", path("sim2/dr.bin"),
                       "--output", path("alone"))
        self.wheelslam("run", "--config", CONFIG, "--input", path("sim2/dr.bin"),
                       "--prior-map", path("map"), "--output", path("in_map"),
                       "--set", "input.initial_pose.north_std_m=1",
                       "--set", "input.initial_pose.east_std_m=1",
                       "--set", "input.initial_pose.heading_std_deg=2")
        alone, in_map = self.evaluate(path("sim2"), path("alone")), \
            self.evaluate(path("sim2"), path("in_map"))
        # Measured: smoothed 1.25 m in the map against 1.65 m alone (the map drive: 0.86 m);
        # the filter 2.00 m against 3.35 m.
        for name in ("filter", "smoothed"):
            self.assertLess(in_map["trajectories"][name]["position_rmse_m"],
                            0.85 * alone["trajectories"][name]["position_rmse_m"], name)
        self.assertGreater(in_map["closures"]["against_prior_map"], 100)
        self.assertIn("row_checks_skipped", in_map)
        # Its rows are its own: as many as its DR file's, the map's below 0 in loops.csv.
        loops = wio.read_loops(path("in_map/loops.csv"))
        self.assertLess(float(np.min(loops.get("matched_row"))), 0.0)
        self.assertEqual(len(wio.read_run_trajectories(path("in_map"))["smoothed"]),
                         wio.read_dr_file(path("sim2/dr.bin")).shape[0])

    def test_joint_smoothing_corrects_the_map_and_the_drive_against_the_truth(self):
        if not os.access(support.EXE, os.X_OK):
            self.skipTest(f"{support.EXE} not built")
        # Three drives of one world: the map, a drive in it (the map's second drive), and a third
        # in both, held and with --joint (prior_map_study.py --joint, seed 1 of its table).
        args = prior_map_study.build_parser().parse_args(
            ["--scenario", "default", "--joint", "--exe", support.EXE])
        r = prior_map_study.one_seed_joint(args, 1, self.dir)
        held, joint = r["held"], r["joint"]
        # Measured: the map drive 0.84 -> 0.51 m, the second 0.88 -> 0.76 m, the third (held in
        # both) 1.04 -> 0.51 m.
        for drive in range(3):
            self.assertLess(joint[drive], 0.9 * held[drive], f"drive {drive + 1}: {r}")
        self.assertLess(joint[2], 0.7 * held[2], r)
        self.assertLess(joint[2], r["alone"][2], r)


class Seq1HalvesTest(unittest.TestCase):
    def test_the_second_half_integrates_to_the_whole_files_rows(self):
        rng = np.random.default_rng(3)
        n = 400
        dr = np.column_stack((0.1 * np.arange(n), np.full(n, 0.5), 0.01 * rng.normal(size=n),
                              0.01 * rng.normal(size=n)))
        dr[0, 1], dr[0, 2] = 0.0, math.radians(seq1_halves.SEQ1_INITIAL_HEADING_DEG)
        whole = wio.integrate_dr(dr)
        half = wio.integrate_dr(seq1_halves.second_half(dr, 150))
        np.testing.assert_allclose(half.north, whole.north[150:] - whole.north[150], atol=1e-9)
        np.testing.assert_allclose(half.east, whole.east[150:] - whole.east[150], atol=1e-9)
        np.testing.assert_allclose(wio.wrap_angle(half.heading - whole.heading[150:]), 0.0,
                                   atol=1e-12)

    def test_the_distance_to_the_map_counts_poses_heading_the_same_way(self):
        t = np.arange(100.0)
        reference = trajectory(t, t, np.zeros(100), np.zeros(100))
        beside = trajectory(t, t, np.full(100, 0.3), np.zeros(100))
        np.testing.assert_allclose(seq1_halves.cross_consistency(beside, reference), 0.3,
                                   atol=1e-12)
        back = trajectory(t, t, np.full(100, 0.3), np.full(100, math.pi))
        self.assertTrue(np.all(np.isnan(seq1_halves.cross_consistency(back, reference))))


if __name__ == "__main__":
    unittest.main()
