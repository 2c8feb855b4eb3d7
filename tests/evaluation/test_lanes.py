#!/usr/bin/python3
"""The back-end's lane hypotheses (backend.revisit.lane_width_m) against the simulator's truth:
on the two-lane `circuit` with lane changes, a quarter of the revisits drove the other lane than
the pass they matched; with the hypotheses the final solve takes them in the right lane and the
smoothed trajectory is closer to the truth than without them. On the single-lane robot route no
revisit is shifted. Skipped (saying why) without the built program."""

import os
import sys
import unittest

import numpy as np

import support
from support import wio

sys.path.insert(0, os.path.join(support.SOURCE_DIR, "evaluation"))
import closure_study  # noqa: E402
import metrics  # noqa: E402

CONFIG = os.path.join(support.SOURCE_DIR, "config", "default.yaml")
SCENARIOS = os.path.join(support.SOURCE_DIR, "config", "scenarios")
SEQ1_CONFIG = os.path.join(support.SOURCE_DIR, "config", "seq1.yaml")
SEQ1_DR = os.path.join(support.SHARED_DATA, "wheelslam-seq1", "wheel-ins_DR.bin")


def solved_lane_offsets(out):
    """For each revisit the final solve took a lane aside: (its lane offset, the mean cross-track
    offset the smoothed trajectory leaves between its constraints' two rows, measured from the
    pass it matched, i.e. against the constraint without the lane offset)."""
    table = wio.read_csv_table(os.path.join(out, "loop_constraints.csv"))
    rows = wio.read_csv_table(os.path.join(out, "trajectories.csv"))
    smoothed = np.full((int(rows.get("row").max()) + 1, 3), np.nan)
    smoothed[rows.get("row").astype(np.int64)] = np.column_stack(
        [rows.get("smoothed_north"), rows.get("smoothed_east"), rows.get("smoothed_heading")])
    # The cross-track component (to the right) of row b in the frame of row a.
    cross = closure_study.relative(smoothed, table.get("from_row").astype(np.int64),
                                   table.get("to_row").astype(np.int64))[:, 1]
    lane = table.get("lane_offset_m")
    error = cross - (table.get("z_cross") - lane)
    revisit = table.get("revisit")
    result = []
    for r in np.unique(revisit[lane != 0.0]):
        own = revisit == r
        result.append((float(lane[own][0]), float(np.mean(error[own]))))
    return result


class LaneHypothesesTest(support.ProgramTest):
    prefix = "wheelslam_lanes_test_"

    def simulate(self, scenario, seed):
        sim = os.path.join(self.dir, f"{scenario}_{seed}")
        if not os.path.isdir(sim):
            self.wheelslam("simulate", "--scenario", os.path.join(SCENARIOS, scenario + ".yaml"),
                           "--output", sim, "--seed", str(seed))
        return sim

    def run_and_score(self, sim, name, seed, *sets):
        out = os.path.join(self.dir, name)
        args = ["run", "--config", CONFIG, "--input", os.path.join(sim, "dr.bin"),
                "--output", out, "--set", f"frontend.seed={seed}"]
        for s in sets:
            args += ["--set", s]
        self.wheelslam(*args)
        truth_path = os.path.join(sim, "ground_truth.csv")
        by_row = closure_study.truth_by_row(truth_path)
        table = wio.read_csv_table(os.path.join(out, "loop_constraints.csv"))
        errors = closure_study.constraint_errors(by_row, table)
        used = ~errors["rejected"]
        smoothed = wio.read_run_trajectories(out)["smoothed"]
        rmse = metrics.trajectory_metrics(smoothed, wio.read_ground_truth(truth_path).trajectory)
        return table, errors["error"][used, 1], rmse["position_rmse_m"]

    def test_circuit_revisits_are_taken_in_their_lane(self):
        sim = self.simulate("circuit", 1)
        table, cross, rmse = self.run_and_score(sim, "circuit_lanes", 1)
        _, cross_off, rmse_off = self.run_and_score(sim, "circuit_no_lanes", 1,
                                                    "backend.revisit.lane_width_m=0")
        wrong_lane = lambda c: float(np.mean(np.abs(c) > 2.0))
        # Without the hypotheses a fifth or more of the constraints are a lane off the truth;
        # with them hardly any, and the revisits shifted are whole lanes.
        self.assertGreater(wrong_lane(cross_off), 0.15)
        self.assertLess(wrong_lane(cross), 0.05)
        offsets = np.unique(table.get("lane_offset_m"))
        self.assertTrue(set(offsets.tolist()) <= {-3.5, 0.0, 3.5}, offsets)
        self.assertGreater(np.count_nonzero(table.get("lane_offset_m")), 0)
        self.assertLess(rmse, 0.7 * rmse_off)

    def assert_solved_in_their_lanes(self, out):
        for lane, solved in solved_lane_offsets(out):
            self.assertLess(abs(solved - lane), abs(solved),
                            f"a revisit taken {lane} m aside, solved {solved:.2f} m from its pass")

    def test_the_solved_graph_follows_every_lane_it_chose(self):
        # The max-mixture's choice is made again at the solution (backend/lane_stage.h):
        # a revisit stays a lane aside only where the graph solved with that lane lies nearer
        # the lane than the revisit's own.
        sim = self.simulate("circuit", 1)
        out = os.path.join(self.dir, "circuit_lanes_verified")
        self.wheelslam("run", "--config", CONFIG, "--input", os.path.join(sim, "dr.bin"),
                       "--output", out, "--set", "frontend.seed=1")
        self.assertGreater(len(solved_lane_offsets(out)), 0)
        self.assert_solved_in_their_lanes(out)

    @unittest.skipUnless(os.path.exists(SEQ1_DR), f"shared data absent: {SEQ1_DR}")
    def test_a_lane_the_real_laps_do_not_follow_is_taken_back(self):
        # Real Seq. 1, seed 9: one shot of the max-mixture takes an 8-constraint revisit (rows
        # 4168-4432 over lap 1) 3.5 m aside, and the solved graph leaves it 0.4-0.9 m from the
        # pass it matched (measured without the check at the solution, which takes it back:
        # docs/experiments/backend-lane-hypotheses.md).
        out = os.path.join(self.dir, "seq1_verified")
        self.wheelslam("run", "--config", SEQ1_CONFIG, "--seed", "9", "--output", out)
        self.assert_solved_in_their_lanes(out)

    def test_no_lane_is_invented_on_a_single_lane_route(self):
        sim = self.simulate("robot", 1)
        table, cross, _ = self.run_and_score(sim, "robot_lanes", 1)
        self.assertGreater(table.get("from_row").size, 0)
        self.assertEqual(np.count_nonzero(table.get("lane_offset_m")), 0)


if __name__ == "__main__":
    unittest.main()
