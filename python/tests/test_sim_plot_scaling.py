"""Smoke test of aimppi.tools.plot_scaling: --quick --cycles 2 against the
aimppi program (AIMPPI_EXE; skipped when unset) writes a PNG and a JSON with
every sweep's points."""

import json
import os
import subprocess
import sys
import tempfile
import unittest

EXE = os.environ.get("AIMPPI_EXE", "")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
PYTHON_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


@unittest.skipUnless(EXE and os.path.isfile(EXE), "AIMPPI_EXE is not set to the aimppi program")
class PlotScalingQuick(unittest.TestCase):
    def test_quick_writes_png_and_json(self):
        with tempfile.TemporaryDirectory() as d:
            env = dict(os.environ, MPLBACKEND="Agg",
                       PYTHONPATH=PYTHON_DIR + os.pathsep + os.environ.get("PYTHONPATH", ""))
            out = subprocess.run([sys.executable, "-m", "aimppi.tools.plot_scaling", "--exe", EXE,
                                  "--out-dir", d, "--quick", "--cycles", "2", "--warmup", "1"],
                                 env=env, capture_output=True, text=True, timeout=120)
            self.assertEqual(out.returncode, 0, out.stderr)
            with open(os.path.join(d, "scaling.png"), "rb") as f:
                self.assertEqual(f.read(8), PNG_MAGIC)
            with open(os.path.join(d, "scaling.json")) as f:
                r = json.load(f)
            self.assertEqual(set(r["sweeps"]), {"samples", "clusters", "agents", "threads"})
            self.assertEqual(len(r["loadavg_start"]), 3)
            for name, s in r["sweeps"].items():
                self.assertGreaterEqual(len(s["points"]), 2, name)
                for p in s["points"]:
                    self.assertEqual(p["cycles"], 2)
                    self.assertGreater(p["median_ms"], 0.0)
                    self.assertGreaterEqual(p["p99_ms"], p["median_ms"])
                    self.assertGreater(p["predictor_flops"], 0.0)
                    self.assertGreater(p["gemm_gflops_per_s_one_core"], 0.0)
                    self.assertAlmostEqual(p["floor_ms"], 1e3 * p["predictor_flops"] / (
                        p["gemm_gflops_per_s_one_core"] * 1e9 * p["threads"]), places=6)
                    if p["bf16_active"]:
                        self.assertAlmostEqual(p["floor_bf16_ms"], 1e3 * p["predictor_flops"] / (
                            p["gemm_bf16_gflops_per_s_one_core"] * 1e9 * p["threads"]), places=6)
                        self.assertLess(p["floor_bf16_ms"], p["floor_ms"])
                    else:
                        self.assertIsNone(p["floor_bf16_ms"])
                    self.assertEqual(set(p["stage_median_ms"]),
                                     {"prepare", "rollout", "encode", "cluster", "predict",
                                      "risk", "update"})
            # the swept variable is the one that moved, and the bench applied it
            pts = r["sweeps"]["samples"]["points"]
            self.assertEqual([p["x"] for p in pts], [p["samples"] for p in pts])
            self.assertLess(pts[0]["samples"], pts[1]["samples"])
            ag = r["sweeps"]["agents"]["points"]
            self.assertEqual([p["agents"] for p in ag], [p["x"] for p in ag])
            cb = r["sweeps"]["clusters"]["points"]
            self.assertEqual([p["clusters"] * p["rollouts"] for p in cb], [p["x"] for p in cb])
            # the predictor's counted work grows with the rollouts it runs
            self.assertLess(cb[0]["predictor_flops"], cb[1]["predictor_flops"])
            self.assertEqual([p["threads"] for p in r["sweeps"]["threads"]["points"]], [1, 2])


if __name__ == "__main__":
    unittest.main()
