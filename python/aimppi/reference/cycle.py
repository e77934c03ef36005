"""The whole planning cycle of aimppi's method "ours" in PyTorch.

A reference implementation written the way a PyTorch user would write it
(batched tensor ops, float32; Python loops only over the 40 horizon steps of
the bicycle rollout, the autoregressive token steps, the layers, the k-means
iterations and the clusters), with the same algorithm and default options as
the C++ planner (planner/mppi_core.cpp, planner/interaction.cpp,
planner/clustering.cpp, graph/cycle_graph.cpp, kernels/scalar_*.cpp,
include/aimppi/options.hpp). The predictor network is python/aimppi/model's
(model.Garpm / model.StepRunner), loaded from the same models/garpm.safetensors.

Stages of one cycle (docs/planner.md):
  prepare  route resampling, agent selection, history tokens, map segments
  rollout  Gaussian perturbation of the warm start, bicycle rollout with
           clamping, path-tracking cost
  cluster  k-means over each sample's box-centre positions at the token
           boundaries (0.5 s .. 4.0 s, metres; k-means++ start from sample 0
           with uniforms hashed from (seed, centre), Lloyd iterations),
           medoids, the predictor's history pass,
           the ego's teacher-forced tokens per cluster
  predict  B rollouts per cluster of all agents (top-K), ego teacher-forced
  risk     per-step mixture weights (log-sum-exp of accumulated
           log-likelihoods), disk probability 1 - Q1(d/sigma, R/sigma) of the
           nearest pair disk, mixture over rollouts, joint over agents,
           soft + hard risk cost
  update   importance weights with the adaptive temperature (bisection on
           log beta for a target ESS), weighted update, the plan in double,
           the chosen sequence's cost breakdown, shifted warm start

Random numbers come from torch generators (the C++ uses Philox): plans are
statistically, not bitwise, comparable. The k-means++ uniforms are the
C++'s bit for bit (splitmix64 of (seed, centre)).
"""
import math
import time
from dataclasses import dataclass

import numpy as np
import torch

from aimppi import paths
from aimppi.model import export, map_tokens, tokens
from aimppi.model.model import StepRunner

from .clustering import (hashed_uniform, kmeans, kmeans_features,  # noqa: F401
                         kmeans_pp_start, kmeans_seed)
from .risk import (DiskTable, circle_cover, disk_probability, joint_probability,  # noqa: F401
                   mixture_weights, risk_cost)
from .inputs import match_plan, step_inputs, to_world
from .scene import VehicleParams, step_bicycle

DEFAULT_MODEL = paths.default_model()
HISTORY_TOKENS = 2    # 1 s of history at the token level
HISTORY_SAMPLES = 11  # poses at -1.0 .. 0 s
STEPS_PER_TOKEN = tokens.STEPS_PER_TOKEN  # aimppi::kStepsPerToken


@dataclass
class Options:
    """The C++ defaults (include/aimppi/options.hpp) of what method "ours" uses."""
    samples: int = 1024
    steps: int = 40
    dt: float = 0.1
    noise_accel_std: float = 0.5
    noise_steering_rate_std: float = 0.2
    temperature: float = 1.0
    target_ess_fraction: float = 0.03
    include_nominal_sample: bool = True
    seed: int = 0x5eed
    # cost
    w_lateral: float = 5.0
    w_heading: float = 50.0
    w_speed: float = 1.0
    w_accel: float = 0.05
    w_steering_rate: float = 0.05
    w_steering: float = 0.0
    w_accel_change: float = 0.05
    w_steering_rate_change: float = 0.05
    w_terminal_lateral: float = 10.0
    w_terminal_heading: float = 20.0
    w_terminal_speed: float = 2.0
    path_resolution: float = 1.0
    # prediction
    clusters: int = 8
    rollouts: int = 16
    max_agents: int = 8
    agent_radius: float = 60.0
    max_map_segments: int = 256
    map_radius: float = 80.0
    top_k: int = 8
    pred_temperature: float = 1.0
    kmeans_iterations: int = 4
    # risk
    sigma: float = 0.6
    w_soft: float = 100.0
    w_hard: float = 1000.0
    threshold: float = 0.1
    circles: int = 3


# ---------------------------------------------------------------------------
# Dynamics, cost, weights (the MPPI core)

def rollout_bicycle(vp, dt, init, accel, steer):
    """Kinematic bicycle (include/aimppi/dynamics.hpp) in float32 over [T, M] controls.

    Returns states [5, T+1, M] (x, y, heading, speed, steering) and the
    effective controls (what the clamped step applied), [T, M] each."""
    T, M = accel.shape
    x = torch.empty(T + 1, M)
    y, h, v, d = torch.empty_like(x), torch.empty_like(x), torch.empty_like(x), torch.empty_like(x)
    x[0], y[0], h[0], v[0], d[0] = (float(z) for z in init)
    a = accel.clamp(-vp.max_decel, vp.max_accel)
    r = steer.clamp(-vp.max_steering_rate, vp.max_steering_rate)
    dt_over_wb = dt / vp.wheelbase
    for k in range(T):
        x[k + 1] = x[k] + v[k] * torch.cos(h[k]) * dt
        y[k + 1] = y[k] + v[k] * torch.sin(h[k]) * dt
        h[k + 1] = h[k] + v[k] * torch.tan(d[k]) * dt_over_wb
        v[k + 1] = (v[k] + a[k] * dt).clamp(0.0, vp.max_speed)
        d[k + 1] = (d[k] + r[k] * dt).clamp(-vp.max_steering, vp.max_steering)
    eff_a = (v[1:] - v[:-1]) / dt
    eff_r = (d[1:] - d[:-1]) / dt
    return torch.stack([x, y, h, v, d]), eff_a, eff_r


def build_route(route, origin, behind, ahead, res):
    """planner/route.cpp: resample the route every `res` m from ego_s - behind to
    ego_s + ahead (extended straight past its end), in the origin-shifted frame.
    Returns float32 tensors px, py [S+1] and ux, uy, length [S]."""
    p = np.asarray(route, np.float64)
    o = np.asarray(origin, np.float64)
    d = np.diff(p, axis=0)
    seg = np.hypot(d[:, 0], d[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    ok = seg > 1e-9
    t = np.clip(((o - p[:-1]) * d).sum(1) / np.where(ok, seg * seg, 1.0), 0.0, 1.0)
    e = p[:-1] + t[:, None] * d - o
    d2 = np.where(ok, (e * e).sum(1), np.inf)
    j = int(np.argmin(d2))
    best, ego_s = d2[j], cum[j] + t[j] * seg[j]
    last = int(np.nonzero(ok)[0][-1])
    u_end = d[last] / seg[last]
    te = float(((o - p[-1]) * u_end).sum())
    if te > 0.0:
        ee = p[-1] + te * u_end - o
        if (ee * ee).sum() < best:
            ego_s = cum[-1] + te
    s_begin = max(0.0, ego_s - behind)
    n = int(math.ceil((ego_s + ahead - s_begin) / res)) + 1
    s = s_begin + np.arange(n) * res
    xs = np.where(s >= cum[-1], p[-1, 0] + (s - cum[-1]) * u_end[0], np.interp(s, cum, p[:, 0]))
    ys = np.where(s >= cum[-1], p[-1, 1] + (s - cum[-1]) * u_end[1], np.interp(s, cum, p[:, 1]))
    px = torch.tensor(xs - o[0], dtype=torch.float32)
    py = torch.tensor(ys - o[1], dtype=torch.float32)
    dx, dy = px[1:] - px[:-1], py[1:] - py[:-1]
    ln = torch.sqrt(dx * dx + dy * dy).clamp(min=1e-6)
    return {"px": px, "py": py, "ux": dx / ln, "uy": dy / ln, "len": ln}


def tracking_cost(o, path, states, eff_a, eff_r, target_speed, prev_a, prev_r):
    """kernels/scalar_tracking.cpp over all samples: per-sample (tracking, speed,
    effort, terminal) sums, each [M]. The nearest point is searched over the
    whole resampled route (the C++ searches a per-chunk window of it, which
    gives the same segment unless the route winds back within the window)."""
    x, y, h, v, d = states[:, 1:]                       # [T, M] each, steps 1..T
    dx = x[..., None] - path["px"][:-1]                 # [T, M, S]
    dy = y[..., None] - path["py"][:-1]
    t = torch.minimum((dx * path["ux"] + dy * path["uy"]).clamp(min=0.0), path["len"])
    ex, ey = dx - t * path["ux"], dy - t * path["uy"]
    d2all = ex * ex + ey * ey
    d2, j = d2all.min(-1)
    mis = 1.0 - (torch.cos(h) * path["ux"][j] + torch.sin(h) * path["uy"][j])
    se2 = (v - target_speed) ** 2
    a_prev = torch.cat([torch.full_like(eff_a[:1], prev_a), eff_a[:-1]])
    r_prev = torch.cat([torch.full_like(eff_r[:1], prev_r), eff_r[:-1]])
    tracking = (o.w_lateral * d2 + o.w_heading * mis).sum(0)
    speed = (o.w_speed * se2).sum(0)
    effort = (o.w_accel * eff_a ** 2 + o.w_steering_rate * eff_r ** 2 + o.w_steering * d ** 2
              + o.w_accel_change * (eff_a - a_prev) ** 2
              + o.w_steering_rate_change * (eff_r - r_prev) ** 2).sum(0)
    terminal = (o.w_terminal_lateral * d2[-1] + o.w_terminal_heading * mis[-1]
                + o.w_terminal_speed * se2[-1])
    return tracking, speed, effort, terminal


def importance_weights(cost, beta):
    """exp(-(S - rho)/beta)/eta over the finite costs; returns (w, rho, ess)."""
    fin = torch.isfinite(cost)
    if not fin.any():
        n = cost.numel()
        return torch.full_like(cost, 1.0 / n), float("inf"), float(n)
    rho = cost[fin].min()
    e = torch.where(fin, torch.exp((rho - cost) / beta), torch.zeros_like(cost))
    w = e / e.double().sum().float()
    return w, float(rho), float(1.0 / (w.double() ** 2).sum())


def adaptive_weights(cost, o):
    """mppi_core.cpp compute_weights: bisection (24 iterations) on log beta in
    [T 1e-3, T 1e6] so that the ESS is about target_ess_fraction * M."""
    M = cost.numel()
    if o.target_ess_fraction <= 0.0 or M < 2:
        w, rho, ess = importance_weights(cost, o.temperature)
        return w, o.temperature, rho, ess
    target = o.target_ess_fraction * M
    lo, hi = math.log(o.temperature * 1e-3), math.log(o.temperature * 1e6)
    for _ in range(24):
        mid = 0.5 * (lo + hi)
        ess = importance_weights(cost, math.exp(mid))[2]
        if ess < target:
            lo = mid
        else:
            hi = mid
    beta = math.exp(hi)
    w, rho, ess = importance_weights(cost, beta)
    return w, beta, rho, ess


# ---------------------------------------------------------------------------
# The predictor (the network's rollouts of every cluster)

class Predictor:
    """Nested sampling with the shipped network: one shared history pass, then
    G groups x B rollouts of all agents over K token steps."""

    def __init__(self, model):
        self.model = model
        self.arch = model.arch
        self.vocab = model.vocab.poses.float()          # [V, 5, 3]
        self.vocab_end = self.vocab[:, -1]

    @torch.no_grad()
    def history(self, mp, hist_tok, hist_pose, hist_ok):
        """The history pass over A nodes; hist_* are [h, A, ...]."""
        h, A = hist_tok.shape
        W = self.arch["window"]
        runner = StepRunner(self.model, mp["feat"], mp["type"], 1, A)
        ego = (torch.arange(A) == 0).long()
        win_pose, win_ok = torch.zeros(A, W, 3), torch.zeros(A, W, dtype=torch.bool)
        logits = None
        for t in range(h):
            win_pose = torch.cat([win_pose[:, 1:], hist_pose[t][:, None]], 1)
            win_ok = torch.cat([win_ok[:, 1:], hist_ok[t][:, None]], 1)
            prev = hist_pose[t - 1] if t > 0 else hist_pose[t]
            has_prev = hist_ok[t] & (hist_ok[t - 1] if t > 0 else torch.zeros_like(hist_ok[t]))
            inp = step_inputs(self.arch, win_pose, win_ok, prev, has_prev, mp, 1, A)
            tok = torch.where(hist_ok[t], hist_tok[t], torch.zeros_like(hist_tok[t]))
            logits = runner.step(tok, inp[0], ego, *inp[1:])
        return {"runner": runner, "logits": logits, "win_pose": win_pose, "win_ok": win_ok,
                "pose": hist_pose[-1], "alive": hist_ok[-1], "tok": hist_tok[-1], "A": A}

    @torch.no_grad()
    def rollout(self, mp, hist, forced, B, K, top_k, temperature, gen):
        """forced [G, K] ego tokens. Returns poses [G, B, A, 5K, 3] (0.1 s) and
        log-likelihoods [G, B, A, K] (0 for agents not simulated)."""
        A, G = hist["A"], forced.shape[0]
        R = G * B
        n = R * A
        W = self.arch["window"]
        runner = StepRunner(self.model, mp["feat"], mp["type"], R, A)
        runner.cache = [[ck.repeat(R, 1, 1), cv.repeat(R, 1, 1)] for ck, cv in hist["runner"].cache]
        win_pose, win_ok = hist["win_pose"].repeat(R, 1, 1), hist["win_ok"].repeat(R, 1)
        cur = hist["pose"].repeat(R, 1)
        alive = hist["alive"].repeat(R)
        ego = (torch.arange(A) == 0).long().repeat(R)
        is_ego = ego.bool()
        forced_rows = forced[:, None, :].expand(G, B, K).reshape(R, K).repeat_interleave(A, 0)
        uniforms = torch.rand(n, K, generator=gen)
        logits = hist["logits"].repeat(R, 1)
        poses = torch.empty(n, 5 * K, 3)
        loglik = torch.zeros(n, K)
        kk = top_k if 0 < top_k < logits.shape[1] else logits.shape[1]
        for j in range(K):
            z = logits / temperature
            top_v, top_i = torch.topk(z, kk, dim=1, sorted=True)
            logp = torch.log_softmax(top_v, 1)
            c = torch.cumsum(torch.exp(logp), 1)
            i = (uniforms[:, j, None] >= c).sum(1).clamp(max=kk - 1)
            tok = top_i.gather(1, i[:, None])[:, 0]
            ll = logp.gather(1, i[:, None])[:, 0]
            tok = torch.where(is_ego, forced_rows[:, j], tok)
            tok = torch.where(alive, tok, torch.zeros_like(tok))
            loglik[:, j] = torch.where(alive & ~is_ego, ll, torch.zeros_like(ll))
            sub = to_world(cur[:, None], self.vocab[tok])                      # [n, 5, 3]
            sub = torch.where(alive[:, None, None], sub, cur[:, None].expand(-1, 5, -1))
            poses[:, 5 * j:5 * j + 5] = sub
            if j == K - 1:
                break
            prev, cur = cur, sub[:, -1]
            win_pose = torch.cat([win_pose[:, 1:], cur[:, None]], 1)
            win_ok = torch.cat([win_ok[:, 1:], alive[:, None]], 1)
            inp = step_inputs(self.arch, win_pose, win_ok, prev, alive, mp, R, A)
            logits = runner.step(tok, inp[0], ego, *inp[1:])
        return poses.view(G, B, A, 5 * K, 3), loglik.view(G, B, A, K)


def load_model(path=None):
    model, _ = export.load_model(path or DEFAULT_MODEL)
    return model


# ---------------------------------------------------------------------------
# The planner

class ReferencePlanner:
    """The planning cycle of method "ours" (aimppi::Planner with Method::kOurs)."""

    def __init__(self, options=None, model=None, vehicle=None, model_path=None):
        self.o = options or Options()
        self.vp = vehicle or VehicleParams()
        self.model = model if model is not None else load_model(model_path)
        self.pred = Predictor(self.model)
        o = self.o
        if o.steps % STEPS_PER_TOKEN:
            raise ValueError("steps = %d: must be a multiple of %d" % (o.steps, STEPS_PER_TOKEN))
        self.tokens = o.steps // STEPS_PER_TOKEN
        eo, er = circle_cover(o.circles, self.vp.length, self.vp.width, self.vp.rear_overhang)
        box = self.model.arch["token_box"]
        ao, ar = circle_cover(o.circles, box[0], box[1], 0.5 * box[0])
        self.geom = {"ego_offsets": eo, "agent_offsets": ao, "radius": er + ar, "sigma": o.sigma,
                     "disk": DiskTable((er + ar) / o.sigma)}
        self._map_cache = None
        self.reset()

    def reset(self):
        T = self.o.steps
        self.nominal_a = torch.zeros(T)
        self.nominal_r = torch.zeros(T)
        self.prev_a = 0.0
        self.prev_r = 0.0
        self.cycle = 0

    # ---- prepare --------------------------------------------------------
    def _map(self, scene, origin):
        """Map segments (cached in the world frame; shifted to the origin each
        cycle), the max_map_segments nearest (middle point) within map_radius."""
        key = id(scene.lanes)
        if self._map_cache is None or self._map_cache[0] != key:
            self._map_cache = (key, map_tokens.map_tokens(scene.lanes))
        mp = self._map_cache[1]
        mid = mp["mid"] - origin
        d2 = (mid * mid).sum(1).astype(np.float32)
        cand = np.nonzero(d2 <= np.float32(self.o.map_radius ** 2))[0]
        keep = cand[np.argsort(d2[cand], kind="stable")[:self.o.max_map_segments]]
        pose = mp["pose"][keep].copy()
        pose[:, :2] -= origin
        t = lambda z, dt=torch.float32: torch.as_tensor(np.ascontiguousarray(z), dtype=dt)
        return {"pose": t(pose), "mid": t(mid[keep]), "feat": t(mp["feat"][keep]),
                "type": t(mp["type"][keep], torch.int64)}

    def _history(self, scene, origin):
        """Agent selection and 1 s history tokens of the ego (box centre) and the
        max_agents nearest agents within agent_radius (interaction.cpp)."""
        o, off = self.o, self.vp.center_offset()
        ego = scene.ego
        cands = []
        for i, h in enumerate(scene.agents):
            dist = math.hypot(h[-1, 0] - ego[0], h[-1, 1] - ego[1])
            if dist <= o.agent_radius:
                cands.append((dist, i))
        cands.sort()
        chosen = [i for _, i in cands[:o.max_agents]]
        A = len(chosen) + 1
        traj = np.zeros((A, HISTORY_SAMPLES, 3))

        def fill(a, pose_at, avail, speed):
            for j in range(HISTORY_SAMPLES):
                back = HISTORY_SAMPLES - 1 - j
                if back < avail:
                    traj[a, j] = pose_at(back)
                else:
                    f = pose_at(avail - 1)
                    dt = 0.1 * (back - (avail - 1))
                    traj[a, j] = [f[0] - speed * dt * math.cos(f[2]),
                                  f[1] - speed * dt * math.sin(f[2]), f[2]]

        eh = scene.ego_history

        def ego_pose(back):
            s = ego if back == 0 else eh[len(eh) - back]
            return [s[0] + off * math.cos(s[2]) - origin[0], s[1] + off * math.sin(s[2]) - origin[1],
                    s[2]]

        ego_avail = 1 + min(len(eh), HISTORY_SAMPLES)
        fill(0, ego_pose, ego_avail, eh[len(eh) - (ego_avail - 1)][3] if ego_avail > 1 else ego[3])
        for k, i in enumerate(chosen):
            h = scene.agents[i]
            avail = min(len(h), HISTORY_SAMPLES)
            fill(k + 1, lambda back: [h[-1 - back, 0] - origin[0], h[-1 - back, 1] - origin[1],
                                      h[-1 - back, 2]], avail, h[len(h) - avail, 3])
        traj = traj.astype(np.float32).astype(np.float64)
        tok, recon, ok = tokens.match(traj, np.ones(traj.shape[:2], bool),
                                      self.pred.vocab.numpy().astype(np.float64))
        return (torch.as_tensor(tok.T.copy()), torch.as_tensor(recon[:, 1:].transpose(1, 0, 2).copy(),
                                                               dtype=torch.float32),
                torch.as_tensor(ok.T.copy()), chosen)

    # ---- the cycle -------------------------------------------------------
    @torch.no_grad()
    def plan(self, scene):
        o, vp, T = self.o, self.vp, self.o.steps
        times = {}
        t0 = time.perf_counter()
        # prepare
        origin = np.array(scene.ego[:2], np.float64)
        horizon = T * o.dt
        reach = min(vp.max_speed * horizon,
                    scene.ego[3] * horizon + 0.5 * vp.max_accel * horizon * horizon)
        path = build_route(scene.route, origin, 4.0 * o.path_resolution,
                           reach + 8.0 * o.path_resolution, o.path_resolution)
        init = [0.0, 0.0, float(scene.ego[2]), min(float(scene.ego[3]), vp.max_speed),
                min(max(float(scene.ego[4]), -vp.max_steering), vp.max_steering)]
        target_speed = min(scene.target_speed, vp.max_speed)
        mp = self._map(scene, origin)
        hist_tok, hist_pose, hist_ok, chosen_agents = self._history(scene, origin)
        t1 = time.perf_counter()
        times["prepare"] = t1 - t0

        # rollout: perturbed warm start, bicycle, tracking cost
        gen = torch.Generator().manual_seed((o.seed * 1000003 + self.cycle) % (2 ** 63))
        M = o.samples
        z = torch.randn(2, T, M, generator=gen)
        accel = self.nominal_a[:, None] + o.noise_accel_std * z[0]
        steer = self.nominal_r[:, None] + o.noise_steering_rate_std * z[1]
        if o.include_nominal_sample:
            accel[:, 0] = self.nominal_a
            steer[:, 0] = self.nominal_r
        states, eff_a, eff_r = rollout_bicycle(vp, o.dt, init, accel, steer)
        parts = tracking_cost(o, path, states, eff_a, eff_r, target_speed, self.prev_a, self.prev_r)
        total = parts[0] + parts[1] + parts[2] + parts[3]
        t2 = time.perf_counter()
        times["rollout"] = t2 - t1

        # cluster: k-means, medoid plans, history pass, forced ego tokens
        feats = kmeans_features(states, vp.center_offset(), self.tokens)
        assign, medoid, _ = kmeans(feats, min(o.clusters, M), o.kmeans_iterations,
                                   kmeans_seed(o.seed, self.cycle + 1))
        G = medoid.shape[0]
        plan_samples = torch.where(medoid >= 0, medoid, torch.zeros_like(medoid))
        steps_at = torch.arange(1, self.tokens + 1) * STEPS_PER_TOKEN
        px = states[0][steps_at][:, plan_samples].t()     # [G, K]
        py = states[1][steps_at][:, plan_samples].t()
        ph = states[2][steps_at][:, plan_samples].t()
        off = vp.center_offset()
        ego_plan = torch.stack([px + off * torch.cos(ph), py + off * torch.sin(ph), ph], -1)
        hist = self.pred.history(mp, hist_tok, hist_pose, hist_ok)
        forced = match_plan(self.pred.vocab_end, hist_pose[-1, 0], ego_plan)
        t3 = time.perf_counter()
        times["cluster"] = t3 - t2

        # predict: G x B rollouts
        poses, loglik = self.pred.rollout(mp, hist, forced, o.rollouts, self.tokens, o.top_k,
                                          o.pred_temperature, gen)
        t4 = time.perf_counter()
        times["predict"] = t4 - t3

        # risk: per cluster, all its samples at once
        sim = hist_ok[-1].clone()
        sim[0] = False                                            # agents a >= 1 simulated
        ag_pose = poses[:, :, sim]                                # [G, B, A', 5K, 3]
        w_tok = mixture_weights(loglik[:, :, sim].permute(0, 2, 1, 3))   # [G, A', B, K]
        w_step = w_tok.repeat_interleave(STEPS_PER_TOKEN, -1)           # [G, A', B, T]
        ag_pose = ag_pose.permute(0, 2, 1, 3, 4)                  # [G, A', B, T, 3]
        ego_rows = states[:3, 1:].permute(2, 1, 0)                # [M, T, 3]
        risk = torch.zeros(M)
        if ag_pose.shape[1] > 0:
            for g in range(G):
                members = torch.nonzero(assign == g)[:, 0]
                if members.numel() == 0:
                    continue
                pj = joint_probability(ego_rows[members], ag_pose[g], w_step[g], self.geom)
                risk[members] = risk_cost(pj, o)
        t5 = time.perf_counter()
        times["risk"] = t5 - t4

        # update
        total = total + risk
        w, beta, rho, ess = adaptive_weights(total, o)
        best_a = (eff_a * w).sum(1)
        best_r = (eff_r * w).sum(1)
        bst, bea, ber = rollout_bicycle(vp, o.dt, init, best_a[:, None], best_r[:, None])
        ch = [float(z[0]) for z in tracking_cost(o, path, bst, bea, ber, target_speed,
                                                 self.prev_a, self.prev_r)]
        # the plan's collision profile against the cluster with the most weight
        mass = torch.zeros(G).index_add_(0, assign, w)
        best_g = int(torch.argmax(mass))
        if ag_pose.shape[1] > 0:
            profile = joint_probability(bst[:3, 1:].permute(2, 1, 0), ag_pose[best_g],
                                        w_step[best_g], self.geom)[0]
        else:
            profile = torch.zeros(T)
        chosen_risk = float(sum(o.w_soft * float(p) + (o.w_hard if float(p) > o.threshold else 0.0)
                                for p in profile))
        traj = [np.array(scene.ego, np.float64)]
        controls = []
        for k in range(T):
            s, eff = step_bicycle(vp, traj[-1], (float(bea[k, 0]), float(ber[k, 0])), o.dt)
            traj.append(s)
            controls.append(eff)
        self.nominal_a = torch.cat([bea[1:, 0], bea[-1:, 0]])
        self.nominal_r = torch.cat([ber[1:, 0], ber[-1:, 0]])
        self.prev_a, self.prev_r = float(controls[0][0]), float(controls[0][1])
        fin = torch.isfinite(total)
        t6 = time.perf_counter()
        times["update"] = t6 - t5
        times["cycle"] = t6 - t0
        plan = {
            "cycle": self.cycle, "controls": np.array(controls), "trajectory": np.array(traj),
            "chosen": {"tracking": ch[0], "speed": ch[1], "effort": ch[2], "terminal": ch[3],
                       "risk": chosen_risk},
            "collision_profile": profile.numpy(), "min_cost": rho,
            "mean_cost": float(total[fin].mean()) if fin.any() else 0.0,
            "ess": ess, "temperature": beta, "clusters": G, "agents": len(chosen_agents),
            "cluster_sizes": torch.bincount(assign, minlength=G).tolist(),
            "times_ms": {k: 1e3 * v for k, v in times.items()},
            "sample_risk": risk, "sample_cost": total,
        }
        self.cycle += 1
        return plan


def options_for(overrides):
    o = Options()
    for k, v in overrides.items():
        setattr(o, k, v)
    return o
