"""The predictor scored against the simulator's counterfactual truth.

  build/release/apps/aimppi score-set --out DIR          # the situations (C++)
  /usr/bin/python3 -m aimppi.model.score --model models/garpm.safetensors \
      --set DIR --out score.json

Each situation of `aimppi score-set` is a probing ego 2 s after its first cue,
replayed by the simulator under an assertive and a passive plan with the
agent's true (hidden) cooperativeness c; the truth of a plan is whether the
ego went first in front of the agent. The model sees the 2 s before the
situation and the ego's replayed future (teacher-forced) and rolls the scene
out; a rollout says "the ego went first" when, at the ego's task step, the
agent is behind it (merges: along the target lane; turn: its front before the
conflict point) and their boxes did not overlap before. P(went first) is the
share of the rollouts. Measured:

* outcome: AUC and the expected calibration error (10 equal-width bins) of
  P against the truth over both plans' predictions; per plan and scenario;
* plan effect: where the truth differs between the plans, the share of
  situations in which P(assertive) > P(passive);
* c: the AUC of P(assertive) for c >= 0.5, beside the ceiling, the AUC of
  the true assertive outcome itself for c >= 0.5.
The same judgement applied to the replayed agent's own trajectory is checked
against the simulator's truth (`judge_agreement`).
"""
import argparse
import json
import os
import time

import numpy as np
import torch

from . import data, map_tokens, rollout
from .tokens import STEPS_PER_TOKEN as TOKEN  # 0.1 s steps per token
from .evaluate import HIST, _log, auc, history, project_s
from .export import load_model

PLANS = ("assertive", "passive")


def _corners(x, y, h, length, width):
    c, s = np.cos(h), np.sin(h)
    dx = np.array([1, 1, -1, -1]) * 0.5 * length
    dy = np.array([1, -1, -1, 1]) * 0.5 * width
    px = x[..., None] + c[..., None] * dx - s[..., None] * dy
    py = y[..., None] + s[..., None] * dx + c[..., None] * dy
    return np.stack([px, py], -1)  # [..., 4, 2]


def boxes_overlap(a, b):
    """Separating-axis test of oriented boxes, corners [..., 4, 2] each."""
    sep = np.zeros(a.shape[:-2], bool)
    for box in (a, b):
        for e in range(2):
            axis = box[..., e + 1, :] - box[..., e, :]
            pa, pb = (a * axis[..., None, :]).sum(-1), (b * axis[..., None, :]).sum(-1)
            sep |= (pa.max(-1) < pb.min(-1)) | (pb.max(-1) < pa.min(-1))
    return ~sep


def went_first(sit, ep, agent_xyh, ego_xyh):
    """The judgement on trajectories of the agent, agent_xyh [..., n, 3] at
    0.1 s from the situation's step + 1 (ego_xyh [n, 3] likewise), at the
    judge step (clipped to the n steps given): the boxes never overlapped and
    the agent is behind the ego."""
    j = min(sit["judge_step"] - sit["step"], agent_xyh.shape[-2])  # 1-based
    if j < 1:
        return np.zeros(agent_xyh.shape[:-2], bool)
    veh = ep["meta"]["vehicle"]
    params = ep["meta"]["agent_param_names"]
    width = ep["agent_params"][sit["agent_index"]][params.index("width")]
    eb = _corners(ego_xyh[:j, 0], ego_xyh[:j, 1], ego_xyh[:j, 2], veh["length"], veh["width"])
    ab = _corners(agent_xyh[..., :j, 0], agent_xyh[..., :j, 1], agent_xyh[..., :j, 2],
                  sit["agent_length"], width)
    hit = boxes_overlap(np.broadcast_to(eb, ab.shape), ab).any(-1)
    lane = [p for (p, _), i in zip(ep["lanes"], ep["lane_ids"]) if i == sit["judge_lane"]][0]
    last = agent_xyh[..., j - 1, :2].reshape(-1, 2)
    s_agent = np.array([project_s(lane, p)[0] for p in last]).reshape(agent_xyh.shape[:-2])
    if ep["meta"]["task"] == "turn":
        ahead = s_agent + 0.5 * sit["agent_length"] < sit["judge_s_agent"]
    else:
        ahead = s_agent < project_s(lane, ego_xyh[j - 1, :2])[0]
    return ahead & ~hit


def score_plan(model, sit, ep, horizon, rollouts, top_k, temperature, seed):
    """P(went first) of one plan's replay: the share of the model's rollouts,
    rolled out up to the judge step (at most `horizon` tokens). Returns it,
    the judgement of the replayed agent's own trajectory, and whether the
    judge step lay beyond the horizon (then both are judged at its end)."""
    vocab = model.vocab.poses.numpy().astype(np.float64)
    b = sit["step"] // TOKEN
    B = (ep["poses"].shape[1] - 1) // TOKEN
    need = -(-(sit["judge_step"] - sit["step"]) // TOKEN)
    steps = max(1, min(horizon, need, B - b))
    tok, recon, ok = history(ep, b, vocab)
    ego = ep["poses"][0, TOKEN * b + 1:TOKEN * (b + steps) + 1]
    mp = map_tokens.map_tokens(ep["lanes"])
    ro = rollout.rollout(model, mp, recon, tok, ok, steps, rollouts,
                         ego_future=ego[TOKEN - 1::TOKEN], top_k=top_k, temperature=temperature,
                         seed=seed)
    a = sit["agent_index"] + 1
    p_model = went_first(sit, ep, ro["poses"][:, a], ego).mean()
    true_traj = ep["poses"][a, TOKEN * b + 1:TOKEN * (b + steps) + 1]
    judged = bool(went_first(sit, ep, true_traj[None], ego)[0])
    return float(p_model), judged, bool(sit["judge_step"] > TOKEN * (b + steps))


def ece(p, y, bins=10):
    """Expected calibration error over equal-width bins of p."""
    p, y = np.asarray(p, float), np.asarray(y, float)
    idx = np.minimum((p * bins).astype(int), bins - 1)
    return float(sum(abs(p[idx == k].mean() - y[idx == k].mean()) * (idx == k).sum()
                     for k in range(bins) if (idx == k).any()) / max(len(p), 1))


def _boot_auc(scores, labels, n=400, seed=0):
    rng = np.random.default_rng(seed)
    s, l = np.asarray(scores, float), np.asarray(labels, bool)
    vals = []
    for _ in range(n):
        i = rng.integers(0, len(s), len(s))
        v = auc(s[i], l[i])
        if np.isfinite(v):
            vals.append(v)
    return [float(np.percentile(vals, 2.5)), float(np.percentile(vals, 97.5))] if vals else None


def summarise(rows):
    """The measures above over `rows` (one dict per situation)."""
    if not rows:
        return {"situations": 0}
    pa = np.array([r["p"]["assertive"] for r in rows])
    pp = np.array([r["p"]["passive"] for r in rows])
    ta = np.array([r["truth"]["assertive"] for r in rows])
    tp = np.array([r["truth"]["passive"] for r in rows])
    coop = np.array([r["coop"] for r in rows]) >= 0.5
    p_all, t_all = np.concatenate([pa, pp]), np.concatenate([ta, tp])
    differ = ta != tp
    judged = np.array([[r["judged"][k] == r["truth"][k] for k in PLANS] for r in rows])
    return {
        "situations": len(rows), "cooperative": int(coop.sum()),
        "outcome_auc": auc(p_all, t_all), "outcome_auc_ci": _boot_auc(p_all, t_all),
        "outcome_ece": ece(p_all, t_all),
        "outcome_auc_assertive": auc(pa, ta), "outcome_auc_passive": auc(pp, tp),
        "ece_assertive": ece(pa, ta), "ece_passive": ece(pp, tp),
        "truth_went_first": {"assertive": float(ta.mean()), "passive": float(tp.mean())},
        "mean_p": {"assertive": float(pa.mean()), "passive": float(pp.mean())},
        "truth_differs": int(differ.sum()),
        "assertive_raises_p_where_truth_differs":
            float((pa[differ] > pp[differ]).mean()) if differ.any() else None,
        "c_auc": auc(pa, coop), "c_auc_ci": _boot_auc(pa, coop),
        "c_auc_ceiling": auc(ta.astype(float), coop),
        "judge_agreement": float(judged.mean()),
        "judged_beyond_horizon": int(sum(r["beyond"][k] for r in rows for k in PLANS)),
    }


def score(model, set_dir, horizon=32, rollouts=16, top_k=16, temperature=1.0, seed=0,
          max_situations=0, log=None):
    with open(os.path.join(set_dir, "set.json")) as f:
        sset = json.load(f)
    rows, skipped = [], 0
    sits = sset["situations"][:max_situations] if max_situations else sset["situations"]
    t0 = time.time()
    for i, s in enumerate(sits):
        if s["step"] // TOKEN < HIST:  # less than 2 s of history
            skipped += 1
            continue
        row = {"scenario": s["scenario"], "seed": s["seed"], "coop": s["coop"],
               "threshold": s["threshold"], "p": {}, "truth": {}, "judged": {}, "beyond": {}}
        for k in PLANS:
            ep = data.load_episode(os.path.join(set_dir, s["files"][k]))
            # Judged at the ego's task step, or where the replay ended when
            # the ego did not do its task (it collided, or it still waited).
            last = ep["poses"].shape[1] - 1
            sit = dict(s, judge_step=s[k]["task_step"] if s[k]["task_step"] >= 0 else last)
            p, judged, beyond = score_plan(model, sit, ep, horizon, rollouts, top_k,
                                           temperature, seed + i)
            row["p"][k], row["judged"][k], row["beyond"][k] = p, judged, beyond
            row["truth"][k] = bool(s[k]["went_first"])
        rows.append(row)
        if log:
            log("score", i + 1, len(sits), t0)
    out = {"set": set_dir, "rollouts": rollouts, "horizon_tokens": horizon, "top_k": top_k,
           "temperature": temperature, "skipped_short_history": skipped,
           "all": summarise(rows)}
    for name in sorted({r["scenario"] for r in rows}):
        out[name] = summarise([r for r in rows if r["scenario"] == name])
    out["rows"] = rows
    return out


def main(argv=None):
    p = argparse.ArgumentParser(prog="aimppi.model.score")
    p.add_argument("--model", default="models/garpm.safetensors")
    p.add_argument("--set", required=True, help="folder written by aimppi score-set")
    p.add_argument("--out", required=True)
    p.add_argument("--rollouts", type=int, default=16)
    p.add_argument("--horizon", type=int, default=32,
                   help="most tokens rolled out (16 s): up to the judge step")
    p.add_argument("--top-k", type=int, default=16)
    p.add_argument("--temperature", type=float, default=1.0)
    p.add_argument("--max-situations", type=int, default=0)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)
    torch.set_num_threads(1)
    model, _ = load_model(a.model)
    t0 = time.time()
    res = score(model, a.set, a.horizon, a.rollouts, a.top_k, a.temperature, a.seed,
                a.max_situations, _log)
    res["model"], res["seconds"] = a.model, round(time.time() - t0, 1)
    with open(a.out, "w") as f:
        json.dump(res, f, indent=1, default=float)
    print(json.dumps({k: v for k, v in res.items() if k != "rows"}, indent=1, default=float))


if __name__ == "__main__":
    main()
