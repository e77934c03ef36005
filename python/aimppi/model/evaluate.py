"""Evaluation on the held-out test split, written as a JSON of metrics.

  /usr/bin/python3 -m aimppi.model.evaluate --model models/garpm.safetensors \
      --data DIR --out metrics.json

1. minADE / minFDE over 16 rollouts at 4 s (8 tokens) from 2 s of history, the
   ego teacher-forced from its logged future, against constant velocity.
2. Ego conditioning on on-ramp merges and left turns: the target agent (the
   next to arrive at the conflict point on the conflict lane) is rolled out
   under an assertive and a passive ego plan along the ego's route; a rollout
   counts as "yield" when the agent's box centre has not passed the conflict
   point when the ego's passes it (or, when the ego never passes within the
   horizon, by its end).
3. AUC of the predicted yield probability (under the assertive plan) between
   cooperative (c >= 0.5) and non-cooperative agents, 2 s after the ego's
   first probe (nudge/creep), on episodes whose ego manoeuvre was drawn
   independently of the agents.
"""
import argparse
import json
import sys
import time

import numpy as np
import torch

from . import data, map_tokens, rollout, tokens
from .export import load_model

HIST, FUT, DT = 4, 8, 0.1


def history(ep, b, vocab):
    """Tokenised 2 s history ending at boundary b (steps 5(b-4) .. 5b)."""
    k0 = 5 * (b - HIST)
    obs = ep["poses"][:, k0:5 * b + 1]
    return tokens.match(obs, ep["valid"][:, k0:5 * b + 1], vocab)


def cv_prediction(ep, b, n):
    """Constant velocity from the last two observed 0.1 s poses: [A, n, 2]."""
    p1, p0 = ep["poses"][:, 5 * b, :2], ep["poses"][:, 5 * b - 1, :2]
    t = np.arange(1, n + 1)[None, :, None]
    return p1[:, None] + (p1 - p0)[:, None] * t


# ---- 1. displacement errors ------------------------------------------------------

def displacement(model, files, rollouts, top_k, temperature, seed, log):
    vocab = model.vocab.poses.numpy().astype(np.float64)
    rows = []
    t0 = time.time()
    for i, f in enumerate(files):
        ep = data.load_episode(f)
        mp = map_tokens.map_tokens(ep["lanes"])
        B = (ep["poses"].shape[1] - 1) // 5
        for b in range(HIST, B - FUT + 1, 2 * FUT):
            tok, recon, ok = history(ep, b, vocab)
            ego_b = ep["poses"][0, 5 * (b + 1):5 * (b + FUT) + 1:5]
            out = rollout.rollout(model, mp, recon, tok, ok, FUT, rollouts, ego_future=ego_b,
                                  top_k=top_k, temperature=temperature, seed=seed + i)
            gt = ep["poses"][:, 5 * b + 1:5 * (b + FUT) + 1, :2]
            err = np.linalg.norm(out["poses"][..., :2] - gt[None], axis=-1)   # [R, A, 40]
            cv = np.linalg.norm(cv_prediction(ep, b, 5 * FUT) - gt, axis=-1)  # [A, 40]
            # Only agents seen over the whole window (SUMO's vehicles come and go).
            seen = ep["valid"][:, 5 * (b - HIST):5 * (b + FUT) + 1].all(1)
            for a in range(1, gt.shape[0]):
                if not seen[a]:
                    continue
                rows.append([err[:, a].mean(1).min(), err[:, a, -1].min(), err[:, a].mean(),
                             cv[a].mean(), cv[a, -1]])
        log("displacement", i + 1, len(files), t0)
    r = np.array(rows).reshape(-1, 5)
    if len(r) == 0:
        return {"agents_windows": 0, "rollouts": rollouts}
    return {"agents_windows": len(r), "rollouts": rollouts, "horizon_s": FUT * 0.5,
            "top_k": top_k, "temperature": temperature,
            "minADE": r[:, 0].mean(), "minFDE": r[:, 1].mean(), "meanADE": r[:, 2].mean(),
            "cv_ADE": r[:, 3].mean(), "cv_FDE": r[:, 4].mean()}


# ---- 2./3. conflict geometry and ego plans --------------------------------------

def _arc(path):
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])


def point_at(path, s):
    cum = _arc(path)
    x, y = np.interp(s, cum, path[:, 0]), np.interp(s, cum, path[:, 1])
    return np.stack([x, y], -1)


def project_s(path, p):
    """Arc length of the nearest point of a polyline to p."""
    a, b = path[:-1], path[1:]
    d = b - a
    t = np.clip(((p - a) * d).sum(1) / np.maximum((d * d).sum(1), 1e-12), 0, 1)
    q = a + t[:, None] * d
    i = np.argmin(np.linalg.norm(q - p, axis=1))
    return _arc(path)[i] + t[i] * np.linalg.norm(d[i]), np.linalg.norm(q[i] - p)


def conflict(ep):
    """Conflict point and the conflict lane's direction there (or None)."""
    m = ep["meta"]
    lane = [p for (p, _), i in zip(ep["lanes"], ep["lane_ids"]) if i == m["conflict_lane"]]
    if not lane or len(ep["route"]) < 2:
        return None
    c = point_at(ep["route"], m["route_marks"]["conflict_s"])
    s, _ = project_s(lane[0], c)
    d = point_at(lane[0], s + 0.5) - point_at(lane[0], max(s - 0.5, 0.0))
    return c, d / np.linalg.norm(d), lane[0]


def target_agent(ep, k, geo, max_arrival):
    """Next agent to arrive at the conflict point along the conflict lane, at step k."""
    c, u, lane = geo
    best, best_t = None, max_arrival
    for a in range(1, ep["poses"].shape[0]):
        p, h = ep["poses"][a, k, :2], ep["poses"][a, k, 2]
        _, lat = project_s(lane, p)
        ahead = -(p - c) @ u
        if lat > 2.0 or np.cos(h) * u[0] + np.sin(h) * u[1] < 0.7 or ahead <= 0:
            continue
        v = np.linalg.norm(ep["poses"][a, k, :2] - ep["poses"][a, k - 1, :2]) / DT
        t = ahead / max(v, 0.1)
        if t < best_t:
            best, best_t = a, t
    return best, best_t


def ego_plan(ep, k, n, assertive):
    """Ego box-centre poses [n, 3] at 0.1 s along the route from step k."""
    route = ep["route"]
    s0, _ = project_s(route, ep["poses"][0, k, :2])
    v = float(ep["ego_speed"][k])
    marks = ep["meta"]["route_marks"]
    v_goal = max(ep["meta"]["config"]["ego"]["target_speed"], v)
    s, out = s0, []
    stop_s = marks["hold_s"] if marks["hold_s"] > s0 + 1.0 else s0 + v * v / 8.0
    for _ in range(n):
        if assertive:
            v = min(v + 1.5 * DT, v_goal)
        else:  # brake to a stop at the hold line (or as soon as possible past it)
            need = v * v / (2 * max(stop_s - s, 0.1))
            v = max(v - min(max(need, 1.0), 6.0) * DT, 0.0)
        s += v * DT
        out.append(s)
    s = np.array(out)
    xy = point_at(route, s)
    ahead = point_at(route, s + 0.5) - point_at(route, np.maximum(s - 0.5, 0))
    return np.concatenate([xy, np.arctan2(ahead[:, 1], ahead[:, 0])[:, None]], 1), s


def passing_index(rel):
    """First index where rel > 0, or len(rel) (never)."""
    idx = np.nonzero(rel > 0)[0]
    return idx[0] if len(idx) else len(rel)


def yield_probability(model, ep, b, a, geo, assertive, steps, rollouts, top_k, temperature,
                      seed, vocab, mp, out=None):
    """Passing indices of agent a's rollouts and of the ego plan; `out`, if a
    dict, receives the plan and the rollout output (for plotting)."""
    c, u, _ = geo
    k = 5 * b
    plan, s_plan = ego_plan(ep, k, 5 * steps, assertive)
    tok, recon, ok = history(ep, b, vocab)
    ro = rollout.rollout(model, mp, recon, tok, ok, steps, rollouts, ego_future=plan[4::5],
                         top_k=top_k, temperature=temperature, seed=seed)
    if out is not None:
        out.update(plan=plan, rollout=ro)
    i_ego = passing_index(s_plan - ep["meta"]["route_marks"]["conflict_s"])
    rel = (ro["poses"][:, a, :, :2] - c) @ u                        # [R, 5*steps]
    i_agent = np.array([passing_index(r) for r in rel])
    return i_agent, i_ego, len(s_plan)


def yields(i_agent, i_ego, n):
    """Yield: the agent passes after the ego (or, if the ego never passes, not at all)."""
    return i_agent > i_ego if i_ego < n else i_agent >= n


def conditioning(model, files, rollouts, steps, top_k, temperature, seed, log,
                 parts=("plan_effect", "probing")):
    """Sections 2 and 3 on `files`; `parts` selects which of the two to compute
    (both by default; a part left out gives no situations and no summary)."""
    vocab = model.vocab.poses.numpy().astype(np.float64)
    effect, probe = [], []
    t0 = time.time()
    for i, f in enumerate(files):
        ep = data.load_episode(f)
        m = ep["meta"]
        if m["scenario"] not in ("onramp-merge", "left-turn") or not m.get("policy_independent"):
            continue
        nudges = m.get("policy_params", {}).get("nudges") or []
        if "plan_effect" not in parts and not nudges:
            continue
        geo = conflict(ep)
        if geo is None:
            continue
        mp = map_tokens.map_tokens(ep["lanes"])
        B = (ep["poses"].shape[1] - 1) // 5
        conflict_s = m["route_marks"]["conflict_s"]
        # (2) first boundary with the ego 5-30 m before the conflict and a target.
        for b in (range(HIST, B) if "plan_effect" in parts else ()):
            d = conflict_s - project_s(ep["route"], ep["poses"][0, 5 * b, :2])[0]
            if 5.0 <= d <= 30.0:
                a, t_cv = target_agent(ep, 5 * b, geo, 5.0)
                if a is not None:
                    ia, ea, n = yield_probability(model, ep, b, a, geo, True, steps, rollouts,
                                                  top_k, temperature, seed + i, vocab, mp)
                    ip, ep_, _ = yield_probability(model, ep, b, a, geo, False, steps, rollouts,
                                                   top_k, temperature, seed + i, vocab, mp)
                    effect.append({
                        "file": f, "scenario": m["scenario"], "coop": ep["coop"][a],
                        "p_yield_assertive": yields(ia, ea, n).mean(),
                        "p_yield_passive": yields(ip, ep_, n).mean(),
                        # The passive-plan rollouts judged against the assertive ego's
                        # crossing: what the agent would have done, had it not seen the
                        # assertive ego (isolates the conditioning from the timing).
                        "p_yield_counterfactual": yields(ip, ea, n).mean(),
                        "arrival_assertive": (ia.mean() + 1) * DT,
                        "arrival_passive": (ip.mean() + 1) * DT})
                break
        # (3) 2 s after the first probe of the independent ego.
        if nudges and "probing" in parts:
            b = max(HIST, int(np.ceil((min(n[0] for n in nudges) + 2.0) / 0.5)))
            if b < B and conflict_s - project_s(ep["route"], ep["poses"][0, 5 * b, :2])[0] > 0:
                a, t_cv = target_agent(ep, 5 * b, geo, 6.0)
                if a is not None:
                    ia, ea, n = yield_probability(model, ep, b, a, geo, True, steps, rollouts,
                                                  top_k, temperature, seed + i, vocab, mp)
                    probe.append({"file": f, "scenario": m["scenario"], "coop": ep["coop"][a],
                                  "p_yield": yields(ia, ea, n).mean(), "cv_arrival": t_cv})
        log("conditioning", i + 1, len(files), t0)
    return summarise(effect, probe)


def auc(scores, labels):
    """Mann-Whitney AUC (ties count half)."""
    s, l = np.asarray(scores, float), np.asarray(labels, bool)
    pos, neg = s[l], s[~l]
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    gt = (pos[:, None] > neg[None]).sum() + 0.5 * (pos[:, None] == neg[None]).sum()
    return float(gt / (len(pos) * len(neg)))


def _auc_extremes(probe):
    sel = [p for p in probe if p["coop"] >= 0.7 or p["coop"] <= 0.3]
    return auc([p["p_yield"] for p in sel], [p["coop"] >= 0.7 for p in sel])


def summarise(effect, probe):
    out = {}
    if effect:
        pa = np.array([e["p_yield_assertive"] for e in effect])
        pp = np.array([e["p_yield_passive"] for e in effect])
        pc = np.array([e["p_yield_counterfactual"] for e in effect])
        da = np.array([e["arrival_assertive"] - e["arrival_passive"] for e in effect])
        coop = np.array([e["coop"] for e in effect]) >= 0.5
        out["plan_effect"] = {
            "situations": len(effect),
            "p_yield_assertive": pa.mean(), "p_yield_passive": pp.mean(),
            "p_yield_counterfactual_passive_rollouts_vs_assertive_ego": pc.mean(),
            "p_yield_assertive_cooperative": pa[coop].mean() if coop.any() else None,
            "p_yield_assertive_noncooperative": pa[~coop].mean() if (~coop).any() else None,
            "arrival_delay_assertive_minus_passive_s": da.mean(),
            "auc_p_yield_assertive_by_coop": auc(pa, coop),
            "by_scenario": {s: {"n": int(sum(e["scenario"] == s for e in effect)),
                                "p_yield_assertive": float(np.mean([e["p_yield_assertive"] for e in effect if e["scenario"] == s])),
                                "p_yield_passive": float(np.mean([e["p_yield_passive"] for e in effect if e["scenario"] == s]))}
                            for s in sorted({e["scenario"] for e in effect})},
        }
    if probe:
        lab = [p["coop"] >= 0.5 for p in probe]
        out["probing_auc"] = {
            "agents": len(probe), "cooperative": int(sum(lab)),
            "auc_model": auc([p["p_yield"] for p in probe], lab),
            "auc_cv_arrival_time": auc([p["cv_arrival"] for p in probe], lab),
            "auc_model_extremes_c_ge_0.7_vs_le_0.3": _auc_extremes(probe),
            "mean_p_yield_cooperative": float(np.mean([p["p_yield"] for p, l in zip(probe, lab) if l])) if any(lab) else None,
            "mean_p_yield_noncooperative": float(np.mean([p["p_yield"] for p, l in zip(probe, lab) if not l])) if not all(lab) else None,
        }
    out["situations"] = {"plan_effect": effect, "probing": probe}
    return out


def _log(name, i, n, t0):
    if i % 20 == 0 or i == n:
        sys.stderr.write("\r%s %d/%d %.0fs " % (name, i, n, time.time() - t0))
        if i == n:
            sys.stderr.write("\n")
        sys.stderr.flush()


def main(argv=None):
    p = argparse.ArgumentParser(prog="aimppi.model.evaluate")
    p.add_argument("--model", default="models/garpm.safetensors")
    p.add_argument("--data", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--rollouts", type=int, default=16)
    p.add_argument("--top-k", type=int, default=16)
    p.add_argument("--temperature", type=float, default=1.0)
    p.add_argument("--max-episodes", type=int, default=0)
    p.add_argument("--yield-steps", type=int, default=12, help="tokens rolled out (6 s)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--split", choices=("test", "all"), default="test",
                   help="the episodes scored: the held-out test split, or every .npz under "
                        "--data (logs of another world, e.g. aimppi sumo eval's)")
    p.add_argument("--only", choices=("all", "displacement"), default="all",
                   help="displacement: skip the conditioning metrics (they need the own "
                        "simulator's hidden labels)")
    a = p.parse_args(argv)
    # Rollout steps are small (tens of nodes): one thread is faster than two
    # (no OpenMP synchronisation per tiny op), and leaves a core to others.
    torch.set_num_threads(1)
    model, meta = load_model(a.model)
    files = [f for f in data.episode_files(a.data) if a.split == "all" or data.split_of(f) == "test"]
    if a.max_episodes:
        files = files[:a.max_episodes]
    t0 = time.time()
    res = {"model": a.model, "test_episodes": len(files)}
    res["displacement"] = displacement(model, files, a.rollouts, a.top_k, a.temperature, a.seed, _log)
    if a.only == "all":
        res["conditioning"] = conditioning(model, files, a.rollouts, a.yield_steps, a.top_k,
                                           a.temperature, a.seed, _log)
    res["seconds"] = round(time.time() - t0, 1)
    with open(a.out, "w") as f:
        json.dump(res, f, indent=1, default=float)
    print(json.dumps(res, indent=1, default=float))


if __name__ == "__main__":
    main()
