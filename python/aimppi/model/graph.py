"""Model inputs from poses: motion features, neighbour selection, edge features
(docs/model_spec.md §4-§5). Computed in float32, like the C++ engine.

Shapes: poses [..., 3] (x, y, heading); an agent index -1 means "no edge".
"""
import numpy as np

F32 = np.float32


def _angle_in_frame(theta, dx, dy, r):
    """Bearing of (dx, dy) in a frame of heading theta; 0 for r < 1e-3."""
    c, s = np.cos(theta), np.sin(theta)
    a = np.arctan2(-s * dx + c * dy, c * dx + s * dy)
    return np.where(r < 1e-3, F32(0), a).astype(F32)


def motion_features(poses, prev, has_prev):
    """[|Δ|/5, cos α, sin α] of poses [..., 3] from prev [..., 3]; Δ = 0 without prev."""
    poses, prev = poses.astype(F32), prev.astype(F32)
    dx = np.where(has_prev, poses[..., 0] - prev[..., 0], F32(0)).astype(F32)
    dy = np.where(has_prev, poses[..., 1] - prev[..., 1], F32(0)).astype(F32)
    r = np.sqrt(dx * dx + dy * dy)
    a = _angle_in_frame(poses[..., 2], dx, dy, r)
    return np.stack([r / F32(5), np.cos(a), np.sin(a)], -1).astype(F32)


def edge_features(dst, src, tau, window):
    """f = [r/20, cos α, sin α, cos β, sin β, τ/window] of source poses relative to destinations."""
    dst, src = dst.astype(F32), src.astype(F32)
    dx, dy = src[..., 0] - dst[..., 0], src[..., 1] - dst[..., 1]
    r = np.sqrt(dx * dx + dy * dy)
    a = _angle_in_frame(dst[..., 2], dx, dy, r)
    b = src[..., 2] - dst[..., 2]
    tau = np.broadcast_to(np.asarray(tau, dtype=F32) / F32(window), r.shape)
    return np.stack([r / F32(20), np.cos(a), np.sin(a), np.cos(b), np.sin(b), tau], -1).astype(F32)


def _nearest(d2, ok, k, radius):
    """Indices [..., k] of the k smallest d2 [..., C] where ok and d2 <= radius²
    (stable: ties to the lower index), -1 where fewer."""
    d2 = np.where(ok & (d2 <= F32(radius * radius)), d2, np.inf).astype(F32)
    order = np.argsort(d2, axis=-1, kind="stable")[..., :k]
    picked = np.take_along_axis(d2, order, -1)
    idx = np.where(np.isfinite(picked), order, -1)
    if idx.shape[-1] < k:  # fewer candidates than k
        pad = np.full(idx.shape[:-1] + (k - idx.shape[-1],), -1)
        idx = np.concatenate([idx, pad], -1)
    return idx.astype(np.int64)


def map_neighbours(poses, valid, mp, arch):
    """Map edges of agents poses [R, A, 3]: idx [R, A, k] into mp's segments, feats [R, A, k, 6]."""
    p = poses.astype(F32)
    mid = mp["mid"].astype(F32)
    M = len(mid)
    k = arch["map_neighbours"]
    if M == 0:
        idx = np.full(p.shape[:-1] + (k,), -1, dtype=np.int64)
    else:
        dx = p[..., None, 0] - mid[:, 0]
        dy = p[..., None, 1] - mid[:, 1]
        idx = _nearest(dx * dx + dy * dy, valid[..., None], k, arch["map_radius"])
    src = mp["pose"].astype(F32)[np.maximum(idx, 0)] if M else np.zeros(idx.shape + (3,), F32)
    f = edge_features(p[..., None, :], src, 0.0, arch["window"])
    return idx, f


def agent_neighbours(poses, valid, arch):
    """Agent edges at one step, poses [R, A, 3]: idx [R, A, k] into the same step's agents
    (R independent groups: scenes, steps or rollouts)."""
    p = poses.astype(F32)
    A = p.shape[-2]
    dx = p[..., None, :, 0] - p[..., :, None, 0]  # [R, A(dst), A(src)]
    dy = p[..., None, :, 1] - p[..., :, None, 1]
    ok = valid[..., :, None] & valid[..., None, :] & ~np.eye(A, dtype=bool)
    idx = _nearest(dx * dx + dy * dy, ok, arch["agent_neighbours"], arch["agent_radius"])
    R, k = p.shape[0], idx.shape[-1]
    src = np.take_along_axis(p, np.maximum(idx, 0).reshape(R, -1, 1), axis=1).reshape(R, A, k, 3)
    f = edge_features(p[..., None, :], src, 0.0, arch["window"])
    return idx, f


def temporal_sources(poses_hist, valid_hist, arch):
    """Temporal edges of the newest step from a history window.

    poses_hist [..., W, 3] / valid_hist [..., W]: the agent's steps t-W+1 .. t
    (last = t). Returns tau-ordered (τ = 0, 1, ..) source slots [..., W]
    (slot τ is step t-τ, -1 when invalid) and feats [..., W, 6]."""
    W = arch["window"]
    rev_p = poses_hist[..., ::-1, :]
    rev_v = valid_hist[..., ::-1]
    tau = np.arange(W, dtype=F32)
    f = edge_features(rev_p[..., :1, :], rev_p, tau, W)
    ok = rev_v & valid_hist[..., -1:]  # an invalid destination gets no edges
    slot = np.where(ok, np.arange(W), -1)
    return slot, f
