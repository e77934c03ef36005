"""The shipped model's ego conditioning (docs/model_card.md, "Evaluation"), on
held-out simulator episodes written here by the aimppi program (AIMPPI_EXE):

1. the target agent's predicted P(yield) is higher under the assertive ego plan
   than under the passive one (model card: 0.486 vs 0.067);
2. 2 s after the ego's first probe, the predicted P(yield) ranks cooperative
   agents (c >= 0.5) above non-cooperative ones: AUC > 0.5 (model card: 0.545,
   weak).

Both are computed by aimppi_model.evaluate.conditioning, as in the model card
(16 rollouts of 6 s, top-K 16), on episodes written here by
`aimppi gen-data --seed DATA_SEED --episodes 6000`. The training set was
`gen-data --seed 1 --episodes 4000`; episode i of a set has seed mix(S, i), so
another data-set seed gives other episodes (checked for the seeds below: none
of their episode seeds is one of the training set's). All splits are used.

Effect 1 is strong (300 episodes, 34-57 situations: assertive 0.43-0.64,
passive 0.03-0.11 over ten data-set seeds). Effect 2 is weak and needs the
large set: the AUC over disjoint blocks of 500 episodes (about 60 probing
agents, the model card's 71) was <= 0.5 in 4 of 26 blocks; over 1 000 (about
130) 0.518-0.574 in 10 blocks; over 2 000 (about 260) 0.526-0.602 for 6 seeds;
over 6 000 (about 850, this test) 0.538-0.603 for the seeds 7 and 3001-3005.
About 2.5 min of CPU with the settings of aimppi_model/fastenv.py (the ctest
registration sets them), 4.5 min without."""
import csv
import os
import subprocess
import sys
import tempfile
import unittest

try:
    import torch
except ImportError:  # Debian's python3-torch is not installed
    raise unittest.SkipTest("python3-torch not available")

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from aimppi_model import evaluate  # noqa: E402
from aimppi_model.export import load_model  # noqa: E402

EXE = os.environ.get("AIMPPI_EXE", "")
MODEL = os.path.join(os.path.dirname(__file__), "..", "..", "models", "garpm.safetensors")

# Not 1 (training); another seed can be tried with AIMPPI_CONDITIONING_SEED.
DATA_SEED = int(os.environ.get("AIMPPI_CONDITIONING_SEED", "7"))
EPISODES = 6000          # written by gen-data (about 8 s): about 850 probing agents
EFFECT_EPISODES = 300    # the first ones, for effect 1 (about 45 situations)
ROLLOUTS, STEPS, TOP_K, TEMPERATURE = 16, 12, 16, 1.0  # as evaluate's defaults
CONFLICT = ("onramp-merge", "left-turn")


def _cpu():
    """CPU seconds of this process and its finished children (gen-data)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


@unittest.skipUnless(EXE and os.path.exists(EXE), "AIMPPI_EXE not set (aimppi not built)")
@unittest.skipUnless(os.path.exists(MODEL), "models/garpm.safetensors missing")
class ShippedModelConditioning(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        t0 = _cpu()
        torch.set_num_threads(1)
        tmp = tempfile.TemporaryDirectory()
        cls.addClassCleanup(tmp.cleanup)
        root = os.path.join(tmp.name, "data")
        subprocess.run([EXE, "gen-data", "--out", root, "--episodes", str(EPISODES),
                        "--seed", str(DATA_SEED), "--threads", "1", "--quiet"],
                       check=True, capture_output=True, timeout=300)
        with open(os.path.join(root, "manifest.csv")) as f:
            rows = list(csv.DictReader(f))
        path = lambda r: os.path.join(root, r["file"])  # noqa: E731
        # What evaluate.conditioning would select anyway (it reads every file to
        # find out): agent-independent on-ramp merges and left turns; only the
        # random policy probes (nudges/creeps).
        indep = [r for r in rows if r["scenario"] in CONFLICT and r["independent"] == "1"]
        effect_files = [path(r) for r in indep if int(r["index"]) < EFFECT_EPISODES]
        probe_files = [path(r) for r in indep if r["policy"] == "random"]
        model, _ = load_model(MODEL)
        quiet = lambda *a: None  # noqa: E731
        cls.effect = evaluate.conditioning(model, effect_files, ROLLOUTS, STEPS, TOP_K,
                                           TEMPERATURE, 0, quiet,
                                           parts=("plan_effect",))["plan_effect"]
        cls.probe = evaluate.conditioning(model, probe_files, ROLLOUTS, STEPS, TOP_K,
                                          TEMPERATURE, 0, quiet,
                                          parts=("probing",))["probing_auc"]
        sys.stderr.write("\ndata seed %d: P(yield) assertive %.3f passive %.3f (%d situations); "
                         "probing AUC %.3f (%d agents, %d cooperative); %.0f s CPU\n" % (
                             DATA_SEED, cls.effect["p_yield_assertive"],
                             cls.effect["p_yield_passive"], cls.effect["situations"],
                             cls.probe["auc_model"], cls.probe["agents"],
                             cls.probe["cooperative"], _cpu() - t0))

    def test_assertive_plan_raises_the_yield_probability(self):
        e = self.effect
        msg = "P(yield) assertive %.3f passive %.3f over %d situations" % (
            e["p_yield_assertive"], e["p_yield_passive"], e["situations"])
        self.assertGreaterEqual(e["situations"], 20, msg)
        self.assertGreater(e["p_yield_assertive"], e["p_yield_passive"], msg)

    def test_probing_separates_cooperative_agents(self):
        p = self.probe
        msg = "AUC %.3f over %d agents (%d cooperative)" % (
            p["auc_model"], p["agents"], p["cooperative"])
        self.assertGreaterEqual(p["agents"], 600, msg)
        self.assertGreater(p["auc_model"], 0.5, msg)
        self.assertGreater(p["mean_p_yield_cooperative"], p["mean_p_yield_noncooperative"], msg)


if __name__ == "__main__":
    unittest.main()
