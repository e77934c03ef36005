"""aimppi.model.score's measures on hand-made inputs: the box test, the
calibration error and the summary of situations."""
import unittest

import numpy as np

try:
    import torch  # noqa: F401  (aimppi.model.score imports it)
except ImportError:
    raise unittest.SkipTest("python3-torch not available")

from aimppi.model import score


def box(x, y, h, length=4.0, width=2.0):
    return score._corners(np.array(x), np.array(y), np.array(h), length, width)


class BoxesOverlap(unittest.TestCase):
    def test_separated_touching_and_rotated(self):
        a = box(0.0, 0.0, 0.0)
        self.assertFalse(score.boxes_overlap(a, box(4.1, 0.0, 0.0)))
        self.assertTrue(score.boxes_overlap(a, box(3.9, 0.0, 0.0)))
        self.assertFalse(score.boxes_overlap(a, box(0.0, 2.1, 0.0)))
        # Rotated 90 degrees: its half-length 2 now lies along y.
        self.assertTrue(score.boxes_overlap(a, box(0.0, 2.9, np.pi / 2)))
        self.assertFalse(score.boxes_overlap(a, box(0.0, 3.1, np.pi / 2)))
        # A corner-to-corner miss that the axis-aligned bounds would call a hit.
        self.assertFalse(score.boxes_overlap(box(0.0, 0.0, np.pi / 4, 2.0, 2.0),
                                             box(1.9, 1.9, np.pi / 4, 2.0, 2.0)))

    def test_batched(self):
        a = np.broadcast_to(box(0.0, 0.0, 0.0), (3, 4, 2))
        b = box([1.0, 5.0, -3.5], [0.0, 0.0, 0.5], [0.0, 0.0, 0.0])
        np.testing.assert_array_equal(score.boxes_overlap(a, b), [True, False, True])


class CalibrationError(unittest.TestCase):
    def test_perfect_and_constant(self):
        self.assertEqual(score.ece([0.0, 0.0, 1.0, 1.0], [0, 0, 1, 1]), 0.0)
        # One bin holding everything: |mean p - mean y|.
        self.assertAlmostEqual(score.ece([0.55] * 4, [1, 0, 0, 0]), 0.30)

    def test_weighted_by_bin_size(self):
        # Bin [0.1, 0.2): p 0.1, y 0 (error 0.1, 3 of 4); bin [0.9, 1]: p 1, y 0 (error 1).
        self.assertAlmostEqual(score.ece([0.1, 0.1, 0.1, 1.0], [0, 0, 0, 0]),
                               (3 * 0.1 + 1.0) / 4)


def row(scenario, coop, pa, pp, ta, tp, judged_passive=None):
    jp = tp if judged_passive is None else judged_passive
    return {"scenario": scenario, "coop": coop, "p": {"assertive": pa, "passive": pp},
            "truth": {"assertive": ta, "passive": tp},
            "judged": {"assertive": ta, "passive": jp},
            "beyond": {"assertive": False, "passive": True}}


class Summary(unittest.TestCase):
    def test_measures_of_a_small_set(self):
        rows = [row("x", 0.9, 0.9, 0.1, True, False),
                row("x", 0.8, 0.7, 0.2, True, False),
                row("x", 0.2, 0.3, 0.4, False, False),
                row("x", 0.1, 0.2, 0.1, False, True, judged_passive=False)]
        s = score.summarise(rows)
        self.assertEqual(s["situations"], 4)
        self.assertEqual(s["cooperative"], 2)
        # Both plans' 8 predictions: positives 0.9, 0.7, 0.1; negatives the rest.
        self.assertAlmostEqual(s["outcome_auc"], (5 + 5 + 0.5) / 15)
        self.assertEqual(s["truth_differs"], 3)
        # Raised in all three (the fourth's 0.2 against 0.1 too).
        self.assertAlmostEqual(s["assertive_raises_p_where_truth_differs"], 1.0)
        self.assertAlmostEqual(s["c_auc"], 1.0)
        self.assertAlmostEqual(s["c_auc_ceiling"], 1.0)
        self.assertAlmostEqual(s["judge_agreement"], 0.875)  # the fourth's passive differs
        self.assertEqual(s["judged_beyond_horizon"], 4)
        self.assertEqual(score.summarise([]), {"situations": 0})


if __name__ == "__main__":
    unittest.main()
