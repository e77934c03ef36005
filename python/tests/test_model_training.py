"""Training smoke: vocabulary + a few iterations on a tiny generated dataset."""
import io
import os
import tempfile
import unittest
from contextlib import redirect_stderr, redirect_stdout

try:
    import torch
except ImportError:  # Debian's python3-torch is not installed
    raise unittest.SkipTest("python3-torch not available")

from aimppi.model import synthetic, train

torch.set_num_threads(1)


class TrainingSmokeTest(unittest.TestCase):
    def test_vocab_then_fit(self):
        tmp = tempfile.mkdtemp()
        root = os.path.join(tmp, "data")
        synthetic.write_dataset(root, 20)
        vocab = os.path.join(tmp, "vocab.npz")
        ckpt = os.path.join(tmp, "ckpt.pt")
        out, err = io.StringIO(), io.StringIO()
        with redirect_stdout(out), redirect_stderr(err):
            train.main(["vocab", "--data", root, "--size", "40", "--out", vocab])
            train.main(["fit", "--data", root, "--vocab", vocab, "--out", ckpt, "--iters", "12",
                        "--val-every", "6", "--batch-nodes", "512", "--lr", "3e-3"])
        self.assertIn("val @12", err.getvalue())
        model, ck = train.load_checkpoint(ckpt)
        hist = ck["training"]["history"]
        self.assertEqual([h["iteration"] for h in hist], [6, 12])
        self.assertLess(hist[-1]["nll"], 3.7)  # ln(40) = 3.69: better than uniform
        self.assertEqual(model.arch["vocab"], len(ck["state_dict"]["vocab.poses"]))


if __name__ == "__main__":
    unittest.main()
