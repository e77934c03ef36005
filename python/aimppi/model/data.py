"""The simulator's episodes (.npz, docs/simulator.md) as tokenised training windows.

An episode becomes a Scene: every vehicle (ego first) tokenised by rolling
matching, the map cut into segments, and the teacher-forced graph of all
steps. Model step s is token boundary s+1: pose = reconstructed end of token
s (the token from boundary s to s+1), so a trajectory of B tokens gives B
steps and the target of step s is the token of step s+1.
"""
import glob
import json
import os

import numpy as np
import torch

from . import graph, map_tokens, tokens

LANE_TYPES = 4


def load_episode(path):
    """Raw episode: poses [A, K, 3] (box centres, ego first), valid, lanes, meta, coop."""
    z = np.load(path)
    meta = json.loads(z["meta"].tobytes().decode())  # JSON text stored as uint8
    ego = z["ego_box"][None].astype(np.float64)                       # [1, K, 3]
    agents = z["agents"].astype(np.float64).transpose(1, 0, 2)[..., :3]  # [N, K, 3]
    poses = np.concatenate([ego, agents], 0)
    pts, off, info = z["lane_points"], z["lane_offsets"], z["lane_info"]
    lanes = [(pts[off[i]:off[i + 1]], int(info[i, 1])) for i in range(len(info))]
    coop = np.concatenate([[np.nan], z["agent_coop"]])
    mode = np.concatenate([np.zeros((len(z["time"]), 1), np.uint8), z["agent_mode"]], 1)
    return {"poses": poses, "valid": np.isfinite(poses).all(-1), "lanes": lanes, "meta": meta,
            "lane_ids": info[:, 0].astype(int), "ego_speed": z["ego"][:, 3],
            "coop": coop, "mode": mode, "route": z["route"], "path": path,
            "agent_params": z["agent_params"]}


def episode_files(root):
    return sorted(glob.glob(os.path.join(root, "**", "*.npz"), recursive=True))


def all_segments(episodes):
    """Every vehicle's 0.5 s segments (vocabulary building)."""
    out = [tokens.segments(p, v) for ep in episodes for p, v in zip(ep["poses"], ep["valid"])]
    return np.concatenate(out, 0)


def tokenize(ep, vocab):
    """Rolling matching of all vehicles: tokens [A, B], recon [A, B+1, 3], ok [A, B]."""
    poses = np.where(ep["valid"][..., None], ep["poses"], 0.0)
    return tokens.match(poses, ep["valid"], vocab)


def scene_graph(recon, tok, ok, mp, arch):
    """Teacher-forced graph of one scene. Nodes n = a*T + s (T = B steps).

    recon [A, T+1, 3] boundary poses, tok/ok [A, T]. Returns numpy arrays."""
    A, T = tok.shape
    W = arch["window"]
    pose = recon[:, 1:]                                   # step s -> boundary s+1
    prev_ok = np.concatenate([np.zeros((A, 1), bool), ok[:, :-1]], 1)
    motion = graph.motion_features(pose, recon[:, :-1], prev_ok)
    # Temporal: window of each node's own past, padded with invalid steps.
    pad_p = np.concatenate([np.zeros((A, W - 1, 3)), pose], 1)
    pad_v = np.concatenate([np.zeros((A, W - 1), bool), ok], 1)
    win = np.stack([np.arange(s, s + W) for s in range(T)])          # [T, W]
    slot, t_f = graph.temporal_sources(pad_p[:, win], pad_v[:, win], arch)  # [A, T, W]
    node = np.arange(A * T).reshape(A, T)
    t_idx = np.where(slot >= 0, node[..., None] - np.maximum(slot, 0), -1)
    # Spatial: one group per step.
    pose_t, ok_t = pose.transpose(1, 0, 2), ok.T                     # [T, A, ...]
    m_idx, m_f = graph.map_neighbours(pose_t, ok_t, mp, arch)
    a_idx, a_f = graph.agent_neighbours(pose_t, ok_t, arch)
    a_node = np.where(a_idx >= 0, np.maximum(a_idx, 0) * T + np.arange(T)[:, None, None], -1)
    tr = lambda z: np.swapaxes(z, 0, 1).reshape((A * T,) + z.shape[2:])  # [T, A] -> nodes
    target = np.concatenate([tok[:, 1:], np.full((A, 1), -1)], 1)
    target = np.where(np.concatenate([ok[:, 1:], np.zeros((A, 1), bool)], 1) & ok, target, -1)
    return {
        "tok": np.maximum(tok, 0).reshape(-1), "valid": ok.reshape(-1),
        "motion": motion.reshape(-1, 3), "target": target.reshape(-1),
        "t_idx": t_idx.reshape(A * T, W), "t_f": t_f.reshape(A * T, W, 6),
        "m_idx": tr(m_idx), "m_f": tr(m_f), "a_idx": tr(a_node), "a_f": tr(a_f),
    }


def make_scene(ep, vocab, arch):
    """Training graph of an episode, or None when it is shorter than 2 tokens."""
    tok, recon, ok = tokenize(ep, vocab)
    if tok.shape[1] < 2:
        return None
    mp = map_tokens.map_tokens(ep["lanes"])
    g = scene_graph(recon, tok, ok, mp, arch)
    A, T = tok.shape
    g["ego"] = np.repeat((np.arange(A) == 0).astype(np.int64), T)
    g["map_feat"], g["map_type"] = mp["feat"].astype(np.float32), mp["type"]
    return g


def collate(scenes):
    """Concatenate scenes into one batch of tensors (indices offset per scene)."""
    out, n_off, m_off = {}, 0, 0
    parts = {k: [] for k in scenes[0]}
    for g in scenes:
        for k, v in g.items():
            if k in ("t_idx", "a_idx"):
                v = np.where(v >= 0, v + n_off, -1)
            elif k == "m_idx":
                v = np.where(v >= 0, v + m_off, -1)
            parts[k].append(v)
        n_off += len(g["tok"])
        m_off += len(g["map_feat"])
    for k, v in parts.items():
        a = np.concatenate(v, 0)
        out[k] = torch.from_numpy(a.astype(np.float32) if a.dtype.kind == "f" else a.astype(np.int64))
    return out


def split_of(path):
    """The split named by a directory in the path (train/val/test), else by hash."""
    for part in reversed(os.path.normpath(path).split(os.sep)):
        if part in ("train", "val", "test"):
            return part
    h = int.from_bytes(os.path.basename(path).encode()[-4:], "little") % 10
    return "val" if h == 8 else "test" if h == 9 else "train"

