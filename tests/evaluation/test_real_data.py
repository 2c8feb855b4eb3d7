#!/usr/bin/python3
"""Sanity check on the real Seq. 1 DR (shared data, read in place; skipped when absent).

The reference figure: the Wheel-INS DR of the first half (5848 rows, data fraction 0.5,
initial heading 27.58 deg = row 0's heading column) has a lap consistency of 2.92 m RMS.
reference_trajectory_default.csv is that DR as the reference implementation computed it.
"""

import math
import os
import unittest

import numpy as np

import support
from support import run_script, wio

import metrics

SEQ1 = os.path.join(support.SHARED_DATA, "wheelslam-seq1")
DR_FILE = os.path.join(SEQ1, "wheel-ins_DR.bin")
REFERENCE = os.path.join(SEQ1, "reference_trajectory_default.csv")
HAVE_DATA = os.path.exists(DR_FILE) and os.path.exists(REFERENCE)
SKIP_REASON = f"shared data absent: {SEQ1} (wheel-ins_DR.bin, reference_trajectory_default.csv)"


@unittest.skipUnless(HAVE_DATA, SKIP_REASON)
class RealSeq1Test(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rows = wio.read_dr_file(DR_FILE)
        cls.rows = rows
        cls.count = wio.data_fraction_rows(rows.shape[0], 0.5)
        cls.dr = wio.integrate_dr(rows[:cls.count])

    def test_file_shape_and_initial_heading(self):
        self.assertEqual(self.rows.shape, (11697, 4))
        self.assertEqual(self.count, 5848)
        self.assertAlmostEqual(math.degrees(self.rows[0, 2]), 27.58, places=2)

    def test_integrated_dr_equals_the_reference_trajectory(self):
        reference = next(iter(wio.read_trajectory_file(REFERENCE).values()))
        self.assertEqual(len(reference), self.count)
        # The reference file prints 1e-9 m and 1e-6 s.
        np.testing.assert_allclose(reference.north, self.dr.north, atol=1e-6)
        np.testing.assert_allclose(reference.east, self.dr.east, atol=1e-6)
        np.testing.assert_allclose(wio.wrap_angle(reference.heading - self.dr.heading), 0.0,
                                   atol=1e-9)

    def test_dr_lap_consistency_is_2_92_m(self):
        summary = metrics.lap_consistency(self.dr, 160.0, 60.0, 30.0).summary()
        self.assertEqual(summary["matched"], summary["queries"])
        self.assertAlmostEqual(summary["rms_m"], 2.92, delta=0.01)

    def test_script_reproduces_2_92_m_on_the_reference_trajectory_and_the_dr_file(self):
        done = run_script("lap_consistency.py", ["--trajectory", REFERENCE, "--dr", DR_FILE,
                                                 "--data-fraction", "0.5"])
        self.assertEqual(done.returncode, 0, done.stderr)
        rows = [line for line in done.stdout.splitlines()
                if line.startswith("| reference_trajectory_default |")
                or line.startswith("| dr (integrated) |")]
        self.assertEqual(len(rows), 2, done.stdout)
        for line in rows:
            rms = float(line.split("|")[5])
            self.assertAlmostEqual(rms, 2.92, delta=0.01, msg=line)


@unittest.skipUnless(HAVE_DATA and os.access(support.EXE, os.X_OK),
                     f"{SKIP_REASON} or {support.EXE} not built")
class Seq1PlottedWithoutTruthTest(unittest.TestCase):
    """The paper's Seq. 1 through `wheelslam run` (config/seq1.yaml) and `evaluate.py --run`
    without ground truth: the trajectory, terrain-map, closure and lap-consistency figures."""

    def test_seq1_figures_and_lap_consistency(self):
        import json
        import shutil
        import subprocess
        import tempfile
        directory = tempfile.mkdtemp(prefix="wheelslam_seq1_plots_")
        try:
            run = os.path.join(directory, "run")
            done = subprocess.run([support.EXE, "run", "--quiet", "--config",
                                   os.path.join(support.SOURCE_DIR, "config", "seq1.yaml"),
                                   "--input", DR_FILE, "--output", run, "--seed", "1"],
                                  capture_output=True, text=True)
            self.assertEqual(done.returncode, 0, done.stderr)
            done = run_script("evaluate.py", ["--run", run, "--format", "svg"])
            self.assertEqual(done.returncode, 0, done.stderr)
            out = os.path.join(run, "evaluation")
            for name in ("trajectories", "terrain_map", "closures", "lap_consistency"):
                with open(os.path.join(out, name + ".svg"), "rb") as stream:
                    self.assertIn(b"<svg", stream.read(2000), name)
            with open(os.path.join(out, "metrics.json")) as stream:
                m = json.load(stream)["trajectories"]
            # The DR of the first half: 2.92 m (the reference figure); smoothing agrees better.
            self.assertAlmostEqual(m["dr"]["rms_m"], 2.92, delta=0.01)
            self.assertLess(m["smoothed"]["rms_m"], m["dr"]["rms_m"])
        finally:
            shutil.rmtree(directory, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()
