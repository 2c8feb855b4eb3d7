#!/usr/bin/python3
"""Lap consistency on synthetic repeated circuits with known offsets, and its command line."""

import json
import math
import os
import shutil
import tempfile
import unittest

import numpy as np

import fake_run
import support  # noqa: F401  (sets sys.path to evaluation/)
from support import run_script, trajectory, wio, write_tum

import metrics

RADIUS = 50.0
SPEED = 5.0
STEP = 2 * math.pi / 628  # rad between poses: 0.5 m, the same angles on every lap


def circuit(radii, directions=None, fraction=1.0):
    """Laps of a circle centred at the origin, lap k with radius radii[k], poses at the same
    angles every lap; direction +1 counter-clockwise (north to east), -1 the other way.
    A lap's end is 0.5 m from its own start (a same-heading older pose), farther than the
    offsets the tests use."""
    directions = directions or [1] * len(radii)
    angles = np.arange(0.0, fraction * 2 * math.pi - 1e-9, STEP)
    t, n, e, h = [], [], [], []
    clock = 0.0
    for radius, direction in zip(radii, directions):
        a = direction * angles
        t.append(clock + RADIUS * angles / SPEED)
        n.append(radius * np.cos(a))
        e.append(radius * np.sin(a))
        h.append(wio.wrap_angle(a + direction * 0.5 * math.pi))
        clock += RADIUS * 2 * math.pi / SPEED
    return trajectory(np.concatenate(t), np.concatenate(n), np.concatenate(e),
                      np.concatenate(h), "circuit")


LAP_TIME = RADIUS * 2 * math.pi / SPEED  # 62.8 s


class LapConsistencyTest(unittest.TestCase):
    def test_each_lap_offset_by_delta_gives_delta(self):
        delta = 0.3
        t = circuit([RADIUS + k * delta for k in range(5)])
        result = metrics.lap_consistency(t, laps_after=70.0, min_age=30.0,
                                         max_heading_diff_deg=30.0)
        summary = result.summary()
        self.assertEqual(summary["queries"], int(np.sum(t.time > 70.0)))
        self.assertEqual(summary["matched"], summary["queries"])
        np.testing.assert_allclose(result.distance, delta, atol=1e-9)
        self.assertAlmostEqual(summary["rms_m"], delta, places=9)
        self.assertAlmostEqual(summary["median_m"], delta, places=9)
        self.assertAlmostEqual(summary["p95_m"], delta, places=9)
        # The match is the same angle one lap earlier.
        per_lap = int(round(2 * math.pi / STEP))
        queries = np.flatnonzero(t.time > 70.0)
        np.testing.assert_array_equal(result.matched_index, queries - per_lap)

    def test_identical_laps_give_zero(self):
        t = circuit([RADIUS] * 3)
        summary = metrics.lap_consistency(t, laps_after=70.0, min_age=30.0).summary()
        self.assertAlmostEqual(summary["rms_m"], 0.0, places=9)

    def test_opposite_direction_lap_is_not_a_match(self):
        t = circuit([RADIUS, RADIUS + 0.1, RADIUS + 0.5], directions=[1, -1, 1])
        third = t.time > 2 * LAP_TIME + 1.0
        gated = metrics.lap_consistency(t, laps_after=0.0, min_age=30.0,
                                        max_heading_diff_deg=30.0)
        queries_third = third[t.time > t.time[0]]
        np.testing.assert_allclose(gated.distance[queries_third], 0.5, atol=1e-9)
        # Without the heading gate (any difference passes) the opposite lap 0.4 m away is the
        # nearest once it is old enough: lap 2 passed the third lap's angle a at an age of
        # 2 a R / V, more than 30 s for a > 1.5 rad.
        ungated = metrics.lap_consistency(t, laps_after=0.0, min_age=30.0,
                                          max_heading_diff_deg=190.0)
        angle = (t.time[t.time > t.time[0]] - 2 * LAP_TIME) * SPEED / RADIUS
        np.testing.assert_allclose(ungated.distance[queries_third & (angle > 1.52)], 0.4,
                                   atol=1e-9)
        np.testing.assert_allclose(ungated.distance[queries_third & (angle < 1.48)], 0.5,
                                   atol=1e-9)

    def test_min_age_longer_than_a_lap_skips_the_previous_lap(self):
        delta = 0.2
        t = circuit([RADIUS + k * delta for k in range(4)])
        result = metrics.lap_consistency(t, laps_after=2 * LAP_TIME + 0.5, min_age=70.0)
        np.testing.assert_allclose(result.distance, 2 * delta, atol=1e-9)

    def test_laps_after_and_unmatched_queries(self):
        t = circuit([RADIUS], fraction=0.5)  # half a lap: nothing older heads the same way
        result = metrics.lap_consistency(t, laps_after=10.0, min_age=30.0)
        summary = result.summary()
        self.assertEqual(summary["queries"], int(np.sum(t.time > 10.0)))
        self.assertEqual(summary["matched"], 0)
        self.assertIsNone(summary["rms_m"])

    def test_tree_search_equals_exhaustive_search(self):
        rng = np.random.default_rng(5)
        n = 3000
        heading = np.cumsum(rng.normal(0.0, 0.08, n))
        north = np.cumsum(0.5 * np.cos(heading))
        east = np.cumsum(0.5 * np.sin(heading))
        # Fold the walk into a small area so that revisits happen.
        north, east = 40 * np.sin(north / 40), 40 * np.sin(east / 40)
        t = trajectory(np.arange(n) * 0.1, north, east, wio.wrap_angle(heading), "walk")
        fast = metrics.lap_consistency(t, laps_after=50.0, min_age=20.0,
                                       max_heading_diff_deg=30.0)
        slow = metrics.lap_consistency_bruteforce(t, laps_after=50.0, min_age=20.0,
                                                  max_heading_diff_deg=30.0)
        np.testing.assert_array_equal(np.isnan(fast.distance), np.isnan(slow))
        ok = ~np.isnan(slow)
        self.assertGreater(ok.sum(), 1000)
        np.testing.assert_allclose(fast.distance[ok], slow[ok], atol=1e-12)


class LapConsistencyCliTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="wheelslam_lap_test_")

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def test_run_folder_and_trajectory_file(self):
        truth = fake_run.parallel_roads(laps=4, leg_m=150.0)
        run = os.path.join(self.dir, "run")
        fake_run.write_run(run, truth, seed=2, particles=100)
        tum = write_tum(os.path.join(self.dir, "circuit.tum"),
                        circuit([RADIUS + 0.25 * k for k in range(3)]))
        done = run_script("lap_consistency.py", [run, "--trajectory", tum, "--laps-after",
                                                 "70", "--min-age", "30"])
        self.assertEqual(done.returncode, 0, done.stderr)
        for label in ("DR (Wheel-INS)", "filter (weighted mean)", "best particle",
                      "smoothed (pose graph)", "circuit"):
            self.assertIn(f"| {label} |", done.stdout)
        with open(os.path.join(run, "evaluation", "lap_consistency.json")) as stream:
            document = json.load(stream)
        self.assertEqual(document["min_age_s"], 30.0)
        self.assertAlmostEqual(document["trajectories"]["circuit"]["rms_m"], 0.25, places=6)
        self.assertEqual(list(document["trajectories"]),
                         ["dr", "filter", "best", "smoothed", "circuit"])

    def test_errors(self):
        done = run_script("lap_consistency.py", [])
        self.assertEqual(done.returncode, 2)
        done = run_script("lap_consistency.py", ["--trajectory",
                                                 os.path.join(self.dir, "absent.tum")])
        self.assertEqual(done.returncode, 3)
        self.assertIn("absent.tum: file not found", done.stderr)
        bad = os.path.join(self.dir, "bad.csv")
        with open(bad, "w") as out:
            out.write("time,north,yaw\n0,0,0\n")
        done = run_script("lap_consistency.py", ["--trajectory", bad])
        self.assertEqual(done.returncode, 3)
        self.assertEqual(len(done.stderr.strip().splitlines()), 1)
        self.assertIn("missing columns", done.stderr)
        done = run_script("lap_consistency.py", [self.dir, "--max-heading-diff", "0"])
        self.assertEqual(done.returncode, 2)


if __name__ == "__main__":
    unittest.main()
