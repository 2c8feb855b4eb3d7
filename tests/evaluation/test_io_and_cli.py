#!/usr/bin/python3
"""Readers and command lines: missing columns and bad fields get one clear line and exit 3."""

import json
import math
import os
import shutil
import tempfile
import unittest

import numpy as np

import fake_run
import support  # noqa: F401  (sets sys.path to evaluation/)
from support import run_script, trajectory, wio, write_csv, write_tum

import evaluate
import metrics


class TempDirTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="wheelslam_eval_test_")

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def path(self, *parts):
        return os.path.join(self.dir, *parts)

    def make_fake(self, laps=2, smoothed=True, with_csv=True):
        truth = fake_run.parallel_roads(laps=laps, leg_m=80.0)
        os.makedirs(self.path("sim"), exist_ok=True)
        fake_run.write_ground_truth(self.path("sim", "ground_truth.csv"), truth)
        fake_run.write_dr_bin(self.path("sim", "dr.bin"), truth)
        fake_run.write_run(self.path("run"), truth, seed=3, particles=100, smoothed=smoothed,
                           with_csv=with_csv)
        return truth


class ReaderTest(TempDirTest):
    def test_ground_truth_missing_heading_names_file_and_column(self):
        gt = write_csv(self.path("gt.csv"), ["time", "north", "east"], [[0, 0, 0], [1, 1, 0]])
        with self.assertRaises(wio.DataFileError) as caught:
            wio.read_ground_truth(gt)
        message = str(caught.exception)
        self.assertIn(gt, message)
        self.assertIn("'heading'", message)
        self.assertNotIn("\n", message)

    def test_non_numeric_field_names_row_and_column(self):
        gt = write_csv(self.path("gt.csv"), ["time", "north", "east", "heading"],
                       [[0, 0, 0, 0], [1, 1, "x1", 0]])
        with self.assertRaises(wio.DataFileError) as caught:
            wio.read_ground_truth(gt)
        self.assertIn("data row 2, column 'east'", str(caught.exception))

    def test_time_going_backwards_is_rejected(self):
        gt = write_csv(self.path("gt.csv"), ["time", "north", "east", "heading"],
                       [[0, 0, 0, 0], [2, 1, 0, 0], [1, 2, 0, 0]])
        with self.assertRaises(wio.DataFileError) as caught:
            wio.read_ground_truth(gt)
        self.assertIn("data row 3, column 'time': time goes backwards", str(caught.exception))

    def test_missing_file_and_empty_file(self):
        with self.assertRaises(wio.DataFileError) as caught:
            wio.read_ground_truth(self.path("absent.csv"))
        self.assertIn("file not found", str(caught.exception))
        open(self.path("empty.csv"), "w").close()
        with self.assertRaises(wio.DataFileError) as caught:
            wio.read_ground_truth(self.path("empty.csv"))
        self.assertIn("empty file", str(caught.exception))

    def test_header_less_file_is_rejected(self):
        with open(self.path("gt.csv"), "w") as out:
            out.write("0,0,0,0\n1,1,0,0\n")
        with self.assertRaises(wio.DataFileError) as caught:
            wio.read_ground_truth(self.path("gt.csv"))
        self.assertIn("no header line", str(caught.exception))

    def test_partial_trajectory_group_in_trajectories_csv(self):
        os.makedirs(self.path("run"))
        write_csv(self.path("run", "trajectories.csv"),
                  ["row", "time", "dr_north", "dr_east", "dr_heading", "filter_north",
                   "filter_east"], [[0, 0, 0, 0, 0, 0, 0], [1, 1, 1, 0, 0, 1, 0]])
        with self.assertRaises(wio.DataFileError) as caught:
            wio.read_run_trajectories(self.path("run"))
        self.assertIn("missing column 'filter_heading'", str(caught.exception))

    def test_trajectories_csv_without_time(self):
        os.makedirs(self.path("run"))
        write_csv(self.path("run", "trajectories.csv"), ["row", "dr_north", "dr_east",
                                                         "dr_heading"], [[0, 0, 0, 0]])
        with self.assertRaises(wio.DataFileError) as caught:
            wio.read_run_trajectories(self.path("run"))
        self.assertIn("missing column 'time'", str(caught.exception))

    def test_a_map_folder_alone_is_a_run_of_its_smoothed_rows(self):
        # A joint run's joint_map/K holds map_rows.csv only: its poses are the smoothed trajectory.
        os.makedirs(self.path("map"))
        write_csv(self.path("map", "map_rows.csv"),
                  ["row", "time", "distance", "heading_increment", "roll", "north", "east",
                   "heading"], [[0, 0.0, 0.0, 0.5, 0.01, 3.0, 4.0, 0.5],
                                [1, 0.1, 0.5, 0.0, 0.02, 3.4, 4.3, 0.5]])
        runs = wio.read_run_trajectories(self.path("map"))
        self.assertEqual(list(runs), ["smoothed"])
        np.testing.assert_array_equal(runs["smoothed"].north, [3.0, 3.4])
        np.testing.assert_array_equal(runs["smoothed"].east, [4.0, 4.3])
        write_csv(self.path("map", "map_rows.csv"), ["row", "time", "north"], [[0, 0.0, 1.0]])
        with self.assertRaises(wio.DataFileError) as caught:
            wio.read_run_trajectories(self.path("map"))
        self.assertIn("map_rows.csv", str(caught.exception))

    def test_empty_run_folder(self):
        os.makedirs(self.path("run"))
        with self.assertRaises(wio.DataFileError) as caught:
            wio.read_run_trajectories(self.path("run"))
        self.assertIn("no trajectories found", str(caught.exception))

    def test_tum_heading_round_trip_near_pi(self):
        headings = np.radians([0.0, 90.0, 179.9, -179.9, -90.0, 45.0])
        t = trajectory(np.arange(6.0), np.arange(6.0), -np.arange(6.0), headings, "x")
        back = wio.read_tum(write_tum(self.path("x.tum"), t))
        np.testing.assert_allclose(wio.wrap_angle(back.heading - headings), 0.0, atol=1e-9)
        np.testing.assert_allclose(back.north, t.north)

    def test_tum_with_wrong_field_count(self):
        with open(self.path("bad.tum"), "w") as out:
            out.write("0 1 2 0 0 0 1\n")
        with self.assertRaises(wio.DataFileError) as caught:
            wio.read_tum(self.path("bad.tum"))
        self.assertIn("line 1: expected 8 fields", str(caught.exception))

    def test_csv_and_tum_of_a_run_agree_and_tum_is_the_fallback(self):
        self.make_fake()
        from_csv = wio.read_run_trajectories(self.path("run"))
        self.assertEqual(list(from_csv), ["dr", "filter", "best", "smoothed"])
        os.remove(self.path("run", "trajectories.csv"))
        from_tum = wio.read_run_trajectories(self.path("run"))
        self.assertEqual(list(from_tum), list(from_csv))
        for name in from_csv:
            np.testing.assert_allclose(from_tum[name].north, from_csv[name].north, atol=1e-8)
            np.testing.assert_allclose(
                wio.wrap_angle(from_tum[name].heading - from_csv[name].heading), 0, atol=1e-9)

    def test_loops_with_a_text_status_column(self):
        self.make_fake()
        loops = wio.read_loops(self.path("run", "loops.csv"))
        self.assertGreater(loops.get("time").size, 3)
        self.assertNotIn("status", loops.columns)  # kept as text, not an error
        fate = evaluate.closure_fates(loops)
        self.assertEqual(fate.size, loops.get("time").size)
        self.assertGreater(np.sum(fate == evaluate.REJECTED), 0)
        self.assertGreater(np.sum(fate == evaluate.USED), 0)

    def test_closure_fates_from_back_end_columns(self):
        header = ["row", "time", "matched_row", "matched_time", "correlation", "n_above"]
        base = [[10, 1.0, 2, 0.1, 0.9, 3], [11, 1.1, 3, 0.2, 0.8, 3], [12, 1.2, 4, 0.3, 0.7, 3]]
        cases = {
            "weight_rejected": (["weight", "rejected"], [[1.0, 0], [0.2, 0], [0.0, 1]]),
            "text_flags": (["rejected"], [["false"], ["false"], ["true"]]),
            "status": (["status"], [["used"], ["down-weighted"], ["rejected"]]),
        }
        for name, (extra, values) in cases.items():
            path = write_csv(self.path(f"{name}.csv"), header + extra,
                             [b + v for b, v in zip(base, values)])
            fate = evaluate.closure_fates(wio.read_loops(path))
            expected = [evaluate.USED, evaluate.USED, evaluate.REJECTED] if name == "text_flags" \
                else [evaluate.USED, evaluate.DOWNWEIGHTED, evaluate.REJECTED]
            self.assertEqual(fate.tolist(), expected, name)
        plain = write_csv(self.path("plain.csv"), header, base)
        self.assertEqual(evaluate.closure_fates(wio.read_loops(plain)).tolist(), [0, 0, 0])

    def test_dr_reader_and_integration(self):
        truth = self.make_fake()
        dr = wio.read_dr_file(self.path("sim", "dr.bin"))
        self.assertEqual(dr.shape, (truth["time"].size, 4))
        with open(self.path("short.bin"), "wb") as out:
            out.write(b"\0" * 40)
        with self.assertRaises(wio.DataFileError) as caught:
            wio.read_dr_file(self.path("short.bin"))
        self.assertIn("not a positive multiple of 32", str(caught.exception))
        # Exact increments (no drift, no scale) integrate back to the truth (midpoint rule
        # on arcs: small chord error only).
        fake_run.write_dr_bin(self.path("exact.bin"), truth, heading_drift_per_m=0.0, scale=1.0)
        integrated = wio.integrate_dr(wio.read_dr_file(self.path("exact.bin")))
        self.assertLess(np.max(np.hypot(integrated.north - truth["north"],
                                        integrated.east - truth["east"])), 0.05)
        self.assertAlmostEqual(integrated.heading[0], truth["heading"][0], places=12)

    def test_text_dr_columns_by_header_name_and_format_by_content(self):
        self.make_fake()
        dr = wio.read_dr_file(self.path("sim", "dr.bin"))
        # Swapped columns, a unit in degrees, an extra column, tab separated, named .dat.
        with open(self.path("swapped.dat"), "w") as out:
            out.write("roll [deg]\tspeed\tTime\tdphi\tDistance_m\n")
            for r in dr:
                out.write(f"{math.degrees(r[3])!r}\t1\t{r[0]!r}\t{r[2]!r}\t{r[1]!r}\n")
        text = wio.read_dr_file(self.path("swapped.dat"))
        np.testing.assert_array_equal(text[:, :3], dr[:, :3])
        np.testing.assert_allclose(text[:, 3], dr[:, 3], rtol=0, atol=1e-15)
        # Without a header, the names given (as lap_consistency.py --columns does).
        with open(self.path("bare.txt"), "w") as out:
            for r in dr:
                out.write(f"{r[2]!r} {r[0]!r} {r[1]!r} {r[3]!r}\n")
        np.testing.assert_array_equal(
            wio.read_dr_file(self.path("bare.txt"), ["dphi", "t", "d", "roll"]), dr)
        with self.assertRaises(wio.UsageError):
            wio.read_dr_file(self.path("bare.txt"), ["dphi", "t", "d"])
        done = run_script("lap_consistency.py", ["--dr", self.path("bare.txt"), "--columns",
                                                 "dphi,t,d,roll"])
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("| dr (integrated) |", done.stdout)
        # Binary named .csv is binary.
        shutil.copy(self.path("sim", "dr.bin"), self.path("binary.csv"))
        np.testing.assert_array_equal(wio.read_dr_file(self.path("binary.csv")), dr)
        for name, content, message in (
                ("bare.csv", "0,0,0.2,0\n", "no header line"),
                ("twice.csv", "time,d,dphi,roll,bank\n0,0,0,0,0\n", "more than one roll"),
                ("none.csv", "time,d,speed,roll\n0,0,0,0\n", "no heading_increment column"),
                ("km.csv", "time,distance [km],dphi,roll\n0,0,0,0\n", "unit 'km'")):
            with open(self.path(name), "w") as out:
                out.write(content)
            with self.assertRaises(wio.DataFileError) as caught:
                wio.read_dr_file(self.path(name))
            self.assertIn(message, str(caught.exception))

    def test_tum_is_enu(self):
        # Heading east (pi/2) at 3 m north, 4 m east: x = 4, y = 3, yaw 0.
        with open(self.path("enu.tum"), "w") as out:
            out.write("0 4 3 0 0 0 0 1\n1 4 3 0 0 0 0.7071067811865476 0.7071067811865476\n")
        t = wio.read_tum(self.path("enu.tum"))
        self.assertEqual((t.north[0], t.east[0]), (3.0, 4.0))
        self.assertAlmostEqual(t.heading[0], math.pi / 2, places=12)
        self.assertAlmostEqual(t.heading[1], 0.0, places=12)  # yaw 90 deg: north
        self.assertEqual(wio.tum_text(t).splitlines()[1].split()[1:3], ["4.000000000", "3.000000000"])

    def test_data_fraction_rows(self):
        self.assertEqual(wio.data_fraction_rows(11697, 0.5), 5848)
        self.assertEqual(wio.data_fraction_rows(10, 1.0), 10)
        with self.assertRaises(wio.UsageError):
            wio.data_fraction_rows(10, 0.0)


REVISIT_HEADER = list(wio.REVISIT_COLUMNS)


def revisit_line(revisit, first, last, offset, source, status, reason, lane=0.0, in_graph=3,
                 rejected=0):
    """A revisits.csv line as the back-end writes it (backend/smoother_io.h)."""
    return [revisit, first, last, f"{first - offset:.2f}", f"{last - offset:.2f}", last - first + 1,
            f"{offset:.3f}", "0.500", "0.3", source, "0.9100", "0.0500", lane, 3, in_graph,
            rejected, 0, 0.0 if rejected == in_graph else 1.0, 2.5, status, reason]


class RevisitsTest(TempDirTest):
    """revisits.csv: the reader, evaluate.py's summary of it and its bad files."""

    def write_revisits(self, truth):
        # The fake route's laps are `lap` rows long (0.5 m each): a revisit of the second lap's
        # first leg at the true offset, one 20 m off on the same road (rejected), and one of its
        # U-turn and return leg matched to the same lap's first leg (inconsistent), D / 2 = 45 m
        # of which the same-road check searches.
        lap = 2.0 * (2 * 80.0 + 2.0 * math.pi * 3.5)
        first = int(math.ceil(lap)) + 20
        return write_csv(self.path("run", "revisits.csv"), REVISIT_HEADER, [
            revisit_line(0, first, first + 80, lap, "located", "used", "agrees"),
            revisit_line(1, first + 100, first + 140, lap + 40, "fallback", "rejected",
                         "chi2 gate", rejected=3),
            revisit_line(2, first + 150, first + 200, 180, "located", "inconsistent",
                         "roll correlation", in_graph=0)])

    def test_summary_counts_statuses_reasons_and_true_revisits(self):
        truth = self.make_fake()
        self.write_revisits(truth)
        done = run_script("evaluate.py", ["--gt", self.path("sim", "ground_truth.csv"),
                                          "--run", self.path("run"), "--no-plots"])
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("Revisits (revisits.csv): 3, 2 located; by status: 1 used, 1 rejected, "
                      "1 inconsistent", done.stdout)
        self.assertIn("| rejected | 1 | 1 chi2 gate (0 true) | 0 | 1 |", done.stdout)
        self.assertIn("| used | 1 | 1 agrees (1 true) | 1 | 1 |", done.stdout)
        with open(self.path("run", "evaluation", "metrics.json")) as stream:
            summary = json.load(stream)["revisits"]
        self.assertEqual(summary["by_status"], {"used": 1, "rejected": 1, "inconsistent": 1})
        self.assertEqual(summary["by_reason"],
                         {"agrees": 1, "chi2 gate": 1, "roll correlation": 1})
        truth_counts = summary["truth"]
        self.assertEqual(truth_counts["true_by_status"],
                         {"used": 1, "rejected": 0, "inconsistent": 0})
        self.assertEqual(truth_counts["true_by_status_and_reason"]["used"], {"agrees": 1})
        self.assertEqual(truth_counts["same_road_by_status"],
                         {"used": 1, "rejected": 1, "inconsistent": 0})
        self.assertLess(truth_counts["separation_median_m_by_status"]["used"], 0.1)
        self.assertAlmostEqual(truth_counts["separation_median_m_by_status"]["rejected"], 20.0,
                               delta=0.5)
        # Without the truth: the counts alone.
        done = run_script("evaluate.py", ["--run", self.path("run"), "--no-plots"])
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("By reason: 1 agrees, 1 chi2 gate, 1 roll correlation", done.stdout)
        with open(self.path("run", "evaluation", "metrics.json")) as stream:
            summary = json.load(stream)["revisits"]
        self.assertEqual(summary["by_status"], {"used": 1, "rejected": 1, "inconsistent": 1})
        self.assertNotIn("truth", summary)

    def test_a_run_without_revisits_csv_has_no_summary(self):
        self.make_fake()
        self.assertIsNone(wio.read_revisits(self.path("run", "revisits.csv")))
        self.assertIsNone(evaluate.evaluate_run_without_truth(self.path("run"))["revisits"])

    def test_malformed_revisits_csv_is_one_line_exit_3(self):
        truth = self.make_fake()
        path = self.write_revisits(truth)
        with open(path, encoding="utf-8") as stream:
            good = stream.read()
        cases = [
            (good.replace(",rejected,chi2 gate", ",lost,chi2 gate"),
             "data row 2, column 'status': 'lost' is not used | downweighted"),
            (good.replace(",fallback,", ",guessed,"),
             "data row 2, column 'offset_source': 'guessed' is not located | pass pair | fallback"),
            (good.replace(",roll correlation\n", ",\n"),
             "data row 3, column 'reason': '' is not a reason"),
            (good.replace(",used,agrees", ",used,x,agrees"), "data row 1 has 22 fields"),
            (good.replace("0.9100", "high", 1), "data row 1, column 'roll_correlation'"),
            (good.replace(",reason\n", "\n"), "missing column 'reason'"),
        ]
        for text, expected in cases:
            with open(path, "w", encoding="utf-8") as stream:
                stream.write(text)
            with self.assertRaises(wio.DataFileError) as raised:
                wio.read_revisits(path)
            self.assertIn(expected, str(raised.exception))
            self.assertIn(path, str(raised.exception))
            done = run_script("evaluate.py", ["--run", self.path("run"), "--no-plots"])
            self.assertEqual(done.returncode, 3, expected)
            lines = done.stderr.strip().splitlines()
            self.assertEqual(len(lines), 1, done.stderr)
            self.assertIn(expected, lines[0])


class EvaluateCliTest(TempDirTest):
    def test_full_run_writes_metrics_table_and_plots(self):
        self.make_fake()
        done = run_script("evaluate.py", ["--gt", self.path("sim", "ground_truth.csv"),
                                          "--run", self.path("run")])
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("| DR (Wheel-INS) |", done.stdout)
        self.assertIn("| smoothed (pose graph) |", done.stdout)
        out = self.path("run", "evaluation")
        with open(os.path.join(out, "metrics.json")) as stream:
            result = json.load(stream)
        self.assertEqual(list(result["trajectories"]), ["dr", "filter", "best", "smoothed"])
        for name in ("trajectories.png", "errors.png", "terrain_map.png", "closures.png"):
            self.assertGreater(os.path.getsize(os.path.join(out, name)), 10000, name)
        # The JSON holds the same numbers the library computes.
        truth = wio.read_ground_truth(self.path("sim", "ground_truth.csv")).trajectory
        dr = wio.read_run_trajectories(self.path("run"))["dr"]
        self.assertAlmostEqual(result["trajectories"]["dr"]["position_rmse_m"],
                               metrics.trajectory_metrics(dr, truth)["position_rmse_m"],
                               places=12)
        self.assertEqual(result["closures"]["count"],
                         wio.read_loops(self.path("run", "loops.csv")).get("time").size)

    def test_run_without_smoothing_and_custom_output(self):
        self.make_fake(smoothed=False)
        done = run_script("evaluate.py", ["--gt", self.path("sim", "ground_truth.csv"),
                                          "--run", self.path("run"), "--output",
                                          self.path("out"), "--no-plots"])
        self.assertEqual(done.returncode, 0, done.stderr)
        with open(self.path("out", "metrics.json")) as stream:
            self.assertEqual(list(json.load(stream)["trajectories"]), ["dr", "filter", "best"])
        self.assertNotIn("smoothed", done.stdout)
        self.assertFalse(os.path.exists(self.path("out", "errors.png")))

    def test_missing_ground_truth_column_exits_3_with_one_line(self):
        self.make_fake()
        gt = write_csv(self.path("gt.csv"), ["time", "north", "heading"], [[0, 0, 0]])
        done = run_script("evaluate.py", ["--gt", gt, "--run", self.path("run")])
        self.assertEqual(done.returncode, 3)
        lines = done.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, done.stderr)
        self.assertIn(gt, lines[0])
        self.assertIn("missing column 'east'", lines[0])
        self.assertFalse(os.path.exists(self.path("run", "evaluation", "metrics.json")))

    def test_missing_run_folder_exits_3(self):
        self.make_fake()
        done = run_script("evaluate.py", ["--gt", self.path("sim", "ground_truth.csv"),
                                          "--run", self.path("nothere")])
        self.assertEqual(done.returncode, 3)
        self.assertIn("run folder not found", done.stderr)

    def test_usage_error_exits_2(self):
        # --gt is optional now (runs without ground truth are evaluated by lap consistency);
        # --run is not.
        done = run_script("evaluate.py", ["--gt", os.path.join(self.dir, "gt.csv")])
        self.assertEqual(done.returncode, 2)
        self.assertIn("--run", done.stderr)


class GroundTruthMatchTest(TempDirTest):
    """evaluate.py refuses a ground truth that belongs to another input (exit 3, one line)."""

    def provenance(self, dr_sha, rows):
        with open(self.path("sim", "ground_truth.json"), "w", encoding="utf-8") as out:
            json.dump({"scenario": "parallel_roads", "seed": 3,
                       "dr": {"file": "dr.bin", "sha256": dr_sha, "rows": rows}}, out)

    def summary(self, input_path, sha):
        with open(self.path("run", "summary.json"), "w", encoding="utf-8") as out:
            json.dump({"provenance": {"input": input_path, "input_sha256": sha}}, out)

    def evaluate(self, *extra):
        return run_script("evaluate.py", ["--gt", self.path("sim", "ground_truth.csv"),
                                          "--run", self.path("run"), "--no-plots"] + list(extra))

    def test_the_run_of_another_simulation_is_refused_and_force_evaluates_it(self):
        truth = self.make_fake()
        self.provenance("a" * 64, truth["time"].size)
        self.summary(self.path("sim", "dr.bin"), "b" * 64)
        done = self.evaluate()
        self.assertEqual(done.returncode, 3, done.stderr)
        lines = done.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, done.stderr)
        self.assertIn("not the ground truth of this run", lines[0])
        self.assertIn("parallel_roads seed 3", lines[0])
        self.assertIn("--force", lines[0])
        self.assertFalse(os.path.exists(self.path("run", "evaluation", "metrics.json")))
        done = self.evaluate("--force")
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("| DR (Wheel-INS) |", done.stdout)

    def test_the_simulations_own_dr_file_and_an_ins_run_of_its_imu_file_pass(self):
        truth = self.make_fake()
        self.provenance("a" * 64, truth["time"].size)
        self.summary(self.path("sim", "dr.bin"), "a" * 64)
        self.assertEqual(self.evaluate().returncode, 0)
        # A run of `wheelslam ins`'s dr.bin: the ins folder's summary.json names the imu.bin.
        with open(self.path("sim", "ground_truth.json"), "w", encoding="utf-8") as out:
            json.dump({"dr": {"sha256": "a" * 64}, "imu": {"file": "imu.bin",
                                                          "sha256": "c" * 64}}, out)
        os.makedirs(self.path("ins"))
        with open(self.path("ins", "summary.json"), "w", encoding="utf-8") as out:
            json.dump({"provenance": {"input": "imu.bin", "input_sha256": "c" * 64}}, out)
        self.summary(self.path("ins", "dr.bin"), "d" * 64)
        done = self.evaluate()
        self.assertEqual(done.returncode, 0, done.stderr)

    def test_a_ground_truth_that_ends_before_the_run_is_refused_without_provenance(self):
        self.make_fake(laps=2)
        longer = fake_run.parallel_roads(laps=1, leg_m=80.0)  # the truth of a shorter drive
        fake_run.write_ground_truth(self.path("sim", "ground_truth.csv"), longer)
        done = self.evaluate()
        self.assertEqual(done.returncode, 3, done.stderr)
        self.assertRegex(done.stderr, r"it spans 1000\.000 to [0-9.]+ s, the run's trajectories "
                                      r"1000\.000 to [0-9.]+ s")
        self.assertEqual(self.evaluate("--force").returncode, 0)

    def test_a_run_that_starts_a_little_before_the_truth_passes_without_provenance(self):
        # As a DR file of `wheelslam ins`: its static seconds come before the drive's truth.
        truth = self.make_fake(laps=2)
        later = {name: values[40:] for name, values in truth.items()}  # 3.4 s later
        fake_run.write_ground_truth(self.path("sim", "ground_truth.csv"), later)
        done = self.evaluate()
        self.assertEqual(done.returncode, 0, done.stderr)

    def test_a_ground_truth_json_with_another_row_count_is_refused(self):
        truth = self.make_fake()
        self.provenance("a" * 64, truth["time"].size + 7)
        self.summary(self.path("sim", "dr.bin"), "a" * 64)
        done = self.evaluate()
        self.assertEqual(done.returncode, 3, done.stderr)
        self.assertIn(f"{truth['time'].size + 7}", done.stderr)


if __name__ == "__main__":
    unittest.main()
