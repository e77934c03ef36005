"""Training CLI: vocabulary building, preprocessing and teacher-forced training.

  /usr/bin/python3 -m aimppi.model.train vocab --data DIR --size 512 --out models/vocab.npz
  /usr/bin/python3 -m aimppi.model.train fit --data DIR --vocab models/vocab.npz --out ckpt.pt
  /usr/bin/python3 -m aimppi.model.train fit --data DIR --init models/garpm.safetensors --out ckpt.pt

Loss: next-token cross-entropy (label smoothing 0.1) over every vehicle step
whose next token is valid; the ego's targets are included (free mode).
"""
import argparse
import json
import math
import os
import sys
import time

import numpy as np
import torch

from . import data, tokens
from .model import Garpm, make_arch


def progress(prefix, i, n, t0, extra=""):
    el = time.time() - t0
    eta = el / max(i, 1) * (n - i)
    sys.stderr.write("\r%s %d/%d  %s  %.0fs elapsed, eta %.0fs   " % (prefix, i, n, extra, el, eta))
    if i == n:
        sys.stderr.write("\n")
    sys.stderr.flush()


def split_files(root):
    files = data.episode_files(root)
    out = {"train": [], "val": [], "test": []}
    for f in files:
        out[data.split_of(f)].append(f)
    return out


def cmd_vocab(a):
    files = split_files(a.data)["train"]
    t0 = time.time()
    eps = []
    for i, f in enumerate(files):
        eps.append(data.load_episode(f))
        if i % 50 == 0 or i + 1 == len(files):
            progress("vocab: loading", i + 1, len(files), t0)
    segs = data.all_segments(eps)
    vocab, tol, left = tokens.build_vocabulary(segs, a.size, seed=a.seed)
    np.savez(a.out, poses=vocab, tolerance=tol, segments=len(segs), uncovered=left)
    print(json.dumps({"vocab": len(vocab), "tolerance": tol, "segments": int(len(segs)),
                      "uncovered": left, "seconds": round(time.time() - t0, 1)}))


def load_vocab(path):
    z = np.load(path)
    return z["poses"].astype(np.float32), float(z["tolerance"])


def scenes_for(files, vocab, arch, cache, name):
    """Preprocessed scene graphs, cached per split next to the data."""
    if cache and os.path.exists(cache + "." + name + ".pt"):
        return torch.load(cache + "." + name + ".pt")
    t0, out = time.time(), []
    for i, f in enumerate(files):
        g = data.make_scene(data.load_episode(f), vocab, arch)
        if g is not None:
            out.append(g)
        if i % 50 == 0 or i + 1 == len(files):
            progress("preprocess %s" % name, i + 1, len(files), t0)
    if cache:
        torch.save(out, cache + "." + name + ".pt")
    return out


def batches(scenes, nodes_per_batch, rng):
    """Shuffled groups of scenes of about `nodes_per_batch` nodes."""
    order = rng.permutation(len(scenes))
    cur, n = [], 0
    for i in order:
        cur.append(scenes[i])
        n += len(scenes[i]["tok"])
        if n >= nodes_per_batch:
            yield cur
            cur, n = [], 0
    if cur:
        yield cur


def loss_and_stats(model, b, smoothing):
    logits = model(b)
    t = b["target"]
    m = t >= 0
    lg, tg = logits[m], t[m]
    loss = torch.nn.functional.cross_entropy(lg, tg, label_smoothing=smoothing)
    with torch.no_grad():
        nll = torch.nn.functional.cross_entropy(lg, tg, reduction="sum").item()
        acc = (lg.argmax(1) == tg).sum().item()
    return loss, nll, acc, int(m.sum())


@torch.no_grad()
def validate(model, scenes, nodes_per_batch):
    model.eval()
    nll = acc = n = 0
    for grp in batches(scenes, nodes_per_batch, np.random.default_rng(0)):
        _, a, b, c = loss_and_stats(model, data.collate(grp), 0.0)
        nll, acc, n = nll + a, acc + b, n + c
    model.train()
    return {"nll": nll / max(n, 1), "accuracy": acc / max(n, 1), "targets": n}


def cmd_fit(a):
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    rng = np.random.default_rng(a.seed)
    if a.init:
        # Fine-tuning: the model file's weights, architecture and vocabulary.
        from .export import load_model
        model, meta = load_model(a.init)
        model.train()
        vocab, tol = model.vocab.poses.detach().numpy(), float(meta["vocab_tolerance"])
    else:
        if not a.vocab:
            sys.exit("aimppi.model.train fit: --vocab (or --init MODEL) is required")
        vocab, tol = load_vocab(a.vocab)
        model = Garpm(make_arch(d=a.d, layers=a.layers), vocab)
    splits = split_files(a.data)
    if a.max_train:
        splits["train"] = splits["train"][:a.max_train]
    if a.max_val:
        splits["val"] = splits["val"][:a.max_val]
    train = scenes_for(splits["train"], vocab, model.arch, a.cache, "train")
    val = scenes_for(splits["val"], vocab, model.arch, a.cache, "val")
    nodes = sum(len(s["tok"]) for s in train)
    per_epoch = max(1, math.ceil(nodes / a.batch_nodes))
    total = a.iters if a.iters else a.epochs * per_epoch
    opt = torch.optim.AdamW(model.parameters(), lr=a.lr, weight_decay=0.01)
    limit = a.time_limit * 60 if a.time_limit else float("inf")
    # Schedule position: iterations or wall time, whichever is further along,
    # so that a time-limited run still ends with a fully decayed rate.
    frac = lambda i: min(1.0, max(i / total, (time.time() - t0) / limit))
    lr_at = lambda i: a.lr * min(1.0, (i + 1) / 100) * (0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * frac(i))))
    t0, it, history = time.time(), 0, []
    print("train %d scenes (%d nodes), val %d; %d iterations (%.1f epochs), %d parameters"
          % (len(train), nodes, len(val), total, total / per_epoch,
             sum(p.numel() for p in model.parameters())), file=sys.stderr)
    run_loss = run_acc = None
    while it < total:
        for grp in batches(train, a.batch_nodes, rng):
            for pg in opt.param_groups:
                pg["lr"] = lr_at(it)
            loss, _, acc, n = loss_and_stats(model, data.collate(grp), a.smoothing)
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), a.clip)
            opt.step()
            it += 1
            run_loss = loss.item() if run_loss is None else 0.98 * run_loss + 0.02 * loss.item()
            run_acc = acc / n if run_acc is None else 0.98 * run_acc + 0.02 * acc / n
            if it % 10 == 0 or it == total:
                progress("fit", it, total, t0, "loss %.3f acc %.3f lr %.1e"
                         % (run_loss, run_acc, lr_at(it)))
            done = it >= total or frac(it) >= 1.0
            if it % a.val_every == 0 or done:
                v = validate(model, val, a.batch_nodes)
                v.update(iteration=it, seconds=round(time.time() - t0, 1), train_loss=run_loss)
                history.append(v)
                sys.stderr.write("\nval @%d: nll %.4f acc %.4f\n" % (it, v["nll"], v["accuracy"]))
                save(a.out, model, tol, a, history, time.time() - t0, len(train))
            if done:
                total = it
                break
    print(json.dumps(history[-1] if history else {}))


def save(path, model, tol, a, history, seconds, n_train):
    summary = {"iterations": history[-1]["iteration"] if history else 0,
               "seconds": round(seconds, 1), "train_episodes": n_train,
               "batch_nodes": a.batch_nodes, "lr": a.lr, "smoothing": a.smoothing,
               "seed": a.seed, "threads": a.threads, "val": history[-1] if history else None,
               "history": history}
    torch.save({"arch": model.arch, "state_dict": model.state_dict(), "tolerance": tol,
                "training": summary}, path)


def load_checkpoint(path):
    ck = torch.load(path)
    vocab = ck["state_dict"]["vocab.poses"].numpy()
    model = Garpm(ck["arch"], vocab)
    model.load_state_dict(ck["state_dict"])
    return model.eval(), ck


def main(argv=None):
    p = argparse.ArgumentParser(prog="aimppi.model.train")
    sub = p.add_subparsers(dest="cmd", required=True)
    v = sub.add_parser("vocab", help="k-disks vocabulary from the training split")
    v.add_argument("--data", required=True)
    v.add_argument("--size", type=int, default=512)
    v.add_argument("--out", required=True)
    v.add_argument("--seed", type=int, default=0)
    f = sub.add_parser("fit", help="teacher-forced next-token training")
    f.add_argument("--data", required=True)
    f.add_argument("--vocab", default="", help="the vocabulary (new models)")
    f.add_argument("--init", default="", help="a model file to fine-tune (its vocabulary, "
                   "architecture and weights; --vocab, --d, --layers are then ignored)")
    f.add_argument("--out", required=True)
    f.add_argument("--cache", default="", help="path prefix for preprocessed scenes")
    f.add_argument("--epochs", type=int, default=10)
    f.add_argument("--iters", type=int, default=0, help="overrides --epochs")
    f.add_argument("--time-limit", type=float, default=0, help="minutes; stop early")
    f.add_argument("--batch-nodes", type=int, default=4096)
    f.add_argument("--lr", type=float, default=2e-3)
    f.add_argument("--smoothing", type=float, default=0.1)
    f.add_argument("--clip", type=float, default=1.0)
    f.add_argument("--val-every", type=int, default=500)
    f.add_argument("--max-train", type=int, default=0)
    f.add_argument("--max-val", type=int, default=0)
    f.add_argument("--d", type=int, default=64)
    f.add_argument("--layers", type=int, default=2)
    # One thread by default: on the shared 2-core machine two OpenMP threads
    # wait for each other whenever a core is taken (measured 13 s vs 0.5 s per
    # 4096-node step under load); 2 pays off only on an idle machine.
    f.add_argument("--threads", type=int, default=1)
    f.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)
    {"vocab": cmd_vocab, "fit": cmd_fit}[a.cmd](a)


if __name__ == "__main__":
    main()
