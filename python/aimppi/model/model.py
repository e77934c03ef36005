"""The GARPM network in PyTorch, exactly per docs/model_spec.md §4-§7.

Two ways to run it, which give the same logits:
* forward(batch): teacher-forced over all steps of all scenes at once (training);
* StepRunner: one step at a time with per-layer temporal key/value caches and
  map keys/values computed once (inference, and what the C++ engine does).
Both go through Block.attend, so the arithmetic is shared.
"""
import json
import math

import numpy as np
import torch
from torch import nn

DEFAULT_ARCH = {
    "d": 64, "heads": 4, "layers": 2, "ffn": 128, "edge_hidden": 16, "vocab": 0,
    "map_neighbours": 8, "agent_neighbours": 6, "window": 4,
    "map_radius": 40.0, "agent_radius": 50.0, "token_box": [4.8, 2.0],
}


def make_arch(**overrides):
    arch = dict(DEFAULT_ARCH)
    arch.update(overrides)
    return arch


class Block(nn.Module):
    """One gated attention block (§6). `bipartite`: map block with its own LN_src."""

    def __init__(self, d, heads, edge_hidden, bipartite):
        super().__init__()
        self.heads = heads
        self.ln_dst = nn.LayerNorm(d, eps=1e-5)
        self.ln_src = nn.LayerNorm(d, eps=1e-5) if bipartite else None
        self.wq, self.wk, self.wv, self.wo = (nn.Linear(d, d) for _ in range(4))
        self.wke = nn.Linear(edge_hidden, d, bias=False)
        self.wve = nn.Linear(edge_hidden, d, bias=False)
        self.wg = nn.Linear(2 * d, d)

    def project_dst(self, x):
        xn = self.ln_dst(x)
        return xn, self.wq(xn)

    def project_src(self, sn):
        """Per-source key and value parts (without the edge terms): cacheable."""
        return self.wk(sn), self.wv(sn)

    def norm_src(self, s):
        return self.ln_src(s) if self.ln_src is not None else self.ln_dst(s)

    def attend(self, x, xn, q, k_tab, v_tab, idx, e):
        """x [N, d] destinations; idx [N, S] rows of k_tab/v_tab (-1: no edge); e [N, S, eh]."""
        N, S = idx.shape
        d = x.shape[-1]
        H, dh = self.heads, d // self.heads
        mask = idx >= 0
        g = idx.clamp(min=0)
        k = (k_tab[g] + self.wke(e)).view(N, S, H, dh)
        v = (v_tab[g] + self.wve(e)).view(N, S, H, dh)
        scores = (q.view(N, 1, H, dh) * k).sum(-1) / math.sqrt(dh)  # [N, S, H]
        scores = scores.masked_fill(~mask[..., None], float("-inf"))
        a = torch.softmax(scores, dim=1)
        a = torch.nan_to_num(a, nan=0.0)  # an empty neighbourhood aggregates to 0
        agg = (a[..., None] * v).sum(1).reshape(N, d)
        gate = torch.sigmoid(self.wg(torch.cat([agg, xn], -1)))
        return x + self.wo(gate * agg)


class Layer(nn.Module):
    def __init__(self, arch):
        super().__init__()
        d, H, eh = arch["d"], arch["heads"], arch["edge_hidden"]
        self.temporal = Block(d, H, eh, bipartite=False)
        self.map = Block(d, H, eh, bipartite=True)
        self.agent = Block(d, H, eh, bipartite=False)
        self.ffn_ln = nn.LayerNorm(d, eps=1e-5)
        self.ffn_in = nn.Linear(d, arch["ffn"])
        self.ffn_out = nn.Linear(arch["ffn"], d)

    def ffn(self, x):
        return x + self.ffn_out(torch.relu(self.ffn_in(self.ffn_ln(x))))


class Vocab(nn.Module):
    """Holds the token poses so that they travel with the weights ("vocab.poses")."""

    def __init__(self, poses):
        super().__init__()
        self.register_buffer("poses", torch.tensor(np.array(poses), dtype=torch.float32))


class Garpm(nn.Module):
    def __init__(self, arch, vocab_poses):
        super().__init__()
        arch = make_arch(**arch)
        arch["vocab"] = int(len(vocab_poses))
        self.arch = arch
        d, V = arch["d"], arch["vocab"]
        self.vocab = Vocab(vocab_poses)
        self.token_table = nn.Embedding(V, d)
        self.motion_in = nn.Linear(3, d)
        self.motion_out = nn.Linear(d, d)
        self.ego_table = nn.Embedding(2, d)
        self.map_in = nn.Linear(4, d)
        self.map_out = nn.Linear(d, d)
        self.type_table = nn.Embedding(4, d)
        self.edge = nn.Linear(6, arch["edge_hidden"])
        self.layers = nn.ModuleList(Layer(arch) for _ in range(arch["layers"]))
        self.head_ln = nn.LayerNorm(d, eps=1e-5)
        self.head = nn.Linear(d, V)

    def arch_json(self):
        return json.dumps(self.arch, sort_keys=True)

    # ---- shared pieces -------------------------------------------------
    def embed(self, tok, motion, ego):
        return (self.token_table(tok) + self.motion_out(torch.relu(self.motion_in(motion)))
                + self.ego_table(ego))

    def embed_map(self, feat, typ):
        return self.map_out(torch.relu(self.map_in(feat))) + self.type_table(typ)

    def edges(self, f):
        return torch.relu(self.edge(f))

    def logits(self, x):
        return self.head(self.head_ln(x))

    # ---- teacher-forced pass over all steps ---------------------------
    def forward(self, b):
        """b: dict of tensors (see data.collate). Returns logits [N, V]."""
        x = self.embed(b["tok"], b["motion"], b["ego"])
        m = self.embed_map(b["map_feat"], b["map_type"])
        et, em, ea = self.edges(b["t_f"]), self.edges(b["m_f"]), self.edges(b["a_f"])
        for layer in self.layers:
            x = self._self_block(layer.temporal, x, b["t_idx"], et)
            xn, q = layer.map.project_dst(x)
            mk, mv = layer.map.project_src(layer.map.norm_src(m))
            x = layer.map.attend(x, xn, q, mk, mv, b["m_idx"], em)
            x = self._self_block(layer.agent, x, b["a_idx"], ea)
            x = layer.ffn(x)
        return self.logits(x)

    @staticmethod
    def _self_block(block, x, idx, e):
        xn, q = block.project_dst(x)
        k, v = block.project_src(xn)  # sources are the same nodes, before this block
        return block.attend(x, xn, q, k, v, idx, e)


class StepRunner:
    """Step-by-step inference over G groups (rollouts) of A agents sharing one map.

    Nodes of a step are ordered g*A + a. Temporal keys/values of the last
    `window` steps are cached per layer; slot W-1 is the newest step."""

    def __init__(self, model, map_feat, map_type, groups, agents):
        self.model = model
        self.n = groups * agents
        self.A = agents
        W, d = model.arch["window"], model.arch["d"]
        self.W = W
        with torch.no_grad():
            m = model.embed_map(map_feat, map_type)
            self.map_kv = [l.map.project_src(l.map.norm_src(m)) for l in model.layers]
        self.cache = [[torch.zeros(self.n, W, d), torch.zeros(self.n, W, d)] for _ in model.layers]

    @torch.no_grad()
    def step(self, tok, motion, ego, t_slot, t_f, m_idx, m_f, a_idx, a_f):
        """One step for all nodes. t_slot [n, W]: slot τ is step t-τ (-1: no edge);
        a_idx [n, k]: node indices of the same step. Returns logits [n, V]."""
        model, n, W = self.model, self.n, self.W
        x = model.embed(tok, motion, ego)
        et, em, ea = model.edges(t_f), model.edges(m_f), model.edges(a_f)
        rows = torch.arange(n)[:, None] * W + (W - 1 - t_slot)
        t_idx = torch.where(t_slot >= 0, rows, torch.full_like(rows, -1))
        for l, layer in enumerate(model.layers):
            xn, q = layer.temporal.project_dst(x)
            k, v = layer.temporal.project_src(xn)
            ck, cv = self.cache[l]
            ck = torch.cat([ck[:, 1:], k[:, None]], 1)
            cv = torch.cat([cv[:, 1:], v[:, None]], 1)
            self.cache[l] = [ck, cv]
            x = layer.temporal.attend(x, xn, q, ck.reshape(n * W, -1), cv.reshape(n * W, -1),
                                      t_idx, et)
            xn, q = layer.map.project_dst(x)
            mk, mv = self.map_kv[l]
            x = layer.map.attend(x, xn, q, mk, mv, m_idx, em)
            x = Garpm._self_block(layer.agent, x, a_idx, ea)
            x = layer.ffn(x)
        return model.logits(x)
