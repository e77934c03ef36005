#!/usr/bin/env python3
"""Plot of the path-tracking demo: route and driven trajectory, lateral error.

usage: plot_tracking.py LOG.json OUT.png   (LOG written by `aimppi run --plot`)
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    with open(argv[1]) as f:
        log = json.load(f)
    route = np.asarray(log["route"], dtype=float)
    traj = np.asarray(log["trajectory"], dtype=float)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    ax.plot(route[:, 0], route[:, 1], "k--", lw=1, label="route")
    sc = ax.scatter(traj[:, 1], traj[:, 2], c=traj[:, 4], s=6, cmap="viridis", label="ego")
    fig.colorbar(sc, ax=ax, label="speed [m/s]")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper left")
    ax.set_title("closed-loop path tracking")
    # Lateral error by brute force against the route segments.
    a, b = route[:-1], route[1:]
    d = b - a
    err = []
    for p in traj[:, 1:3]:
        t = np.clip(((p - a) * d).sum(1) / (d * d).sum(1), 0, 1)
        err.append(np.min(np.hypot(*(a + t[:, None] * d - p).T)))
    ax2.plot(traj[:, 0], err)
    ax2.axhline(0.2, color="r", lw=0.8, ls=":")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("distance to route [m]")
    ax2.set_title("tracking error")
    fig.tight_layout()
    fig.savefig(argv[2], dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
