#!/usr/bin/python3
"""Multi-drive worlds (`wheelslam simulate --drives N`, issue 26) in the evaluation: evaluate.py
on a truth that does not start at the origin (drive k's, in drive 1's frame) with a run started
at that true start pose gives what it gives at the origin, ins_accuracy.py starts its dead
reckoning at the truth's start, and drives.py's table per drive."""

import json
import math
import os
import shutil
import subprocess
import tempfile
import unittest

import support
from support import run_script, wio

import fake_run

START = (292.398153, 168.2739)  # drive 2's start in drive 1's frame (default, seed 3)
# Paths (and messages naming them), and the alignment's shift.
FRAME_KEYS = {"ground_truth", "run", "translation_m", "row_checks_skipped"}


def shifted(truth, north, east):
    out = dict(truth)
    out["north"] = truth["north"] + north
    out["east"] = truth["east"] + east
    return out


def assert_same_numbers(case, a, b, where="metrics"):
    """Every number of two metrics.json trees equal (within 1e-6), paths and shifts aside."""
    if isinstance(a, dict):
        case.assertEqual(set(a), set(b), where)
        for key in a:
            if key not in FRAME_KEYS:
                assert_same_numbers(case, a[key], b[key], f"{where}.{key}")
    elif isinstance(a, list):
        case.assertEqual(len(a), len(b), where)
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same_numbers(case, x, y, f"{where}[{i}]")
    elif isinstance(a, float):
        case.assertAlmostEqual(a, b, delta=1e-6 * max(1.0, abs(a)), msg=where)
    else:
        case.assertEqual(a, b, where)


class TruthAwayFromTheOriginTest(unittest.TestCase):
    """The synthetic run of fake_run.py (no program needed)."""

    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="wheelslam_drives_eval_")
        self.addCleanup(shutil.rmtree, self.dir, True)

    def world(self, name, truth):
        gt = os.path.join(self.dir, name + "_ground_truth.csv")
        fake_run.write_ground_truth(gt, truth)
        run = os.path.join(self.dir, name + "_run")
        fake_run.write_run(run, truth, seed=3, particles=100)
        return gt, run

    def evaluate(self, gt, run, name):
        out = os.path.join(self.dir, name)
        done = run_script("evaluate.py", ["--gt", gt, "--run", run, "--no-plots", "--align",
                                          "--force", "--output", out])
        self.assertEqual(done.returncode, 0, done.stderr)
        with open(os.path.join(out, "metrics.json")) as stream:
            return json.load(stream)

    def test_a_run_started_at_its_true_start_pose_evaluates_as_one_at_the_origin(self):
        truth = fake_run.parallel_roads(laps=3, leg_m=80.0)
        at_origin = self.evaluate(*self.world("origin", truth), "origin")
        away = shifted(truth, *START)
        gt_away, run_away = self.world("away", away)
        assert_same_numbers(self, self.evaluate(gt_away, run_away, "away"), at_origin)
        # The start is not aligned away: a run started at the origin is off by the start.
        _, run_origin = self.world("origin", truth)
        wrong = self.evaluate(gt_away, run_origin, "wrong")
        self.assertGreater(wrong["trajectories"]["dr"]["position_rmse_m"], 300.0)
        self.assertLess(at_origin["trajectories"]["dr"]["position_rmse_m"], 20.0)


def shift_csv(source, target, columns, north, east):
    """A copy of a CSV file with its `columns` (name -> "north" or "east") shifted."""
    table = wio.read_csv_table(source)
    add = {"north": north, "east": east}
    with open(target, "w", encoding="utf-8") as out:
        out.write(",".join(table.header) + "\n")
        for i in range(table.get(table.header[0]).size):
            out.write(",".join(
                f"{table.get(c)[i] + add[columns[c]]:.9f}" if c in columns
                else repr(float(table.get(c)[i])) if c not in ("row", "time")
                else (str(int(table.get(c)[i])) if c == "row" else f"{table.get(c)[i]:.6f}")
                for c in table.header) + "\n")


class DrivesScriptTest(support.ProgramTest):
    """A real `simulate --drives 2`, real runs of both drives: evaluate.py on drive 2's truth
    (away from the origin) and drives.py's table."""
    prefix = "wheelslam_drives_"

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.sim = os.path.join(cls.dir, "sim")
        cls.run1 = os.path.join(cls.dir, "run1")
        cls.run2 = os.path.join(cls.dir, "run2")
        config = os.path.join(support.SOURCE_DIR, "config", "default.yaml")
        commands = [["simulate", "--scenario", "default", "--seed", "3", "--drives", "2",
                     "--set", "plan.laps=2", "--imu", "--output", cls.sim, "--quiet"]]
        for k, run in ((1, cls.run1), (2, cls.run2)):
            commands.append(["run", "--config", config, "--particles", "100", "--input",
                             os.path.join(cls.sim, f"drive_{k}", "dr.bin"), "--output", run])
        for command in commands:
            done = subprocess.run([support.EXE] + command, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True, check=False)
            assert done.returncode == 0, done.stderr

    def metrics(self, gt, run, name, force=False):
        out = os.path.join(self.dir, name)
        done = run_script("evaluate.py", ["--gt", gt, "--run", run, "--no-plots", "--output", out]
                          + (["--force"] if force else []))
        self.assertEqual(done.returncode, 0, done.stderr)
        with open(os.path.join(out, "metrics.json")) as stream:
            return json.load(stream)

    def test_a_run_started_at_drive_twos_true_start_evaluates_as_at_the_origin(self):
        # Drive 2's run starts at the origin of its own frame (the run's start); the same run
        # moved to drive 2's true start (drives.csv) is what a run started there writes.
        table = wio.read_csv_table(os.path.join(self.sim, "drives.csv"), text_columns=("folder",))
        north, east = table.get("start_north")[1], table.get("start_east")[1]
        self.assertGreater(math.hypot(north, east), 300.0)
        gt = os.path.join(self.sim, "drive_2", "ground_truth.csv")
        own_frame = os.path.join(self.dir, "own_frame_ground_truth.csv")
        shift_csv(gt, own_frame, {"north": "north", "east": "east"}, -north, -east)
        moved = os.path.join(self.dir, "run2_at_start")
        shutil.copytree(self.run2, moved)
        header = wio.read_csv_table(os.path.join(self.run2, "trajectories.csv")).header
        shift_csv(os.path.join(self.run2, "trajectories.csv"),
                  os.path.join(moved, "trajectories.csv"),
                  {c: c.rsplit("_", 1)[1] for c in header if c.endswith(("_north", "_east"))},
                  north, east)
        at_origin = self.metrics(own_frame, self.run2, "at_origin", force=True)
        at_start = self.metrics(gt, moved, "at_start")  # its truth: no --force
        self.assertIn("oracle", at_start["trajectories"])
        self.assertIn("first_lap", at_start)
        assert_same_numbers(self, at_start, at_origin)

    def test_a_run_started_with_input_initial_pose_at_drive_twos_start(self):
        # `wheelslam run --set input.initial_pose...` with drives.csv's start: the DR is the
        # origin run's moved there, so evaluate.py gives its numbers; the filter (its grid
        # aligned to the frame) is its own but starts right, not 300 m off.
        table = wio.read_csv_table(os.path.join(self.sim, "drives.csv"), text_columns=("folder",))
        north, east = table.get("start_north")[1], table.get("start_east")[1]
        run = os.path.join(self.dir, "run2_initial_pose")
        done = subprocess.run(
            [support.EXE, "run", "--config", os.path.join(support.SOURCE_DIR, "config",
                                                          "default.yaml"),
             "--particles", "100", "--input", os.path.join(self.sim, "drive_2", "dr.bin"),
             "--output", run, "--set", f"input.initial_pose.north_m={north!r}",
             "--set", f"input.initial_pose.east_m={east!r}", "--set", "backend.enabled=false"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, check=False)
        self.assertEqual(done.returncode, 0, done.stderr)
        gt = os.path.join(self.sim, "drive_2", "ground_truth.csv")
        own_frame = os.path.join(self.dir, "own_frame_truth_2.csv")
        shift_csv(gt, own_frame, {"north": "north", "east": "east"}, -north, -east)
        started = self.metrics(gt, run, "initial_pose")["trajectories"]
        at_origin = self.metrics(own_frame, self.run2, "origin_2", force=True)["trajectories"]
        assert_same_numbers(self, started["dr"], at_origin["dr"])
        self.assertLess(started["filter"]["position_rmse_m"],
                        at_origin["dr"]["position_rmse_m"] + 5.0)
        done = run_script("drives.py", ["--sim", self.sim, "--run", self.run1, run])
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn(f"| {started['dr']['position_rmse_m']:.2f} "
                      f"| {started['filter']['position_rmse_m']:.2f} | - |", done.stdout)

    def test_ins_accuracy_and_sim_statistics_start_the_dead_reckoning_at_drive_twos_start(self):
        # simulate --imu's truth of drive 2 is in drive 1's frame too; `wheelslam ins` starts at
        # the origin, and ins_accuracy.py starts it (and the simulator's DR) at the truth's start.
        import ins_accuracy
        folder = os.path.join(self.sim, "drive_2")
        ins = os.path.join(self.dir, "ins2")
        done = subprocess.run([support.EXE, "ins", "--config", os.path.join(folder, "ins.yaml"),
                               "--imu", os.path.join(folder, "imu.bin"), "--output", ins],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              check=False)
        self.assertEqual(done.returncode, 0, done.stderr)
        imu_truth = wio.read_csv_table(os.path.join(folder, "imu_truth.csv"))
        truth = wio.read_csv_table(os.path.join(folder, "ground_truth.csv"))
        self.assertAlmostEqual(imu_truth.get("north")[0], truth.get("north")[0], delta=1e-6)
        self.assertAlmostEqual(imu_truth.get("east")[0], truth.get("east")[0], delta=1e-6)
        self.assertGreater(math.hypot(truth.get("north")[0], truth.get("east")[0]), 300.0)
        figures = ins_accuracy.ins_figures(folder, ins)
        self.assertLess(figures["ins_dr"]["drift_percent"], 1.0)
        self.assertLess(figures["ins_navigation"]["drift_percent"], 1.0)
        # The simulator's DR figures as in the drive's own frame.
        own = os.path.join(self.dir, "drive_2_own_frame")
        shutil.copytree(folder, own)
        shift_csv(os.path.join(folder, "ground_truth.csv"), os.path.join(own, "ground_truth.csv"),
                  {"north": "north", "east": "east"}, -truth.get("north")[0],
                  -truth.get("east")[0])
        away, at_origin = (ins_accuracy.simulator_dr_figures(f) for f in (folder, own))
        assert_same_numbers(self, away, at_origin)
        self.assertLess(away["drift_percent"], 3.0)
        # And sim_statistics.py's (its DR RMSE and revisit errors).
        import sim_statistics
        away, at_origin = (sim_statistics.statistics(sim_statistics.load(f, True))
                           for f in (folder, own))
        assert_same_numbers(self, away, at_origin)
        self.assertLess(away["dr_rmse_m"], 20.0)

    def test_one_row_per_run_as_evaluate_py_gives_it(self):
        out = os.path.join(self.dir, "drives.json")
        done = run_script("drives.py", ["--sim", self.sim, "--run", self.run1, "--json", out])
        self.assertEqual(done.returncode, 0, done.stderr)
        lines = [l for l in done.stdout.splitlines() if l.startswith("| 1 |")]
        self.assertEqual(len(lines), 1, done.stdout)
        self.assertIn("| 0.00 | 0.00 |", lines[0])
        with open(out) as stream:
            results = json.load(stream)
        self.assertEqual([r["drive"] for r in results], [1])
        reference = os.path.join(self.dir, "evaluate")
        done = run_script("evaluate.py", ["--gt", os.path.join(self.sim, "drive_1",
                                                               "ground_truth.csv"),
                                          "--run", self.run1, "--no-plots", "--output", reference])
        self.assertEqual(done.returncode, 0, done.stderr)
        with open(os.path.join(reference, "metrics.json")) as stream:
            expected = json.load(stream)
        for name in ("dr", "filter", "smoothed"):
            self.assertAlmostEqual(
                results[0]["evaluation"]["trajectories"][name]["position_rmse_m"],
                expected["trajectories"][name]["position_rmse_m"], places=9)
            self.assertIn(f"{expected['trajectories'][name]['position_rmse_m']:.2f}", lines[0])

    def test_a_run_of_another_drive_and_too_many_runs_are_refused(self):
        # Drive 1's run is not drive 2's: its truth belongs to another dr.bin (exit 3).
        done = run_script("drives.py", ["--sim", self.sim, "--run", self.run1, self.run1])
        self.assertEqual(done.returncode, 3, done.stderr)
        self.assertIn("drive_2", done.stderr)
        done = run_script("drives.py", ["--sim", self.sim, "--run", self.run1, self.run1,
                                        self.run1])
        self.assertEqual(done.returncode, 2, done.stderr)
        self.assertIn("3 runs for the 2 drives", done.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
