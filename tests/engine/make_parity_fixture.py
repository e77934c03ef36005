"""Writes a C++/PyTorch parity fixture in the golden-fixture format of
tests/engine/fixtures/README.md (python/aimppi/model/export.py), from a
synthetic scene, so that the parity test also runs where no trained model
and dataset exist.

    /usr/bin/python3 tests/engine/make_parity_fixture.py --out DIR [--model FILE.safetensors]

Writes DIR/garpm_rollout.json and DIR/<model file>. Without --model the
model is a seeded random initialisation of the default architecture with a
128-token synthetic vocabulary (LayerNorm parameters perturbed so that they
matter); with --model, that file.
"""
import argparse
import hashlib
import json
import os
import shutil

import numpy as np
import torch

from aimppi.model import export, synthetic
from aimppi.model.model import Garpm


def random_model(rng):
    torch.manual_seed(0)
    model = Garpm({}, synthetic.arc_vocabulary(rng, 128)).eval()
    with torch.no_grad():
        for n, p in model.named_parameters():
            if "ln" in n:
                p.add_(0.1 * torch.randn_like(p))
    return model


def synthetic_episode(rng, agents=6, steps=61):
    """Constant-speed vehicles on three lanes and a ramp, 0.1 s poses [A, steps, 3]."""
    lanes = [(np.array([[-80.0, y], [260.0, y]]), t) for y, t in [(-3.5, 0), (0.0, 0), (3.5, 3)]]
    xs = np.arange(-40, 81, 2.0)
    lanes.append((np.stack([xs, -30 + 26.5 * (1 - np.exp(-0.025 * (xs + 40)))], 1), 1))
    poses = np.zeros((agents, steps, 3))
    for a in range(agents):
        x0 = 0.0 if a == 0 else rng.uniform(-30, 50)
        y0 = 0.0 if a == 0 else 3.5 * rng.integers(-1, 2)
        sp, yaw = rng.uniform(4, 14), 0.01 * (a % 3 - 1)
        for i in range(steps):
            t = 0.1 * i
            poses[a, i] = [x0 + sp * t * np.cos(yaw), y0 + sp * t * np.sin(yaw), yaw]
    return {"poses": poses, "lanes": lanes, "path": "synthetic/episode.npz"}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--model", default="")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rng = np.random.default_rng(0)
    torch.set_num_threads(1)
    model_path = os.path.join(a.out, os.path.basename(a.model) if a.model else "random_garpm.safetensors")
    if a.model:
        shutil.copyfile(a.model, model_path)
    else:
        export.export_model(random_model(rng), model_path, 0.0, {"random_init": True})
    model, _ = export.load_model(model_path)
    ep = synthetic_episode(rng)
    case = export.fixture_case(model, ep, 4, 6, 8, 3, top_k=8, temperature=1.0, seed=7)
    with open(model_path, "rb") as f:
        sha = hashlib.sha256(f.read()).hexdigest()
    case = {"format": "aimppi-garpm-fixture", "version": 1, "model": os.path.basename(model_path),
            "model_sha256": sha, "arch": model.arch, **case}
    with open(os.path.join(a.out, "garpm_rollout.json"), "w") as f:
        json.dump(case, f, separators=(",", ":"))
    print("wrote %s/garpm_rollout.json (min_cdf_margin %.2e)" % (a.out, case["min_cdf_margin"]))


if __name__ == "__main__":
    main()
