"""Motion tokens: k-disks vocabulary, rolling matching, pose reconstruction.

A token is a 0.5 s motion (5 poses at 0.1 s) of a nominal 4.8 x 2.0 box in the
frame of the agent's pose at the token's start (docs/model_spec.md §2).
Poses are (x, y, heading) arrays in the last dimension.
"""
import numpy as np

BOX = (4.8, 2.0)
STEPS_PER_TOKEN = 5
# Corner offsets in the box frame: front-left, front-right, back-right, back-left.
_CORNERS = np.array([[0.5, 0.5], [0.5, -0.5], [-0.5, -0.5], [-0.5, 0.5]]) * np.array(BOX)


def wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def corners(poses):
    """[..., 3] poses -> [..., 4, 2] corners of the nominal box."""
    c, s = np.cos(poses[..., 2:3]), np.sin(poses[..., 2:3])
    cx, cy = _CORNERS[:, 0], _CORNERS[:, 1]
    x = poses[..., 0:1] + c * cx - s * cy
    y = poses[..., 1:2] + s * cx + c * cy
    return np.stack([x, y], axis=-1)


def to_local(origin, poses):
    """Express world `poses` [..., 3] in the frame of `origin` (broadcast)."""
    dx, dy = poses[..., 0] - origin[..., 0], poses[..., 1] - origin[..., 1]
    c, s = np.cos(origin[..., 2]), np.sin(origin[..., 2])
    return np.stack([c * dx + s * dy, -s * dx + c * dy, wrap(poses[..., 2] - origin[..., 2])], -1)


def to_world(origin, local):
    """Place `local` poses [..., 3] at `origin` poses (broadcast) — the §2 formula."""
    c, s = np.cos(origin[..., 2]), np.sin(origin[..., 2])
    x = origin[..., 0] + c * local[..., 0] - s * local[..., 1]
    y = origin[..., 1] + s * local[..., 0] + c * local[..., 1]
    return np.stack([x, y, wrap(origin[..., 2] + local[..., 2])], -1)


def segments(poses, valid):
    """0.5 s segments of one trajectory [K, 3] in their start frames: [S, 5, 3].

    Starts at every multiple of 5 steps with both ends valid (interior steps
    must be valid too, otherwise the segment is not a clean 0.5 s motion)."""
    out = []
    for k in range(0, len(poses) - STEPS_PER_TOKEN, STEPS_PER_TOKEN):
        if valid[k:k + STEPS_PER_TOKEN + 1].all():
            out.append(to_local(poses[k], poses[k + 1:k + STEPS_PER_TOKEN + 1]))
    return np.array(out).reshape(-1, STEPS_PER_TOKEN, 3)


def _kdisks(segs, tolerance, max_tokens, rng):
    """Greedy k-disks: token 0 is stand-still, then random picks absorb their disk
    (members: mean corner distance to the pick below `tolerance`)."""
    remaining, rem_corners = segs, corners(segs)  # distances are over corners: cache them
    tokens = []
    while len(tokens) < max_tokens and len(remaining) > 0:
        first = not tokens
        pick = np.zeros((STEPS_PER_TOKEN, 3)) if first else remaining[rng.integers(len(remaining))]
        d = np.linalg.norm(rem_corners - corners(pick)[None], axis=-1).mean(axis=(-1, -2))
        members = d < tolerance
        tokens.append(pick if first else _mean_segment(remaining[members]))  # token 0 stays all-zero
        remaining, rem_corners = remaining[~members], rem_corners[~members]
    return np.array(tokens), len(remaining)


def _mean_segment(members):
    mean = members.mean(axis=0)
    mean[:, 2] = np.arctan2(np.sin(members[:, :, 2]).mean(0), np.cos(members[:, :, 2]).mean(0))
    return mean


def build_vocabulary(segs, target, seed=0, max_fit=60000):
    """k-disks vocabulary of about `target` tokens; returns (poses [V, 5, 3], tolerance).

    The tolerance is bisected on a subsample so that the disks cover the
    segments with about `target` tokens; the final run uses all segments."""
    rng = np.random.default_rng(seed)
    fit = segs[rng.permutation(len(segs))[:max_fit]]
    lo, hi = 0.005, 2.0
    for _ in range(14):
        tol = np.sqrt(lo * hi)
        # Segments left over after `target` tokens: the disks are too small.
        left = _kdisks(fit, tol, target, np.random.default_rng(seed))[1]
        lo, hi = (tol, hi) if left > 0 else (lo, tol)
    tol = hi
    vocab, left = _kdisks(segs, tol, target, np.random.default_rng(seed))
    return vocab.astype(np.float32), float(tol), int(left)


def match(poses, valid, vocab):
    """Rolling matching of trajectories [A, K, 3] (0.1 s, valid [A, K]) to tokens.

    Boundaries are steps 0, 5, 10, ...; returns for B = (K-1)//5 tokens
    tokens [A, B] (-1 where an end is invalid), recon [A, B+1, 3] reconstructed
    boundary poses (recon[:, 0] = observed pose at step 0) and ok [A, B]."""
    A, K = poses.shape[:2]
    B = (K - 1) // STEPS_PER_TOKEN
    end_local = vocab[:, -1].astype(np.float64)  # [V, 3]
    tokens = np.full((A, B), -1, dtype=np.int64)
    recon = np.zeros((A, B + 1, 3))
    ok = np.zeros((A, B), dtype=bool)
    ref = poses[:, 0].astype(np.float64).copy()
    recon[:, 0] = ref
    for b in range(B):
        k0, k1 = b * STEPS_PER_TOKEN, (b + 1) * STEPS_PER_TOKEN
        good = valid[:, k0] & valid[:, k1]
        k, end = nearest_token(ref, poses[:, k1], end_local)
        tokens[:, b] = np.where(good, k, -1)
        ok[:, b] = good
        # An invalid end restarts from the raw observed pose (nothing to absorb).
        ref = np.where(good[:, None], end, poses[:, k1])
        recon[:, b + 1] = ref
    return tokens, recon, ok


def nearest_token(ref, target, end_local):
    """Token whose end contour placed at `ref` [A, 3] is nearest (summed corner
    distance) to the contour at `target` [A, 3]; ties to the lowest index.
    Returns (ids [A], end poses [A, 3])."""
    ends = to_world(ref[:, None, :], end_local[None])             # [A, V, 3]
    d = np.linalg.norm(corners(ends) - corners(target)[:, None], axis=-1).sum(-1)  # [A, V]
    k = np.argmin(d, axis=1)  # argmin returns the first minimum: lowest index on ties
    return k, ends[np.arange(len(k)), k]


def reconstruct(start, tokens, vocab):
    """Poses at 0.1 s [A, 5*B, 3] of token sequences [A, B] from start poses [A, 3]."""
    A, B = tokens.shape
    out = np.zeros((A, B * STEPS_PER_TOKEN, 3))
    ref = start.astype(np.float64)
    for b in range(B):
        sub = to_world(ref[:, None, :], vocab[tokens[:, b]].astype(np.float64))  # [A, 5, 3]
        out[:, b * STEPS_PER_TOKEN:(b + 1) * STEPS_PER_TOKEN] = sub
        ref = sub[:, -1]
    return out


def quantisation_error(poses, valid, vocab):
    """Mean corner distance between observed and reconstructed boundary poses."""
    tokens, recon, ok = match(poses, valid, vocab)
    obs = poses[:, STEPS_PER_TOKEN::STEPS_PER_TOKEN][:, :tokens.shape[1]]
    d = np.linalg.norm(corners(recon[:, 1:]) - corners(obs), axis=-1).mean(-1)
    return float(d[ok].mean()) if ok.any() else float("nan")
