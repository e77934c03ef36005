"""The PyTorch reference's options against the C++ option table.

`aimppi options --json` prints every field of the planner's options with its
effective default (include/aimppi/option_fields.hpp). The reference
(python/aimppi/reference) repeats the defaults of what method "ours" uses in
its Options and VehicleParams dataclasses; this test keeps the two equal, and
the token grid (STEPS_PER_TOKEN) with the C++ one. Skipped without AIMPPI_EXE.
"""
import dataclasses
import json
import os
import subprocess
import unittest

from aimppi.model import tokens
from aimppi.reference.cycle import Options
from aimppi.reference.scene import VehicleParams

EXE = os.environ.get("AIMPPI_EXE", "")
# Reference names that differ from the C++ member's.
RENAMED = {"pred_temperature": "prediction.temperature", "temperature": "mppi.temperature"}
GROUPS = ("mppi", "cost", "prediction", "risk")


def cpp_table():
    out = subprocess.run([EXE, "options", "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


@unittest.skipUnless(EXE and os.path.exists(EXE), "AIMPPI_EXE (the aimppi program) not built")
class ReferenceOptions(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.table = cpp_table()
        cls.defaults = {f["name"]: f["default"] for f in cls.table["fields"]}

    def cpp_name(self, field):
        if field in RENAMED:
            return RENAMED[field]
        names = [g + "." + field for g in GROUPS if g + "." + field in self.defaults]
        self.assertEqual(len(names), 1, "%s: no single C++ field (%s)" % (field, names))
        return names[0]

    def test_options_defaults_equal_the_table(self):
        for f in dataclasses.fields(Options):
            name = self.cpp_name(f.name)
            self.assertEqual(f.default, self.defaults[name], "%s (C++ %s)" % (f.name, name))

    def test_vehicle_defaults_equal_the_table(self):
        for f in dataclasses.fields(VehicleParams):
            self.assertEqual(f.default, self.defaults["vehicle." + f.name], f.name)

    def test_every_reference_default_is_within_the_bounds(self):
        rows = {f["name"]: f for f in self.table["fields"]}
        for f in dataclasses.fields(Options):
            row = rows[self.cpp_name(f.name)]
            if row.get("min") is not None:
                op = (lambda a, b: a > b) if row["min_open"] else (lambda a, b: a >= b)
                self.assertTrue(op(f.default, row["min"]), f.name)
            if row.get("max") is not None:
                op = (lambda a, b: a < b) if row["max_open"] else (lambda a, b: a <= b)
                self.assertTrue(op(f.default, row["max"]), f.name)

    def test_token_grid(self):
        grid = self.table["time_grid"]
        self.assertEqual(tokens.STEPS_PER_TOKEN, grid["steps_per_token"])
        self.assertAlmostEqual(Options().dt, grid["dt"])


if __name__ == "__main__":
    unittest.main()
