#!/usr/bin/python3
"""evaluation/dr_quality_sweep.py: the true revisits of a ground truth and the share the back-end
used, on a hand-made circuit whose answer is known row by row; bad levels are usage errors."""

import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import support

sys.path.insert(0, os.path.join(support.SOURCE_DIR, "evaluation"))
import dr_quality_sweep as sweep  # noqa: E402

SCRIPT = os.path.join(support.SOURCE_DIR, "evaluation", "dr_quality_sweep.py")
LAP_ROWS = 400  # a circle of 200 m at 0.5 m rows


def circuit(laps: int, reverse_lap: int = -1):
    """Rows every 0.5 m round a circle of 200 m, 0.1 s apart; lap `reverse_lap` driven the other
    way round."""
    radius = 200.0 / (2.0 * math.pi)
    rows = laps * LAP_ROWS
    angle, heading = np.zeros(rows), np.zeros(rows)
    for j in range(rows):
        lap, k = divmod(j, LAP_ROWS)
        sign = -1.0 if lap == reverse_lap else 1.0
        angle[j] = sign * 2.0 * math.pi * k / LAP_ROWS
        heading[j] = angle[j] + sign * math.pi / 2.0
    return 0.1 * np.arange(rows), radius * np.cos(angle), radius * np.sin(angle), heading


class TrueRevisitTest(unittest.TestCase):
    def test_a_lap_over_the_first_is_a_revisit_once_the_whole_sequence_ran_over_it(self):
        revisit = sweep.true_revisit_rows(*circuit(3))
        # Lap 2 matches lap 1 once the 50 m before it lie on lap 1's rows: from its 101st row,
        # or 4 rows (the 2 m tolerance) earlier against rows 4 ahead; lap 3 matches both.
        self.assertEqual(np.flatnonzero(revisit).tolist(), list(range(496, 3 * LAP_ROWS)))

    def test_the_other_direction_is_not_a_revisit(self):
        revisit = sweep.true_revisit_rows(*circuit(2, reverse_lap=1))
        self.assertFalse(revisit.any())

    def test_places_used_need_a_kept_constraint_at_the_right_place(self):
        t, n, e, h = circuit(3)
        with tempfile.TemporaryDirectory() as folder:
            gt = os.path.join(folder, "ground_truth.csv")
            with open(gt, "w", encoding="utf-8") as out:
                out.write("time,north,east,heading\n")
                for row in zip(t, n, e, h):
                    out.write(",".join(f"{v:.9f}" for v in row) + "\n")
            # (from, to, rejected): two right ones in place 5, a rejected one in place 8, one
            # 10 m off in place 10.
            constraints = [(120, 520, 0), (160, 560, 0), (400, 800, 1), (620, 1000, 0)]
            with open(os.path.join(folder, "loop_constraints.csv"), "w", encoding="utf-8") as out:
                out.write("revisit,from_row,to_row,rejected,lane_offset_m\n")
                for k, (a, b, rejected) in enumerate(constraints):
                    out.write(f"{k},{a},{b},{rejected},0\n")
            usage = sweep.revisit_usage(gt, folder)
        self.assertEqual(usage, {"true_places": 7, "used_places": 1, "constraints": 4,
                                 "rejected": 1, "wrong_kept": 1})


class UsageTest(unittest.TestCase):
    def test_a_level_out_of_range_is_a_usage_error(self):
        with tempfile.TemporaryDirectory() as folder:
            proc = subprocess.run([sys.executable, SCRIPT, "--levels", "7:0", "--output", folder],
                                  capture_output=True, text=True)
        self.assertEqual(proc.returncode, 2)
        self.assertIn("--levels", proc.stderr)


if __name__ == "__main__":
    unittest.main()
