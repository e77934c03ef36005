"""pytest tests of the compiled module aimppi._core through the package
(docs/python.md): options, scenes, plans, the GIL, equality with the aimppi
program, leaks, and the simulator's episodes. Needs the module on
PYTHONPATH (CTest sets it) and, for the comparisons, AIMPPI_EXE."""
import json
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import aimppi
import aimppi.sim as sim

EXE = os.environ.get("AIMPPI_EXE", "")
needs_exe = pytest.mark.skipif(not (EXE and os.path.isfile(EXE)), reason="AIMPPI_EXE is not set")

ROUTE = np.stack([np.linspace(0.0, 120.0, 121), np.zeros(121)], 1)


def merge_scene(offset=0.0):
    """Two agents in the next lane and one ahead, with their 2 s histories."""
    hist = np.arange(21) * 0.1
    agents = np.zeros((3, 21, 4))
    for a, (x0, y, v) in enumerate([(-6.0, 3.5, 6.0), (8.0, 3.5, 5.0), (25.0, 0.0, 4.0)]):
        agents[a, :, 0] = x0 + offset + v * (hist - 2.0)
        agents[a, :, 1] = y
        agents[a, :, 3] = v
    lanes = [ROUTE, ROUTE + [0.0, 3.5]]
    return aimppi.Scene([0.0, 0.3, 0.0, 5.0, 0.0], ROUTE, target_speed=8.0, agents=agents,
                        lanes=lanes, lane_successors=[[], []], lane_types=["main", "main"])


def test_options_round_trip():
    table = aimppi.option_table()
    assert len(table) > 40 and all({"name", "default", "bounds", "unit"} <= set(r) for r in table)
    p = aimppi.Planner({"mppi": {"samples": 256}, "method": "tracking"}, cost={"w_speed": 2.0})
    o = p.options
    assert o["mppi"]["samples"] == 256 and o["cost"]["w_speed"] == 2.0 and o["method"] == "tracking"
    # The full dict reads back to the same options, dotted keys too.
    again = aimppi.Planner(o).options
    assert again == o
    assert aimppi.Planner({"mppi.samples": 300}).options["mppi"]["samples"] == 300
    # help(aimppi.Planner) lists every option with its default, bounds and unit.
    doc = aimppi.Planner.__doc__
    for row in table:
        assert "  %s = " % row["name"] in doc, row["name"]
    assert "mppi.samples = 1024  [1, 65536]" in doc
    # The table's defaults are the Planner's, but for the model, which the
    # Planner finds (the shipped one).
    defaults = aimppi.options_to_dict()
    for row in table:
        group, _, member = row["name"].rpartition(".")
        value = defaults[group][member] if group else defaults[member]
        if row["name"] != "prediction.model_path":
            assert value == row["default"], row["name"]
    assert defaults["prediction"]["model_path"].endswith(".safetensors")
    d = dict(defaults, method="ours")
    assert aimppi.Planner(d).setup_status == "ok"
    # Keyword groups merge into the positional dict's field by field.
    merged = aimppi.Planner({"mppi": {"samples": 300}}, mppi={"steps": 30}).options["mppi"]
    assert merged["samples"] == 300 and merged["steps"] == 30
    # numpy scalars of the right kind are numbers.
    assert aimppi.Planner(mppi={"samples": np.int64(256)}, risk={"sigma": np.float32(0.5)})


def test_option_errors_name_the_field():
    with pytest.raises(ValueError, match=r"mppi.samples = 0: must be in \[1, 65536\]"):
        aimppi.Planner(mppi={"samples": 0})
    with pytest.raises(ValueError, match="unknown option 'mppi.sampels'"):
        aimppi.Planner(mppi={"sampels": 10})
    with pytest.raises(ValueError, match="unknown option 'bogus'"):
        aimppi.Planner(bogus=1)
    with pytest.raises(TypeError, match="mppi.samples must be int"):
        aimppi.Planner(mppi={"samples": 1.5})
    with pytest.raises(ValueError, match="method"):
        aimppi.Planner(method="fastest")
    with pytest.raises(ValueError):  # a finite double is required
        aimppi.Planner(risk={"sigma": float("nan")})
    with pytest.raises(ValueError, match=r"mppi.samples = 9223372036854775808: must be in"):
        aimppi.Planner(mppi={"samples": 2**63})
    with pytest.raises(ValueError, match=r"mppi.seed = -1: must be an integer in \[0, 2\^64 - 1\]"):
        aimppi.Planner(mppi={"seed": -1})
    with pytest.raises(ValueError, match="mppi.seed = 18446744073709551616"):
        aimppi.Planner(mppi={"seed": 2**64})
    with pytest.raises(ValueError, match="risk.sigma = 1000"):
        aimppi.Planner(risk={"sigma": 10**400})
    with pytest.raises(TypeError, match="mppi.samples must be int, got bool"):
        aimppi.Planner(mppi={"samples": np.bool_(True)})
    with pytest.raises(TypeError, match="option group 'mppi' takes a dict"):
        aimppi.Planner(mppi=5)
    with pytest.raises(TypeError, match="options must be a dict, got str"):
        aimppi.Planner("x")
    with pytest.raises(TypeError, match="prediction.model_path must be str"):
        aimppi.Planner(prediction={"model_path": 3})


def test_scene_shapes_and_dtypes():
    with pytest.raises(ValueError, match=r"ego: expected shape \(4,\) or \(5,\)"):
        aimppi.Scene([0, 0, 0], ROUTE)
    with pytest.raises(ValueError, match=r"agents: expected shape \(agents, history, 3\+\)"):
        aimppi.Scene([0, 0, 0, 0], ROUTE, agents=np.zeros((2, 21)))
    with pytest.raises(ValueError, match=r"route: expected shape \(n, 2\)"):
        aimppi.Scene([0, 0, 0, 0], np.zeros((4, 3)))
    with pytest.raises(TypeError, match="route must hold real numbers"):
        aimppi.Scene([0, 0, 0, 0], np.array([["a", "b"]]))
    with pytest.raises(ValueError, match="agent_sizes"):
        aimppi.Scene([0, 0, 0, 0], ROUTE, agents=np.zeros((2, 3, 3)), agent_sizes=np.ones((3, 2)))
    with pytest.raises(ValueError, match="lane_types"):
        aimppi.Scene([0, 0, 0, 0], ROUTE, lanes=[ROUTE], lane_types=["highway"])
    three = np.zeros((1, 3, 3))
    for ids, needle in [([1e20], r"agent_ids\[0\] = 1e\+20"), ([1.7], "agent_ids"),
                        ([2**40], "must be an integer in"), ([1, 2], "expected 1 ids")]:
        with pytest.raises(ValueError, match=needle):
            aimppi.Scene([0, 0, 0, 0], ROUTE, agents=three, agent_ids=ids)
    with pytest.raises(ValueError, match="agent_types"):
        aimppi.Scene([0, 0, 0, 0], ROUTE, agents=three, agent_types=[2**70])
    with pytest.raises(ValueError, match="agent_types"):
        aimppi.Scene([0, 0, 0, 0], ROUTE, agents=three, agent_types=np.array([True]))
    with pytest.raises(ValueError, match=r"lane_successors\[0\]\[0\] = 'a'"):
        aimppi.Scene([0, 0, 0, 0], ROUTE, lanes=[ROUTE], lane_successors=[["a"]])
    with pytest.raises(TypeError, match=r"lane_successors\[0\] must be a sequence"):
        aimppi.Scene([0, 0, 0, 0], ROUTE, lanes=[ROUTE], lane_successors=[3])
    with pytest.raises(TypeError, match="lanes must be a sequence"):
        aimppi.Scene([0, 0, 0, 0], ROUTE, lanes=5)
    with pytest.raises(TypeError, match="target_speed must be a number, got bool"):
        aimppi.Scene([0, 0, 0, 0], ROUTE, target_speed=True)
    assert aimppi.Scene([0, 0, 0, 0], ROUTE, target_speed=np.float32(8), time=3).time == 3.0
    assert aimppi.Scene([0, 0, 0, 0], ROUTE, agents=three, agent_ids=np.array([7]),
                        agent_types=[2]).agent_count == 1
    s = merge_scene()
    assert s.agent_count == 3 and s.lane_count == 2
    back = aimppi.Scene.from_json(s.to_json())
    assert back.to_json() == s.to_json()
    with pytest.raises(ValueError, match="scene: ego"):
        aimppi.Scene.from_json('{"ego": [1, 2]}')


def test_plan_arrays_and_bad_input_fallback():
    p = aimppi.Planner(method="ours", execution={"threads": 1})
    plan = p.plan(merge_scene())
    assert plan.status == "ok" and plan.usable and not plan.fallback
    T = p.options["mppi"]["steps"]
    assert plan.controls.shape == (T, 2) and plan.trajectory.shape == (T + 1, 5)
    assert plan.collision_profile.shape == (T,)
    n = len(plan.intent_ids)
    assert n >= 1 and plan.intent_probs.shape == (n, 3)
    np.testing.assert_allclose(plan.intent_probs.sum(1), 1.0, atol=1e-5)
    assert set(plan.costs) == {"tracking", "speed", "effort", "terminal", "risk", "total"}
    assert plan.times["total_ms"] > 0
    assert plan.times["predict_work_ms"] > 0 and plan.times["risk_work_ms"] > 0
    bad = aimppi.Scene([np.nan, 0, 0, 5], ROUTE)
    fb = p.plan(bad)
    assert fb.fallback and not fb.usable and fb.status == "invalid_input" and fb.outcome == "fallback"
    assert fb.controls.shape == (T, 2) and np.all(np.isfinite(fb.controls))
    assert p.plan(merge_scene()).usable  # a bad cycle does not poison the next
    lanes = [ROUTE, ROUTE + [0.0, 3.5]]
    for kw in ({"lane_widths": np.nan}, {"lane_speed_limits": np.inf}, {"time": np.inf}):
        bad = aimppi.Scene([0, 0.3, 0, 5], ROUTE, lanes=lanes, **kw)
        assert p.plan(bad).status == "invalid_input", kw
    missing = aimppi.Planner(method="ours", prediction={"model_path": "/nonexistent.safetensors"})
    assert missing.setup_status.startswith("model_error") or "nonexistent" in missing.setup_status
    assert missing.plan(merge_scene()).fallback


def test_threads_sharing_a_planner_get_their_own_plans():
    """Two threads on one planner take turns: each gets the plan of its scene."""
    p = aimppi.Planner(method="tracking", mppi={"samples": 64}, execution={"threads": 1})
    scenes = [aimppi.Scene([0.0, y, 0.0, 5.0], ROUTE) for y in (0.25, -0.75)]
    wrong = []

    def work(k):
        for _ in range(2000):
            plan = p.plan(scenes[k])
            if plan.trajectory[0, 1] != scenes[k].ego[1]:
                wrong.append(k)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not wrong


def test_two_threads_plan_at_once():
    """plan() releases the GIL: the calls of two threads overlap in time.
    (The speed-up is printed, not asserted: no timing thresholds in tests.)"""
    planners = [aimppi.Planner(method="ours", execution={"threads": 1}) for _ in range(2)]
    scene = merge_scene()
    for p in planners:
        p.plan(scene)
    spans = [[], []]

    def work(k, n=6):
        for _ in range(n):
            t0 = time.perf_counter()
            planners[k].plan(scene)
            spans[k].append((t0, time.perf_counter()))

    t0 = time.perf_counter()
    work(0)
    work(1)
    series = time.perf_counter() - t0
    spans = [[], []]
    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    parallel = time.perf_counter() - t0
    overlap = sum(max(0.0, min(a1, b1) - max(a0, b0)) for a0, a1 in spans[0] for b0, b1 in spans[1])
    print("series %.3f s, two threads %.3f s (x%.2f), overlap %.3f s"
          % (series, parallel, series / parallel, overlap))
    assert overlap > 0.0


@needs_exe
def test_plan_equals_the_program(tmp_path):
    scene = merge_scene(offset=1.5)
    path = tmp_path / "scene.json"
    path.write_text(scene.to_json())
    flags = ["--method", "ours", "--samples", "512", "--threads", "1"]
    out = subprocess.run([EXE, "plan", "--scene", str(path), "--cycles", "3", "--json"] + flags,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    cli = json.loads(out.stdout)
    p = aimppi.Planner(method="ours", mppi={"samples": 512}, execution={"threads": 1})
    for _ in range(3):
        plan = p.plan(scene)
    assert plan.status == cli["status"]
    np.testing.assert_array_equal(plan.controls, np.array(cli["controls"]))
    np.testing.assert_array_equal(plan.trajectory, np.array(cli["trajectory"]))
    assert plan.costs["total"] == cli["costs"]["total"]
    np.testing.assert_array_equal(plan.intent_ids, [i["id"] for i in cli["intents"]])


def test_no_leak_over_ten_thousand_calls():
    p = aimppi.Planner(method="tracking", mppi={"samples": 64}, execution={"threads": 1})
    scene = aimppi.Scene([0.0, 0.3, 0.0, 5.0], ROUTE)

    def rss_kib():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024

    for _ in range(1000):
        p.plan(scene)
    before = rss_kib()
    for _ in range(10000):
        plan = p.plan(scene)
        assert plan.usable
    grown = rss_kib() - before
    # 10 000 plans of 41 states: a leak of one plan's arrays a call would be > 25 MiB.
    assert grown < 4096, "resident memory grew by %d KiB" % grown


def test_sim_configs():
    cfg = sim.scenario("onramp-merge", {"traffic": {"count": 3}}, seed=1010, coop=0.5)
    assert cfg["seed"] == 1010 and cfg["traffic"]["count"] == 3
    assert cfg["agents"]["cooperativeness"] == [0.5, 0.5]
    with pytest.raises(ValueError, match="traffic"):
        sim.scenario("onramp-merge", {"traffic": {"count": 99}})
    with pytest.raises(ValueError, match="family"):
        sim.scenario("roundabout")
    with pytest.raises(TypeError):
        sim.scenario("left-turn", seed=1.5)
    with pytest.raises(ValueError, match="coop"):
        sim.scenario("left-turn", coop=float("nan"))
    with pytest.raises(ValueError, match="2\\^62"):
        sim.standard_runs("left-turn", base_seed=2**62)
    runs = sim.standard_runs("left-turn")
    assert len(runs) == 20 and runs[0]["seed"] == 1000 and runs[19]["agents"]["cooperativeness"][0] == 0
    assert [r["seed"] for r in sim.drawn_runs(sim.scenario("left-turn"), runs=3)] == [3000, 3001, 3002]


@needs_exe
def test_episode_equals_the_program(tmp_path):
    log = tmp_path / "ep.npz"
    out = subprocess.run([EXE, "run", "--scenario", "left-turn", "--seed", "1004", "--coop", "0.7",
                          "--policy", "probe", "--log", str(log), "--json"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    ep = sim.run(sim.scenario("left-turn", seed=1004, coop=0.7), policy="probe")
    assert ep.metrics == json.loads(out.stdout)["metrics"]
    with np.load(log) as z:
        assert sorted(z.files) == sorted(list(ep.log) + ["meta"])
        for k in ep.log:
            np.testing.assert_array_equal(ep.log[k], z[k], err_msg=k)
    out = subprocess.run([EXE, "run", "--scenario", "onramp-merge", "--seed", "1002", "--method",
                          "b3", "--samples", "128", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    planned = sim.run(sim.scenario("onramp-merge", seed=1002), method="b3",
                      options={"mppi": {"samples": 128}})
    assert planned.meta["policy"] == "planner" and planned.log["ego"].shape[1] == 5
    assert planned.metrics == json.loads(out.stdout)["metrics"]
    with pytest.raises(ValueError, match="built-in policy takes none"):
        sim.run("onramp-merge", policy="probe", options={"mppi": {"samples": 0}})
