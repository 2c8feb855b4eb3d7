#!/usr/bin/python3
"""evaluation/scenario_table.py: the back-end against its floor over montecarlo.py folders. The
figures of hand-made metrics.json files (means, the floor ratio, the first lap's worst seed and
its do-no-harm count, the geometric mean) and the one-line errors for missing folders or files."""

import io
import json
import math
import os
import sys
import tempfile
import unittest
from contextlib import redirect_stdout

import support

sys.path.insert(0, os.path.join(support.SOURCE_DIR, "evaluation"))
import scenario_table as st  # noqa: E402
import wheelslam_io as wio  # noqa: E402


def write_run(root, scenario, seed, dr, smoothed, oracle, first_dr, first_smoothed, chi2, nees):
    folder = os.path.join(root, scenario, f"seed_{seed:03d}", "particles_0100", "evaluation")
    os.makedirs(folder)
    metrics = {
        "trajectories": {name: {"position_rmse_m": value} for name, value in
                         (("dr", dr), ("filter", dr / 2), ("smoothed", smoothed),
                          ("oracle", oracle))},
        "first_lap": {"dr_rmse_m": first_dr, "smoothed_rmse_m": first_smoothed},
        "loop_consistency": {"mean_chi2": chi2},
        "position_nees": {"mean": nees}}
    with open(os.path.join(folder, "metrics.json"), "w", encoding="utf-8") as stream:
        json.dump(metrics, stream)


class ScenarioTableTest(unittest.TestCase):
    def setUp(self):
        self.root = tempfile.mkdtemp()
        # seed 1: first lap 0.5 against DR 0.4 (0.5 <= 1.1 * 0.4 + 0.1 = 0.54: no harm);
        # seed 2: 0.9 against 0.4 (harm).
        write_run(self.root, "a", 1, 4.0, 1.0, 0.5, 0.4, 0.5, 3.0, 2.0)
        write_run(self.root, "a", 2, 6.0, 2.0, 1.5, 0.4, 0.9, 5.0, 4.0)
        write_run(self.root, "b", 1, 2.0, 0.8, 0.8, 1.0, 0.2, 1.0, 1.0)

    def test_the_figures_of_each_scenario(self):
        table = st.collect(self.root, ["a", "b", "absent"])
        self.assertEqual(list(table), ["a", "b"])
        a = table["a"]
        self.assertEqual(a["seeds"], 2)
        self.assertAlmostEqual(a["dr"], 5.0)
        self.assertAlmostEqual(a["smoothed"], 1.5)
        self.assertAlmostEqual(a["oracle"], 1.0)
        self.assertAlmostEqual(a["floor_ratio"], 1.5)
        self.assertAlmostEqual(a["first_lap_ratio"], (1.25 + 2.25) / 2)
        self.assertAlmostEqual(a["first_lap_worst"], 2.25)
        self.assertEqual(a["harm"], 1)
        self.assertAlmostEqual(a["rtr"], 4.0)
        self.assertAlmostEqual(a["nees"], 3.0)
        self.assertEqual(table["b"]["harm"], 0)
        self.assertAlmostEqual(st.geometric_mean([a["floor_ratio"], table["b"]["floor_ratio"]]),
                               math.sqrt(1.5))

    def test_the_printed_table_with_an_earlier_sweep(self):
        out = io.StringIO()
        with redirect_stdout(out):
            self.assertEqual(st.main([self.root, "--scenarios", "a,b", "--before", self.root]), 0)
        text = out.getvalue()
        self.assertIn("| a | 2 | 5.00 (5.00) |", text)
        self.assertIn("1.50 (1.50)", text)
        self.assertIn("geometric mean s/floor 1.225 (1.225); first-lap harm on 1 of 3 seeds", text)

    def test_a_missing_sweep_or_a_bad_file_is_one_line(self):
        with self.assertRaises(wio.DataFileError) as missing:
            st.collect(os.path.join(self.root, "nothing"), ["a"])
        self.assertIn("none of the scenario folders", str(missing.exception))
        bad = os.path.join(self.root, "a", "seed_001", "particles_0100", "evaluation",
                           "metrics.json")
        with open(bad, "w", encoding="utf-8") as stream:
            stream.write("{\"trajectories\": ")
        with self.assertRaises(wio.DataFileError) as error:
            st.collect(self.root, ["a"])
        self.assertIn(bad, str(error.exception))
        self.assertNotIn("\n", str(error.exception))


if __name__ == "__main__":
    unittest.main()
