"""Times the PyTorch reference rollout (python/aimppi/model/rollout.py) at
W-ref's batch: 128 rollouts (8 clusters x 16), 8 agents + ego, 8 future token
steps from 2 history steps, ~200 map segments, top-8 sampling, ego
teacher-forced: the batch bench/bench_engine.cpp times in C++.

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \\
        /usr/bin/python3 -m aimppi.reference.bench_engine [--threads N] [--repeat R] [--model FILE]

(Unset those two variables for this command alone: they slow a current
OpenBLAS, see shared/reference/toolchain_notes.md.) Prints one JSON line:
median_ms of the whole rollout (graph building in numpy included) and
model_median_ms of the network steps alone (StepRunner.step).
The model: --model, else models/garpm.safetensors, else a random one (V=512).
"""
import argparse
import json
import os
import time

import numpy as np
import torch

from aimppi import paths
from aimppi.model import export, map_tokens, model as model_mod, rollout, synthetic, tokens


def random_model(vocab=512):
    poses = synthetic.arc_vocabulary(np.random.default_rng(0), vocab)
    torch.manual_seed(0)
    return model_mod.Garpm({}, poses).eval()


def scene(vocab, agents=9, history=2):
    rng = np.random.default_rng(1)
    lanes = [(np.array([[-60.0, y], [140.0, y]]), t) for y, t in [(-3.5, 0), (0.0, 0), (3.5, 3)]]
    lanes += [(np.array([[-60.0, y], [90.0, y]]), 3) for y in (12.0, 15.5)]
    xs = np.arange(-40, 41, 2.0)
    lanes.append((np.stack([xs, -30 + 26.5 * (1 - np.exp(-0.025 * (xs + 40)))], 1), 1))
    mp = map_tokens.map_tokens(lanes)
    poses = np.zeros((agents, 5 * history + 1, 3))
    for a in range(agents):
        x0 = 0.0 if a == 0 else rng.uniform(-30, 60)
        y0 = 0.0 if a == 0 else 3.5 * rng.integers(-1, 2)
        sp = rng.uniform(4, 14)
        for i in range(5 * history + 1):
            poses[a, i] = [x0 + sp * (i - 5 * history) * 0.1, y0, 0.0]
    valid = np.ones(poses.shape[:2], bool)
    tok, recon, ok = tokens.match(poses, valid, vocab)
    return mp, tok, recon, ok


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--model", default=paths.default_model())
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    m = export.load_model(a.model)[0] if os.path.exists(a.model) else random_model()
    vocab = m.vocab.poses.numpy()
    mp, tok, recon, ok = scene(vocab)
    K, G = 8, 128
    ego_future = np.array([[5.0 * (k + 1), 0.0, 0.0] for k in range(K)])
    step_time = [0.0]
    orig = model_mod.StepRunner.step

    def timed(self, *args):
        t0 = time.perf_counter()
        r = orig(self, *args)
        step_time[0] += time.perf_counter() - t0
        return r

    model_mod.StepRunner.step = timed
    totals, models = [], []
    for r in range(a.repeat + 1):
        step_time[0] = 0.0
        t0 = time.perf_counter()
        rollout.rollout(m, mp, recon, tok, ok, K, groups=G, ego_future=ego_future, top_k=8, seed=r)
        if r > 0:  # the first run warms up
            totals.append(time.perf_counter() - t0)
            models.append(step_time[0])
    print(json.dumps({"batch": f"{G} rollouts x {tok.shape[0]} agents x {K} steps",
                      "map_segments": int(len(mp["pose"])), "vocab": int(len(vocab)),
                      "threads": a.threads, "median_ms": 1e3 * float(np.median(totals)),
                      "model_median_ms": 1e3 * float(np.median(models))}))


if __name__ == "__main__":
    main()
