"""Snapshots of the scripted policy panel: for each scenario and policy
(overconfident, wait, probe), one episode of the standard sweep with every
driver cooperative (run 0, c = 1) and one with every driver non-cooperative
(run 19, c = 0), logged by the aimppi program and drawn by render_episode.

    PYTHONPATH=python /usr/bin/python3 -m aimppi.tools.panel_figures [--exe build/release/apps/aimppi]
        [--out-dir docs/figures/panel] [--scenarios adjacent-merge,...] [--policies ...]

Writes OUT_DIR/<scenario>_<policy>_c1.png and _c0.png and prints one line per
episode (termination, task time, collision).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

from aimppi import paths
from aimppi.tools.episode import load_episode
from aimppi.tools.render_episode import render

RUNS = {"c1": (1000, 1.0), "c0": (1019, 0.0)}  # standard sweep runs 0 and 19


def main(argv=None):
    root = paths.source_root() or os.getcwd()
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--exe", default=paths.default_exe())
    ap.add_argument("--out-dir", default=os.path.join(root, "docs", "figures", "panel"))
    ap.add_argument("--scenarios", default="adjacent-merge,onramp-merge,left-turn")
    ap.add_argument("--policies", default="overconfident,wait,probe")
    a = ap.parse_args(argv)
    os.makedirs(a.out_dir, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in a.scenarios.split(","):
            for policy in a.policies.split(","):
                for tag, (seed, coop) in RUNS.items():
                    log = os.path.join(tmp, "%s_%s_%s.npz" % (scenario, policy, tag))
                    cmd = [a.exe, "run", "--scenario", scenario, "--policy", policy,
                           "--seed", str(seed), "--coop", str(coop), "--log", log, "--json"]
                    out = subprocess.run(cmd, capture_output=True, text=True)
                    if out.returncode != 0:
                        print("%s: %s" % (" ".join(cmd), out.stderr.strip()), file=sys.stderr)
                        return 1
                    m = json.loads(out.stdout)["metrics"]
                    png = os.path.join(a.out_dir, "%s_%s_%s.png" % (scenario, policy, tag))
                    render(load_episode(log), png)
                    print("%-15s %-14s c=%.0f: %-10s task %s  collision %s  -> %s"
                          % (scenario, policy, coop, m["termination"],
                             "-" if m["task_time"] is None else "%.1f s" % m["task_time"],
                             m["collision"], os.path.relpath(png, root)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
