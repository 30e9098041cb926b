# ctest-labels: slow
"""Ctrl+C (SIGINT) during a long step or run: KeyboardInterrupt within a batch of ticks, and
the session goes on from where it stopped."""
import os
import signal
import threading
import time
import unittest

import numpy as np

import armlab
from armlab_test_util import PAPER

# 30 s on the paper's circle without its rise (the spiral leaves the arm's reach after ~9 s).
LONG = {"duration_s": 30, "trajectory.rise_m_s": 0}


def sigint_after(seconds):
    timer = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


class InterruptTest(unittest.TestCase):
    def test_sigint_during_step_raises_keyboard_interrupt_and_session_goes_on(self):
        s = armlab.Session(armlab.Scenario.load(PAPER, set=LONG))
        timer = sigint_after(0.3)
        t0 = time.perf_counter()
        with self.assertRaises(KeyboardInterrupt):
            s.step(30000)  # ~0.4 s a 1000 ticks here: far longer than 0.3 s
        elapsed = time.perf_counter() - t0
        timer.join()
        stopped = s.tick
        self.assertGreater(stopped, 0)
        self.assertLess(stopped, 30000)
        self.assertLess(elapsed, 5.0)
        self.assertEqual(s.status, "running")
        self.assertEqual(s.step(10), 10)
        self.assertEqual(s.tick, stopped + 10)
        log = s.record()
        self.assertEqual(len(log["time"]), stopped + 10)
        np.testing.assert_allclose(np.diff(log["time"]), 0.001, rtol=1e-9)

    def test_sigint_during_run_raises_keyboard_interrupt(self):
        scenario = armlab.Scenario.load(PAPER, set=LONG)
        timer = sigint_after(0.3)
        t0 = time.perf_counter()
        with self.assertRaises(KeyboardInterrupt):
            armlab.run(scenario)
        timer.join()
        self.assertLess(time.perf_counter() - t0, 5.0)
        # The module is usable afterwards.
        r = armlab.run(armlab.Scenario.load(PAPER, set={"duration_s": 0.01}))
        self.assertEqual(r.ticks, 10)


if __name__ == "__main__":
    unittest.main()
