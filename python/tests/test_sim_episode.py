"""Tests of aimppi.tools: the episode/data-set readers and the renderer, on a
synthetic file and on episodes written by the aimppi program (AIMPPI_EXE)."""

import json
import os
import subprocess
import tempfile
import unittest

import numpy as np

from aimppi.tools import episode as ep_mod
from aimppi.tools.render_episode import render

EXE = os.environ.get("AIMPPI_EXE", "")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def synthetic(path, K=5, N=2):
    meta = {"format": "aimppi-episode", "version": 1, "scenario": "adjacent-merge", "seed": 1,
            "policy": "random", "dt": 0.1, "termination": "time_limit",
            "report_channels": ["phase"], "vehicle": {"length": 4.8, "width": 2.0},
            "agent_param_names": ["cooperativeness", "length", "width"]}
    np.savez(path,
             time=np.arange(K) * 0.1, ego=np.zeros((K, 5)), ego_box=np.zeros((K, 3)),
             ego_control=np.zeros((K, 2)), agents=np.zeros((K, N, 4), np.float32),
             agent_mode=np.zeros((K, N), np.uint8), agent_ids=np.arange(1, N + 1, dtype=np.int32),
             agent_params=np.tile([0.5, 4.8, 2.0], (N, 1)), agent_coop=np.full(N, 0.5),
             reports=np.ones((K, 1)), lane_points=np.array([[0, 0], [10, 0], [0, 3], [10, 3]],
                                                            float),
             lane_offsets=np.array([0, 2, 4], np.int32), lane_info=np.array([[1, 0, 3.5, 10],
                                                                              [2, 0, 3.5, 10]]),
             barriers=np.zeros((0, 5)), route=np.array([[0, 0], [10, 0]], float),
             meta=np.frombuffer(json.dumps(meta).encode(), np.uint8))


class SyntheticEpisode(unittest.TestCase):
    def test_reader(self):
        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "e.npz")
            synthetic(p)
            e = ep_mod.load_episode(p)
            self.assertEqual(e.num_steps, 5)
            self.assertEqual(e.num_agents, 2)
            self.assertAlmostEqual(e.dt, 0.1)
            lanes = e.lanes()
            self.assertEqual([l[0] for l in lanes], [1, 2])
            self.assertEqual(lanes[1][3].shape, (2, 2))
            np.testing.assert_array_equal(e.report("phase"), np.ones(5))
            np.testing.assert_array_equal(e.agent_param("cooperativeness"), [0.5, 0.5])

    def test_not_an_episode(self):
        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "x.npz")
            np.savez(p, meta=np.frombuffer(b'{"format": "other"}', np.uint8))
            with self.assertRaises(ValueError):
                ep_mod.load_episode(p)


@unittest.skipUnless(EXE and os.path.exists(EXE), "AIMPPI_EXE not set (aimppi not built)")
class ProgramEpisodes(unittest.TestCase):
    def run_exe(self, *args):
        r = subprocess.run([EXE] + list(args), capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stderr)
        return r

    def test_run_log_matches_the_printed_metrics(self):
        with tempfile.TemporaryDirectory() as d:
            log = os.path.join(d, "ep.npz")
            r = self.run_exe("run", "--scenario", "left-turn", "--policy", "probe", "--seed", "2",
                             "--log", log, "--json")
            out = json.loads(r.stdout)
            e = ep_mod.load_episode(log)
            self.assertEqual(e.num_steps, out["steps"])
            self.assertEqual(e.meta["scenario"], "left-turn")
            self.assertEqual(e.meta["policy"], "probe")
            self.assertFalse(e.meta["policy_independent"])
            K, N = e.num_steps, e.num_agents
            self.assertEqual(e.ego.shape, (K, 5))
            self.assertEqual(e.agents.shape, (K, N, 4))
            self.assertEqual(e.agent_mode.shape, (K, N))
            self.assertEqual(e.reports.shape, (K, len(e.meta["report_channels"])))
            self.assertTrue(np.all((e.agent_coop >= 0) & (e.agent_coop <= 1)))
            np.testing.assert_allclose(np.diff(e.time), 0.1, atol=1e-9)
            # The logged metrics are the printed ones; mean velocity from the arrays.
            self.assertAlmostEqual(e.meta["metrics"]["mean_velocity"],
                                   out["metrics"]["mean_velocity"])
            self.assertAlmostEqual(float(e.ego[:, 3].mean()), out["metrics"]["mean_velocity"],
                                   places=9)
            # The box centre is the rear axle moved forward along the heading.
            off = 0.5 * e.meta["vehicle"]["length"] - e.meta["vehicle"]["rear_overhang"]
            np.testing.assert_allclose(e.ego_box[:, 0], e.ego[:, 0] + off * np.cos(e.ego[:, 2]))
            png = os.path.join(d, "ep.png")
            render(e, png)
            with open(png, "rb") as f:
                self.assertEqual(f.read(8), PNG_MAGIC)

    def test_plot_option_writes_a_png(self):
        with tempfile.TemporaryDirectory() as d:
            png = os.path.join(d, "plot.png")
            self.run_exe("run", "--scenario", "adjacent-merge", "--policy", "gap-accept",
                         "--coop", "1", "--plot", png)
            with open(png, "rb") as f:
                self.assertEqual(f.read(8), PNG_MAGIC)

    def test_same_seed_same_file(self):
        with tempfile.TemporaryDirectory() as d:
            a, b = os.path.join(d, "a.npz"), os.path.join(d, "b.npz")
            for p in (a, b):
                self.run_exe("run", "--scenario", "onramp-merge", "--policy", "random",
                             "--seed", "5", "--log", p)
            with open(a, "rb") as fa, open(b, "rb") as fb:
                self.assertEqual(fa.read(), fb.read())

    def test_gen_data(self):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "ds")
            r = self.run_exe("gen-data", "--out", out, "--episodes", "12", "--seed", "3",
                             "--json")
            summary = json.loads(r.stdout)
            self.assertEqual(summary["episodes"], 12)
            self.assertIn("episodes/s", r.stderr)  # progress on stderr
            rows = ep_mod.load_manifest(out)
            self.assertEqual([x["index"] for x in rows], list(range(12)))
            self.assertEqual({x["scenario"] for x in rows},
                             {"adjacent-merge", "onramp-merge", "left-turn"})
            n = 0
            for row, e in ep_mod.iter_dataset(out):
                n += 1
                self.assertEqual(e.meta["dataset_index"], row["index"])
                self.assertEqual(e.meta["split"], row["file"].split("/")[0])
                self.assertEqual(e.meta["policy"], row["policy"])
                self.assertEqual(bool(e.meta["policy_independent"]), bool(row["independent"]))
                self.assertAlmostEqual(float(e.agent_coop.mean()), row["mean_coop"], places=5)
                self.assertEqual(e.num_steps, row["steps"])
            self.assertEqual(n, 12)
            with open(os.path.join(out, "dataset.json")) as f:
                info = json.load(f)
            self.assertEqual(sum(info["splits"].values()), 12)


if __name__ == "__main__":
    unittest.main()
