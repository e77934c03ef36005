"""Model file and golden fixtures for the C++ engine.

  /usr/bin/python3 -m aimppi.model.export --checkpoint CKPT --out models/garpm.safetensors \
      --data DIR --fixtures tests/engine/fixtures

safetensors is written by hand (Debian 12 has no package): an 8-byte
little-endian header length, a JSON header (padded with spaces to a multiple
of 8 bytes), then the raw little-endian tensors in header order.
"""
import argparse
import hashlib
import json
import os
import struct

import numpy as np
import torch

from . import data, map_tokens, rollout, tokens
from .model import Garpm

FORMAT, FORMAT_VERSION = "aimppi-garpm", "1"
_DTYPES = {"F32": np.dtype("<f4"), "I32": np.dtype("<i4"), "I64": np.dtype("<i8")}


def write_safetensors(path, tensors, metadata):
    """tensors: name -> numpy array (float32/int32/int64); metadata: str -> str."""
    header, blobs, off = {}, [], 0
    for name in sorted(tensors):
        a = np.ascontiguousarray(tensors[name])
        dt = {"f": "F32", "i": "I64" if a.dtype.itemsize == 8 else "I32"}[a.dtype.kind]
        b = a.astype(_DTYPES[dt]).tobytes()
        header[name] = {"dtype": dt, "shape": list(a.shape), "data_offsets": [off, off + len(b)]}
        blobs.append(b)
        off += len(b)
    header["__metadata__"] = {k: str(v) for k, v in metadata.items()}
    h = json.dumps(header, separators=(",", ":")).encode()
    h += b" " * (-len(h) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(h)))
        f.write(h)
        for b in blobs:
            f.write(b)


def read_safetensors(path):
    with open(path, "rb") as f:
        raw = f.read()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8:8 + n])
    meta = header.pop("__metadata__", {})
    base = 8 + n
    out = {}
    for name, h in header.items():
        a, b = h["data_offsets"]
        out[name] = np.frombuffer(raw[base + a:base + b], dtype=_DTYPES[h["dtype"]]).reshape(h["shape"])
    return out, meta


def export_model(model, path, tolerance, training, ranges=None):
    """ranges: the training ranges (aimppi.model.ranges) the planner checks
    scenes against; None leaves them out (the planner then checks nothing)."""
    tensors = {k: v.detach().numpy().astype(np.float32) for k, v in model.state_dict().items()}
    meta = {"format": FORMAT, "format_version": FORMAT_VERSION, "arch": model.arch_json(),
            "vocab_tolerance": repr(float(tolerance)), "training": json.dumps(training)}
    if ranges is not None:
        meta["training_ranges"] = json.dumps(ranges)
    write_safetensors(path, tensors, meta)


def load_model(path):
    """A Garpm from a model file; refuses a wrong format, names or shapes."""
    tensors, meta = read_safetensors(path)
    if meta.get("format") != FORMAT or meta.get("format_version") != FORMAT_VERSION:
        raise ValueError("%s: not an %s v%s file" % (path, FORMAT, FORMAT_VERSION))
    model = Garpm(json.loads(meta["arch"]), tensors["vocab.poses"])
    expected = model.state_dict()
    for name, t in expected.items():
        if name not in tensors or tuple(tensors[name].shape) != tuple(t.shape):
            raise ValueError("%s: tensor %s missing or of the wrong shape" % (path, name))
    extra = set(tensors) - set(expected)
    if extra:
        raise ValueError("%s: unexpected tensor %s" % (path, sorted(extra)[0]))
    model.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in tensors.items()})
    return model.eval(), meta


# ---- golden fixtures ---------------------------------------------------------

def _r(a, nd=7):
    """JSON-ready nested lists; floats with nd significant digits."""
    a = np.asarray(a)
    if a.dtype.kind in "iub":
        return a.astype(int).tolist()
    a = np.where(np.isneginf(a), -1e30, a)  # JSON has no infinity
    return np.vectorize(lambda v: float("%.*g" % (nd, v)), otypes=[float])(a).tolist() if a.size else a.tolist()


def fixture_case(model, ep, t0, agents, steps, rollouts, top_k, temperature, seed):
    """One fixture: the scene at boundary t0 of an episode, history 4 tokens."""
    vocab = model.vocab.poses.numpy().astype(np.float64)
    h = 4
    k0 = 5 * (t0 - h)
    obs = ep["poses"][:agents, k0:k0 + 5 * h + 1]            # 2 s of history at 0.1 s
    ego_future = ep["poses"][0, k0 + 5 * h + 1:k0 + 5 * (h + steps) + 1]  # prescribed, 0.1 s
    valid = np.ones(obs.shape[:2], bool)
    tok, recon, ok = tokens.match(obs, valid, vocab)
    mp = map_tokens.map_tokens(ep["lanes"])
    ego_b = ego_future[4::5]
    greedy = rollout.rollout(model, mp, recon, tok, ok, steps, 1, ego_future=ego_b, greedy=True)
    u = np.random.default_rng(seed).random((rollouts, agents, steps))
    samp = rollout.rollout(model, mp, recon, tok, ok, steps, rollouts, ego_future=ego_b,
                           uniforms=u, top_k=top_k, temperature=temperature)
    free = rollout.rollout(model, mp, recon, tok, ok, steps, rollouts, ego_future=None,
                           uniforms=u, top_k=top_k, temperature=temperature)
    margin = min(samp["margin"][:, 1:].min(), free["margin"].min())
    return {
        "min_cdf_margin": float(margin),
        "source": os.path.relpath(ep["path"], os.path.dirname(os.path.dirname(ep["path"]))),
        "inputs": {
            "lanes": [{"type": int(t), "points": _r(p, 9)} for p, t in ep["lanes"]],
            "history_poses": _r(obs, 9), "ego_future_poses": _r(ego_future, 9),
            "ego_future_boundary_poses": _r(ego_b, 9),
            "sampling": {"top_k": top_k, "temperature": temperature, "steps": steps,
                         "rollouts": rollouts, "history_tokens": h},
            "uniforms": _r(u, 9),
        },
        "expected": {
            "map_segments": {"pose": _r(mp["pose"]), "mid": _r(mp["mid"]), "feat": _r(mp["feat"]),
                             "type": _r(mp["type"])},
            "history_tokens": _r(tok), "history_recon": _r(recon),
            "greedy": {"tokens": _r(greedy["tokens"][0]), "logits": _r(greedy["logits"][0], 6),
                       "loglik": _r(greedy["loglik"][0]), "boundary_poses": _r(greedy["boundary"][0])},
            "sampled": {"tokens": _r(samp["tokens"]), "loglik": _r(samp["loglik"]),
                        "boundary_poses": _r(samp["boundary"])},
            "sampled_free_ego": {"tokens": _r(free["tokens"]), "loglik": _r(free["loglik"]),
                                 "boundary_poses": _r(free["boundary"])},
        },
    }


def pick_episode(files, agents, t0, steps):
    """First episode with enough vehicles and steps (deterministic)."""
    for f in files:
        ep = data.load_episode(f)
        if ep["poses"].shape[0] >= agents and ep["poses"].shape[1] > 5 * (t0 + steps) + 1:
            return ep
    raise RuntimeError("no episode with %d vehicles and %d steps" % (agents, 5 * (t0 + steps)))


def write_fixtures(model, model_path, files, out_dir, agents=4, steps=8, rollouts=2):
    os.makedirs(out_dir, exist_ok=True)
    ep = pick_episode(files, agents, 4, steps)
    case = fixture_case(model, ep, 4, agents, steps, rollouts, top_k=8, temperature=1.0, seed=7)
    with open(model_path, "rb") as f:
        sha = hashlib.sha256(f.read()).hexdigest()
    case = {"format": "aimppi-garpm-fixture", "version": 1, "model": os.path.basename(model_path),
            "model_sha256": sha, "arch": model.arch, **case}
    path = os.path.join(out_dir, "garpm_rollout.json")
    with open(path, "w") as f:
        json.dump(case, f, separators=(",", ":"))
    return path


def main(argv=None):
    from .train import load_checkpoint
    p = argparse.ArgumentParser(prog="aimppi.model.export")
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--out", default="models/garpm.safetensors")
    p.add_argument("--data", help="dataset root: the training ranges from its train split, "
                   "the fixture scene from its test split")
    p.add_argument("--fixtures", default="", help="directory for the golden fixtures")
    a = p.parse_args(argv)
    torch.set_num_threads(2)
    model, ck = load_checkpoint(a.checkpoint)
    training = {k: v for k, v in ck["training"].items() if k != "history"}
    ranges = None
    if a.data:
        from .ranges import training_ranges
        ranges = training_ranges([f for f in data.episode_files(a.data)
                                  if data.split_of(f) == "train"])
        print("training ranges:", json.dumps(ranges))
    export_model(model, a.out, ck["tolerance"], training, ranges)
    back, _ = load_model(a.out)
    print("wrote %s (%d bytes)" % (a.out, os.path.getsize(a.out)))
    if a.fixtures:
        files = [f for f in data.episode_files(a.data) if data.split_of(f) == "test"]
        print("wrote", write_fixtures(back, a.out, files, a.fixtures))


if __name__ == "__main__":
    main()
