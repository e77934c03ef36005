#!/usr/bin/env python3
"""Smoke test of `aimppi eval` and its figures: a few runs of two methods on
two scenarios; the outputs must be complete and well-formed, a second call must
resume (run nothing), other settings in the same folder must be refused, and
python/aimppi/tools/eval_figures.py must draw every figure from the folder.

usage: check_eval.py AIMPPI_EXECUTABLE WORK_DIR SOURCE_DIR
"""
import json
import math
import os
import shutil
import subprocess
import sys
import unittest

EXE = WORK = SRC = None
SCENARIOS = ["onramp-merge", "left-turn"]
METHODS = ["ours", "b1"]
RUNS = 2


def eval_cmd(out, *extra):
    return [EXE, "eval", "--out", out, "--runs", str(RUNS), "--methods", ",".join(METHODS),
            "--scenarios", ",".join(SCENARIOS), "--samples", "256", "--clusters", "2",
            "--rollouts", "4", "--jobs", "2", *extra]


class EvalSmoke(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.out = os.path.join(WORK, "eval_smoke")
        shutil.rmtree(cls.out, ignore_errors=True)
        cls.first = subprocess.run(eval_cmd(cls.out), capture_output=True, text=True, timeout=900)

    def records(self):
        with open(os.path.join(self.out, "runs.jsonl")) as f:
            return [json.loads(line) for line in f if line.strip()]

    def test_1_complete_and_well_formed(self):
        self.assertEqual(self.first.returncode, 0, self.first.stderr)
        recs = self.records()
        self.assertEqual(len(recs), len(SCENARIOS) * len(METHODS) * RUNS)
        keys = {(r["scenario"], r["method"], r["seed"]) for r in recs}
        self.assertEqual(len(keys), len(recs), "a run was recorded twice")
        for r in recs:
            self.assertNotIn("error", r)
            self.assertIn(r["scenario"], SCENARIOS)
            self.assertIn(r["method"], METHODS)
            self.assertEqual(r["seed"], 1000 + r["run"])
            self.assertAlmostEqual(r["coop"], 1.0 - r["run"] / (RUNS - 1))
            m = r["metrics"]
            for k in ("mean_velocity", "travelled_distance", "duration", "max_stopped_time"):
                self.assertTrue(math.isfinite(m[k]) and m[k] >= 0.0, (k, m[k]))
            self.assertEqual(m["task_done"], m["task_time"] is not None)
            self.assertFalse(m["collision"] and m["deadlock"])
            self.assertGreater(r["plan_ms_mean"], 0.0)
            self.assertEqual(r["over_budget_steps"], 0)  # no budget set, none over it
            # Steps outside the model's training ranges: a count (0 for a
            # model file without ranges), at most one per planning step.
            self.assertIsInstance(r["ood_steps"], int)
            self.assertTrue(0 <= r["ood_steps"] <= round(m["duration"] / 0.1) + 1, r)
            self.assertIsInstance(r["recovery_steps"], int)
            self.assertTrue(0 <= r["recovery_steps"] <= round(m["duration"] / 0.1) + 1, r)
            self.assertTrue(os.path.exists(os.path.join(self.out, r["log"])))
        summary = json.load(open(os.path.join(self.out, "summary.json")))
        self.assertTrue(summary["complete"])
        for sc in SCENARIOS:
            for me in METHODS:
                s = summary["scenarios"][sc][me]
                self.assertEqual(s["runs"], RUNS)
                for rate, k, ci in (("success_rate", "success", "success_ci"),
                                    ("collision_rate", "collisions", "collision_ci"),
                                    ("deadlock_rate", "deadlocks", "deadlock_ci")):
                    self.assertTrue(0.0 <= s[rate] <= 1.0)
                    self.assertAlmostEqual(s[rate], s[k] / RUNS)
                    lo, hi = s[ci]  # Wilson 95 %: around the rate, inside [0, 1]
                    self.assertTrue(0.0 <= lo <= s[rate] <= hi <= 1.0, (sc, me, rate, s[ci]))
                    self.assertLess(lo, hi)
                for mean in ("mean_velocity", "task_time"):
                    if s[mean]["count"] > 0:
                        lo, hi = s[mean]["ci"]
                        self.assertTrue(lo <= s[mean]["mean"] + 1e-9 and s[mean]["mean"] <= hi + 1e-9)
                    else:
                        self.assertIsNone(s[mean]["ci"])
            paired = summary["paired"][sc]
            self.assertEqual(paired["reference"], "ours")
            self.assertEqual(sorted(paired["methods"]), [m for m in METHODS if m != "ours"])
            for me, t in paired["methods"].items():
                for measure in ("success", "collision", "deadlock"):
                    x = t[measure]
                    self.assertLessEqual(x["ref_only"] + x["other_only"], RUNS)
                    self.assertTrue(0.0 < x["p"] <= x["p_holm"] <= 1.0, (sc, me, measure, x))
                for measure in ("task_time", "mean_velocity"):
                    x = t[measure]
                    self.assertLessEqual(x["pairs"], RUNS)
                    self.assertTrue(0.0 < x["p"] <= x["p_holm"] <= 1.0, (sc, me, measure, x))
        tables = open(os.path.join(self.out, "tables.md")).read()
        self.assertEqual(tables, self.first.stdout)
        for sc in SCENARIOS:
            self.assertIn("### " + sc, tables)
        self.assertEqual(tables.count("| Ours |"), len(SCENARIOS))
        self.assertEqual(tables.count("| Baseline 1 |"), len(SCENARIOS))
        self.assertIn("Trav. Dist. [m]", tables)
        self.assertIn("| TR 95% | CR 95% | DL 95% | Time 95% [s] | Vel. 95% [m/s] |", tables)
        self.assertIn("| MR 95% | CR 95% | DL 95% |", tables)
        for sc in SCENARIOS:
            self.assertIn("#### %s: ours against each method, paired on the common seeds" % sc,
                          tables)
        self.assertEqual(tables.count("| b1 | "), len(SCENARIOS))
        self.assertIn("Holm", tables)

    def test_2_resumes(self):
        before = self.records()
        r = subprocess.run(eval_cmd(self.out), capture_output=True, text=True, timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("0 to run", r.stderr)
        self.assertEqual(self.records(), before)
        # A damaged record is run again, and only that one: a mistyped
        # number does not count as done, and every dropped line is named and
        # moved aside (the cut line included).
        damaged = json.loads(json.dumps(before[0]))
        damaged["metrics"]["mean_velocity"] = str(damaged["metrics"]["mean_velocity"])
        with open(os.path.join(self.out, "runs.jsonl"), "w") as f:
            f.write(json.dumps(damaged) + "\n")
            for rec in before[1:]:
                f.write(json.dumps(rec) + "\n")
            f.write('{"scenario": "left-tu')  # cut by an interruption
        r = subprocess.run(eval_cmd(self.out), capture_output=True, text=True, timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("1 to run", r.stderr)
        self.assertIn("line 1 dropped: metrics.mean_velocity", r.stderr)
        self.assertIn("line %d dropped: not valid JSON" % (len(before) + 1), r.stderr)
        with open(os.path.join(self.out, "runs.rejected.jsonl")) as f:
            self.assertEqual(len(f.read().splitlines()), 2)
        again = self.records()  # every line parses again
        self.assertEqual(len(again), len(before))
        lost = before[0]
        redo = [x for x in again if (x["scenario"], x["method"], x["seed"]) ==
                (lost["scenario"], lost["method"], lost["seed"])]
        self.assertEqual(redo[0]["metrics"], lost["metrics"], "a rerun must be reproducible")

    def test_3_other_settings_refused(self):
        # The training-range options are settings too (listed when not the defaults).
        for extra in (["--rollouts", "8"], ["--ood-sigma-scale", "2"], ["--no-range-check"]):
            r = subprocess.run(eval_cmd(self.out, *extra), capture_output=True, text=True,
                               timeout=60)
            self.assertEqual(r.returncode, 2, extra)
            self.assertIn("other settings", r.stderr)

    def test_3b_missing_settings(self):
        # Without eval.json, records stamped with these settings resume and
        # eval.json is written again; a record of other settings is refused.
        settings = os.path.join(self.out, "eval.json")
        with open(settings) as f:
            kept = f.read()
        os.remove(settings)
        r = subprocess.run(eval_cmd(self.out), capture_output=True, text=True, timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("0 to run", r.stderr)
        with open(settings) as f:
            self.assertEqual(json.load(f), json.loads(kept))
        os.remove(settings)
        r = subprocess.run(eval_cmd(self.out, "--rollouts", "8"), capture_output=True, text=True,
                           timeout=60)
        self.assertEqual(r.returncode, 2)
        self.assertIn("no eval.json", r.stderr)
        self.assertFalse(os.path.exists(settings))
        with open(settings, "w") as f:
            f.write(kept)

    def test_5_drawn_set(self):
        # The drawn set: seeds 3000 + i, every agent's c on its own (the
        # record's coop is the agents' mean, not one value of a sweep).
        out = os.path.join(WORK, "eval_smoke_drawn")
        shutil.rmtree(out, ignore_errors=True)
        r = subprocess.run([EXE, "eval", "--out", out, "--set", "drawn", "--runs", "2",
                            "--methods", ",".join(METHODS), "--scenarios", "onramp-merge",
                            "--samples", "256", "--clusters", "2", "--rollouts", "4",
                            "--jobs", "2", "--no-logs"],
                           capture_output=True, text=True, timeout=600)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(out, "runs.jsonl")) as f:
            recs = [json.loads(line) for line in f if line.strip()]
        self.assertEqual(len(recs), 2 * len(METHODS))
        for rec in recs:
            self.assertEqual(rec["seed"], 3000 + rec["run"])
            self.assertTrue(0.0 < rec["coop"] < 1.0, rec["coop"])
        with open(os.path.join(out, "eval.json")) as f:
            self.assertEqual(json.load(f)["set"], "drawn")
        summary = json.load(open(os.path.join(out, "summary.json")))
        self.assertEqual(summary["set"], "drawn")
        self.assertIn("b1", summary["paired"]["onramp-merge"]["methods"])
        bad = subprocess.run([EXE, "eval", "--out", out, "--set", "uniform"], capture_output=True,
                             text=True, timeout=60)
        self.assertEqual(bad.returncode, 2)
        self.assertIn("--set", bad.stderr)

    def test_6_compare(self):
        # eval-compare: rows from eval folders, paired on the first row's
        # seeds; a folder of another run set is refused by name.
        drawn = os.path.join(WORK, "eval_smoke_drawn")
        table = os.path.join(WORK, "eval_smoke_compare.md")
        r = subprocess.run([EXE, "eval-compare", "--rows", "ref=%s,other=%s:b1" % (drawn, drawn),
                            "--scenarios", "onramp-merge", "--out", table, "--json"],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr)
        summary = json.loads(r.stdout)
        self.assertEqual([row["name"] for row in summary["rows"]], ["ref", "other"])
        self.assertEqual(summary["paired"]["onramp-merge"]["reference"], "ref")
        self.assertIn("other", summary["paired"]["onramp-merge"]["methods"])
        with open(table) as f:
            self.assertIn("ref against each method", f.read())
        bad = subprocess.run([EXE, "eval-compare", "--rows", "a=%s,b=%s" % (drawn, self.out)],
                             capture_output=True, text=True, timeout=60)
        self.assertEqual(bad.returncode, 2)
        self.assertIn("same seeds", bad.stderr)

    def test_4_figures(self):
        figs = os.path.join(WORK, "eval_smoke_figures")
        shutil.rmtree(figs, ignore_errors=True)
        env = dict(os.environ, PYTHONPATH=os.path.join(SRC, "python"), MPLBACKEND="Agg")
        r = subprocess.run(["/usr/bin/python3", "-m", "aimppi.tools.eval_figures", self.out, figs],
                           capture_output=True, text=True, timeout=600, env=env)
        self.assertEqual(r.returncode, 0, r.stderr)
        for sc in SCENARIOS:
            for kind in ("snapshots", "intent", "probing"):
                with open(os.path.join(figs, "%s_%s.png" % (kind, sc)), "rb") as f:
                    self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        with open(os.path.join(figs, "rates.png"), "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        rows = open(os.path.join(figs, "runs.csv")).read().splitlines()
        self.assertEqual(len(rows), 1 + len(SCENARIOS) * len(METHODS) * RUNS)


if __name__ == "__main__":
    EXE, WORK, SRC = sys.argv[1], sys.argv[2], sys.argv[3]
    os.makedirs(WORK, exist_ok=True)
    unittest.main(argv=[sys.argv[0], "-v"])
