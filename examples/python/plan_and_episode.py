"""Plans one scene and runs one closed-loop episode (docs/python.md).

    PYTHONPATH=python:build/release/python /usr/bin/python3 examples/python/plan_and_episode.py
"""
import numpy as np

import aimppi
import aimppi.sim

route = np.stack([np.linspace(0, 100, 101), np.zeros(101)], 1)          # (n, 2) m
agents = np.zeros((1, 21, 4))                                           # 2 s at 0.1 s
agents[0, :, 0] = 10 + 5 * (np.arange(21) * 0.1 - 2)                    # x, 5 m/s
agents[0, :, 1], agents[0, :, 3] = 3.5, 5.0                             # next lane
scene = aimppi.Scene([0, 0, 0, 5, 0], route, target_speed=8, agents=agents,
                     lanes=[route, route + [0, 3.5]], lane_successors=[[], []])
planner = aimppi.Planner(method="ours", mppi={"samples": 512})
plan = planner.plan(scene)
print(plan.outcome, plan.controls[0], dict(zip(plan.intent_ids, plan.intent_probs.tolist())))

episode = aimppi.sim.run(aimppi.sim.scenario("onramp-merge", seed=1010, coop=0.5), method="ours")
print(episode.metrics["task_done"], episode.metrics["task_time"], episode.log["ego"].shape)
