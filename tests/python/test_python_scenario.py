# ctest-labels: unit
"""armlab.Scenario.load: the command line's scenario reader and its messages."""
import json
import os
import unittest

import armlab
from armlab_test_util import PAPER, tmpdir


class ScenarioTest(unittest.TestCase):
    def test_scenario_load_reads_the_paper_scenario(self):
        s = armlab.Scenario.load(PAPER)
        with open(PAPER) as f:
            text = json.load(f)
        self.assertEqual(s.name, text["name"])
        self.assertEqual(s.duration_s, text.get("duration_s", 8.0))
        self.assertEqual(s.controller, "rbf_ndo")
        self.assertEqual(s.control_hz, 1000.0)
        self.assertTrue(os.path.isabs(s.urdf) and os.path.exists(s.urdf), s.urdf)
        self.assertEqual(s.overrides, [])

    def test_scenario_load_applies_overrides_as_json_values(self):
        s = armlab.Scenario.load(PAPER, set={"duration_s": 0.25, "controller.name": "smc_ndo",
                                             "gains.lambda": 20})
        self.assertEqual(s.duration_s, 0.25)
        self.assertEqual(s.controller, "smc_ndo")
        self.assertEqual(s.overrides,
                         ["duration_s=0.25", 'controller.name="smc_ndo"', "gains.lambda=20"])
        t = s.with_set({"duration_s": 0.5})
        self.assertEqual((t.duration_s, s.duration_s), (0.5, 0.25))

    def test_scenario_bad_field_raises_value_error_naming_file_and_field(self):
        d = tmpdir(self, "bad_scenario")
        path = os.path.join(d, "bad.json")
        with open(path, "w") as f:
            json.dump({"duration_s": -1}, f)
        with self.assertRaises(ValueError) as e:
            armlab.Scenario.load(path)
        self.assertIn(path, str(e.exception))
        self.assertIn("duration_s", str(e.exception))
        with self.assertRaises(ValueError) as e:
            armlab.Scenario.load(PAPER, set={"disturbances.friction.coulombb_Nm": 1})
        self.assertIn("coulombb_Nm", str(e.exception))
        with self.assertRaises(ValueError):
            armlab.Scenario.load(os.path.join(d, "missing.json"))

    def test_scenario_unknown_gain_raises_value_error_naming_it(self):
        with self.assertRaises(ValueError) as e:
            armlab.Session(armlab.Scenario.load(PAPER, set={"duration_s": 0.01}),
                           gains={"lambdaa": 3})
        self.assertIn("lambdaa", str(e.exception))


if __name__ == "__main__":
    unittest.main()
