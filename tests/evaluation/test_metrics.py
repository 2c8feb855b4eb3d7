#!/usr/bin/python3
"""Metrics on hand-made trajectories with known answers: RMSE, interpolation, wrap, RPE."""

import math
import unittest

import numpy as np

import support  # noqa: F401  (sets sys.path to evaluation/)
from support import trajectory, wio

import metrics


def straight(duration=100.0, rate=1.0, speed=1.0, heading=0.0, start=0.0):
    t = start + np.arange(0.0, duration + 1e-9, 1.0 / rate)
    s = speed * (t - start)
    return trajectory(t, s * math.cos(heading), s * math.sin(heading), np.full(t.size, heading),
                      "truth")


class AbsoluteErrorTest(unittest.TestCase):
    def test_constant_offset_gives_its_length(self):
        truth = straight()
        estimate = trajectory(truth.time, truth.north + 3.0, truth.east + 4.0, truth.heading)
        m = metrics.trajectory_metrics(estimate, truth)
        self.assertEqual(m["samples"], 1001)  # 0..100 s at 10 Hz
        self.assertAlmostEqual(m["position_rmse_m"], 5.0, places=9)
        self.assertAlmostEqual(m["position_max_m"], 5.0, places=9)
        self.assertAlmostEqual(m["position_final_m"], 5.0, places=9)
        self.assertAlmostEqual(m["distance_m"], 100.0, places=9)
        self.assertAlmostEqual(m["final_error_percent_of_distance"], 5.0, places=9)
        self.assertAlmostEqual(m["heading_rmse_deg"], 0.0, places=12)

    def test_linearly_growing_error_has_the_discrete_rms(self):
        truth = straight()
        a = 2.0  # east error grows from 0 to a over the run
        estimate = trajectory(truth.time, truth.north, truth.east + a * truth.time / 100.0,
                              truth.heading + math.radians(1.0) * truth.time / 100.0)
        m = metrics.trajectory_metrics(estimate, truth)
        n = 1000  # grid samples 0..n
        expected = a * math.sqrt((2 * n + 1) / (6.0 * n))
        self.assertAlmostEqual(m["position_rmse_m"], expected, places=9)
        self.assertAlmostEqual(m["position_max_m"], a, places=9)
        self.assertAlmostEqual(m["heading_rmse_deg"], math.sqrt((2 * n + 1) / (6.0 * n)),
                               places=9)
        self.assertAlmostEqual(m["heading_final_deg"], 1.0, places=9)
        self.assertAlmostEqual(m["position_mean_m"], a / 2, places=9)

    def test_rmse_is_not_a_mean(self):
        # Errors 0 for the first half, 4 m for the second (step in the middle).
        t = np.arange(0.0, 10.0 + 1e-9, 0.1)
        truth = trajectory(t, t, 0 * t, 0 * t)
        east = np.where(t < 5.0 - 1e-9, 0.0, 4.0)
        estimate = trajectory(t, t, east, 0 * t)
        m = metrics.trajectory_metrics(estimate, truth)
        fraction = np.mean(east > 0)
        self.assertAlmostEqual(m["position_rmse_m"], 4.0 * math.sqrt(fraction), places=9)


class InterpolationTest(unittest.TestCase):
    def test_different_sampling_of_the_same_motion_gives_zero_error(self):
        truth = trajectory(np.arange(0.0, 11.0), 2.0 * np.arange(0.0, 11.0),
                           -np.arange(0.0, 11.0), np.full(11, 0.3))
        t = np.array([0.05, 0.37, 1.9, 2.0, 4.44, 7.1, 9.99])
        estimate = trajectory(t, 2.0 * t, -t, np.full(t.size, 0.3))
        aligned = metrics.align(estimate, truth)
        # Grid starts at the later start and stops at the earlier end.
        self.assertAlmostEqual(aligned.time[0], 0.05, places=12)
        self.assertLessEqual(aligned.time[-1], 9.99 + 1e-9)
        self.assertEqual(aligned.time.size, int(math.floor((9.99 - 0.05) * 10 + 1e-9)) + 1)
        np.testing.assert_allclose(np.diff(aligned.time), 0.1, atol=1e-9)
        np.testing.assert_allclose(aligned.position_error(), 0.0, atol=1e-12)
        np.testing.assert_allclose(aligned.gt_north, 2.0 * aligned.time, atol=1e-12)

    def test_interpolation_happens_on_the_grid_not_at_rows(self):
        # Estimate: a single jump of 1 m between t=4 and t=5; truth static. Linear
        # interpolation on the 10 Hz grid makes the error ramp from 0 to 1 between them.
        truth = trajectory([0.0, 10.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
        estimate = trajectory([0.0, 4.0, 5.0, 10.0], [0.0, 0.0, 1.0, 1.0], [0.0] * 4, [0.0] * 4)
        aligned = metrics.align(estimate, truth)
        error = aligned.position_error()
        self.assertEqual(error.size, 101)
        self.assertAlmostEqual(error[45], 0.5, places=9)
        self.assertAlmostEqual(float(np.sum(error[40:51])), sum(k / 10 for k in range(11)),
                               places=9)

    def test_no_overlap_is_a_clear_error(self):
        truth = straight(duration=10.0)
        estimate = straight(duration=10.0, start=20.0)
        with self.assertRaises(wio.DataFileError) as caught:
            metrics.align(estimate, truth)
        self.assertIn("does not overlap", str(caught.exception))


class HeadingWrapTest(unittest.TestCase):
    def test_179_against_minus_179_is_2_degrees(self):
        t = np.arange(0.0, 5.0 + 1e-9, 0.5)
        truth = trajectory(t, 0 * t, 0 * t, np.full(t.size, math.radians(179.0)))
        estimate = trajectory(t, 0 * t, 0 * t, np.full(t.size, math.radians(-179.0)))
        m = metrics.trajectory_metrics(estimate, truth)
        self.assertAlmostEqual(m["heading_rmse_deg"], 2.0, places=9)
        self.assertAlmostEqual(m["heading_max_abs_deg"], 2.0, places=9)
        self.assertAlmostEqual(m["heading_final_deg"], 2.0, places=9)  # est - truth = +2

    def test_interpolation_goes_the_short_way_across_pi(self):
        value = metrics.interpolate_heading(np.array([0.5]), np.array([0.0, 1.0]),
                                            np.radians([179.0, -179.0]))
        self.assertAlmostEqual(abs(math.degrees(value[0])), 180.0, places=9)

    def test_spinning_circle_matches_itself(self):
        # Heading passes +-pi many times; identical trajectories sampled differently agree.
        def circle(t):
            angle = 0.2 * t
            return trajectory(t, 20 * np.sin(angle), 20 * (1 - np.cos(angle)),
                              wio.wrap_angle(angle), "c")
        truth = circle(np.arange(0.0, 200.0, 0.3))
        estimate = circle(np.arange(0.1, 200.0, 0.7))
        m = metrics.trajectory_metrics(estimate, truth)
        # Only the chord-vs-arc interpolation error remains (at most the two sagittas,
        # R (1 - cos(step / 2)) for 0.7 s and 0.3 s steps) and the heading is exactly linear.
        sagitta = 20 * (1 - math.cos(0.5 * 0.2 * 0.7)) + 20 * (1 - math.cos(0.5 * 0.2 * 0.3))
        self.assertLess(m["position_max_m"], sagitta + 1e-9)
        self.assertGreater(m["position_max_m"], 0.5 * sagitta)
        self.assertLess(m["heading_max_abs_deg"], 1e-6)

    def test_wrap_angle_range(self):
        wrapped = wio.wrap_angle(np.array([math.pi, -math.pi, 3 * math.pi, 7.0, -7.0]))
        self.assertTrue(np.all(wrapped >= -math.pi) and np.all(wrapped < math.pi))
        self.assertAlmostEqual(float(wrapped[3]), 7.0 - 2 * math.pi, places=12)


class RelativeErrorTest(unittest.TestCase):
    def test_rigid_motion_of_the_whole_estimate_has_zero_relative_error(self):
        t = np.arange(0.0, 400.0, 0.5)
        angle = 0.01 * t
        truth = trajectory(t, 100 * np.sin(angle), 100 * (1 - np.cos(angle)),
                           wio.wrap_angle(angle))
        theta = math.radians(30.0)
        c, s = math.cos(theta), math.sin(theta)
        estimate = trajectory(t, c * truth.north - s * truth.east + 12.0,
                              s * truth.north + c * truth.east - 5.0,
                              wio.wrap_angle(truth.heading + theta))
        m = metrics.trajectory_metrics(estimate, truth)
        self.assertGreater(m["position_rmse_m"], 10.0)  # large absolute error ...
        for r in m["relative"]:
            self.assertGreater(r["segments"], 100)
            self.assertLess(r["translation_rmse_m"], 1e-6)  # ... no relative error
            self.assertLess(r["heading_rmse_deg"], 1e-6)

    def test_one_percent_scale_error_is_one_percent_of_each_length(self):
        truth = straight(duration=300.0, rate=10.0)
        estimate = trajectory(truth.time, 1.01 * truth.north, truth.east, truth.heading)
        m = metrics.trajectory_metrics(estimate, truth)
        for r in m["relative"]:
            length = r["length_m"]
            self.assertAlmostEqual(r["translation_rmse_m"], 0.01 * length, delta=0.002)
            self.assertAlmostEqual(r["translation_rmse_percent"], 1.0, delta=0.005)
            # Starts every 1 m from 0 to 300 - L.
            self.assertEqual(r["segments"], int(300 - length) + 1)

    def test_heading_drift_rate_shows_as_relative_heading_error(self):
        truth = straight(duration=300.0, rate=10.0)
        drift = math.radians(0.2) / 100.0  # 0.2 deg per 100 m
        estimate = trajectory(truth.time, truth.north, truth.east,
                              truth.heading + drift * truth.north)
        m = metrics.trajectory_metrics(estimate, truth)
        for r in m["relative"]:
            self.assertAlmostEqual(r["heading_rmse_deg"], 0.2 * r["length_m"] / 100.0,
                                   delta=1e-3)
            # Rotating the frame at the segment start by the drift moves the end point sideways.
            self.assertGreater(r["translation_rmse_m"], 0.0)

    def test_lateral_error_in_the_local_frame(self):
        # Estimate drifts 1 m sideways per 100 m driven: 0.5 m over 50 m, along any heading.
        truth = straight(duration=300.0, rate=10.0, heading=math.radians(120.0))
        left = np.array([math.cos(math.radians(210.0)), math.sin(math.radians(210.0))])
        s = truth.time
        estimate = trajectory(truth.time, truth.north + 0.01 * s * left[0],
                              truth.east + 0.01 * s * left[1], truth.heading)
        r = metrics.trajectory_metrics(estimate, truth)["relative"][0]
        self.assertAlmostEqual(r["translation_rmse_m"], 0.5, delta=0.002)

    def test_too_short_for_a_length_reports_no_segments(self):
        truth = straight(duration=120.0, rate=10.0)
        m = metrics.trajectory_metrics(truth, truth)
        by_length = {r["length_m"]: r for r in m["relative"]}
        self.assertEqual(by_length[200.0]["segments"], 0)
        self.assertIsNone(by_length[200.0]["translation_rmse_m"])
        self.assertEqual(by_length[50.0]["segments"], 71)
        self.assertAlmostEqual(by_length[50.0]["translation_rmse_m"], 0.0, places=12)


class ClosureSeparationTest(unittest.TestCase):
    def test_separation_of_matched_times(self):
        truth = straight(duration=100.0)
        separation = metrics.closure_separation(truth, np.array([50.0, 10.5]),
                                                np.array([50.0, 7.0]))
        np.testing.assert_allclose(separation, [0.0, 3.5], atol=1e-12)


if __name__ == "__main__":
    unittest.main()
