"""A tiny stand-in for `aimppi gen-data`: episodes in the simulator's .npz layout.

Used by the unit tests (and before the simulator existed). One on-ramp-like
scene: a main lane along +x and a ramp joining it at the origin; the ego comes
down the ramp at a speed drawn independently of the agents; main-lane agents
follow IDM and slow down for the ego when their cooperativeness is high.
"""
import json
import os

import numpy as np

DT = 0.1


def arc_vocabulary(rng, size):
    """A motion-token vocabulary of `size` constant-curvature arcs (token 0
    standing still): 5 poses at 0.1 s each, speed in [0, 15) m/s, curvature
    in [-0.08, 0.08) 1/m, drawn from `rng` (for random test models)."""
    vocab = np.zeros((size, 5, 3), np.float32)
    for k in range(1, size):
        v, c = rng.uniform(0, 15), rng.uniform(-0.08, 0.08)
        for j in range(5):
            s = v * 0.1 * (j + 1)
            vocab[k, j] = [np.sin(c * s) / c, (1 - np.cos(c * s)) / c, c * s]
    return vocab


def _lanes():
    main = np.stack([np.linspace(-120, 80, 81), np.zeros(81)], 1)
    ang = np.deg2rad(20.0)
    ramp = np.stack([-np.cos(ang) * np.linspace(60, 0, 25), -np.sin(ang) * np.linspace(60, 0, 25)], 1)
    return [main, ramp]


def _along(path, s):
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    cum = np.concatenate([[0], np.cumsum(seg)])
    s = np.clip(s, 0, cum[-1] - 1e-6)
    i = np.searchsorted(cum, s, side="right") - 1
    t = (s - cum[i]) / seg[i]
    p = path[i] + t[..., None] * (path[i + 1] - path[i])
    d = path[i + 1] - path[i]
    return p, np.arctan2(d[..., 1], d[..., 0])


def episode(seed, steps=150, agents=3):
    rng = np.random.default_rng(seed)
    main, ramp = _lanes()
    v_ego = rng.uniform(3.0, 9.0)          # the ego's manoeuvre: independent of the agents
    coop = rng.uniform(0, 1, agents)
    s = 120.0 - 30.0 - np.arange(agents) * rng.uniform(10, 16, agents).cumsum()
    v = rng.uniform(5, 8, agents)
    v0 = v.copy()
    s_ego = 0.0
    ego_xy, ego_h, ag = [], [], []
    modes = []
    for k in range(steps):
        if s_ego < 60:
            p, h = _along(ramp, np.array(s_ego))
        else:
            p, h = _along(main, np.array(120 + s_ego - 60))
        ego_xy.append(p)
        ego_h.append(h)
        pa, ha = _along(main, s)
        ag.append(np.concatenate([pa, ha[:, None], v[:, None]], 1))
        # Agents: free-road IDM, plus yielding to a merging ego when cooperative.
        acc = 1.5 * (1 - (v / v0) ** 4)
        gap = np.concatenate([[np.inf], s[:-1] - s[1:] - 5.0])
        acc = np.minimum(acc, np.where(gap < 8, -3.0, 1.5))
        t_ego = max(60 - s_ego, 0) / max(v_ego, 0.1)
        t_ag = np.maximum(120 - s, 0) / np.maximum(v, 0.1)
        yielding = (s_ego < 60) & (120 - s > 0) & (t_ego < coop * t_ag * 1.5)
        acc = np.where(yielding, np.minimum(acc, -2.0), acc)
        modes.append(yielding.astype(np.uint8))
        v = np.maximum(v + acc * DT, 0.0)
        s = s + v * DT
        s_ego += v_ego * DT
    ego_xy, ego_h = np.array(ego_xy), np.array(ego_h)
    box = np.concatenate([ego_xy, ego_h[:, None]], 1)
    off = 1.4  # rear axle = box centre - 1.4 m along the heading
    rear = np.stack([box[:, 0] - off * np.cos(box[:, 2]), box[:, 1] - off * np.sin(box[:, 2]),
                     box[:, 2], np.full(steps, v_ego), np.zeros(steps)], 1)
    lanes = _lanes()
    meta = {"format": "aimppi-episode", "version": 1, "scenario": "onramp-merge", "seed": seed,
            "policy": "random", "policy_independent": True, "dt": DT, "num_steps": steps,
            "num_agents": agents, "task": "merge", "route_marks": {"conflict_s": 60.0},
            "policy_params": {"speed": v_ego}}
    route = np.concatenate([ramp, main[main[:, 0] > 0]], 0)
    return {
        "time": np.arange(steps) * DT, "ego": rear, "ego_box": box,
        "ego_control": np.zeros((steps, 2)),
        "agents": np.array(ag, dtype=np.float32), "agent_mode": np.array(modes, dtype=np.uint8),
        "agent_ids": np.arange(1, agents + 1, dtype=np.int32),
        "agent_coop": coop, "agent_params": np.zeros((agents, 12)),
        "lane_points": np.concatenate(lanes, 0),
        "lane_offsets": np.array([0, len(lanes[0]), len(lanes[0]) + len(lanes[1])], np.int32),
        "lane_info": np.array([[0, 0, 3.5, 13.9], [1, 1, 3.5, 13.9]]),
        "route": route, "barriers": np.zeros((0, 5)),
        "meta": np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8),
    }


def write_dataset(root, episodes, seed=0):
    """root/{train,val,test}/ep_XXXXX.npz, 80/10/10."""
    paths = []
    for i in range(episodes):
        split = "train" if i % 10 < 8 else "val" if i % 10 == 8 else "test"
        os.makedirs(os.path.join(root, split), exist_ok=True)
        p = os.path.join(root, split, "ep_%05d.npz" % i)
        np.savez(p, **episode(seed * 100000 + i))
        paths.append(p)
    return paths
