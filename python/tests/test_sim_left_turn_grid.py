"""Smoke test of aimppi/tools/left_turn_grid.py: the first two runs of the
grid against the aimppi program (AIMPPI_EXE; skipped when unset)."""
import os
import re
import subprocess
import sys
import unittest

EXE = os.environ.get("AIMPPI_EXE", "")


@unittest.skipUnless(EXE and os.path.isfile(EXE), "AIMPPI_EXE is not set to the aimppi program")
class LeftTurnGridSmoke(unittest.TestCase):
    def grid(self, *args):
        """The first two runs of the grid: its three output lines."""
        out = subprocess.run([sys.executable, "-m", "aimppi.tools.left_turn_grid", "--exe", EXE, *args, "--limit", "2",
                              "--threads", "1"], capture_output=True, text=True, timeout=300)
        self.assertEqual(out.returncode, 0, out.stderr)
        lines = out.stdout.strip().splitlines()
        self.assertEqual(len(lines), 3)
        return lines

    def test_two_runs(self):
        lines = self.grid()
        for line, c in zip(lines[:2], ("0", "1")):
            m = re.match(r"brake 2.0  approach 12 m v0 2 off -1.0 s c (\d): collision ([01]) "
                         r"time +(\S+) s ego min ([\d.]+) m/s stopped ([\d.]+) s car min ([\d.]+)",
                         line)
            self.assertIsNotNone(m, line)
            self.assertEqual(m.group(1), c)
            self.assertLessEqual(float(m.group(6)), 9.0)
        self.assertRegex(lines[2], r"^\d+ collisions in 2 runs$")

    def test_waiting_two_runs(self):
        lines = self.grid("--waiting")
        for line, c in zip(lines[:2], ("0", "1")):
            m = re.match(r"seed 1 c (\d): collision ([01]) time +(\S+) s car crosses ([\d.]+) s "
                         r"ego min near it ([\d.]+) m/s car min ([\d.]+) m/s ego first ([01])$",
                         line)
            self.assertIsNotNone(m, line)
            self.assertEqual(m.group(1), c)
            self.assertGreater(float(m.group(4)), 0.0)
        self.assertRegex(lines[2], r"^c = 0: stopped as the car crossed in [01] of 1; "
                                   r"c = 1: turned first in [01] of 1; [0-2] collisions$")


if __name__ == "__main__":
    unittest.main()
