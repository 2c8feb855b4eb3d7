#!/usr/bin/python3
"""oracle.py's SE(2) solver and closure_study.py's error model on synthetic graphs."""

import math
import unittest

import numpy as np

import support  # noqa: F401  (paths)
import closure_study
import oracle


def circle(n: int, radius: float) -> np.ndarray:
    """n poses on a circle, heading along it (north, east, heading from north towards east)."""
    angle = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    north, east = radius * np.sin(angle), radius * (1.0 - np.cos(angle))
    return np.column_stack([north, east, oracle.wio.wrap_angle(angle)])


def integrate(start: np.ndarray, increments: np.ndarray) -> np.ndarray:
    """The poses of a chain of relative poses from `start` (heading wrapped)."""
    poses = [start]
    for inc in increments:
        p = poses[-1]
        c, s = math.cos(p[2]), math.sin(p[2])
        poses.append([p[0] + c * inc[0] - s * inc[1], p[1] + s * inc[0] + c * inc[1],
                      oracle.wio.wrap_angle(p[2] + inc[2])])
    return np.asarray(poses)


class OracleSolverTest(unittest.TestCase):
    def test_between_inverts_composition(self):
        a = np.array([[1.0, 2.0, 0.3], [-4.0, 0.5, -2.9]])
        b = np.array([[2.0, 2.5, 1.0], [-3.0, -1.0, 3.0]])
        z = oracle.between(a, b)
        c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
        back = np.column_stack([a[:, 0] + c * z[:, 0] - s * z[:, 1],
                                a[:, 1] + s * z[:, 0] + c * z[:, 1]])
        np.testing.assert_allclose(back, b[:, :2], atol=1e-12)
        np.testing.assert_allclose(oracle.wio.wrap_angle(a[:, 2] + z[:, 2] - b[:, 2]), 0.0,
                                   atol=1e-12)

    def test_exact_loops_pull_a_drifted_chain_onto_the_truth(self):
        truth = circle(200, 30.0)
        increments = oracle.between(truth[:-1], truth[1:])
        drifted = increments.copy()
        drifted[:, 2] += math.radians(0.05)  # a heading bias per step
        dr = integrate(truth[0], drifted)
        odo_sqrt = np.tile(np.diag([1 / 0.02, 1 / 0.02, 1 / math.radians(0.05)]), (199, 1, 1))
        loops = np.array([[0, 199], [50, 150], [20, 120]])
        z = np.vstack([drifted, oracle.between(truth[loops[:, 0]], truth[loops[:, 1]])])
        sqrt_information = np.concatenate(
            [odo_sqrt, np.tile(np.diag([100.0, 100.0, 1000.0]), (3, 1, 1))])
        poses, iterations, converged = oracle.solve_pose_graph(
            dr, np.concatenate([np.arange(199), loops[:, 0]]),
            np.concatenate([np.arange(1, 200), loops[:, 1]]), z, sqrt_information)
        dr_error = np.hypot(*(dr[:, :2] - truth[:, :2]).T).max()
        error = np.hypot(*(poses[:, :2] - truth[:, :2]).T).max()
        self.assertGreater(dr_error, 1.0)
        self.assertLess(error, 0.1 * dr_error)
        self.assertLess(iterations, 30)
        self.assertTrue(converged)
        np.testing.assert_allclose(poses[0], dr[0])  # the first node is held

    def laps_with_a_large_heading_drift(self, laps: int = 6, per_lap: int = 120,
                                        drift_deg: float = 1.0):
        """A circle driven `laps` times, the DR's heading drifting by 1 deg a step (120 deg a lap,
        720 deg over the drive), with an exact loop edge from each lap to the next at every 10th
        row."""
        one = circle(per_lap, 25.0)
        n = laps * per_lap
        truth = np.vstack([one] * laps)
        increments = oracle.between(truth[:-1], truth[1:])
        drifted = increments.copy()
        drifted[:, 2] += math.radians(drift_deg)
        dr = integrate(truth[0], drifted)
        later = np.array([i for i in range(per_lap, n) if i % 10 == 0])
        loops = np.column_stack([later - per_lap, later])
        edges_from = np.concatenate([np.arange(n - 1), loops[:, 0]])
        edges_to = np.concatenate([np.arange(1, n), loops[:, 1]])
        z = np.vstack([drifted, oracle.between(truth[loops[:, 0]], truth[loops[:, 1]])])
        sqrt_information = np.concatenate(
            [np.tile(np.diag([1 / 0.02, 1 / 0.02, 1 / math.radians(0.4)]), (n - 1, 1, 1)),
             np.tile(np.diag([100.0, 100.0, 1000.0]), (loops.shape[0], 1, 1))])
        return truth, dr, edges_from, edges_to, z, sqrt_information

    def test_the_linear_start_reaches_the_minimum_where_the_dr_heading_wraps(self):
        truth, dr, a, b, z, sqrt_information = self.laps_with_a_large_heading_drift()
        error = lambda poses: np.hypot(*(poses[:, :2] - truth[:, :2]).T).max()
        start = oracle.linear_initialization(dr, a, b, z, sqrt_information)
        poses, iterations, converged = oracle.solve_pose_graph(start, a, b, z, sqrt_information)
        self.assertGreater(error(dr), 40.0)  # the DR is off by more than the circle's radius
        self.assertLess(error(start), 2.0)
        self.assertLess(error(poses), 1.5)
        self.assertTrue(converged)
        self.assertLess(iterations, 10)
        # From the DR itself, in the 30 iterations the floor had before, the same solver does
        # not get there (36 m off; it converges only after 122 iterations).
        from_dr, _, _ = oracle.solve_pose_graph(dr, a, b, z, sqrt_information, max_iterations=30)
        self.assertGreater(error(from_dr), 10.0)
        np.testing.assert_allclose(start[0], dr[0])
        np.testing.assert_allclose(poses[0], dr[0])

    def test_the_heading_rate_jacobian_is_the_derivative_of_a_row(self):
        distance = np.array([0.5, 0.5, 0.7])
        dphi = np.array([0.0, 0.02, -0.3])
        row = lambda b: np.column_stack([distance * np.cos(0.5 * (dphi - b * distance)),
                                         distance * np.sin(0.5 * (dphi - b * distance)),
                                         dphi - b * distance])
        numeric = (row(1e-6) - row(-1e-6)) / 2e-6
        np.testing.assert_allclose(oracle.OdometryModel.heading_rate_jacobians(distance, dphi),
                                   numeric, atol=1e-8)

    def test_the_heading_rate_bias_state_takes_up_a_constant_drift(self):
        # Six laps with a constant heading drift and exact loops every half lap: the per-row
        # odometry alone spreads the correction evenly between loops, the bias state follows it.
        truth, dr, a, b, z, sqrt_information = self.laps_with_a_large_heading_drift(drift_deg=0.05)
        keep = (np.arange(a.size) < truth.shape[0] - 1) | ((b % 60) == 0)
        a, b, z, sqrt_information = a[keep], b[keep], z[keep], sqrt_information[keep]
        distance = np.hypot(z[:, 0], z[:, 1])
        jacobian = oracle.OdometryModel.heading_rate_jacobians(distance, z[:, 2])
        jacobian[truth.shape[0] - 1:] = 0.0  # loop edges carry no bias
        error = lambda poses: np.sqrt(np.mean(np.sum((poses[:, :2] - truth[:, :2]) ** 2, 1)))
        start = oracle.linear_initialization(dr, a, b, z, sqrt_information)
        plain, _, _ = oracle.solve_pose_graph(start, a, b, z, sqrt_information)
        biased, _, converged = oracle.solve_pose_graph(
            start, a, b, z, sqrt_information, bias_jacobian=jacobian,
            bias_prior_std=math.radians(10.0) / 100.0)
        self.assertTrue(converged)
        self.assertGreater(error(plain), 0.05)
        self.assertLess(error(biased), 0.3 * error(plain))  # 0.015 m against 0.21 m

    def test_a_solve_stopped_by_the_iteration_cap_says_so(self):
        truth, dr, a, b, z, sqrt_information = self.laps_with_a_large_heading_drift()
        _, iterations, converged = oracle.solve_pose_graph(dr, a, b, z, sqrt_information,
                                                           max_iterations=2)
        self.assertEqual(iterations, 2)
        self.assertFalse(converged)

    def test_odometry_model_follows_the_back_end(self):
        config = {"frontend": {"motion": {"distance_std_ratio": 0.05,
                                          "heading_increment_std_deg": 0.05}},
                  "backend": {"odometry": {"heading_increment_std_deg": 0.1}}}
        model = oracle.OdometryModel(config)
        cov = model.covariances(np.array([0.5]), np.array([0.0]))[0]
        self.assertAlmostEqual(cov[0, 0], 0.025 ** 2)
        self.assertAlmostEqual(cov[1, 1], 0.002 ** 2)  # the back-end's lateral std
        self.assertAlmostEqual(cov[2, 2], math.radians(0.1) ** 2)  # the back-end's override
        # The back-end's floors: 0.01 m per row, 0.02 deg per row.
        quiet = oracle.OdometryModel({"frontend": {"motion": {"distance_std_ratio": 0.0,
                                                              "heading_increment_std_deg": 0.0}},
                                      "backend": {"odometry": {}}})
        cov = quiet.covariances(np.array([0.5]), np.array([0.0]))[0]
        self.assertAlmostEqual(cov[0, 0], 0.01 ** 2)
        self.assertAlmostEqual(cov[2, 2], math.radians(0.02) ** 2)
        with self.assertRaises(oracle.wio.DataFileError):
            oracle.OdometryModel({"frontend": {}})


class OracleRunFolderTest(unittest.TestCase):
    """oracle_trajectory on a small run folder: it solves, and refuses a truth of other rows."""

    def make_run(self, directory: str, truth_time_shift: float) -> str:
        import json
        import os
        truth = circle(120, 15.0)
        time = np.arange(120) * 0.1
        lines = ["row,time,dr_north,dr_east,dr_heading"] + [
            f"{i},{t:.6f},{p[0]:.9f},{p[1]:.9f},{p[2]:.12f}" for i, (t, p) in
            enumerate(zip(time, truth))]
        with open(os.path.join(directory, "trajectories.csv"), "w") as out:
            out.write("\n".join(lines) + "\n")
        config = {"frontend": {"motion": {"distance_std_ratio": 0.05,
                                          "heading_increment_std_deg": 0.05}},
                  "backend": {"odometry": {}}}
        with open(os.path.join(directory, "summary.json"), "w") as out:
            json.dump({"config": config}, out)
        with open(os.path.join(directory, "loops.csv"), "w") as out:
            out.write("row,time,matched_row,matched_time,correlation,n_above\n"
                      "110,11.0,5,0.5,0.9,3\n")
        gt = os.path.join(directory, "ground_truth.csv")
        support.write_csv(gt, ["time", "north", "east", "heading", "row"],
                          [(t + truth_time_shift, p[0], p[1], p[2], i)
                           for i, (t, p) in enumerate(zip(time, truth))])
        return gt

    def test_same_rows_solve_and_other_rows_are_refused(self):
        import tempfile
        with tempfile.TemporaryDirectory() as directory:
            gt = self.make_run(directory, 0.0)
            trajectory, info = oracle.oracle_trajectory(directory, gt)
            self.assertEqual(info["loop_edges"], 1)
            self.assertEqual(info["loop_source"], "loops.csv")
            self.assertLess(np.max(np.abs(trajectory.north - circle(120, 15.0)[:, 0])), 1e-3)
        with tempfile.TemporaryDirectory() as directory:
            gt = self.make_run(directory, 0.5)  # e.g. a DR file of `wheelslam ins`
            with self.assertRaises(oracle.wio.DataFileError):
                oracle.oracle_trajectory(directory, gt)


class LoopMeasurementTest(unittest.TestCase):
    """The loop edges with the truth's lateral offsets, or none (the revisit model's view)."""

    def test_lateral_model_drops_the_offset_between_the_passes_and_keeps_the_rest(self):
        # An old pass along a 20 m-radius circle and a new pass 1.2 m outside it.
        old = circle(60, 20.0)
        new = old.copy()
        centre = np.array([0.0, 20.0])
        radial = old[:, :2] - centre
        new[:, :2] = centre + radial * (21.2 / 20.0)
        truth = np.vstack([old, new])
        pairs = np.column_stack([np.arange(60, 120), np.arange(60)])[5:50:5]
        true = oracle.loop_measurements(truth, pairs, "true")
        model = oracle.loop_measurements(truth, pairs, "model")
        self.assertTrue(np.allclose(np.abs(true[:, 1]), 1.2, atol=1e-9))
        self.assertLess(np.max(np.abs(model[:, 1])), 1e-9)
        np.testing.assert_allclose(model[:, [0, 2]], true[:, [0, 2]])
        # On a road of 1 m lanes the pass 1.2 m outside drove the next lane: 1 m of it stays.
        lanes = oracle.loop_measurements(truth, pairs, "model", lane_width_m=1.0)
        self.assertTrue(np.allclose(np.abs(lanes[:, 1]), 1.0, atol=1e-9))
        # A new pass on the old line, one row ahead: the arc's own lateral part (the chord's) stays.
        ahead = np.vstack([old, old])
        step = oracle.between(old[:1], old[1:2])[0]
        ahead_one = np.array([[60 + 1, 0]])
        self.assertAlmostEqual(oracle.loop_measurements(ahead, ahead_one, "model")[0, 1], step[1],
                               places=9)


class ClosureStudyTest(unittest.TestCase):
    def test_relative_pose_and_lag_correlation(self):
        truth = circle(100, 20.0)
        rel = closure_study.relative(truth, np.array([0, 10]), np.array([0, 10]))
        np.testing.assert_allclose(rel, 0.0, atol=1e-12)
        values = np.array([1.0, 1.1, 1.2, 5.0, 5.1, 5.3, -2.0, -2.1])
        groups = np.array([0, 0, 0, 1, 1, 1, 2, 2])
        self.assertGreater(closure_study.lag1_correlation(values, groups), 0.9)
        self.assertTrue(math.isnan(closure_study.lag1_correlation(values[:2], groups[:2])))

    def test_along_drift_slope_per_revisit(self):
        # Revisit 0 drifts by 1 % over 100 m, revisit 1 is too short to tell (20 m), revisit 2
        # holds one offset with noise about it.
        distance = np.concatenate([np.linspace(0, 100, 6), np.linspace(500, 520, 5),
                                   np.linspace(900, 1000, 6)])
        error = np.concatenate([0.3 + 0.01 * (distance[:6] - 50), np.full(5, 2.0),
                                np.array([0.1, -0.1, 0.1, -0.1, 0.1, -0.1])])
        groups = np.repeat([0, 1, 2], [6, 5, 6])
        slopes = closure_study.along_drift_slopes(error, distance, groups)
        self.assertEqual(slopes.size, 2)
        self.assertAlmostEqual(slopes[0], 0.01, places=12)
        self.assertLess(abs(slopes[1]), 0.003)
        truth = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0], [3.0, 4.0, 0.0], [3.0, 10.0, 0.0]])
        np.testing.assert_allclose(closure_study.path_distance(truth), [0, 5, 5, 11])


if __name__ == "__main__":
    unittest.main()
