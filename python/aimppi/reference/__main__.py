"""python3 -m aimppi.reference [--workload W-ref|W-large] [--cycles N] [--threads T]

Runs N closed-loop cycles of the PyTorch reference planner on a workload and
prints, per cycle, the time of each stage and the chosen plan's costs.
The benchmark against the C++ planner is `python3 -m aimppi.reference.bench`."""
import argparse
import json
import sys


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workload", default="W-ref")
    ap.add_argument("--cycles", type=int, default=5)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--model", default=None)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    import torch
    from . import cycle, scene as sc
    torch.set_num_threads(a.threads)
    overrides, scene = sc.make_workload(a.workload)
    planner = cycle.ReferencePlanner(cycle.options_for(overrides), model_path=a.model)
    for c in range(a.cycles):
        plan = planner.plan(scene)
        row = {"cycle": c, "times_ms": {k: round(v, 2) for k, v in plan["times_ms"].items()},
               "chosen": {k: round(v, 3) for k, v in plan["chosen"].items()},
               "ess": round(plan["ess"], 2), "temperature": round(plan["temperature"], 3),
               "cluster_sizes": plan["cluster_sizes"],
               "control": [round(float(x), 4) for x in plan["controls"][0]]}
        print(json.dumps(row) if a.json else row)
        sc.advance_workload(scene, plan["controls"][0])
        scene = sc.closed_loop_reset(scene, a.workload)
    return 0


if __name__ == "__main__":
    sys.exit(main())
