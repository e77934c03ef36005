"""Motion and map tokens: round-trip, rolling matching, vocabulary."""
import unittest

import numpy as np

from aimppi.model import map_tokens, tokens


def arc_trajectory(steps, speed, yaw_rate, x0=0.0, h0=0.3):
    t = np.arange(steps) * 0.1
    h = h0 + yaw_rate * t
    if abs(yaw_rate) < 1e-9:
        x, y = x0 + speed * t * np.cos(h0), speed * t * np.sin(h0)
    else:
        r = speed / yaw_rate
        x = x0 + r * (np.sin(h) - np.sin(h0))
        y = -r * (np.cos(h) - np.cos(h0))
    return np.stack([x, y, h], -1)


def small_vocab():
    rng = np.random.default_rng(0)
    trajs = [arc_trajectory(51, rng.uniform(0, 12), rng.uniform(-0.3, 0.3)) for _ in range(200)]
    segs = np.concatenate([tokens.segments(t, np.ones(len(t), bool)) for t in trajs])
    return tokens.build_vocabulary(segs, 96, seed=0)


class TokenTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.vocab, cls.tol, cls.left = small_vocab()

    def test_stand_still_is_token_zero(self):
        np.testing.assert_array_equal(self.vocab[0], np.zeros((5, 3)))

    def test_vocabulary_size_and_tolerance(self):
        self.assertLessEqual(len(self.vocab), 96)
        self.assertGreater(len(self.vocab), 60)
        self.assertGreater(self.tol, 0.0)

    def test_local_world_round_trip(self):
        rng = np.random.default_rng(1)
        origin = rng.normal(size=(10, 3)) * [20, 20, 2]
        local = rng.normal(size=(10, 3))
        back = tokens.to_local(origin, tokens.to_world(origin, local))
        np.testing.assert_allclose(back[:, :2], local[:, :2], atol=1e-9)
        np.testing.assert_allclose(tokens.wrap(back[:, 2] - local[:, 2]), 0, atol=1e-9)

    def test_tokens_reconstruct_their_own_poses(self):
        # A trajectory made of tokens is matched back to exactly those tokens.
        seq = np.array([[3, 7, 7, 12, 1, 0, 5]])
        start = np.array([[10.0, -4.0, 0.7]])
        poses = tokens.reconstruct(start, seq, self.vocab)
        traj = np.concatenate([start[:, None], poses], 1)
        got, recon, ok = tokens.match(traj, np.ones(traj.shape[:2], bool), self.vocab)
        np.testing.assert_array_equal(got, seq)
        self.assertTrue(ok.all())
        np.testing.assert_allclose(recon[:, 1:], poses[:, 4::5], atol=1e-6)

    def test_matching_does_not_accumulate_error(self):
        traj = arc_trajectory(301, 9.3, 0.05)[None]  # 30 s: 60 tokens
        got, recon, ok = tokens.match(traj, np.ones((1, 301), bool), self.vocab)
        err = np.linalg.norm(recon[0, :, :2] - traj[0, ::5, :2], axis=-1)
        self.assertLess(err.max(), 0.5)
        # No drift: the last third is no worse than the first third.
        self.assertLess(err[40:].mean(), err[:20].mean() + 0.1)

    def test_quantisation_error_small(self):
        traj = arc_trajectory(101, 6.0, -0.1)[None]
        q = tokens.quantisation_error(traj, np.ones((1, 101), bool), self.vocab)
        self.assertLess(q, 0.3)

    def test_invalid_end_restarts_from_observation(self):
        traj = arc_trajectory(31, 5.0, 0.0)[None]
        valid = np.ones((1, 31), bool)
        valid[0, 10] = False
        got, recon, ok = tokens.match(traj, valid, self.vocab)
        self.assertEqual(list(ok[0]), [True, False, False, True, True, True])
        self.assertEqual(got[0, 1], -1)
        np.testing.assert_allclose(recon[0, 3], traj[0, 15])


class MapTokenTest(unittest.TestCase):
    def test_segments_of_a_straight_lane(self):
        lane = np.array([[0.0, 0.0], [12.0, 0.0]])  # 12 m: 5 + 5 + 2 m tail
        segs = map_tokens.lane_segments(lane)
        self.assertEqual(len(segs), 3)
        np.testing.assert_allclose(segs[0], [[0, 0], [2.5, 0], [5, 0]])
        np.testing.assert_allclose(segs[2], [[10, 0], [11, 0], [12, 0]])

    def test_short_tail_is_dropped(self):
        self.assertEqual(len(map_tokens.lane_segments(np.array([[0.0, 0], [11.0, 0]]))), 2)

    def test_features_in_segment_frame(self):
        lane = np.array([[1.0, 1.0], [1.0, 6.0]])  # heading +y
        mp = map_tokens.map_tokens([(lane, 2)])
        np.testing.assert_allclose(mp["pose"][0], [1, 1, np.pi / 2])
        np.testing.assert_allclose(mp["feat"][0], [2.5, 0, 5, 0], atol=1e-9)
        self.assertEqual(mp["type"][0], 2)


if __name__ == "__main__":
    unittest.main()
