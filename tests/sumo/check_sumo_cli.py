"""`aimppi sumo` end to end: an episode with its log, a network written, the
evaluation's smoke with its resume, and errors that name what is wrong.

usage: check_sumo_cli.py AIMPPI WORKDIR
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np

exe, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
failures = []


def run(*args, rc=0, needle=None):
    p = subprocess.run([exe, "sumo", *args], capture_output=True, text=True, timeout=400)
    if p.returncode != rc:
        failures.append(f"{args}: exit {p.returncode}, wanted {rc}: {p.stderr[-600:]}")
    if needle is not None and needle not in p.stderr:
        failures.append(f"{args}: stderr lacks {needle!r}: {p.stderr[-600:]}")
    return p


# One planner episode, its metrics and its log (the own simulator's format).
log = os.path.join(work, "ep.npz")
p = run("run", "--scenario", "adjacent-merge", "--seed", "1000", "--coop", "0.5", "--json",
        "--log", log, "--work-dir", os.path.join(work, "ep"))
if p.returncode == 0:
    j = json.loads(p.stdout)
    assert j["world"] == "sumo" and "metrics" in j, j
    assert isinstance(j["metrics"]["task_done"], bool)
    assert j["sumo_log"].endswith("sumo.log")
    z = np.load(log)
    meta = json.loads(z["meta"].tobytes().decode())
    assert meta["world"] == "sumo", meta.get("world")
    K, N = z["agents"].shape[:2]
    assert K == j["steps"] and N == j["agents"], (K, N, j)
    assert np.isfinite(z["ego"]).all()

# The network files of a scenario.
netdir = os.path.join(work, "net")
p = run("net", "--scenario", "left-turn", "--seed", "3", "--out", netdir, "--json")
if p.returncode == 0:
    j = json.loads(p.stdout)
    assert os.path.exists(j["net"]) and os.path.exists(j["routes"]), j

# Errors: a missing network, a bad option, an unknown scenario.
run("run", "--net", "/nonexistent/x.net.xml", "--ego", "me", rc=1, needle="/nonexistent/x.net.xml")
run("run", "--scenario", "adjacent-merge", "--observe-range", "0", rc=2, needle="observe-range")
run("run", "--scenario", "roundabout", rc=2, needle="roundabout")
run("frobnicate", rc=2, needle="frobnicate")

# The evaluation's smoke: 1 scenario x 2 methods x 2 runs in child processes,
# then the same command again resumes with nothing left to run.
out = os.path.join(work, "eval")
args = ("eval", "--out", out, "--scenarios", "onramp-merge", "--methods", "b3,b4", "--runs", "2",
        "--jobs", "2", "--no-shadow")
p = run(*args)
recs = [json.loads(l) for l in open(os.path.join(out, "runs.jsonl")) if l.strip()]
if len(recs) != 4:
    failures.append(f"eval: {len(recs)} records, wanted 4")
for r in recs:
    if "error" in r or "metrics" not in r or "sumo_collision" not in r:
        failures.append(f"eval record: {r}")
settings = json.load(open(os.path.join(out, "eval.json")))
if "sumo" not in settings.get("world", {}):
    failures.append(f"eval.json without the SUMO settings: {settings.get('world')}")
if not os.path.exists(os.path.join(out, "tables.md")):
    failures.append("eval: no tables.md")
p = run(*args)
if "4 already in" not in p.stderr or "0 to run" not in p.stderr:
    failures.append(f"eval resume: {p.stderr[:300]}")

if failures:
    print("\n".join(failures))
    sys.exit(1)
print("sumo cli: ok")
