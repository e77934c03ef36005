"""Autoregressive rollouts (docs/model_spec.md §8) on top of model.StepRunner.

All groups (rollouts) share the map and start from the same history. Agent 0
is the ego; its tokens are teacher-forced by rolling matching against a
prescribed trajectory, or sampled like the others (ego_future=None).
"""
import numpy as np
import torch

from . import graph, tokens
from .model import StepRunner


def sample_topk(logits, u, top_k, temperature):
    """Inverse-CDF draw from top-K of softmax(logits/T) with uniforms u in [0, 1).

    The top-K set is ordered by decreasing logit (ties: lower index); returns
    (tokens [n], log-likelihoods [n]) renormalised over the set."""
    z = logits.astype(np.float64) / temperature
    order = np.argsort(-z, axis=1, kind="stable")[:, :top_k]
    zk = np.take_along_axis(z, order, 1)
    zk = zk - zk.max(1, keepdims=True)
    p = np.exp(zk)
    p /= p.sum(1, keepdims=True)
    c = np.cumsum(p, 1)
    i = np.minimum((u[:, None] >= c).sum(1), top_k - 1)
    rows = np.arange(len(u))
    return order[rows, i], np.log(p[rows, i])


def cdf_margin(logits, u, top_k, temperature):
    """Distance of each uniform to the nearest cumulative boundary of its draw
    (how far a draw is from being ambiguous under rounding)."""
    z = logits.astype(np.float64) / temperature
    zk = -np.sort(-z, axis=1)[:, :top_k]
    p = np.exp(zk - zk.max(1, keepdims=True))
    c = np.cumsum(p / p.sum(1, keepdims=True), 1)
    return np.abs(c - u[:, None]).min(1)


def log_likelihood(logits, tok, top_k, temperature):
    """log p(tok) under the same top-K/temperature distribution (-inf outside the set)."""
    z = logits.astype(np.float64) / temperature
    order = np.argsort(-z, axis=1, kind="stable")[:, :top_k]
    zk = np.take_along_axis(z, order, 1)
    m = zk.max(1, keepdims=True)
    lse = m[:, 0] + np.log(np.exp(zk - m).sum(1))
    inside = (order == tok[:, None]).any(1)
    return np.where(inside, z[np.arange(len(tok)), tok] - lse, -np.inf)


class _Window:
    """The last W boundary poses of every node (for temporal edges and motion)."""

    def __init__(self, n, W):
        self.pose = np.zeros((n, W, 3))
        self.ok = np.zeros((n, W), bool)

    def push(self, pose, ok):
        self.pose = np.concatenate([self.pose[:, 1:], pose[:, None]], 1)
        self.ok = np.concatenate([self.ok[:, 1:], ok[:, None]], 1)


def step_inputs(model, win, prev, has_prev, mp, groups, agents):
    """Graph inputs of the newest step of `win` (nodes g*A + a)."""
    arch = model.arch
    pose, ok = win.pose[:, -1], win.ok[:, -1]
    motion = graph.motion_features(pose, prev, has_prev)
    t_slot, t_f = graph.temporal_sources(win.pose, win.ok, arch)
    pg, og = pose.reshape(groups, agents, 3), ok.reshape(groups, agents)
    m_idx, m_f = graph.map_neighbours(pg, og, mp, arch)
    a_idx, a_f = graph.agent_neighbours(pg, og, arch)
    base = (np.arange(groups) * agents)[:, None, None]
    a_idx = np.where(a_idx >= 0, a_idx + base, -1)
    n = groups * agents
    t = lambda z, dt=torch.float32: torch.as_tensor(np.ascontiguousarray(z), dtype=dt)
    return dict(motion=t(motion), t_slot=t(t_slot, torch.int64), t_f=t(t_f),
                m_idx=t(m_idx.reshape(n, -1), torch.int64), m_f=t(m_f.reshape(n, -1, 6)),
                a_idx=t(a_idx.reshape(n, -1), torch.int64), a_f=t(a_f.reshape(n, -1, 6)))


def rollout(model, mp, hist_recon, hist_tok, hist_ok, steps, groups=1, ego_future=None,
            uniforms=None, top_k=8, temperature=1.0, greedy=False, seed=0):
    """Roll out `steps` tokens.

    hist_recon [A, h+1, 3] boundary poses, hist_tok/hist_ok [A, h]; ego_future
    [steps, 3] the prescribed ego poses at the next boundaries (None: free);
    uniforms [groups, A, steps] (default: numpy from `seed`).
    Returns dict: tokens [G, A, steps], poses [G, A, 5*steps, 3] (0.1 s),
    boundary [G, A, steps, 3], logits [G, A, steps, V], loglik [G, A, steps]."""
    A, h = hist_tok.shape
    G, V, W = groups, model.arch["vocab"], model.arch["window"]
    n = G * A
    vocab = model.vocab.poses.numpy().astype(np.float64)
    if uniforms is None:
        uniforms = np.random.default_rng(seed).random((G, A, steps))
    runner = StepRunner(model, torch.as_tensor(mp["feat"], dtype=torch.float32),
                        torch.as_tensor(mp["type"]), G, A)
    ego = torch.as_tensor(np.tile((np.arange(A) == 0).astype(np.int64), G))
    rep = lambda z: np.tile(z, (G,) + (1,) * (z.ndim - 1))
    win = _Window(n, W)
    alive = rep(hist_ok[:, -1])  # agents valid at the last history step are simulated
    out_tok = np.zeros((n, steps), np.int64)
    out_pose = np.zeros((n, 5 * steps, 3))
    out_logits = np.zeros((n, steps, V), np.float32)
    out_ll = np.zeros((n, steps))
    out_margin = np.full((n, steps), np.inf)
    cur, cur_tok = None, None
    for s in range(h + steps - 1):
        if s < h:  # history: the given tokens
            pose, prev = rep(hist_recon[:, s + 1]), rep(hist_recon[:, s])
            ok = rep(hist_ok[:, s])
            has_prev = ok & (rep(hist_ok[:, s - 1]) if s > 0 else False)
            tok = rep(hist_tok[:, s])
        else:
            pose, prev, ok, has_prev, tok = cur, win.pose[:, -1], alive, alive, cur_tok
        win.push(pose, ok)
        inp = step_inputs(model, win, prev, has_prev, mp, G, A)
        logits = runner.step(torch.as_tensor(np.maximum(tok, 0)), inp["motion"], ego,
                             inp["t_slot"], inp["t_f"], inp["m_idx"], inp["m_f"],
                             inp["a_idx"], inp["a_f"]).numpy()
        if s < h - 1:
            continue
        j = s - (h - 1)  # index of the token being drawn
        if greedy:
            nxt = np.argmax(logits, 1)
            ll = log_likelihood(logits, nxt, V, temperature)
        else:
            uj = uniforms.reshape(n, steps)[:, j]
            nxt, ll = sample_topk(logits, uj, top_k, temperature)
            out_margin[:, j] = cdf_margin(logits, uj, top_k, temperature)
        if ego_future is not None:  # ego: rolling match against the prescribed pose
            ek, _ = tokens.nearest_token(win.pose[0::A, -1], np.repeat(ego_future[j][None], G, 0),
                                         vocab[:, -1])
            nxt[0::A] = ek
            ll[0::A] = log_likelihood(logits[0::A], ek, top_k if not greedy else V, temperature)
        sub = tokens.to_world(win.pose[:, -1][:, None], vocab[nxt])   # [n, 5, 3]
        out_tok[:, j], out_logits[:, j], out_ll[:, j] = nxt, logits, ll
        out_pose[:, 5 * j:5 * j + 5] = sub
        cur, cur_tok = sub[:, -1], nxt
    shape = lambda z: z.reshape((G, A) + z.shape[1:])
    return {"tokens": shape(out_tok), "poses": shape(out_pose),
            "boundary": shape(out_pose[:, 4::5]), "logits": shape(out_logits),
            "loglik": shape(out_ll), "margin": shape(out_margin)}


def replay(model, mp, recon, tok, ok):
    """Step-by-step logits [A, T, V] of a fully given token sequence (one group):
    what the rollout computes, for comparison with the teacher-forced pass."""
    A, T = tok.shape
    runner = StepRunner(model, torch.as_tensor(mp["feat"], dtype=torch.float32),
                        torch.as_tensor(mp["type"]), 1, A)
    ego = torch.as_tensor((np.arange(A) == 0).astype(np.int64))
    win = _Window(A, model.arch["window"])
    out = []
    for s in range(T):
        win.push(recon[:, s + 1], ok[:, s])
        has_prev = ok[:, s] & (ok[:, s - 1] if s > 0 else False)
        inp = step_inputs(model, win, recon[:, s], has_prev, mp, 1, A)
        out.append(runner.step(torch.as_tensor(np.maximum(tok[:, s], 0)), inp["motion"], ego,
                               inp["t_slot"], inp["t_f"], inp["m_idx"], inp["m_f"],
                               inp["a_idx"], inp["a_f"]).numpy())
    return np.stack(out, 1)
