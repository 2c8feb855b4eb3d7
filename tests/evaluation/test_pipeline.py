#!/usr/bin/python3
"""scripts/demo.sh end to end: with the stand-in executable always, with the real build/wheelslam
when it has both `simulate` and `run` (skipped otherwise, saying why)."""

import json
import os
import re
import shutil
import subprocess
import tempfile
import unittest

import numpy as np

import support
from support import wio

DEMO = os.path.join(support.SOURCE_DIR, "scripts", "demo.sh")
FAKE_EXE = os.path.join(support.HERE, "fake_wheelslam.py")
CONFIG = os.path.join(support.SOURCE_DIR, "config", "default.yaml")


def real_exe_problem():
    """Why the real pipeline cannot run here, or None."""
    if not os.access(support.EXE, os.X_OK):
        return f"{support.EXE} not built"
    if not os.path.isfile(CONFIG):
        return f"{CONFIG} absent"
    # `wheelslam SUB --help` succeeds even for an unregistered SUB (the top-level help), so
    # look for the subcommands in the listing of `wheelslam --help`.
    done = subprocess.run([support.EXE, "--help"], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, check=False)
    for command in ("simulate", "run"):
        if not re.search(rf"^\s+{command}\b", done.stdout, re.MULTILINE):
            return f"`wheelslam {command}` not available yet (not listed by wheelslam --help)"
    return None


class DemoTestCase(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="wheelslam_demo_test_")

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def demo(self, exe, config):
        env = dict(os.environ, WHEELSLAM_EXE=exe, WHEELSLAM_CONFIG=config)
        return subprocess.run(["bash", DEMO, os.path.join(self.dir, "demo")], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              check=False)

    def check_outputs(self, done):
        self.assertEqual(done.returncode, 0, done.stderr[-3000:])
        self.assertIn("| DR (Wheel-INS) |", done.stdout)
        self.assertIn("Lap consistency", done.stdout)
        evaluation = os.path.join(self.dir, "demo", "run", "evaluation")
        for name in ("metrics.json", "lap_consistency.json", "trajectories.png", "errors.png"):
            self.assertTrue(os.path.exists(os.path.join(evaluation, name)), name)
        with open(os.path.join(evaluation, "metrics.json")) as stream:
            return json.load(stream)


class DemoScriptTest(DemoTestCase):
    def test_with_the_stand_in_executable(self):
        config = os.path.join(self.dir, "config.yaml")
        with open(config, "w") as out:
            out.write("frontend:\n  particles: 100\n")
        self.check_outputs(self.demo(FAKE_EXE, config))

    def test_a_failing_step_fails_the_script(self):
        config = os.path.join(self.dir, "config.yaml")
        open(config, "w").close()
        done = self.demo("/bin/false", config)
        self.assertNotEqual(done.returncode, 0)
        self.assertIn('step "simulate', done.stderr)
        done = self.demo(os.path.join(self.dir, "absent"), config)
        self.assertEqual(done.returncode, 2)
        self.assertIn("not found", done.stderr)


class RealPipelineTest(DemoTestCase):
    def test_with_the_real_executable(self):
        problem = real_exe_problem()
        if problem:
            self.skipTest(problem)
        result = self.check_outputs(self.demo(support.EXE, CONFIG))
        self.assertIn("dr", result["trajectories"])
        self.assertIn("filter", result["trajectories"])
        # The smoothing checks of a simulated run with the back-end: the oracle floor (the run's
        # own constraints with true relative poses) is below the smoothed output's error, which
        # is below DR's; the loop residuals against the truth and the first lap are reported.
        t = result["trajectories"]
        self.assertIn("oracle", t)
        self.assertLess(t["oracle"]["position_rmse_m"], t["smoothed"]["position_rmse_m"] + 1e-9)
        self.assertLess(t["smoothed"]["position_rmse_m"], t["dr"]["position_rmse_m"])
        self.assertGreater(result["loop_consistency"]["constraints"], 0)
        self.assertTrue(np.isfinite(result["loop_consistency"]["mean_chi2"]))
        self.assertGreater(result["first_lap"]["rows"], 100)
        # Cross-check the contract: the run's DR trajectory is the DR file integrated as
        # interfaces.md says (when the run starts from the file's initial heading).
        rows = wio.read_dr_file(os.path.join(self.dir, "demo", "sim", "dr.bin"))
        dr = wio.read_run_trajectories(os.path.join(self.dir, "demo", "run"))["dr"]
        if abs(float(wio.wrap_angle(dr.heading[0] - rows[0, 2]))) < 1e-9:
            integrated = wio.integrate_dr(rows[:len(dr)])
            np.testing.assert_allclose(dr.north, integrated.north, atol=1e-5)
            np.testing.assert_allclose(dr.east, integrated.east, atol=1e-5)


if __name__ == "__main__":
    unittest.main()
