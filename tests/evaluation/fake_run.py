#!/usr/bin/python3
"""Synthetic files in wheelslam's formats, for testing the evaluation scripts without the C++.

A test double only: the route (two parallel roads joined by U-turns, like Seq. 1), its ground
truth and a "run" whose trajectories are the truth plus known, seeded errors. Nothing here is an
estimator; it writes the files interfaces.md describes so the readers, metrics, plots and the
Monte-Carlo driver can be exercised end to end.
"""

from __future__ import annotations

import math
import os
import struct
from typing import Dict

import numpy as np

ROW_SPACING_M = 0.5


def parallel_roads(laps: int = 3, leg_m: float = 120.0, road_gap_m: float = 7.0,
                   speed: float = 5.9, start_time: float = 1000.0,
                   initial_heading: float = math.radians(27.58)) -> Dict[str, np.ndarray]:
    """Truth sampled every 0.5 m: legs of `leg_m` out and back, U-turns of radius gap / 2."""
    radius = 0.5 * road_gap_m
    lap_length = 2.0 * leg_m + 2.0 * math.pi * radius
    s = np.arange(0.0, laps * lap_length + 1e-9, ROW_SPACING_M)
    u = np.mod(s, lap_length)
    forward = np.zeros_like(u)
    left = np.zeros_like(u)
    yaw = np.zeros_like(u)
    a = u < leg_m                                    # out on the first road
    forward[a], left[a], yaw[a] = u[a], 0.0, 0.0
    b = (u >= leg_m) & (u < leg_m + math.pi * radius)  # U-turn to the left
    angle = (u[b] - leg_m) / radius
    forward[b] = leg_m + radius * np.sin(angle)
    left[b] = radius * (1.0 - np.cos(angle))
    yaw[b] = -angle                                  # turning left: heading decreases
    c = (u >= leg_m + math.pi * radius) & (u < 2 * leg_m + math.pi * radius)
    forward[c] = leg_m - (u[c] - leg_m - math.pi * radius)
    left[c] = road_gap_m
    yaw[c] = -math.pi
    d = u >= 2 * leg_m + math.pi * radius            # U-turn back
    angle = (u[d] - 2 * leg_m - math.pi * radius) / radius
    forward[d] = -radius * np.sin(angle)
    left[d] = road_gap_m - radius * (1.0 - np.cos(angle))
    yaw[d] = -math.pi - angle
    heading = initial_heading + yaw
    # Rotate the local frame (forward along the initial heading, left = towards -90 deg).
    north = forward * math.cos(initial_heading) + left * math.cos(initial_heading - 0.5 * math.pi)
    east = forward * math.sin(initial_heading) + left * math.sin(initial_heading - 0.5 * math.pi)
    north -= north[0]
    east -= east[0]
    time = start_time + s / speed
    # Bank: a smooth function of the place, sign flipped with the direction of travel.
    place = np.where(u < lap_length / 2, u, lap_length - u)
    bank = math.radians(1.6) * (-1.0 + 0.4 * np.sin(place / 9.0) + 0.3 * np.sin(place / 23.0))
    return {"time": time, "north": north, "east": east,
            "heading": np.mod(heading + math.pi, 2 * math.pi) - math.pi, "bank": bank,
            "distance": s}


def write_ground_truth(path: str, truth: Dict[str, np.ndarray]) -> None:
    with open(path, "w", encoding="utf-8") as out:
        out.write("time,north,east,heading,bank,row\n")
        for i in range(truth["time"].size):
            out.write(f"{truth['time'][i]:.6f},{truth['north'][i]:.9f},{truth['east'][i]:.9f},"
                      f"{truth['heading'][i]:.12f},{truth['bank'][i]:.12f},{i}\n")


def write_dr_bin(path: str, truth: Dict[str, np.ndarray], heading_drift_per_m: float = 4e-5,
                 scale: float = 1.005) -> None:
    """DR rows: row 0 holds the initial heading; later rows the (biased) increments."""
    heading = np.unwrap(truth["heading"])
    with open(path, "wb") as out:
        for i in range(truth["time"].size):
            if i == 0:
                row = (truth["time"][0], 0.0, heading[0], truth["bank"][0])
            else:
                row = (truth["time"][i], ROW_SPACING_M * scale,
                       heading[i] - heading[i - 1] + heading_drift_per_m * ROW_SPACING_M,
                       truth["bank"][i])
            out.write(struct.pack("<4d", *row))


def perturbed(truth: Dict[str, np.ndarray], rng: np.random.Generator, position_sigma: float,
              heading_sigma: float, drift: float = 0.0) -> Dict[str, np.ndarray]:
    """Truth plus a smooth random error (low-pass noise) and an optional growing drift."""
    n = truth["time"].size
    kernel = np.ones(41) / 41.0
    smooth = lambda: np.convolve(rng.normal(size=n + 40), kernel, mode="valid") * math.sqrt(41)
    growth = drift * truth["distance"]
    return {
        "north": truth["north"] + position_sigma * smooth() + growth,
        "east": truth["east"] + position_sigma * smooth(),
        "heading": truth["heading"] + heading_sigma * smooth(),
    }


def write_run(directory: str, truth: Dict[str, np.ndarray], seed: int, particles: int,
              smoothed: bool = True, with_csv: bool = True) -> Dict[str, Dict[str, np.ndarray]]:
    """A fake run folder: trajectories whose error shrinks with the particle count, loops, map."""
    os.makedirs(directory, exist_ok=True)
    rng = np.random.default_rng(seed * 7919 + particles)
    sigma = 2.0 / math.sqrt(particles / 100.0)
    trajectories = {
        "dr": perturbed(truth, np.random.default_rng(seed), 0.3, 0.002, drift=0.01),
        "filter": perturbed(truth, rng, sigma, 0.01),
        "best": perturbed(truth, rng, 0.7 * sigma, 0.008),
    }
    if smoothed:
        trajectories["smoothed"] = perturbed(truth, rng, 0.3 * sigma, 0.004)
    names = list(trajectories)
    n = truth["time"].size
    if with_csv:
        with open(os.path.join(directory, "trajectories.csv"), "w", encoding="utf-8") as out:
            out.write("row,time," + ",".join(f"{k}_north,{k}_east,{k}_heading"
                                             for k in names) + "\n")
            for i in range(n):
                fields = [str(i), f"{truth['time'][i]:.6f}"]
                for k in names:
                    t = trajectories[k]
                    fields += [f"{t['north'][i]:.9f}", f"{t['east'][i]:.9f}",
                               f"{t['heading'][i]:.12f}"]
                out.write(",".join(fields) + "\n")
    for k in names:
        t = trajectories[k]
        with open(os.path.join(directory, f"trajectory_{k}.tum"), "w", encoding="utf-8") as out:
            out.write("# time x(east) y(north) z qx qy qz qw\n")
            for i in range(n):
                yaw = 0.5 * math.pi - t['heading'][i]
                out.write(f"{truth['time'][i]:.6f} {t['east'][i]:.9f} {t['north'][i]:.9f} 0 0 0 "
                          f"{math.sin(0.5 * yaw):.12f} {math.cos(0.5 * yaw):.12f}\n")
    # Closures: every 40th row of the later laps matched to the same place one lap earlier.
    lap_rows = int(np.argmax(truth["distance"] >= truth["distance"][-1] / 3.0))
    with open(os.path.join(directory, "loops.csv"), "w", encoding="utf-8") as out:
        out.write("row,time,matched_row,matched_time,correlation,n_above,status\n")
        for row in range(lap_rows + 200, n, 40):
            matched = row - lap_rows + (3 if row % 80 else -2)
            out.write(f"{row},{truth['time'][row]:.6f},{matched},{truth['time'][matched]:.6f},"
                      f"{0.6 + 0.3 * ((row // 40) % 3) / 2:.6f},3,"
                      f"{'rejected' if (row // 40) % 5 == 0 else 'used'}\n")
    best = trajectories["best"]
    cell = 1.5
    keys = np.stack((np.floor(best["north"] / cell), np.floor(best["east"] / cell)), axis=1)
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    with open(os.path.join(directory, "terrain_map.csv"), "w", encoding="utf-8") as out:
        out.write("cell_north,cell_east,center_north,center_east,bank,visits,first_row\n")
        for c in range(unique.shape[0]):
            members = np.flatnonzero(inverse == c)
            out.write(f"{int(unique[c, 0])},{int(unique[c, 1])},{(unique[c, 0] + 0.5) * cell:.3f},"
                      f"{(unique[c, 1] + 0.5) * cell:.3f},{np.mean(truth['bank'][members]):.9f},"
                      f"{members.size},{members[0]}\n")
    with open(os.path.join(directory, "summary.json"), "w", encoding="utf-8") as out:
        out.write('{"fake": true, "particles": %d, "seed": %d}\n' % (particles, seed))
    return trajectories
