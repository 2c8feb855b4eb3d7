#!/usr/bin/python3
"""Shared helpers for the evaluation tests: paths, imports and running the scripts."""

import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
from typing import List, Optional

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.environ.get("WHEELSLAM_SOURCE_DIR",
                            os.path.dirname(os.path.dirname(HERE)))
EVALUATION_DIR = os.path.join(SOURCE_DIR, "evaluation")
SHARED_DATA = os.environ.get("WHEELSLAM_SHARED_DATA",
                             os.path.join(SOURCE_DIR, "..", "shared", "data"))
EXE = os.environ.get("WHEELSLAM_EXE", os.path.join(SOURCE_DIR, "build", "wheelslam"))
PYTHON = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable

for path in (EVALUATION_DIR, HERE):
    if path not in sys.path:
        sys.path.insert(0, path)

import wheelslam_io as wio  # noqa: E402


def trajectory(time, north, east, heading, name="t") -> "wio.Trajectory":
    return wio.Trajectory(name, np.asarray(time, float), np.asarray(north, float),
                          np.asarray(east, float), np.asarray(heading, float), name)


def write_csv(path: str, header: List[str], rows) -> str:
    with open(path, "w", encoding="utf-8") as out:
        out.write(",".join(header) + "\n")
        for row in rows:
            out.write(",".join(str(v) for v in row) + "\n")
    return path


def write_tum(path: str, t: "wio.Trajectory") -> str:
    """TUM in ENU, written here by hand (not with the reader's module): x = east, y = north,
    yaw = pi/2 - heading counter-clockwise from east."""
    with open(path, "w", encoding="utf-8") as out:
        out.write("# time x(east) y(north) z qx qy qz qw\n")
        for i in range(len(t)):
            yaw = 0.5 * math.pi - t.heading[i]
            out.write(f"{t.time[i]:.6f} {t.east[i]:.9f} {t.north[i]:.9f} 0 0 0 "
                      f"{math.sin(0.5 * yaw):.12f} {math.cos(0.5 * yaw):.12f}\n")
    return path


def run_script(script: str, args: List[str], cwd: Optional[str] = None):
    """Runs evaluation/<script> with /usr/bin/python3; returns the CompletedProcess."""
    return subprocess.run([PYTHON, os.path.join(EVALUATION_DIR, script)] + args,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd,
                          check=False)


class ProgramTest(unittest.TestCase):
    """Tests that run the built program, each class in a temporary folder of its own (`dir`);
    skipped, saying why, without the program."""
    prefix = "wheelslam_test_"

    @classmethod
    def setUpClass(cls):
        if not os.access(EXE, os.X_OK):
            raise unittest.SkipTest(f"{EXE} not built")
        cls.dir = tempfile.mkdtemp(prefix=cls.prefix)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def wheelslam(self, *args):
        done = subprocess.run([EXE, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, check=False)
        self.assertEqual(done.returncode, 0, done.stderr[-2000:])
