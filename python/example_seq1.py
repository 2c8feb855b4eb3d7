#!/usr/bin/env python3
"""wheelslam from Python, notebook style: Seq. 1 (or any config) through the pipeline.

Usage: PYTHONPATH=build/python /usr/bin/python3 python/example_seq1.py [CONFIG] [OUTPUT_DIR]
(defaults: config/seq1.yaml, runs/seq1_python). Writes the files of `wheelslam run` (without
summary.json) and, with matplotlib, trajectories.png into OUTPUT_DIR.
"""
import sys

import wheelslam

config = sys.argv[1] if len(sys.argv) > 1 else "config/seq1.yaml"
output = sys.argv[2] if len(sys.argv) > 2 else "runs/seq1_python"

# The user code: options from the same config as `wheelslam run`, rows from its input.path
# (or wheelslam.run(options, rows) with an (N, 4) numpy array), results as numpy arrays.
options = wheelslam.Options(config, set=sys.argv[3:])
result = wheelslam.run(options)
print(result.counts)
print("closures in the best lineage:", len(result.closures["row"]))
print("last pose (time, north, east, heading): filter", result.filter[-1], "smoothed", result.smoothed[-1])
result.write(output)

try:  # a figure, when matplotlib is there
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(0)
fig, ax = plt.subplots(figsize=(7, 6))
for name in ("dead_reckoning", "filter", "best", "smoothed"):
    t = getattr(result, name)
    if t is not None:
        ax.plot(t[:, 2], t[:, 1], label=name, lw=0.8)  # east right, north up
ax.set_xlabel("east [m]")
ax.set_ylabel("north [m]")
ax.set_aspect("equal")
ax.legend()
fig.savefig(f"{output}/trajectories.png", dpi=120)
print("wrote", f"{output}/trajectories.png")
