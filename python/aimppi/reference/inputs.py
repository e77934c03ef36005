"""The predictor's per-step inputs in torch for the reference cycle
(docs/model_spec.md §4-§5; aimppi/model/graph.py has them in numpy), and
the frame and footprint helpers of the cycle (used by cycle.py)."""
import math

import torch

from aimppi.model import tokens

def _wrap(a):
    return torch.remainder(a + math.pi, 2.0 * math.pi) - math.pi


def _angle_in_frame(theta, dx, dy, r):
    c, s = torch.cos(theta), torch.sin(theta)
    a = torch.atan2(-s * dx + c * dy, c * dx + s * dy)
    return torch.where(r < 1e-3, torch.zeros_like(a), a)


def motion_features(pose, prev, has_prev):
    z = torch.zeros_like(pose[..., 0])
    dx = torch.where(has_prev, pose[..., 0] - prev[..., 0], z)
    dy = torch.where(has_prev, pose[..., 1] - prev[..., 1], z)
    r = torch.sqrt(dx * dx + dy * dy)
    a = _angle_in_frame(pose[..., 2], dx, dy, r)
    return torch.stack([r / 5.0, torch.cos(a), torch.sin(a)], -1)


def edge_features(dst, src, tau, window):
    dx, dy = src[..., 0] - dst[..., 0], src[..., 1] - dst[..., 1]
    r = torch.sqrt(dx * dx + dy * dy)
    a = _angle_in_frame(dst[..., 2], dx, dy, r)
    b = src[..., 2] - dst[..., 2]
    tau = torch.as_tensor(tau, dtype=torch.float32).expand_as(r) / window
    return torch.stack([r / 20.0, torch.cos(a), torch.sin(a), torch.cos(b), torch.sin(b), tau], -1)


def _nearest(d2, ok, k, radius):
    d2 = torch.where(ok & (d2 <= radius * radius), d2, torch.full_like(d2, float("inf")))
    kk = min(k, d2.shape[-1])
    val, idx = torch.topk(d2, kk, dim=-1, largest=False, sorted=True)
    idx = torch.where(torch.isfinite(val), idx, torch.full_like(idx, -1))
    if kk < k:
        idx = torch.cat([idx, torch.full(idx.shape[:-1] + (k - kk,), -1, dtype=idx.dtype)], -1)
    return idx


def step_inputs(arch, win_pose, win_ok, prev, has_prev, mp, groups, agents):
    """Graph inputs of the newest step of the window (nodes r*A + a), in torch."""
    W = arch["window"]
    pose, ok = win_pose[:, -1], win_ok[:, -1]
    n = pose.shape[0]
    motion = motion_features(pose, prev, has_prev)
    # temporal: slot tau is step t - tau
    rev_p, rev_v = win_pose.flip(1), win_ok.flip(1)
    t_f = edge_features(rev_p[:, :1], rev_p, torch.arange(W, dtype=torch.float32), W)
    t_slot = torch.where(rev_v & ok[:, None], torch.arange(W).expand(n, W),
                         torch.full((n, W), -1, dtype=torch.int64))
    # map
    if mp["mid"].shape[0] == 0:
        m_idx = torch.full((n, arch["map_neighbours"]), -1, dtype=torch.int64)
        m_src = torch.zeros(n, arch["map_neighbours"], 3)
    else:
        dx = pose[:, None, 0] - mp["mid"][:, 0]
        dy = pose[:, None, 1] - mp["mid"][:, 1]
        m_idx = _nearest(dx * dx + dy * dy, ok[:, None], arch["map_neighbours"],
                         arch["map_radius"])
        m_src = mp["pose"][m_idx.clamp(min=0)]
    m_f = edge_features(pose[:, None], m_src, 0.0, W)
    # agents of the same rollout
    pg, og = pose.view(groups, agents, 3), ok.view(groups, agents)
    dx = pg[:, None, :, 0] - pg[:, :, None, 0]
    dy = pg[:, None, :, 1] - pg[:, :, None, 1]
    aok = og[:, :, None] & og[:, None, :] & ~torch.eye(agents, dtype=torch.bool)
    a_loc = _nearest(dx * dx + dy * dy, aok, arch["agent_neighbours"], arch["agent_radius"])
    kA = a_loc.shape[-1]
    src = torch.gather(pg, 1, a_loc.clamp(min=0).view(groups, -1, 1).expand(-1, -1, 3))
    a_f = edge_features(pg[:, :, None], src.view(groups, agents, kA, 3), 0.0, W)
    base = (torch.arange(groups) * agents)[:, None, None]
    a_idx = torch.where(a_loc >= 0, a_loc + base, torch.full_like(a_loc, -1))
    return (motion, t_slot, t_f, m_idx, m_f, a_idx.view(n, kA), a_f.view(n, kA, 6))


def to_world(origin, local):
    c, s = torch.cos(origin[..., 2]), torch.sin(origin[..., 2])
    x = origin[..., 0] + c * local[..., 0] - s * local[..., 1]
    y = origin[..., 1] + s * local[..., 0] + c * local[..., 1]
    return torch.stack([x, y, _wrap(origin[..., 2] + local[..., 2])], -1)


_CORNERS = torch.tensor(tokens._CORNERS, dtype=torch.float32)


def corners(p):
    c, s = torch.cos(p[..., 2:3]), torch.sin(p[..., 2:3])
    x = p[..., 0:1] + c * _CORNERS[:, 0] - s * _CORNERS[:, 1]
    y = p[..., 1:2] + s * _CORNERS[:, 0] + c * _CORNERS[:, 1]
    return torch.stack([x, y], -1)


def match_plan(vocab_end, start, targets):
    """Rolling matching (teacher forcing) of per-group ego plans targets [G, K, 3]
    from the ego's reconstructed pose start [3]: tokens [G, K]."""
    G, K = targets.shape[:2]
    cur = start.expand(G, 3)
    out = torch.empty(G, K, dtype=torch.int64)
    for s in range(K):
        ends = to_world(cur[:, None], vocab_end[None])                  # [G, V, 3]
        d = torch.linalg.norm(corners(ends) - corners(targets[:, s])[:, None], dim=-1).sum(-1)
        k = torch.argmin(d, 1)
        out[:, s] = k
        cur = ends[torch.arange(G), k]
    return out
