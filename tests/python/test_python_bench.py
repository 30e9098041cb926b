# ctest-labels: slow
"""python/bench_step.py (the step(1) overhead measurement) runs and reports consistent figures
(one round; the figures themselves are for a person to read, python/README.md)."""
import json
import os
import subprocess
import sys
import unittest

from armlab_test_util import SOURCE


class BenchTest(unittest.TestCase):
    def test_bench_step_reports_the_step_overhead(self):
        p = subprocess.run([sys.executable, os.path.join(SOURCE, "python", "bench_step.py"), "1"],
                           capture_output=True, text=True, check=True)
        figures = json.loads(p.stdout.strip().splitlines()[-1])
        for k in ("cli_s", "batch_s", "loop_s", "call_us"):
            self.assertGreater(figures[k], 0.0, k)
        self.assertAlmostEqual(figures["loop_over_cli"], figures["loop_s"] / figures["cli_s"])
        self.assertAlmostEqual(figures["overhead_us"],
                               (figures["loop_s"] - figures["batch_s"]) / 8000 * 1e6)
        self.assertIn("step(1) overhead per call", p.stdout)


if __name__ == "__main__":
    unittest.main()
