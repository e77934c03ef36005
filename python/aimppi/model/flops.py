"""FLOPs per agent-token of one rollout step, counted from the architecture.

Counted for inference as the engine runs it (docs/model_spec.md §8): one new
agent-token with full neighbourhoods (window, map_neighbours and
agent_neighbours edges), temporal keys/values cached, map keys/values computed
once per planning cycle (reported separately, per map segment). A multiply-add
is 2 FLOPs; LayerNorm, softmax, sigmoid and ReLU are counted at a few FLOPs
per element.

  /usr/bin/python3 -m aimppi.model.flops [--vocab V]
"""
import argparse
import json

from .model import make_arch

LN, SOFTMAX, SIGMOID = 8, 5, 4  # FLOPs per element (approximate, small terms)


def linear(i, o, bias=True):
    return 2 * i * o + (o if bias else 0)


def block(arch, sources, own_kv, reassociated=False):
    """reassociated: the edge terms applied once per destination instead of per
    edge, q.(Wke e) = (Wke^T q).e and sum a Wve e = Wve (sum a e) per head;
    the same function (Wke, Wve have no bias), fewer FLOPs."""
    d, eh, H = arch["d"], arch["edge_hidden"], arch["heads"]
    f = LN * d + linear(d, d)                                 # LN_dst, query
    if own_kv:
        f += 2 * linear(d, d)                                 # this token's key/value parts
    if reassociated:
        f += 2 * 2 * eh * d + sources * 2 * (2 * H * eh) + sources * 2 * d
    else:
        f += sources * 2 * linear(eh, d, bias=False)          # edge terms of keys and values
        f += sources * (2 * d + d)                            # k + edge term, v + edge term, q.k
    f += sources * H * SOFTMAX + sources * 2 * d              # softmax, weighted sum of values
    f += linear(2 * d, d) + d * SIGMOID + d + linear(d, d) + d  # gate, g*agg, Wo, residual
    return f


def count(arch, reassociated=False):
    d, eh, V = arch["d"], arch["edge_hidden"], arch["vocab"]
    nt, nm, na = arch["window"], arch["map_neighbours"], arch["agent_neighbours"]
    parts = {
        "input_embedding": linear(3, d) + d + linear(d, d) + 2 * d,
        "edge_encoding": (nt + nm + na) * (linear(6, eh) + eh + 30),  # 30: the features
        "temporal_blocks": arch["layers"] * block(arch, nt, own_kv=True, reassociated=reassociated),
        "map_blocks": arch["layers"] * block(arch, nm, own_kv=False, reassociated=reassociated),
        "agent_blocks": arch["layers"] * block(arch, na, own_kv=True, reassociated=reassociated),
        "ffn": arch["layers"] * (LN * d + linear(d, arch["ffn"]) + arch["ffn"]
                                 + linear(arch["ffn"], d) + d),
        "head": LN * d + linear(d, V),
    }
    total = sum(parts.values())
    per_segment = arch["layers"] * (LN * d + 2 * linear(d, d)) + linear(4, d) + d + linear(d, d) + d
    return {"per_agent_token": total, "parts": parts,
            "per_map_segment_per_cycle": per_segment, "arch": arch}


def main(argv=None):
    p = argparse.ArgumentParser(prog="aimppi.model.flops")
    p.add_argument("--vocab", type=int, default=512)
    a = p.parse_args(argv)
    arch = make_arch(vocab=a.vocab)
    out = count(arch)
    out["per_agent_token_reassociated"] = count(arch, reassociated=True)["per_agent_token"]
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
