# ctest-labels: slow
"""armlab.sweep is `armlab sweep`: the same points.csv, as arrays; bad input as ValueError."""
import csv
import math
import os
import signal
import threading
import unittest

import numpy as np

import armlab
from armlab_test_util import PAPER, cli, tmpdir

SET = {"duration_s": 0.3}
PARAMS = {"gains.ndo_c": [20, 60]}


class SweepTest(unittest.TestCase):
    def test_sweep_returns_the_points_armlab_sweep_writes(self):
        out = tmpdir(self, "sweep_cli")
        cli("sweep", "--scenario", PAPER, "--param", "gains.ndo_c=20,60", "--set", "duration_s=0.3",
            "--jobs", "2", "--out", out + "/study")
        with open(out + "/study/points.csv") as f:
            rows = list(csv.DictReader(f))
        kept = tmpdir(self, "sweep_py")
        points = armlab.sweep(armlab.Scenario.load(PAPER, set=SET), params=PARAMS, jobs=2,
                              out=kept + "/study")
        self.assertEqual(list(points), list(rows[0]))
        np.testing.assert_array_equal(points["point"], [0, 1])
        np.testing.assert_array_equal(points["gains.ndo_c"], [20.0, 60.0])
        self.assertEqual(list(points["status"]), ["finished", "finished"])
        for name in rows[0]:
            if name in ("status", "gains.ndo_c", "point", "seed"):
                continue
            for i, row in enumerate(rows):
                self.assertEqual(points[name][i], float(row[name]), name)
        self.assertNotEqual(points["mse_x"][0], points["mse_x"][1])
        # The study folder is kept (out=): resume=True finds every point complete.
        self.assertTrue(os.path.exists(kept + "/study/point_0001/metrics.json"))
        again = armlab.sweep(armlab.Scenario.load(PAPER, set=SET), params=PARAMS,
                             out=kept + "/study", resume=True)
        np.testing.assert_array_equal(again["mse_x"], points["mse_x"])

    def test_sweep_with_samples_draws_the_same_points_as_the_command_line(self):
        out = tmpdir(self, "sweep_mc")
        cli("sweep", "--scenario", PAPER, "--sample", "model_uncertainty=uniform:0:0.5",
            "--samples", "2", "--seed", "3", "--set", "duration_s=0.2", "--out", out + "/s")
        with open(out + "/s/points.csv") as f:
            rows = list(csv.DictReader(f))
        p = armlab.sweep(armlab.Scenario.load(PAPER, set={"duration_s": 0.2}),
                         sample={"model_uncertainty": "uniform:0:0.5"}, samples=2, seed=3)
        self.assertEqual([float(r["model_uncertainty"]) for r in rows],
                         list(p["model_uncertainty"]))
        self.assertEqual([float(r["rms_error"]) for r in rows], list(p["rms_error"]))
        self.assertTrue(all(math.isfinite(x) for x in p["rms_error"]))

    def test_sigint_during_sweep_raises_keyboard_interrupt_and_resume_finishes_it(self):
        out = tmpdir(self, "sweep_int") + "/study"
        scenario = armlab.Scenario.load(PAPER)
        params = {"gains.ndo_c": [10, 20, 30, 40, 50, 60, 70, 80]}  # 0.1-0.3 s a point
        timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
        timer.start()
        try:
            with self.assertRaises(KeyboardInterrupt):
                armlab.sweep(scenario, params=params, jobs=1, out=out)
        finally:
            timer.cancel()
        done = [p for p in sorted(os.listdir(out))
                if os.path.exists(os.path.join(out, p, "metrics.json"))]
        self.assertLess(len(done), 8)
        points = armlab.sweep(scenario, params=params, jobs=2, out=out, resume=True)
        self.assertEqual(list(points["status"]), ["finished"] * 8)
        self.assertTrue(all(math.isfinite(x) for x in points["rms_error"]))

    def test_sweep_bad_param_raises_value_error_with_armlab_message(self):
        with self.assertRaises(ValueError) as e:
            armlab.sweep(armlab.Scenario.load(PAPER, set=SET), params={"gains.no_such": [1, 2]})
        self.assertIn("no_such", str(e.exception))


if __name__ == "__main__":
    unittest.main()
