"""aimppi.tools.worlds_table: two evaluations' rates side by side, paired on seeds."""
import json
import os
import tempfile
import unittest

from aimppi.tools import worlds_table


def record(method, seed, done, collision=False, time=5.0):
    return {"scenario": "onramp-merge", "method": method, "run": seed - 1000, "seed": seed,
            "coop": 0.5, "metrics": {"task_done": done, "collision": collision,
                                     "deadlock": not done and not collision,
                                     "task_time": time if done else None}}


class WorldsTableTest(unittest.TestCase):
    def test_pairs_on_common_seeds(self):
        tmp = tempfile.mkdtemp()
        a, b = os.path.join(tmp, "a.jsonl"), os.path.join(tmp, "b.jsonl")
        with open(a, "w") as f:
            for s in range(1000, 1004):
                f.write(json.dumps(record("ours", s, True, time=4.0)) + "\n")
            f.write(json.dumps(dict(record("ours", 1004, True), error="x")) + "\n")
        with open(b, "w") as f:
            f.write(json.dumps(record("ours", 1000, True, time=6.0)) + "\n")
            f.write(json.dumps(record("ours", 1001, False, collision=True)) + "\n")
            f.write(json.dumps(record("ours", 1002, False)) + "\n")
            f.write(json.dumps(record("ours", 1004, True)) + "\n")  # its pair failed: left out
        rows = list(worlds_table.rows(worlds_table.load(a), worlds_table.load(b)))
        self.assertEqual(len(rows), 1)
        r = rows[0]
        self.assertEqual(r["runs"], 3)
        self.assertEqual(r["task"], (3, 1))
        self.assertEqual(r["only"], (2, 0))
        self.assertEqual(r["collision"], (0, 1))
        self.assertEqual(r["deadlock"], (0, 1))
        self.assertEqual(r["time"], (4.0, 6.0))
        lo, hi = worlds_table.wilson(1, 3)
        self.assertAlmostEqual(lo, 6.1, delta=0.1)
        self.assertAlmostEqual(hi, 79.2, delta=0.1)
        text = worlds_table.markdown(rows, ["own", "SUMO"])
        self.assertIn("| onramp-merge | ours | 3/3 [44, 100] | 1/3 [6, 79] | 2 / 0 |", text)


if __name__ == "__main__":
    unittest.main()
