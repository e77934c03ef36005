"""The network: teacher-forced pass == step-by-step rollout, sampling, shapes."""
import tempfile
import unittest

import numpy as np

try:
    import torch
except ImportError:  # Debian's python3-torch is not installed
    raise unittest.SkipTest("python3-torch not available")

from aimppi.model import data, map_tokens, rollout, synthetic, tokens
from aimppi.model.model import Garpm, make_arch

torch.set_num_threads(1)


def tiny_world():
    tmp = tempfile.mkdtemp()
    files = synthetic.write_dataset(tmp, 6)
    eps = [data.load_episode(f) for f in files]
    vocab, _, _ = tokens.build_vocabulary(data.all_segments(eps), 48, seed=0)
    torch.manual_seed(0)
    model = Garpm(make_arch(), vocab).eval()
    return eps, vocab, model


class NetworkTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.eps, cls.vocab, cls.model = tiny_world()

    def scene(self, ep, drop=None):
        tok, recon, ok = data.tokenize(ep, self.vocab)
        tok, recon, ok = tok[:, :14], recon[:, :15], ok[:, :14]
        if drop is not None:
            ok[drop] = False
        return tok, recon, ok, map_tokens.map_tokens(ep["lanes"])

    def teacher_forced(self, tok, recon, ok, mp):
        g = data.scene_graph(recon, tok, ok, mp, self.model.arch)
        A, T = tok.shape
        g["ego"] = np.repeat((np.arange(A) == 0).astype(np.int64), T)
        g["map_feat"], g["map_type"] = mp["feat"].astype(np.float32), mp["type"]
        with torch.no_grad():
            return self.model(data.collate([g])).numpy().reshape(A, T, -1)

    def test_teacher_forced_equals_step_by_step(self):
        tok, recon, ok, mp = self.scene(self.eps[0])
        tf = self.teacher_forced(tok, recon, ok, mp)
        st = rollout.replay(self.model, mp, recon, tok, ok)
        self.assertLess(np.abs(tf - st).max(), 1e-5)

    def test_equality_with_invalid_steps(self):
        tok, recon, ok, mp = self.scene(self.eps[1], drop=(2, slice(3, 7)))
        tf = self.teacher_forced(tok, recon, ok, mp)
        st = rollout.replay(self.model, mp, recon, tok, ok)
        self.assertLess(np.abs(tf - st)[ok].max(), 1e-5)

    def test_greedy_rollout_matches_replay_of_its_tokens(self):
        # Feeding the rollout's own tokens back through replay gives its logits.
        tok, recon, ok, mp = self.scene(self.eps[2])
        h, K = 4, 6
        ego_b = recon[0, h + 1:h + K + 1]
        out = rollout.rollout(self.model, mp, recon[:, :h + 1], tok[:, :h], ok[:, :h], K,
                              ego_future=ego_b, greedy=True)
        full_tok = np.concatenate([tok[:, :h], out["tokens"][0]], 1)
        full_rec = np.concatenate([recon[:, :h + 1], out["boundary"][0]], 1)
        ok2 = np.ones(full_tok.shape, bool)
        st = rollout.replay(self.model, mp, full_rec, full_tok, ok2)
        np.testing.assert_allclose(out["logits"][0], st[:, h - 1:h - 1 + K], atol=1e-5)
        # Non-ego agents took the argmax.
        np.testing.assert_array_equal(out["tokens"][0, 1:], out["logits"][0, 1:].argmax(-1))

    def test_ego_is_teacher_forced(self):
        tok, recon, ok, mp = self.scene(self.eps[3])
        out = rollout.rollout(self.model, mp, recon[:, :5], tok[:, :4], ok[:, :4], 6, groups=3,
                              ego_future=recon[0, 5:11])
        for g in range(3):
            np.testing.assert_array_equal(out["tokens"][g, 0], tok[0, 4:10])

    def test_sampling_inverse_cdf(self):
        logits = np.array([[0.0, 2.0, 1.0, -5.0]], np.float32)
        p = np.exp([2.0, 1.0, 0.0])
        c = np.cumsum(p / p.sum())
        for u, want in [(0.0, 1), (c[0] - 1e-6, 1), (c[0] + 1e-6, 2), (0.999999, 0)]:
            k, ll = rollout.sample_topk(logits, np.array([u]), 3, 1.0)
            self.assertEqual(k[0], want)
        k, ll = rollout.sample_topk(logits, np.array([0.5]), 1, 1.0)
        self.assertEqual(k[0], 1)
        self.assertAlmostEqual(ll[0], 0.0)

    def test_same_seed_same_rollout(self):
        tok, recon, ok, mp = self.scene(self.eps[4])
        a = rollout.rollout(self.model, mp, recon[:, :5], tok[:, :4], ok[:, :4], 4, 2, seed=3)
        b = rollout.rollout(self.model, mp, recon[:, :5], tok[:, :4], ok[:, :4], 4, 2, seed=3)
        np.testing.assert_array_equal(a["tokens"], b["tokens"])


if __name__ == "__main__":
    unittest.main()
