"""Closed-loop episodes in aimppi's simulator (docs/simulator.md), from Python.

    import aimppi.sim as sim
    cfg = sim.scenario("onramp-merge", {"traffic": {"count": 3}}, seed=1010, coop=0.5)
    ep = sim.run(cfg, method="ours")          # or policy="probe"
    ep.metrics["task_done"], ep.log["ego"].shape   # (K, 5)

Configurations are plain dicts in the JSON form of scenarios/*.json
(`aimppi run --scenario NAME --help` documents the keys); the log holds the
same arrays as the .npz logs of `aimppi run --log` and `aimppi eval`, and
`ep.meta` their metadata.
"""
import io
import json
import math
import operator

import numpy as np

from . import _core

FAMILIES = ("adjacent-merge", "onramp-merge", "left-turn")
POLICIES = ("lane-follow", "gap-accept", "probe", "wait", "random")


class Episode:
    """One episode: metrics (dict, as in runs.jsonl), log (dict of numpy
    arrays, as in the .npz logs), meta (the log's metadata dict)."""

    def __init__(self, metrics, archive):
        self.metrics = metrics
        with np.load(io.BytesIO(archive), allow_pickle=False) as z:
            self.log = {k: z[k] for k in z.files if k != "meta"}
            self.meta = json.loads(bytes(z["meta"]).decode())
        self.archive = archive

    def save(self, path):
        """Writes the log as .npz (readable by aimppi.tools.load_episode and
        the renderer, `python3 -m aimppi.tools.render_episode`)."""
        with open(path, "wb") as f:
            f.write(self.archive)

    def __repr__(self):
        return "<aimppi.sim.Episode %s %s, %d steps>" % (
            self.meta.get("scenario"), self.meta.get("policy"), self.meta.get("num_steps", 0))


def _text(overrides):
    if overrides is None:
        return ""
    return overrides if isinstance(overrides, str) else json.dumps(overrides)


def scenario(family, overrides=None, seed=None, coop=None):
    """The family's default configuration with `overrides` (a dict or JSON
    text) applied; `seed` and `coop` (every agent's cooperativeness) as
    `aimppi run --seed --coop`. ValueError names a bad key or value."""
    cfg = json.loads(_core.sim.config(family, _text(overrides)))
    if seed is not None:
        seed = operator.index(seed)  # TypeError for 1.5
        if not 0 <= seed <= 2**62:
            raise ValueError("seed = %d: must be in [0, 2^62]" % seed)
        cfg["seed"] = seed
    if coop is not None:
        coop = float(coop)
        if not (math.isfinite(coop) and 0.0 <= coop <= 1.0):
            raise ValueError("coop = %r: must be in [0, 1]" % coop)
        cfg.setdefault("agents", {})["cooperativeness"] = [coop, coop]
    return json.loads(_core.sim.normalise(json.dumps(cfg)))


def scenario_from_json(text_or_path):
    """A complete configuration from JSON text or a file."""
    text = text_or_path
    if not text.lstrip().startswith("{"):
        with open(text_or_path) as f:
            text = f.read()
    return json.loads(_core.sim.normalise(text))


def standard_runs(kind, base_seed=1000, runs=20):
    """The sweep set of a family (run i: seed base_seed + i, every agent's
    c = 1 - i / (runs - 1)), as configurations."""
    return [json.loads(c) for c in _core.sim.standard_runs(kind, base_seed, runs)]


def drawn_runs(config, base_seed=3000, runs=100):
    """The drawn set of a configuration (run i: seed base_seed + i, each
    agent's c drawn from the configuration's range)."""
    return [json.loads(c) for c in _core.sim.drawn_runs(json.dumps(config), base_seed, runs)]


def run(config, method="ours", policy=None, options=None):
    """Runs one episode of `config` (a configuration dict or a family name)
    with the planner (`method`, `options` as for aimppi.Planner) or a
    built-in policy (`policy`, one of POLICIES). The GIL is released while
    it runs. Returns an Episode."""
    if isinstance(config, str):
        config = scenario(config)
    if policy is not None and options:
        raise ValueError("options are the planner's: a built-in policy takes none")
    opts = dict(options or {})
    if policy is None:
        opts.setdefault("method", method)
    metrics, archive = _core.sim.run(json.dumps(config), policy or "", opts)
    return Episode(json.loads(metrics), archive)
