"""A grid of one-car left turns: does the planner wait for a car that will not yield?

    PYTHONPATH=python /usr/bin/python3 -m aimppi.tools.left_turn_grid [--exe build/release/apps/aimppi]
        [--model models/garpm.safetensors] [--threads 2] [--limit N] [--waiting [--seeds N]]
        [-- extra run options]

One oncoming car at 9 m/s; seed 7; every combination of its braking limit
for the ego cutting in (2 m/s^2, or the scenario default 2-4), the ego's approach (12 or 25 m), the
ego's initial speed (2 or 4 m/s), the car's arrival at the conflict relative
to the ego's nominal arrival (-1, -0.5, 0, 0.5 s) and its cooperativeness
(0 or 1). Prints one line per run: collision, time to clear the turn, the
ego's lowest speed, its longest stop and the car's lowest speed (a car that
had to brake for the ego drops well below 9 m/s).

--waiting: instead, the ego at rest pulled up to the edge of the oncoming lane
(approach -6 m), the car arriving 0.8 s after the ego's nominal arrival, seeds
1..N (default 9), against a car that cannot stop (c = 0, 2 m/s^2) and one that
yields (c = 1, default braking). Prints per run the time the car crosses the
ego's route, the ego's lowest speed within 0.5 s of it (a stop: below 0.1
m/s), whether the ego turned first (cleared the turn before the car crossed;
the behaviour test also asks the car below 3 m/s and the ego above 1 m/s
then), and totals.
"""
import argparse
import itertools
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

from aimppi import paths


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--exe", default=paths.default_exe())
    ap.add_argument("--model", default=paths.default_model())
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--limit", type=int, default=0, help="only the first N runs (smoke test)")
    ap.add_argument("--waiting", action="store_true", help="the waiting-at-the-lane-edge grid")
    ap.add_argument("--seeds", type=int, default=9, help="--waiting: seeds 1..N")
    ap.add_argument("extra", nargs="*", help="further aimppi run options (after --)")
    a = ap.parse_args(argv)
    if a.waiting:
        return waiting_grid(a)
    collisions = runs = 0
    with tempfile.TemporaryDirectory() as d:
        for brake, appr, v0, off, c in itertools.product(
                [2.0, None], [12.0, 25.0], [2.0, 4.0], [-1.0, -0.5, 0.0, 0.5], [0.0, 1.0]):
            if a.limit and runs == a.limit:
                break
            runs += 1
            cfg = {"scenario": "left-turn",
                   "traffic": {"count": 1, "arrival_offset": [off, off]},
                   "agents": {"desired_speed": [9.0, 9.0]},
                   "ego": {"initial_speed": v0}, "geometry": {"approach_length": appr}}
            if brake:
                cfg["agents"]["cut_in_decel"] = [brake, brake]
            try:
                m, z = run_once(a, cfg, 7, c, d)
            except RuntimeError as e:
                print(e, file=sys.stderr)
                return 1
            collisions += bool(m["collision"])
            t = "%.1f" % m["task_time"] if m["task_time"] is not None else "-"
            print("brake %-4s approach %2.0f m v0 %.0f off %+.1f s c %.0f: collision %d time %4s s "
                  "ego min %.2f m/s stopped %.1f s car min %.2f m/s"
                  % (brake or "2-4", appr, v0, off, c, m["collision"], t, z["ego"][:, 3].min(),
                     m["max_stopped_time"], z["agents"][:, 0, 3].min()), flush=True)
    print("%d collisions in %d runs" % (collisions, runs))
    return 0


def run_once(a, cfg, seed, c, d):
    """One episode: (metrics, log arrays)."""
    cfg_path, log_path = os.path.join(d, "cfg.json"), os.path.join(d, "log.npz")
    with open(cfg_path, "w") as f:
        json.dump(cfg, f)
    out = subprocess.run([a.exe, "run", "--scenario", "left-turn", "--config", cfg_path,
                          "--seed", str(seed), "--coop", str(c), "--threads", str(a.threads),
                          "--model", a.model, "--log", log_path, "--json", *a.extra],
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(out.stderr)
    return json.loads(out.stdout)["metrics"], dict(np.load(log_path))


def waiting_grid(a):
    stops = firsts = collisions = runs = 0
    with tempfile.TemporaryDirectory() as d:
        for seed, c in itertools.product(range(1, a.seeds + 1), [0.0, 1.0]):
            if a.limit and runs == a.limit:
                break
            runs += 1
            cfg = {"scenario": "left-turn",
                   "traffic": {"count": 1, "arrival_offset": [0.8, 0.8]},
                   "agents": {"desired_speed": [9.0, 9.0]},
                   "ego": {"initial_speed": 0.0}, "geometry": {"approach_length": -6.0}}
            if c == 0.0:
                cfg["agents"]["cut_in_decel"] = [2.0, 2.0]
            try:
                m, z = run_once(a, cfg, seed, c, d)
            except RuntimeError as e:
                print(e, file=sys.stderr)
                return 1
            meta = json.loads(bytes(z["meta"]).decode())
            route = z["route"]
            # The conflict point: where the ego's route crosses the car's lane
            # centre (the car drives south along x = -w/2).
            x_car = z["agents"][0, 0, 0]
            k = int(np.argmin(np.abs(route[:, 0] - x_car)))
            y_conf = route[k, 1]
            car = z["agents"][:, 0]
            kc = int(np.argmin(np.abs(car[:, 1] - y_conf)))
            w = int(round(0.5 / meta["dt"]))  # steps in 0.5 s
            near = z["ego"][max(kc - w, 0):kc + w + 1, 3].min()
            tt = m["task_time"]
            first = tt is not None and tt < kc * meta["dt"]
            stopped = near < 0.1
            collisions += bool(m["collision"])
            stops += stopped and c == 0.0
            firsts += first and c == 1.0
            print("seed %d c %.0f: collision %d time %4s s car crosses %.1f s ego min near it "
                  "%.2f m/s car min %.2f m/s ego first %d"
                  % (seed, c, m["collision"], "-" if tt is None else "%.1f" % tt, kc * meta["dt"],
                     near, car[:, 3].min(), first), flush=True)
    n0 = (runs + 1) // 2
    print("c = 0: stopped as the car crossed in %d of %d; c = 1: turned first in %d of %d; "
          "%d collisions" % (stops, n0, firsts, runs - n0, collisions))
    return 0


if __name__ == "__main__":
    sys.exit(main())
