"""Map tokens: lane centrelines cut into ~5 m segments of 3 points (docs/model_spec.md §3).

A lane is (points [P, 2], type) with type 0 main, 1 ramp, 2 turn, 3 oncoming.
"""
import numpy as np

RESAMPLE = 0.5      # m between resampled points
SEG_POINTS = 11     # 5 m
MIN_REMAINDER = 1.5  # m: a shorter tail segment is kept from this length


def resample(points, step=RESAMPLE):
    """Points every `step` m of arc length from the start (the tail < step is dropped)."""
    p = np.asarray(points, dtype=np.float64)
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(0.0, cum[-1] + 1e-9, step)
    return np.stack([np.interp(s, cum, p[:, 0]), np.interp(s, cum, p[:, 1])], axis=1)


def lane_segments(points):
    """Cut one centreline into segments; returns a list of [3, 2] (first, middle, last)."""
    r = resample(points)
    out = []
    start = 0
    while start + SEG_POINTS <= len(r):
        out.append(r[[start, start + SEG_POINTS // 2, start + SEG_POINTS - 1]])
        start += SEG_POINTS - 1
    n = len(r) - start  # points of the tail (shares its first point with the last segment)
    if (n - 1) * RESAMPLE >= MIN_REMAINDER - 1e-9:
        out.append(r[[start, start + (n - 1) // 2, start + n - 1]])
    return out


def map_tokens(lanes):
    """All segments of a map.

    Returns dict: pose [M, 3] (first point, chord heading), mid [M, 2] (world
    middle point, for neighbour selection), feat [M, 4] (middle and last point
    in the segment frame), type [M] int."""
    pose, mid, feat, typ = [], [], [], []
    for points, lane_type in lanes:
        for s in lane_segments(points):
            h = np.arctan2(s[2, 1] - s[0, 1], s[2, 0] - s[0, 0])
            c, si = np.cos(h), np.sin(h)
            d = s[1:] - s[0]
            local = np.stack([c * d[:, 0] + si * d[:, 1], -si * d[:, 0] + c * d[:, 1]], 1)
            pose.append([s[0, 0], s[0, 1], h])
            mid.append(s[1])
            feat.append(local.reshape(-1))
            typ.append(int(lane_type))
    return {
        "pose": np.array(pose, dtype=np.float64).reshape(-1, 3),
        "mid": np.array(mid, dtype=np.float64).reshape(-1, 2),
        "feat": np.array(feat, dtype=np.float64).reshape(-1, 4),
        "type": np.array(typ, dtype=np.int64),
    }
