"""Readers of aimppi simulator episodes (.npz) and data sets.

An episode file is a NumPy .npz archive (see docs/simulator.md):

  time         (K,)      float64  s, 0, 0.1, ...
  ego          (K, 5)    float64  rear axle x, y [m], heading [rad], speed [m/s], steering [rad]
  ego_box      (K, 3)    float64  box centre x, y, heading
  ego_control  (K, 2)    float64  effective accel [m/s^2], steering rate [rad/s] after step k
  agents       (K, N, 4) float32  box centre x, y, heading, speed
  agent_mode   (K, N)    uint8    hidden label: 0 free, 1 yield, 2 follow_ego, 3 block, 4 ignore
  agent_cue    (K, N)    uint8    hidden label: 1 where the ego's state is an intent cue for it
  agent_ids    (N,)      int32
  agent_params (N, 15)   float64  names in meta["agent_param_names"]
  agent_coop   (N,)      float64  hidden cooperativeness c in [0, 1]
  reports      (K, C)    float64  controller channels, names in meta["report_channels"]
  plans        (K, P, 2) float32  planned path (planner controller only)
  lane_points  (M, 2), lane_offsets (L+1,), lane_info (L, 4: id, type, width, speed limit)
  barriers     (B, 5)    x, y, heading, length, width
  route        (R, 2)    the ego's target path
  meta         uint8     JSON text: scenario, seed, config, policy, policy_params,
                         policy_independent, vehicle, termination, metrics, ...
"""

import csv
import json
import os

import numpy as np


class Episode:
    """One episode: every array of the file as an attribute, plus `meta`."""

    def __init__(self, arrays, meta):
        self.meta = meta
        self._arrays = arrays
        for k, v in arrays.items():
            setattr(self, k, v)

    @property
    def num_steps(self):
        return int(self.time.shape[0])

    @property
    def num_agents(self):
        return int(self.agents.shape[1])

    @property
    def dt(self):
        return float(self.meta["dt"])

    def lanes(self):
        """List of (id, type, width, points (n, 2)) per lane."""
        out = []
        for i in range(self.lane_info.shape[0]):
            a, b = int(self.lane_offsets[i]), int(self.lane_offsets[i + 1])
            lid, ltype, width, _ = self.lane_info[i]
            out.append((int(lid), int(ltype), float(width), self.lane_points[a:b]))
        return out

    def report(self, name):
        """One controller channel over time (K,)."""
        return self.reports[:, self.meta["report_channels"].index(name)]

    def agent_param(self, name):
        return self.agent_params[:, self.meta["agent_param_names"].index(name)]

    def ego_size(self):
        v = self.meta["vehicle"]
        return float(v["length"]), float(v["width"])


def load_episode(path):
    """Reads one .npz episode file."""
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files if k != "meta"}
        meta = json.loads(bytes(z["meta"]).decode("utf-8"))
    if meta.get("format") != "aimppi-episode":
        raise ValueError("%s: not an aimppi episode (format %r)" % (path, meta.get("format")))
    return Episode(arrays, meta)


def load_manifest(dataset_dir):
    """The data set's manifest.csv as a list of dicts (numbers converted)."""
    ints = {"index", "seed", "independent", "steps", "agents", "task_done", "collision", "deadlock"}
    rows = []
    with open(os.path.join(dataset_dir, "manifest.csv"), newline="") as f:
        for r in csv.DictReader(f):
            for k in ints:
                r[k] = int(r[k])
            r["mean_coop"] = float(r["mean_coop"])
            rows.append(r)
    return rows


def iter_dataset(dataset_dir, split=None, scenario=None, policy=None):
    """Yields (manifest row, Episode) for the episodes matching the filters."""
    for r in load_manifest(dataset_dir):
        if split is not None and r["file"].split("/")[0] != split:
            continue
        if scenario is not None and r["scenario"] != scenario:
            continue
        if policy is not None and r["policy"] != policy:
            continue
        yield r, load_episode(os.path.join(dataset_dir, r["file"]))
