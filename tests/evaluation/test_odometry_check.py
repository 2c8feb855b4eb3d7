#!/usr/bin/python3
"""evaluation/odometry_check.py: the variance factor of the back-end's odometry heading noise
from a run's own revisits. The estimator and the model's variance on synthetic numbers; on two
simulated scenarios (a low-drift and a high-drift Wheel-INS) the factor the closures give against
the one the DR's true heading errors give. The simulated part is skipped (saying why) without the
built program."""

import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import support

sys.path.insert(0, os.path.join(support.SOURCE_DIR, "evaluation"))
import odometry_check as oc  # noqa: E402
import wheelslam_io as wio  # noqa: E402

CONFIG = os.path.join(support.SOURCE_DIR, "config", "default.yaml")
SCENARIOS = os.path.join(support.SOURCE_DIR, "config", "scenarios")
SCRIPT = os.path.join(support.SOURCE_DIR, "evaluation", "odometry_check.py")

MODEL = {"heading_std_rad": math.radians(0.05), "min_heading_std_rad": math.radians(0.02),
         "drift_std_rad_per_m": math.radians(0.15) / 100.0}


class EstimatorTest(unittest.TestCase):
    def test_the_factor_of_synthetic_innovations_is_recovered(self):
        rng = np.random.default_rng(7)
        P = rng.uniform(1e-4, 1e-2, 3000)
        R = np.full(P.size, 1e-5)
        for f in (0.05, 1.0, 6.0):
            nu = rng.normal(0.0, np.sqrt(f * P + R))
            result = oc.variance_factor(nu, P, R)
            self.assertAlmostEqual(math.log(result["f"]), math.log(f), delta=0.1, msg=result)
            self.assertLess(result["f_low"], result["f"])
            self.assertGreater(result["f_high"], result["f"])
            self.assertFalse(result["at_search_bound"])

    def test_fewer_independent_pass_pairs_widen_the_range(self):
        rng = np.random.default_rng(3)
        P = rng.uniform(1e-4, 1e-2, 200)
        nu = rng.normal(0.0, np.sqrt(P))
        every = oc.variance_factor(nu, P, np.zeros_like(P))
        pairs = oc.variance_factor(nu, P, np.zeros_like(P), effective_count=8)
        self.assertAlmostEqual(every["f"], pairs["f"], places=6)
        # Information scaled by 8 / 200: the 1-sigma range in ln f is 5 x wider.
        self.assertAlmostEqual(math.log(pairs["f_high"] / pairs["f"]),
                               5.0 * math.log(every["f_high"] / every["f"]), delta=0.05)

    def test_innovations_within_the_measurement_noise_pin_the_factor_to_the_bound(self):
        P = np.full(5, 1e-2)
        R = np.full(5, 1e-2)
        result = oc.variance_factor(np.full(5, 1e-4), P, R)
        self.assertTrue(result["at_search_bound"])
        self.assertLess(result["f"], 0.01)

    def test_the_model_variance_adds_its_terms(self):
        dphi = np.zeros(200)  # 100 m of straight road, 0.5 m rows
        white = 200 * math.radians(0.05) ** 2
        drift = (math.radians(0.15) / 100.0 * 100.0) ** 2
        self.assertAlmostEqual(oc.predicted_variance(MODEL, dphi, 100.0), white + drift, places=15)
        floored = dict(MODEL, heading_std_rad=0.0)
        self.assertAlmostEqual(oc.predicted_variance(floored, dphi, 100.0),
                               200 * math.radians(0.02) ** 2 + drift, places=15)
        # The constant bias grows with the distance, not with the rows.
        still = dict(MODEL, heading_std_rad=0.0, min_heading_std_rad=0.0)
        self.assertAlmostEqual(oc.predicted_variance(still, np.zeros(0), 300.0),
                               9.0 * drift, places=15)

    def test_revisits_of_the_same_two_passes_count_as_one_pair(self):
        # Offsets of one lap (1444 rows) along a lap, the same offset a lap later (another pair:
        # the next lap over the previous one), and two laps back at once (a third).
        revisits = [(1500, 1444), (1700, 1446), (2000, 1441), (2950, 1445), (3100, 1444),
                    (3120, 2890)]
        self.assertEqual(oc.pass_pairs(revisits), 3)
        self.assertEqual(oc.pass_pairs([]), 0)


class EffectiveConfigTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="wheelslam_odometry_check_")

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def write(self, text):
        path = os.path.join(self.dir, "config_effective.yaml")
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        return path

    def test_the_front_end_heading_noise_is_taken_where_the_back_end_says_so(self):
        path = self.write("frontend:\n  motion:\n    heading_increment_std_deg: 0.08  # c\n"
                          "backend:\n  odometry:\n"
                          "    heading_drift_std_deg_per_100m: 0.15\n"
                          "    heading_increment_std_deg: frontend\n")
        model = oc.odometry_model(path)
        self.assertAlmostEqual(model["heading_std_rad"], math.radians(0.08))
        self.assertAlmostEqual(model["drift_std_rad_per_m"], math.radians(0.15) / 100.0)
        # The floor is the back-end's constant, not a key.
        self.assertAlmostEqual(model["min_heading_std_rad"], math.radians(0.02))
        own = oc.odometry_model(self.write("backend:\n  odometry:\n"
                                           "    heading_drift_std_deg_per_100m: 0.5\n"
                                           "    heading_increment_std_deg: 0.03\n"))
        self.assertAlmostEqual(own["heading_std_rad"], math.radians(0.03))
        self.assertAlmostEqual(own["drift_std_rad_per_m"], math.radians(0.5) / 100.0)

    def test_a_missing_or_bad_key_names_the_file_and_the_key(self):
        path = self.write("backend:\n  odometry:\n    heading_increment_std_deg: 0.05\n")
        with self.assertRaisesRegex(wio.DataFileError, "heading_drift_std_deg_per_100m"):
            oc.odometry_model(path)
        path = self.write("backend:\n  odometry:\n    heading_increment_std_deg: nan\n")
        with self.assertRaisesRegex(wio.DataFileError, "config_effective.yaml: key "
                                    "'backend.odometry.heading_increment_std_deg'"):
            oc.odometry_model(path)

    def test_the_command_line_rejects_a_truth_count_that_does_not_match(self):
        done = subprocess.run([sys.executable, SCRIPT, self.dir, "--truth", "a", "--truth", "b"],
                              capture_output=True, text=True, check=False)
        self.assertEqual(done.returncode, 2, done.stderr)
        done = subprocess.run([sys.executable, SCRIPT, self.dir], capture_output=True,
                              text=True, check=False)
        self.assertEqual(done.returncode, 3, done.stderr)
        self.assertIn("config_effective.yaml", done.stderr)


class SimulatedRunsTest(support.ProgramTest):
    prefix = "wheelslam_odometry_check_runs_"

    def factor(self, scenario):
        sim = os.path.join(self.dir, scenario)
        out = os.path.join(self.dir, scenario + "_run")
        if not os.path.isdir(out):  # one simulation and run per scenario for the class
            self.wheelslam("simulate", "--scenario", os.path.join(SCENARIOS, scenario + ".yaml"),
                           "--output", sim, "--seed", "1")
            self.wheelslam("run", "--config", CONFIG, "--input", os.path.join(sim, "dr.bin"),
                           "--output", out, "--set", "frontend.seed=1", "--quiet")
        return oc.check_run(out, os.path.join(sim, "ground_truth.csv"))

    def test_a_constraint_without_a_heading_names_its_row(self):
        self.factor("circuit")
        run = os.path.join(self.dir, "circuit_run")
        bad = os.path.join(self.dir, "circuit_bad")
        shutil.copytree(run, bad)
        path = os.path.join(bad, "loop_constraints.csv")
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
        header = lines[0].split(",")
        fields = lines[3].split(",")
        fields[header.index("z_heading")] = "nan"
        fields[header.index("rejected")] = "0"
        lines[3] = ",".join(fields)
        with open(path, "w", encoding="utf-8") as f:
            f.write("\n".join(lines) + "\n")
        with self.assertRaisesRegex(wio.DataFileError,
                                    "loop_constraints.csv: data row 3, column 'z_heading'"):
            oc.check_run(bad)

    def test_the_closures_tell_a_low_drift_from_a_high_drift_wheel_ins(self):
        # parallel_lowdrift's Wheel-INS drifts 0.03 deg / 100 m (Gauss-Markov 0.06), circuit's
        # 0.35 deg / 100 m (0.3): against config/default.yaml's odometry the first is far below
        # the model, the second above it, and the closures say so as the truth does.
        # The run's final solve measured that too and tightened its model
        # (backend.odometry.heading_noise_from_revisits; circuit's is not widened): the check's
        # f is relative to the model the output came from, so against the config's it is
        # f x factor_applied, and against the final model the low-drift run fits.
        low, high = self.factor("parallel_lowdrift"), self.factor("circuit")
        self.assertLess(low["factor_applied"], 0.3, low)
        self.assertEqual(high["factor_applied"], 1.0, high)
        self.assertLess(low["f_high"] * low["factor_applied"], 0.3, low)
        self.assertLess(low["f_low"], 1.0, low)
        self.assertGreater(low["f_high"], 1.0, low)
        self.assertGreater(high["f_low"], 1.0, high)
        for result in (low, high):
            self.assertGreater(result["pass_pairs"], 3, result)
            self.assertAlmostEqual(math.log(result["f"]), math.log(result["f_truth"]),
                                   delta=math.log(1.5), msg=result)


if __name__ == "__main__":
    unittest.main()
