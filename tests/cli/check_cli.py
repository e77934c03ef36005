#!/usr/bin/env python3
"""Checks of the aimppi command line (standard library only).

usage: check_cli.py AIMPPI_EXECUTABLE WORK_DIR
"""
import json
import os
import subprocess
import sys
import unittest

EXE = None
WORK = None


def run(*args):
    return subprocess.run([EXE, *args], capture_output=True, text=True, timeout=240)


class Cli(unittest.TestCase):
    def test_help(self):
        r = run("--help")
        self.assertEqual(r.returncode, 0)
        for cmd in ("run", "gen-data", "bench"):
            self.assertIn(cmd, r.stdout)

    def test_run_help_names_both_forms(self):
        for args in (["run", "--help"], ["run", "--scenario", "path-tracking", "--help"]):
            r = run(*args)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("usage: aimppi run", r.stdout)
            self.assertIn("path-tracking", r.stdout)
            self.assertIn("--scenario adjacent-merge|onramp-merge|left-turn", r.stdout)
        r = run("run", "--scenario", "left-turn", "--help")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("--policy", r.stdout)

    def test_run_json(self):
        r = run("run", "--duration", "6", "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        j = json.loads(r.stdout)
        self.assertEqual(j["scenario"], "path-tracking")
        self.assertEqual(j["fallback_cycles"], 0)
        self.assertGreaterEqual(j["converged_within_0_2m_at_s"], 0.0)
        self.assertLessEqual(j["converged_within_0_2m_at_s"], 5.0)

    def test_run_plot(self):
        png = os.path.join(WORK, "run.png")
        if os.path.exists(png):
            os.remove(png)
        r = run("run", "--duration", "3", "--plot", png)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")

    def test_bench_json(self):
        r = run("bench", "--samples", "256", "--cycles", "5", "--warmup", "1", "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        j = json.loads(r.stdout)
        for key in ("median_ms", "p99_ms", "rollout_steps_per_s"):
            self.assertGreater(j[key], 0.0)
        self.assertLessEqual(j["median_ms"], j["p99_ms"])

    def test_bench_wref_json(self):
        r = run("bench", "--workload", "W-ref", "--cycles", "3", "--warmup", "1", "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        j = json.loads(r.stdout)
        self.assertEqual(j["workload"], "W-ref")
        self.assertEqual(j["samples"], 1024)
        for key in ("median_ms", "p99_ms", "predictor_flops", "gemm_gflops_per_s_one_core",
                    "gemm_gflops_per_s_all_threads", "floor_all_threads_ms"):
            self.assertGreater(j[key], 0.0)
        for stage in ("rollout", "encode", "cluster", "predict", "risk", "update"):
            self.assertIn(stage, j["stage_median_ms"])

    def test_scenario_with_each_method(self):
        # Two of them with the training-range options (accepted as documented).
        extra = {"b3": ["--ood-sigma-scale", "2"], "b4": ["--no-range-check"]}
        for method in ("ours", "b1", "b2", "b3", "b4"):
            r = run("run", "--scenario", "onramp-merge", "--method", method, "--seed", "1003",
                    "--samples", "256", "--clusters", "4", "--rollouts", "8", "--json",
                    *extra.get(method, []))
            self.assertEqual(r.returncode, 0, method + ": " + r.stderr)
            j = json.loads(r.stdout)
            self.assertIn("collision", j["metrics"], method)

    def test_errors_name_the_argument(self):
        cases = [
            (["run", "--samples", "0"], "--samples"),
            (["run", "--bogus", "1"], "--bogus"),
            (["run", "--duration", "abc"], "--duration"),
            (["bench", "--workload", "nope"], "--workload"),
            (["frobnicate"], "frobnicate"),
            (["run", "--scenario", "left-turn", "--method", "b9"], "--method"),
            (["run", "--scenario", "left-turn", "--model", "/nonexistent.safetensors"],
             "/nonexistent.safetensors"),
            (["run", "--scenario", "left-turn", "--ood-sigma-scale", "0.5"], "--ood-sigma-scale"),
            # sigma * ood_sigma_scale = 30 m > 20 m: refused by the planner's options.
            (["run", "--scenario", "left-turn", "--sigma", "10", "--ood-sigma-scale", "3"],
             "risk.ood_sigma_scale"),
        ]
        for args, needle in cases:
            r = run(*args)
            self.assertNotEqual(r.returncode, 0, args)
            self.assertIn(needle, r.stderr, args)
            self.assertEqual(r.stdout.strip(), "", args)


    def test_plan_scene(self):
        scene = {"time": 0.0, "ego": [0, 0.2, 0, 5, 0],
                 "route": {"path": [[x, 0.0] for x in range(0, 80, 2)], "target_speed": 8},
                 "agents": [], "lanes": []}
        path = os.path.join(WORK, "plan_scene.json")
        with open(path, "w") as f:
            json.dump(scene, f)
        r = run("plan", "--scene", path, "--method", "tracking", "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        plan = json.loads(r.stdout)
        self.assertEqual(plan["status"], "ok")
        self.assertEqual(len(plan["trajectory"]), len(plan["controls"]) + 1)
        # A NaN state (null) is the flagged fallback: exit status 1, the plan printed.
        scene["ego"][0] = None
        with open(path, "w") as f:
            json.dump(scene, f)
        r = run("plan", "--scene", path, "--method", "tracking", "--json")
        self.assertEqual(r.returncode, 1)
        self.assertTrue(json.loads(r.stdout)["fallback"])
        for text, needle in [("{", "not valid JSON"), ('{"ego": [1]}', "ego must be an array of 5"),
                             ('{"ego": [0, 0, 0, 0, 0], "agents": [{"type": "bus"}]}',
                              "agents[0].type must be one of vehicle|cyclist|pedestrian|static")]:
            with open(path, "w") as f:
                f.write(text)
            r = run("plan", "--scene", path)
            self.assertEqual(r.returncode, 2, text)
            self.assertIn(needle, r.stderr, text)
        r = run("plan")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--scene", r.stderr)


if __name__ == "__main__":
    EXE, WORK = sys.argv[1], sys.argv[2]
    unittest.main(argv=[sys.argv[0], "-v"])
