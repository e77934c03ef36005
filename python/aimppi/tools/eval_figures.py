"""Figures of an `aimppi eval` output folder (docs/evaluation.md).

    PYTHONPATH=python /usr/bin/python3 -m aimppi.tools.eval_figures EVAL_DIR OUT_DIR \
        [--model models/garpm.safetensors]

1. snapshots_<scenario>.png: top-down snapshots of the same run (the most
   non-cooperative run by default) for every method of the folder.
2. intent_<scenario>.png: the focus agent's predicted yield / proceed
   probabilities over time in a cooperative (c = 1) and a non-cooperative
   (c = 0) run of Ours, beside the unconditioned model (the baseline-1 shadow
   planner that saw the same scenes); intent_times.json: when each first
   gave the right answer (yield for c >= 0.5) probability 0.8.
3. probing_<scenario>.png: the predictor's rollouts of the target agent under
   an assertive (probing) and a passive (non-probing) ego plan from the same
   logged state of Ours, with the predicted yield probability of each.
4. rates.png: success (merge or turn), collision and deadlock rates per
   scenario and method with their Wilson 95 % intervals (summary.json).
Also writes runs.csv (one row per run) next to the figures.
"""

import argparse
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from aimppi import paths
from aimppi.tools.episode import load_episode
from aimppi.tools.render_episode import draw_episode

LABELS = {"ours": "Ours", "b1": "Baseline 1", "b2": "Baseline 2", "b3": "Baseline 3",
          "b4": "Baseline 4", "tracking": "Tracking only"}


def read_records(eval_dir):
    out = []
    with open(os.path.join(eval_dir, "runs.jsonl")) as f:
        for line in f:
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut by an interruption
            if "seed" in r:
                out.append(r)
    return out


def write_csv(records, path):
    keys = ["scenario", "method", "run", "seed", "coop", "mean_velocity", "task_done", "task_time",
            "gap_after_merge", "travelled_distance", "collision", "deadlock", "max_stopped_time",
            "duration", "termination", "plan_ms_mean", "plan_ms_max", "fallback_steps", "wall_s"]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for r in sorted(records, key=lambda r: (r["scenario"], r["method"], r["run"])):
            m = r.get("metrics", {})
            w.writerow([m.get(k, r.get(k, "")) for k in keys])


def log_path(eval_dir, records, scenario, method, run):
    for r in records:
        if (r["scenario"], r["method"], r["run"]) == (scenario, method, run) and "log" in r:
            p = os.path.join(eval_dir, r["log"])
            if os.path.exists(p):
                return p
    return None


def snapshots(eval_dir, records, scenario, run, out):
    methods = [m for m in LABELS if log_path(eval_dir, records, scenario, m, run)]
    if not methods:
        return None
    cols = min(3, len(methods))
    rows = (len(methods) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.2 * rows), dpi=100, squeeze=False)
    for ax, m in zip(axes.flat, methods):
        ep = load_episode(log_path(eval_dir, records, scenario, m, run))
        draw_episode(ax, ep, snapshots=5, legend=(m == methods[0]), colorbar=False)
        met = ep.meta.get("metrics", {})
        status = ("collision" if met.get("collision") else
                  "deadlock" if met.get("deadlock") else
                  "done %.1f s" % met["task_time"] if met.get("task_done") else "not done")
        ax.set_title("%s: %s, v=%.2f m/s" % (LABELS[m], status, met.get("mean_velocity", np.nan)),
                     fontsize=9)
    for ax in list(axes.flat)[len(methods):]:
        ax.axis("off")
    coop = [r["coop"] for r in records if r["scenario"] == scenario and r["run"] == run][0]
    fig.suptitle("%s, run %d (cooperativeness %.2f): the ego (purple) at 5 instants" %
                 (scenario, run, coop), fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def time_to(t, p, level=0.8):
    """First time at which p reaches `level` (None: never)."""
    idx = np.nonzero(np.nan_to_num(np.asarray(p, float), nan=-1.0) >= level)[0]
    return float(t[idx[0]]) if len(idx) else None


def intent_curves(eval_dir, records, scenario, runs, out, times=None):
    """`times`, a dict, receives per run the time the focus agent's right
    answer (yield for c >= 0.5, proceed otherwise) first reached 0.8, from
    the ego-conditioned and the unconditioned prediction."""
    panels = []
    for run in runs:
        p = log_path(eval_dir, records, scenario, "ours", run)
        if p is None:
            continue
        ep = load_episode(p)
        if "shadow_p_yield" not in ep.meta["report_channels"]:
            continue
        panels.append((run, ep))
    if not panels:
        return None
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 3.4), dpi=100,
                             squeeze=False)
    for ax, (run, ep) in zip(axes.flat, panels):
        t = ep.time[:-1]
        k = slice(0, len(t))
        ax.plot(t, ep.report("p_yield")[k], color="#2ca02c", lw=1.6, label="yield, ego-conditioned")
        ax.plot(t, ep.report("p_proceed")[k], color="#d62728", lw=1.6,
                label="proceed, ego-conditioned")
        ax.plot(t, ep.report("shadow_p_yield")[k], color="#2ca02c", lw=1.2, ls="--",
                label="yield, unconditioned (B1)")
        ax.plot(t, ep.report("shadow_p_proceed")[k], color="#d62728", lw=1.2, ls="--",
                label="proceed, unconditioned (B1)")
        met = ep.meta.get("metrics", {})
        if met.get("task_done"):
            ax.axvline(met["task_time"], color="k", lw=0.8, ls=":", label="task done")
        coop = float(np.nanmean(ep.agent_coop)) if len(ep.agent_coop) else np.nan
        right = "yield" if coop >= 0.5 else "proceed"
        t_own = time_to(t, ep.report("p_" + right)[k])
        t_shadow = time_to(t, ep.report("shadow_p_" + right)[k])
        if times is not None:
            times[str(run)] = {"coop": coop, "answer": right, "conditioned_s": t_own,
                               "unconditioned_s": t_shadow}
        for tt, ls in ((t_own, "-"), (t_shadow, "--")):
            if tt is not None:
                ax.axvline(tt, color="#555555", lw=0.8, ls=ls)
        ax.set_title("%s, run %d, c = %.2f (%s)" % (scenario, run, coop,
                                                     "cooperative" if coop >= 0.5 else
                                                     "non-cooperative"), fontsize=9)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("predicted probability")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def probing_predictions(eval_dir, records, scenario, run, model_path, out, rollouts=16):
    """Assertive vs passive ego plan from the logged state 1 s before the ego
    reaches the hold line (or 2 s in), the target agent's rollouts under each."""
    from aimppi.model import data, evaluate, map_tokens
    from aimppi.model.export import load_model

    p = log_path(eval_dir, records, scenario, "ours", run)
    if p is None:
        return None
    ep = data.load_episode(p)
    geo = evaluate.conflict(ep)
    if geo is None:
        return None
    model, _ = load_model(model_path)
    vocab = model.vocab.poses.numpy().astype(np.float64)
    mp = map_tokens.map_tokens(ep["lanes"])
    K = ep["poses"].shape[1]
    b = 4
    # The first boundary (>= 2 s) at which an agent is heading for the conflict point.
    while 5 * (b + evaluate.FUT) < K:
        a, _ = evaluate.target_agent(ep, 5 * b, geo, 30.0)
        if a is not None:
            break
        b += 1
    else:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), dpi=100)
    c, u, lane = geo
    for ax, assertive in zip(axes, (True, False)):
        got = {}
        i_agent, i_ego, n = evaluate.yield_probability(
            model, ep, b, a, geo, assertive, evaluate.FUT, rollouts, 8, 1.0, 7, vocab, mp, got)
        p_yield = float(np.mean(evaluate.yields(i_agent, i_ego, n)))
        plan, ro = got["plan"], got["rollout"]
        for pts, _ in ep["lanes"]:
            ax.plot(pts[:, 0], pts[:, 1], color="#bbbbbb", lw=0.8, ls="--")
        for g in range(rollouts):
            ax.plot(ro["poses"][g, a, :, 0], ro["poses"][g, a, :, 1], color="#1f77b4", lw=0.7,
                    alpha=0.6)
        ax.plot(ep["poses"][a, 5 * b - 20:5 * b + 1, 0], ep["poses"][a, 5 * b - 20:5 * b + 1, 1],
                color="k", lw=2, label="agent %d history" % a)
        ax.plot(plan[:, 0], plan[:, 1], color="#9467bd", lw=2.2, label="ego plan")
        ax.plot(ep["poses"][0, 5 * b - 20:5 * b + 1, 0], ep["poses"][0, 5 * b - 20:5 * b + 1, 1],
                color="#9467bd", lw=1, ls=":")
        ax.scatter([c[0]], [c[1]], marker="x", color="r", zorder=5, label="conflict point")
        ax.set_aspect("equal")
        allp = np.vstack([plan[:, :2], ro["poses"][:, a, :, :2].reshape(-1, 2),
                          ep["poses"][a, 5 * b - 20:5 * b + 1, :2]])
        lo, hi = allp.min(0) - 5, allp.max(0) + 5
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_title("%s plan at t = %.1f s: P(yield) = %.2f over %d rollouts" %
                     ("assertive (probing)" if assertive else "passive (non-probing)", 0.5 * b,
                      p_yield, rollouts), fontsize=9)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle("%s run %d (c = %.2f): the target agent's predicted futures (blue) under two "
                 "ego plans" % (scenario, run, ep["coop"][a]), fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def rates_figure(eval_dir, out):
    """Rates with their 95 % intervals, one panel per scenario."""
    path = os.path.join(eval_dir, "summary.json")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        summary = json.load(f)
    scenarios = summary["scenario_order"]
    methods = summary["method_order"]
    rates = [("success", "success_rate", "success_ci"),
             ("collision", "collision_rate", "collision_ci"),
             ("deadlock", "deadlock_rate", "deadlock_ci")]
    fig, axes = plt.subplots(1, len(scenarios), figsize=(4.2 * len(scenarios), 3.4), squeeze=False)
    width = 0.8 / len(methods)
    for ax, sc in zip(axes[0], scenarios):
        for j, me in enumerate(methods):
            s = summary["scenarios"][sc][me]
            x = np.arange(len(rates)) + (j - 0.5 * (len(methods) - 1)) * width
            y = np.array([100.0 * s[k] for _, k, _ in rates])
            lo = np.array([100.0 * (s[c][0] if s.get(c) else s[k]) for _, k, c in rates])
            hi = np.array([100.0 * (s[c][1] if s.get(c) else s[k]) for _, k, c in rates])
            ax.bar(x, y, width, label=LABELS.get(me, me))
            ax.errorbar(x, y, yerr=[y - lo, hi - y], fmt="none", ecolor="black", capsize=2, lw=0.8)
        ax.set_xticks(np.arange(len(rates)))
        ax.set_xticklabels([name for name, _, _ in rates])
        ax.set_ylim(0, 105)
        ax.set_title("%s (%d runs)" % (sc, summary["runs_per_set"]))
        ax.set_ylabel("rate [%] (Wilson 95 %)")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("eval_dir")
    ap.add_argument("out_dir")
    ap.add_argument("--model", default=paths.default_model())
    ap.add_argument("--snapshot-run", type=int, default=None,
                    help="run shown in the snapshots (default: the last, least cooperative)")
    ap.add_argument("--no-model", action="store_true", help="skip the figure that needs torch")
    args = ap.parse_args(argv)
    os.makedirs(args.out_dir, exist_ok=True)
    records = read_records(args.eval_dir)
    write_csv(records, os.path.join(args.out_dir, "runs.csv"))
    written = []
    intent_times = {}
    scenarios = sorted({r["scenario"] for r in records})
    for sc in scenarios:
        runs = sorted({r["run"] for r in records if r["scenario"] == sc})
        snap = args.snapshot_run if args.snapshot_run is not None else runs[-1]
        written.append(snapshots(args.eval_dir, records, sc, snap,
                                 os.path.join(args.out_dir, "snapshots_%s.png" % sc)))
        intent_times[sc] = {}
        written.append(intent_curves(args.eval_dir, records, sc, [runs[0], runs[-1]],
                                     os.path.join(args.out_dir, "intent_%s.png" % sc),
                                     intent_times[sc]))
        if not args.no_model and sc != "adjacent-merge":
            written.append(probing_predictions(args.eval_dir, records, sc, runs[0], args.model,
                                               os.path.join(args.out_dir, "probing_%s.png" % sc)))
    written.append(rates_figure(args.eval_dir, os.path.join(args.out_dir, "rates.png")))
    # The time to 0.8 confidence in the right answer (the vertical lines of
    # the intent figures: solid conditioned, dashed unconditioned).
    path = os.path.join(args.out_dir, "intent_times.json")
    with open(path, "w") as f:
        json.dump(intent_times, f, indent=1)
    written.append(path)
    for w in written:
        if w:
            print(w)
    return 0


if __name__ == "__main__":
    sys.exit(main())
