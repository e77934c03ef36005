"""The reference cycle's k-means over the samples' box-centre positions,
bit for bit the C++ seeding and hashing of planner/clustering.cpp (used by
cycle.py)."""
import numpy as np
import torch

from aimppi.model.tokens import STEPS_PER_TOKEN

_MASK64 = (1 << 64) - 1
KMEANS_SEED_SALT = 0x6b6d65616e73  # "kmeans"; interaction.cpp: seed ^ (salt + cycle)


def hashed_uniform(seed, index):
    """A uniform in [0, 1) from (seed, index): splitmix64's finaliser, bit for
    bit the C++ hashed_uniform of planner/clustering.cpp (uint64 arithmetic)."""
    z = (seed + 0x9e3779b97f4a7c15 * (index + 1)) & _MASK64
    z = ((z ^ (z >> 30)) * 0xbf58476d1ce4e5b9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94d049bb133111eb) & _MASK64
    z ^= z >> 31
    return (z >> 11) * 2.0 ** -53


def kmeans_seed(seed, cycle):
    """The k-means seed of a cycle (interaction.cpp): mppi.seed ^ (salt + cycle),
    with the C++ cycle count (1 on the first cycle: it is counted in prepare)."""
    return (seed ^ ((KMEANS_SEED_SALT + cycle) & _MASK64)) & _MASK64


def kmeans_features(states, center_offset, tokens):
    """The planner's k-means features: each sample's box-centre positions
    (x, y) = rear axle + center_offset (cos h, sin h) at the token boundaries
    (steps 5, 10, ..., 5 tokens), in metres, laid out [x_0, y_0, x_1, y_1, ...].
    states [5, T+1, M] -> [M, 2 tokens] float32."""
    at = torch.arange(1, tokens + 1) * STEPS_PER_TOKEN
    x, y, h = states[0][at], states[1][at], states[2][at]          # [K, M]
    cx = x + center_offset * torch.cos(h)
    cy = y + center_offset * torch.sin(h)
    return torch.stack([cx, cy], -1).permute(1, 0, 2).reshape(x.shape[1], 2 * tokens)


def kmeans_pp_start(f, k, seed):
    """The k-means++ start of planner/clustering.cpp: the sample indices of the
    k initial centres (the first is sample 0). f [M, D] float32."""
    M = f.shape[0]
    picks = [0]
    min_d2 = ((f - f[0]) ** 2).sum(1)
    for c in range(1, k):
        u = hashed_uniform(seed, c)
        cum = np.cumsum(min_d2.numpy().astype(np.float64))   # sequential, like the C++ loop
        total = float(cum[-1])
        if total > 0.0:
            # the first sample whose cumulative squared distance exceeds u * total
            pick = min(int(np.searchsorted(cum, u * total, side="right")), M - 1)
        else:
            pick = int(u * M)  # identical samples: uniform
        picks.append(pick)
        min_d2 = torch.minimum(min_d2, ((f - f[pick]) ** 2).sum(1))
    return picks


def kmeans(features, k, iterations, seed):
    """k-means over the rows of `features` [M, D] (planner/clustering.cpp):
    k-means++ start from sample 0 (centre c >= 1 is the first sample whose
    cumulative squared distance to the nearest chosen centre exceeds
    u_c * total, u_c = hashed_uniform(seed, c), accumulated in double; all
    distances 0: sample floor(u_c M)), then `iterations` Lloyd iterations
    (ties: the lowest cluster; an empty cluster keeps its centre); the last
    assignment stands. Returns (assign [M], medoid [k] (-1 for an empty
    cluster), min_d2 [M])."""
    f = features.float()
    M = f.shape[0]
    k = max(1, min(k, M))
    centres = f[kmeans_pp_start(f, k, seed)].clone()
    for it in range(iterations + 1):
        d2 = ((f[:, None, :] - centres[None]) ** 2).sum(-1)  # [M, k]
        min_d2, assign = d2.min(1)
        if it == iterations:
            break
        counts = torch.bincount(assign, minlength=k)
        sums = torch.zeros_like(centres).index_add_(0, assign, f)
        live = counts > 0  # an empty cluster keeps its centre
        centres[live] = sums[live] / counts[live, None].float()
    masked = torch.where(assign[None, :] == torch.arange(k)[:, None], min_d2[None, :],
                         torch.full((k, M), float("inf")))
    best, medoid = masked.min(1)
    medoid = torch.where(torch.isfinite(best), medoid, torch.full_like(medoid, -1))
    return assign, medoid, min_d2
