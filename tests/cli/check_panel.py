#!/usr/bin/env python3
"""A CI-sized smoke of the scripted policy panel and of the counterfactual
replay (standard library only): a few runs per scenario, and a check that the
output is complete (every scenario x policy row with its rates and Wilson
intervals, the classifier and replay rows, both file forms).

usage: check_panel.py AIMPPI_EXECUTABLE WORK_DIR
"""
import json
import math
import os
import subprocess
import sys
import unittest

EXE = None
WORK = None
SCENARIOS = ("adjacent-merge", "onramp-merge", "left-turn")
POLICIES = ("overconfident", "wait", "probe")


def run(*args):
    return subprocess.run([EXE, *args], capture_output=True, text=True, timeout=600)


def check_rate(test, r, name):
    test.assertIn(name, r)
    x = r[name]
    test.assertGreaterEqual(x["k"], 0)
    test.assertLessEqual(x["k"], x["n"])
    lo, hi = x["ci"]
    test.assertTrue(0.0 <= lo <= hi <= 1.0, x)
    if x["n"] > 0:
        test.assertTrue(lo <= x["rate"] <= hi, x)


class Panel(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.out = os.path.join(WORK, "panel")
        r = run("panel", "--runs", "4", "--sweep-runs", "2", "--coop-grid", "0,0.5,1",
                "--out", cls.out, "--json")
        assert r.returncode == 0, r.stderr
        cls.j = json.loads(r.stdout)

    def test_every_row_is_there(self):
        j = self.j
        self.assertEqual(j["format"], "aimppi-panel")
        rows = {(r["scenario"], r["policy"], r["set"]) for r in j["policies"]}
        for s in SCENARIOS:
            for p in POLICIES:
                for st in ("drawn", "sweep"):
                    self.assertIn((s, p, st), rows)
        for r in j["policies"]:
            self.assertEqual(r["runs"], 4 if r["set"] == "drawn" else 2)
            self.assertEqual(r["errors"], 0)
            for name in ("success", "collision", "deadlock", "not_done", "collision_low_c",
                         "collision_high_c"):
                check_rate(self, r, name)
            # Every run ends one way: done, collided, or not done.
            self.assertEqual(r["success"]["k"] + r["collision"]["k"] + r["not_done"]["k"],
                             r["runs"])

    def test_classifier_and_replay_rows(self):
        j = self.j
        self.assertEqual(sorted(r["scenario"] for r in j["classifier"]), sorted(SCENARIOS))
        for r in j["classifier"]:
            self.assertLessEqual(r["before_n"], r["situations"])
            self.assertLessEqual(r["after_n"], r["situations"])
            for key in ("auc_before", "auc_after"):
                v = r[key]
                self.assertTrue(v is None or 0.0 <= v <= 1.0, r)
        plans = {(r["scenario"], r["plan"]) for r in j["replay"]}
        for s in SCENARIOS:
            self.assertIn((s, "overconfident"), plans)
            self.assertIn((s, "wait"), plans)
        for r in j["replay"]:
            self.assertEqual(len(r["went_first"]), 3)
            self.assertEqual(r["pairs"], 3 * r["situations"])
            for w in r["went_first"]:
                self.assertTrue(w is None or 0.0 <= w <= 1.0)

    def test_files(self):
        with open(os.path.join(self.out, "panel.json")) as f:
            self.assertEqual(json.load(f), self.j)
        with open(os.path.join(self.out, "panel.md")) as f:
            md = f.read()
        for s in SCENARIOS:
            self.assertIn(s, md)
        self.assertIn("AUC before the cue", md)

    def test_errors_name_the_argument(self):
        r = run("panel", "--policies", "nope")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--policies", r.stderr)
        r = run("panel", "--coop-grid", "0,2")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--coop-grid", r.stderr)
        r = run("panel", "--config-dir", os.path.join(WORK, "no-such-folder"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("--config-dir", r.stderr)


class Replay(unittest.TestCase):
    def test_outcomes_per_value(self):
        r = run("replay", "--scenario", "left-turn", "--seed", "3001", "--coop", "0,1", "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        j = json.loads(r.stdout)
        self.assertEqual(j["policy"], "probe")
        self.assertEqual(j["plan"], "overconfident")
        self.assertGreater(j["step"], 0)
        self.assertGreaterEqual(j["agent"], 1)
        self.assertEqual([o["coop"] for o in j["outcomes"]], [0.0, 1.0])
        for o in j["outcomes"]:
            self.assertFalse(o["went_first"] and o["collision"])

    def test_logs_and_errors(self):
        d = os.path.join(WORK, "replay_logs")
        r = run("replay", "--scenario", "onramp-merge", "--seed", "3002", "--plan", "wait",
                "--coop", "0.5", "--log-dir", d)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.exists(os.path.join(d, "replay_c0.5.npz")))
        r = run("replay", "--scenario", "left-turn")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--seed", r.stderr)
        r = run("replay", "--scenario", "left-turn", "--seed", "1", "--plan", "fly")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--plan", r.stderr)
        r = run("replay", "--scenario", "left-turn", "--seed", "1", "--coop", "0.5abc")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--coop", r.stderr)
        r = run("replay", "--scenario", "left-turn", "--seed", "1", "--step", "100000",
                "--agent", "1")
        self.assertEqual(r.returncode, 1)
        self.assertIn("episode's end", r.stderr)


if __name__ == "__main__":
    EXE, WORK = sys.argv[1], sys.argv[2]
    os.makedirs(WORK, exist_ok=True)
    unittest.main(argv=[sys.argv[0]], verbosity=2)
