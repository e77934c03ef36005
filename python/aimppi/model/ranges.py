"""The training ranges of a data set: what the planner checks each scene against.

Written into the model file's metadata by `aimppi.model.export --data DIR`
(key "training_ranges", a JSON string; docs/planner.md, "Outside the
training ranges"). Measured over every 0.1 s step of the training split's
episodes, positions as the planner sees them: the ego's state (x, y), the
agents' box centres.

  agent_speed         [min, max] speed of every non-ego vehicle within agent_radius
  ego_speed           [min, max] of the ego
  agent_distance_max  largest ego-agent distance among agents within agent_radius
  agent_gap_min       smallest distance of an agent to the nearest other agent
                      (steps with one agent left out); the simulator's agents
                      never touch each other, so the minimum is a real state
  agents_max          most agents within agent_radius at one step

  /usr/bin/python3 -m aimppi.model.ranges --data DIR   # prints the JSON
"""
import argparse
import json
import sys

import numpy as np

AGENT_RADIUS = 60.0  # m, the planner's default PredictionOptions::agent_radius


def episode_features(path, radius=AGENT_RADIUS):
    """Per-episode arrays: agent speeds, ego speeds, distances, gaps, counts."""
    z = np.load(path)
    ego = z["ego"][:, :2]                      # [K, 2] state position
    ego_v = z["ego"][:, 3]
    ag = z["agents"].astype(np.float64)        # [K, N, 4]
    pos, v = ag[..., :2], ag[..., 3]
    finite = np.isfinite(pos).all(-1)
    dist = np.linalg.norm(pos - ego[:, None], axis=-1)
    near = finite & (dist <= radius)
    gaps = np.empty(0)
    if ag.shape[1] > 1:
        d = np.linalg.norm(pos[:, :, None] - pos[:, None], axis=-1)   # [K, N, N]
        d[:, np.arange(ag.shape[1]), np.arange(ag.shape[1])] = np.inf
        d = np.where(finite[:, None, :] & finite[:, :, None], d, np.inf)
        nearest = d.min(-1)
        gaps = nearest[near & np.isfinite(nearest)]
    return v[near], ego_v, dist[near], gaps, near.sum(1)


def training_ranges(files, radius=AGENT_RADIUS):
    sv, se, sd, sg, sc = [], [], [], [], []
    for f in files:
        v, e, d, g, c = episode_features(f, radius)
        sv.append(v), se.append(e), sd.append(d), sg.append(g), sc.append(c)
    v, e, d, g, c = (np.concatenate(x) for x in (sv, se, sd, sg, sc))
    return {"version": 1, "agent_radius": radius,
            "agent_speed": [float(v.min()), float(v.max())],
            "ego_speed": [float(e.min()), float(e.max())],
            "agent_distance_max": float(d.max()),
            "agent_gap_min": float(g.min()),
            "agents_max": int(c.max()),
            "episodes": len(files), "agent_steps": int(len(v))}


def main(argv=None):
    from . import data
    p = argparse.ArgumentParser(prog="aimppi.model.ranges")
    p.add_argument("--data", required=True)
    a = p.parse_args(argv)
    files = [f for f in data.episode_files(a.data) if data.split_of(f) == "train"]
    json.dump(training_ranges(files), sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
