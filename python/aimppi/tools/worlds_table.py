"""Each method's rates in two evaluations of the same run set side by side
(the own world and SUMO: docs/sumo.md), paired on the seeds both ran.

  /usr/bin/python3 -m aimppi.tools.worlds_table OWN/runs.jsonl SUMO/runs.jsonl [--names own,SUMO]

Prints a markdown table: per scenario and method the task rate of each
evaluation with its Wilson 95 % interval, the discordant seeds (task done
only in the first / only in the second), collisions, deadlocks and the mean
task time over the runs that did the task. (The paired tests are
`aimppi eval-compare`'s.)
"""
import argparse
import json
import math

SCENARIOS = ("adjacent-merge", "onramp-merge", "left-turn")
METHODS = ("ours", "b1", "b2", "b3", "b4")


def load(path):
    """The valid records of a runs.jsonl, keyed by (scenario, method, seed)."""
    out = {}
    with open(path) as f:
        for line in f:
            if not line.strip():
                continue
            r = json.loads(line)
            if "metrics" in r and "error" not in r:
                out[(r["scenario"], r["method"], r["seed"])] = r
    return out


def wilson(k, n, z=1.96):
    """The Wilson score interval of k in n, in percent."""
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return 100 * (c - h), 100 * (c + h)


def rows(a, b):
    """One row per scenario and method that both evaluations ran."""
    for sc in SCENARIOS:
        for m in METHODS:
            keys = sorted(k for k in a if k[0] == sc and k[1] == m and k in b)
            if not keys:
                continue
            count = lambda recs, q: sum(bool(recs[k]["metrics"][q]) for k in keys)
            done = lambda recs, k: bool(recs[k]["metrics"]["task_done"])
            times = lambda recs: [recs[k]["metrics"]["task_time"] for k in keys if done(recs, k)]
            yield {"scenario": sc, "method": m, "runs": len(keys),
                   "task": (count(a, "task_done"), count(b, "task_done")),
                   "only": (sum(done(a, k) and not done(b, k) for k in keys),
                            sum(done(b, k) and not done(a, k) for k in keys)),
                   "collision": (count(a, "collision"), count(b, "collision")),
                   "deadlock": (count(a, "deadlock"), count(b, "deadlock")),
                   "time": tuple(sum(t) / len(t) if t else float("nan")
                                 for t in (times(a), times(b)))}


def markdown(table, names):
    x, y = names
    out = [f"| Scenario | Method | Task {x} | Task {y} | only {x} / only {y} | Coll. {x} | "
           f"Coll. {y} | Deadl. {x} | Deadl. {y} | Time {x} [s] | Time {y} [s] |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in table:
        n = r["runs"]
        task = ["%d/%d [%.0f, %.0f]" % ((k, n) + wilson(k, n)) for k in r["task"]]
        t = ["-" if math.isnan(v) else "%.2f" % v for v in r["time"]]
        out.append(f"| {r['scenario']} | {r['method']} | {task[0]} | {task[1]} | "
                   f"{r['only'][0]} / {r['only'][1]} | {r['collision'][0]} | {r['collision'][1]} | "
                   f"{r['deadlock'][0]} | {r['deadlock'][1]} | {t[0]} | {t[1]} |")
    return "\n".join(out) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(prog="aimppi.tools.worlds_table")
    p.add_argument("first")
    p.add_argument("second")
    p.add_argument("--names", default="own,SUMO")
    a = p.parse_args(argv)
    names = a.names.split(",")
    if len(names) != 2:
        p.error("--names takes two names")
    print(markdown(list(rows(load(a.first), load(a.second))), names), end="")


if __name__ == "__main__":
    main()
