#!/usr/bin/python3
"""evo's APE (metrics.evo_ape) on hand-computed cases: the association by time stamp, the
translation RMSE over the pairs, the SE(2) Umeyama alignment; and evaluate.py's tables with a
TUM ground truth and the --align option."""

import json
import math
import os
import shutil
import tempfile
import unittest

import numpy as np

import support  # noqa: F401  (sets sys.path to evaluation/)
from support import run_script, trajectory, wio, write_tum

import metrics


class AssociationTest(unittest.TestCase):
    def test_nearest_stamp_within_max_diff_shorter_walks(self):
        ref = np.array([0.0, 1.0, 2.0, 3.0])
        est = np.array([0.005, 1.02, 1.995, 2.999, 4.0])
        r, e = metrics.associate_poses(ref, est)
        # 1.0 -> 1.02 is 0.02 s apart (> 0.01 s): dropped.
        self.assertEqual(r.tolist(), [0, 2, 3])
        self.assertEqual(e.tolist(), [0, 2, 3])
        # The estimate shorter: it is walked instead; both stamps 0.5 away: the first wins.
        r, e = metrics.associate_poses(np.array([0.0, 1.0, 2.0]), np.array([0.5]), max_diff=0.6)
        self.assertEqual((r.tolist(), e.tolist()), ([0], [0]))
        r, e = metrics.associate_poses(np.array([0.0, 1.0]), np.array([5.0]))
        self.assertEqual(r.size, 0)

    def test_equal_to_a_brute_force_argmin(self):
        rng = np.random.default_rng(3)
        ref = np.sort(rng.uniform(0, 100, 300))
        est = np.sort(np.concatenate((ref[::2] + rng.normal(0, 0.004, 150), rng.uniform(0, 100, 20))))
        r, e = metrics.associate_poses(ref, est, max_diff=0.01)
        # Brute force, exactly as evo's matching_time_indices: the shorter one is est here.
        expected_e, expected_r = [], []
        for i, s in enumerate(est):
            j = int(np.argmin(np.abs(ref - s)))
            if abs(ref[j] - s) <= 0.01:
                expected_e.append(i)
                expected_r.append(j)
        self.assertEqual(e.tolist(), expected_e)
        self.assertEqual(r.tolist(), expected_r)


class EvoApeTest(unittest.TestCase):
    def test_hand_computed_rmse(self):
        # Errors 3-4-5 (5 m), 0, 1 m east, and one pose without a partner (dropped).
        ref = trajectory([0, 1, 2, 3], [0, 10, 20, 30], [0, 0, 0, 0], [0, 0, 0, 0], "ref")
        est = trajectory([0, 1, 2, 7], [3, 10, 20, 99], [4, 0, 1, 99], [0, 0, 0, 0], "est")
        a = metrics.evo_ape(est, ref)
        self.assertEqual(a["pairs"], 3)
        self.assertAlmostEqual(a["rmse_m"], math.sqrt((25 + 0 + 1) / 3), places=12)
        self.assertAlmostEqual(a["mean_m"], 2.0, places=12)
        self.assertAlmostEqual(a["median_m"], 1.0, places=12)
        self.assertAlmostEqual(a["max_m"], 5.0, places=12)
        self.assertAlmostEqual(a["std_m"], float(np.std([5.0, 0.0, 1.0])), places=12)

    def test_alignment_removes_a_rigid_motion(self):
        t = np.arange(0.0, 50.0)
        ref = trajectory(t, 20 * np.sin(t / 8), t * 1.5, t * 0, "ref")
        angle = math.radians(7.0)
        c, s = math.cos(angle), math.sin(angle)
        # est = R (ref) + offset in ENU (x = east, y = north), exactly rigid.
        x, y = ref.east, ref.north
        est = trajectory(t, s * x + c * y - 4.0, c * x - s * y + 12.0, t * 0, "est")
        self.assertGreater(metrics.evo_ape(est, ref)["rmse_m"], 5.0)
        aligned = metrics.evo_ape(est, ref, align=True)
        self.assertLess(aligned["rmse_m"], 1e-9)
        self.assertAlmostEqual(aligned["rotation_deg"], -7.0, places=9)

    def test_alignment_of_a_hand_case(self):
        # Two points 2 m apart, the estimate rotated by 90 deg about its centre: aligned exactly;
        # a third point off by 3 m: the best rigid fit leaves a known residual.
        ref = trajectory([0, 1], [0, 0], [-1, 1], [0, 0], "ref")   # east -1 .. 1
        est = trajectory([0, 1], [-1, 1], [5, 5], [0, 0], "est")   # north -1 .. 1 at east 5
        self.assertAlmostEqual(metrics.evo_ape(est, ref, align=True)["rmse_m"], 0.0, places=12)
        # Unaligned: distances from (e, n) = (5, -1) to (-1, 0) and (5, 1) to (1, 0).
        expected = math.sqrt((37 + 17) / 2)
        self.assertAlmostEqual(metrics.evo_ape(est, ref)["rmse_m"], expected, places=12)


class FakeRunCase(unittest.TestCase):
    """A fake simulation (ground truth) and run folder in a temporary folder."""

    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="wheelslam_evo_")
        import fake_run
        truth = fake_run.parallel_roads(laps=3, leg_m=80.0)
        self.truth_csv = os.path.join(self.dir, "ground_truth.csv")
        fake_run.write_ground_truth(self.truth_csv, truth)
        self.run = os.path.join(self.dir, "run")
        fake_run.write_run(self.run, truth, seed=3, particles=100)

    def tearDown(self):
        shutil.rmtree(self.dir)


class EvaluateWithTumTruthTest(FakeRunCase):
    def test_tum_ground_truth_gives_the_same_paper_metric_and_the_ape(self):
        truth = wio.read_ground_truth(self.truth_csv).trajectory
        tum = write_tum(os.path.join(self.dir, "ground_truth.tum"), truth)
        a = run_script("evaluate.py", ["--gt", self.truth_csv, "--run", self.run, "--no-plots",
                                       "--output", os.path.join(self.dir, "a")])
        self.assertEqual(a.returncode, 0, a.stderr)
        b = run_script("evaluate.py", ["--gt", tum, "--run", self.run, "--no-plots", "--align",
                                       "--output", os.path.join(self.dir, "b")])
        self.assertEqual(b.returncode, 0, b.stderr)
        self.assertIn("evo's APE", b.stdout)
        self.assertIn("aligned APE RMSE", b.stdout)
        with open(os.path.join(self.dir, "a", "metrics.json")) as f:
            ma = json.load(f)
        with open(os.path.join(self.dir, "b", "metrics.json")) as f:
            mb = json.load(f)
        for name, m in ma["trajectories"].items():
            if "ape" not in m:
                continue
            self.assertAlmostEqual(mb["trajectories"][name]["position_rmse_m"],
                                   m["position_rmse_m"], places=6)
            self.assertAlmostEqual(mb["trajectories"][name]["ape"]["rmse_m"], m["ape"]["rmse_m"],
                                   places=6)
            self.assertLessEqual(mb["trajectories"][name]["ape_aligned"]["rmse_m"],
                                 m["ape"]["rmse_m"] + 1e-9)
            # The APE by hand: every row of the run is a row of the truth (same stamps).
            run = wio.read_run_trajectories(self.run)[name]
            index = np.searchsorted(truth.time, run.time)
            expected = math.sqrt(np.mean((run.north - truth.north[index]) ** 2 +
                                         (run.east - truth.east[index]) ** 2))
            self.assertAlmostEqual(m["ape"]["rmse_m"], expected, places=9)
            self.assertEqual(m["ape"]["pairs"], len(run))

    def test_align_without_gt_is_a_usage_error(self):
        done = run_script("evaluate.py", ["--run", self.run, "--align"])
        self.assertEqual(done.returncode, 2, done.stderr)


class EvaluateWithoutTruthTest(FakeRunCase):
    def test_plots_in_every_format_without_ground_truth(self):
        for fmt, magic in (("png", b"\x89PNG"), ("pdf", b"%PDF"), ("svg", b"<?xml")):
            out = os.path.join(self.dir, fmt)
            done = run_script("evaluate.py", ["--run", self.run, "--output", out, "--format", fmt,
                                              "--laps-after", "35", "--min-age", "20"])
            self.assertEqual(done.returncode, 0, done.stderr)
            self.assertIn("(no ground truth)", done.stdout)
            self.assertIn("| smoothed (pose graph) |", done.stdout)
            for name in ("trajectories", "terrain_map", "closures", "lap_consistency"):
                with open(os.path.join(out, f"{name}.{fmt}"), "rb") as stream:
                    self.assertEqual(stream.read(len(magic)), magic, name)
            self.assertFalse(os.path.exists(os.path.join(out, f"errors.{fmt}")))
            with open(os.path.join(out, "metrics.json")) as stream:
                m = json.load(stream)
            self.assertIsNone(m["ground_truth"])
            # The fake run's smoothed laps agree better than its DR's.
            self.assertLess(m["trajectories"]["smoothed"]["rms_m"], m["trajectories"]["dr"]["rms_m"])
            self.assertEqual(m["closures"]["count"], m["closures"]["used"] + m["closures"]["rejected"]
                             + m["closures"]["downweighted"])
        done = run_script("evaluate.py", ["--run", self.run, "--format", "jpg"])
        self.assertEqual(done.returncode, 2)


if __name__ == "__main__":
    unittest.main()
