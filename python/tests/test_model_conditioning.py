"""The shipped model scored against the simulator's truth (docs/model_card.md,
"Scored against the replay"), on held-out situations the aimppi program
(AIMPPI_EXE) writes here:

1. `aimppi score-set --runs RUNS --base-seed SCORE_SEED`: probing egos 2 s
   after their first cue, each replayed by the simulator under an assertive
   and a passive plan with the agent's true, hidden c. The model's
   P(the ego goes first) (aimppi.model.score, 16 rollouts) must rank the true
   outcomes (AUC), be calibrated (expected calibration error, 10 bins), be
   raised by the assertive plan where the truth differs between the plans,
   and rank cooperative agents (c >= 0.5) above the others;
2. `aimppi gen-data --seed DATA_SEED`: minADE over 16 rollouts at 4 s below a
   third of constant velocity's (aimppi.model.evaluate.displacement).

The bounds are the model card's targets loosened for the test's smaller set
(RUNS situations per scenario instead of 300; the reported set uses seeds
7000-7299, this one SCORE_SEED on). Other seeds can be tried with
AIMPPI_SCORE_SEED. About 2 min of CPU with the settings of
aimppi/model/fastenv.py (applied when aimppi.model is imported)."""
import os
import subprocess
import sys
import tempfile
import unittest

try:
    import torch
except ImportError:  # Debian's python3-torch is not installed
    raise unittest.SkipTest("python3-torch not available")

from aimppi.model import data, evaluate, score
from aimppi.model.export import load_model

EXE = os.environ.get("AIMPPI_EXE", "")
MODEL = os.path.join(os.path.dirname(__file__), "..", "..", "models", "garpm.safetensors")

SCORE_SEED = int(os.environ.get("AIMPPI_SCORE_SEED", "7500"))
RUNS = 30                # situations per scenario
DATA_SEED, EPISODES = 7, 120  # gen-data seed (training used 1) and episodes for minADE
ROLLOUTS, TOP_K, TEMPERATURE = 16, 16, 1.0


def _cpu():
    """CPU seconds of this process and its finished children."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


@unittest.skipUnless(EXE and os.path.exists(EXE), "AIMPPI_EXE not set (aimppi not built)")
@unittest.skipUnless(os.path.exists(MODEL), "models/garpm.safetensors missing")
class ShippedModelAgainstTheReplay(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        t0 = _cpu()
        torch.set_num_threads(1)
        tmp = tempfile.TemporaryDirectory()
        cls.addClassCleanup(tmp.cleanup)
        sset, root = os.path.join(tmp.name, "set"), os.path.join(tmp.name, "data")
        subprocess.run([EXE, "score-set", "--out", sset, "--runs", str(RUNS), "--base-seed",
                        str(SCORE_SEED), "--jobs", "1"], check=True, capture_output=True,
                       timeout=300)
        subprocess.run([EXE, "gen-data", "--out", root, "--episodes", str(EPISODES), "--seed",
                        str(DATA_SEED), "--threads", "1", "--quiet"], check=True,
                       capture_output=True, timeout=300)
        model, _ = load_model(MODEL)
        cls.score = score.score(model, sset, rollouts=ROLLOUTS, top_k=TOP_K,
                                temperature=TEMPERATURE)["all"]
        files = data.episode_files(root)
        cls.disp = evaluate.displacement(model, files, ROLLOUTS, TOP_K, TEMPERATURE, 0,
                                         lambda *a: None)
        s = cls.score
        sys.stderr.write(
            "\nscore seed %d: %d situations, outcome AUC %.3f ECE %.3f, assertive raises P in "
            "%.2f of %d, c-AUC %.3f (ceiling %.3f), judge agreement %.3f; minADE %.3f CV %.3f; "
            "%.0f s CPU\n" % (SCORE_SEED, s["situations"], s["outcome_auc"], s["outcome_ece"],
                              s["assertive_raises_p_where_truth_differs"], s["truth_differs"],
                              s["c_auc"], s["c_auc_ceiling"], s["judge_agreement"],
                              cls.disp["minADE"], cls.disp["cv_ADE"], _cpu() - t0))

    def test_predicted_outcome_ranks_the_true_outcome(self):
        s = self.score
        self.assertGreaterEqual(s["situations"], 2 * RUNS)
        self.assertGreaterEqual(s["outcome_auc"], 0.85, s)

    def test_predicted_outcome_is_calibrated(self):
        self.assertLessEqual(self.score["outcome_ece"], 0.12, self.score)

    def test_assertive_plan_raises_the_probability_where_it_matters(self):
        s = self.score
        self.assertGreaterEqual(s["truth_differs"], 20, s)
        self.assertGreaterEqual(s["assertive_raises_p_where_truth_differs"], 0.8, s)

    def test_probing_reveals_the_cooperative_agents(self):
        s = self.score
        self.assertGreaterEqual(s["c_auc"], 0.75, s)
        self.assertGreaterEqual(s["c_auc"], s["c_auc_ceiling"] - 0.15, s)

    def test_the_judgement_matches_the_simulator_on_the_true_trajectories(self):
        self.assertGreaterEqual(self.score["judge_agreement"], 0.95, self.score)

    def test_min_ade_is_below_a_third_of_constant_velocity(self):
        d = self.disp
        self.assertGreaterEqual(d["agents_windows"], 200, d)
        self.assertLess(d["minADE"], d["cv_ADE"] / 3.0, d)


if __name__ == "__main__":
    unittest.main()
