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

from aimppi.model import export, synthetic, train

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

        # Fine-tuning a model file (--init): its weights are the start, its
        # vocabulary and architecture are kept, and more iterations lower
        # the validation loss from where the file left it.
        model_file = os.path.join(tmp, "m.safetensors")
        export.export_model(model, model_file, ck["tolerance"], {})
        tuned = os.path.join(tmp, "tuned.pt")
        with redirect_stdout(out), redirect_stderr(err):
            train.main(["fit", "--data", root, "--init", model_file, "--out", tuned, "--iters",
                        "12", "--val-every", "6", "--batch-nodes", "512", "--lr", "3e-3"])
        model2, ck2 = train.load_checkpoint(tuned)
        self.assertEqual(model2.arch, model.arch)
        self.assertTrue(torch.equal(ck2["state_dict"]["vocab.poses"],
                                    ck["state_dict"]["vocab.poses"]))
        self.assertEqual(ck2["tolerance"], ck["tolerance"])
        self.assertLess(ck2["training"]["history"][-1]["nll"], hist[-1]["nll"])


if __name__ == "__main__":
    unittest.main()
