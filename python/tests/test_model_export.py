"""Model file: safetensors layout, metadata, round-trip, refusal of mismatches; fixtures."""
import json
import os
import struct
import tempfile
import unittest

import numpy as np

try:
    import torch
except ImportError:  # Debian's python3-torch is not installed
    raise unittest.SkipTest("python3-torch not available")

from aimppi.model import data, export, synthetic, tokens
from aimppi.model.model import Garpm, make_arch

torch.set_num_threads(1)


class ExportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp()
        cls.files = synthetic.write_dataset(os.path.join(cls.tmp, "d"), 10)
        eps = [data.load_episode(f) for f in cls.files[:3]]
        vocab, cls.tol, _ = tokens.build_vocabulary(data.all_segments(eps), 32, seed=0)
        torch.manual_seed(1)
        cls.model = Garpm(make_arch(), vocab).eval()
        cls.path = os.path.join(cls.tmp, "m.safetensors")
        export.export_model(cls.model, cls.path, cls.tol, {"iterations": 0})

    def test_layout(self):
        with open(self.path, "rb") as f:
            raw = f.read()
        (n,) = struct.unpack("<Q", raw[:8])
        self.assertEqual(n % 8, 0)
        header = json.loads(raw[8:8 + n])
        meta = header.pop("__metadata__")
        self.assertEqual(meta["format"], "aimppi-garpm")
        self.assertEqual(meta["format_version"], "1")
        self.assertEqual(json.loads(meta["arch"])["vocab"], 32)
        self.assertEqual(header["vocab.poses"]["shape"], [32, 5, 3])
        end = max(h["data_offsets"][1] for h in header.values())
        self.assertEqual(len(raw), 8 + n + end)
        self.assertTrue(all(h["dtype"] == "F32" for h in header.values()))
        self.assertEqual(set(header), set(self.model.state_dict()))

    def test_round_trip_same_logits(self):
        back, meta = export.load_model(self.path)
        for k, v in self.model.state_dict().items():
            np.testing.assert_array_equal(back.state_dict()[k].numpy(), v.numpy())
        self.assertAlmostEqual(float(meta["vocab_tolerance"]), self.tol)

    def test_refuses_wrong_shape(self):
        t, meta = export.read_safetensors(self.path)
        t = dict(t)
        t["head.bias"] = np.zeros(7, np.float32)
        bad = os.path.join(self.tmp, "bad.safetensors")
        export.write_safetensors(bad, t, meta)
        with self.assertRaisesRegex(ValueError, "head.bias"):
            export.load_model(bad)

    def test_fixture_written_and_self_consistent(self):
        back, _ = export.load_model(self.path)
        p = export.write_fixtures(back, self.path, self.files, os.path.join(self.tmp, "fx"),
                                  agents=3, steps=4, rollouts=2)
        with open(p) as f:
            fx = json.load(f)
        g = fx["expected"]["greedy"]
        self.assertEqual(np.array(g["logits"]).shape, (3, 4, 32))
        self.assertEqual(np.array(fx["expected"]["sampled"]["tokens"]).shape, (2, 3, 4))
        # Greedy non-ego tokens are the argmax of the stored logits.
        np.testing.assert_array_equal(np.array(g["tokens"])[1:], np.array(g["logits"])[1:].argmax(-1))
        self.assertLess(os.path.getsize(p), 400_000)


if __name__ == "__main__":
    unittest.main()
