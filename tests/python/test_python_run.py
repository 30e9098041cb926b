# ctest-labels: slow
"""armlab.run against `armlab run`: the same metrics (every digit), the same log, the same
messages."""
import json
import os
import unittest

import numpy as np

import armlab
from armlab_test_util import PAPER, TIMING, assert_equal_to_10_digits, cli, cli_run, read_csv, tmpdir


class RunTest(unittest.TestCase):
    def check_metrics(self, run, cli_metrics):
        # metrics.json's "log" block describes armlab run's log file; Run.log is in memory.
        self.assertEqual(cli_metrics.pop("log")["rows"], run.ticks)
        self.assertEqual(set(run.metrics), set(cli_metrics))
        for k, v in cli_metrics.items():
            if k in TIMING or k == "units":
                continue
            self.assertEqual(run.metrics[k], v, k)
            self.assertEqual(repr(run.metrics[k]), repr(v), k)  # every digit print() shows

    def test_run_metrics_equal_armlab_run_metrics_json_to_every_digit(self):
        out = tmpdir(self, "run_paper")
        cli_metrics = cli_run(out)
        r = armlab.run(armlab.Scenario.load(PAPER))
        self.check_metrics(r, cli_metrics)
        self.assertEqual(r.status, "finished")
        self.assertEqual(r.ticks, 8000)
        self.assertGreater(r.metrics["cpu_time"], 0.0)
        # The one-liner prints the same text as metrics.json holds.
        self.assertEqual(str(r.metrics["rms_x"]), str(cli_metrics["rms_x"]))
        header, rows = read_csv(os.path.join(out, "log.csv"))
        self.assertEqual(list(r.log), header)
        for c, name in enumerate(header):
            self.assertEqual(r.log[name].shape, (8000,), name)
            assert_equal_to_10_digits(self, r.log[name], rows[:, c], name)

    def test_run_controller_and_gains_equal_armlab_run_controller_and_set(self):
        out = tmpdir(self, "run_smc")
        cli_metrics = cli_run(out, "--controller", "smc_ndo", "--set", "gains.lambda=25",
                              "--set", "duration_s=1")
        r = armlab.run(armlab.Scenario.load(PAPER, set={"duration_s": 1}), controller="smc_ndo",
                       gains={"lambda": 25})
        self.assertEqual(r.controller, "smc_ndo")
        self.check_metrics(r, cli_metrics)
        base = armlab.run(armlab.Scenario.load(PAPER, set={"duration_s": 1}),
                          controller="smc_ndo")
        self.assertNotEqual(base.metrics["mse_x"], r.metrics["mse_x"])

    def test_run_bad_input_raises_value_error_with_the_command_line_message(self):
        p = cli("run", "--scenario", PAPER, "--out", tmpdir(self, "run_bad"), "--set",
                "gains.lambda=-5", check=False)
        self.assertEqual(p.returncode, 2)
        with self.assertRaises(ValueError) as e:
            armlab.run(armlab.Scenario.load(PAPER), gains={"lambda": -5})
        self.assertEqual("armlab: " + str(e.exception), p.stderr.strip())
        self.assertIn("gains.lambda", str(e.exception))

    def test_session_stepped_8000_ticks_equals_armlab_run_log_csv(self):
        out = tmpdir(self, "run_session")
        cli_run(out)
        s = armlab.Session(armlab.Scenario.load(PAPER))
        ticks = 0
        while s.step(1):
            ticks += 1
        self.assertEqual(ticks, 8000)
        header, rows = read_csv(os.path.join(out, "log.csv"))
        log = s.record()
        self.assertEqual(list(log), header)
        for c, name in enumerate(header):
            assert_equal_to_10_digits(self, log[name], rows[:, c], name)

    def test_run_log_columns_are_contiguous_float64_views(self):
        r = armlab.run(armlab.Scenario.load(PAPER, set={"duration_s": 0.05}))
        t = r.log["time"]
        self.assertEqual(t.dtype, np.float64)
        self.assertTrue(t.flags["C_CONTIGUOUS"])
        np.testing.assert_allclose(t, np.arange(50) * 0.001, rtol=0, atol=1e-15)


if __name__ == "__main__":
    unittest.main()
