# ctest-labels: slow
"""The GIL is released while a session steps: two sessions in two Python threads take well
under twice one session's wall time. That needs two free cores: each attempt also times two
threads hashing (hashlib releases the GIL and touches no new memory) against one, and the
test is skipped (exit 77, ctest "Skipped") when even those do not run side by side (a busy
shared machine)."""
import hashlib
import os
import sys
import threading
import time
import unittest

import armlab
from armlab_test_util import PAPER

TICKS = 3000


def timed(work):
    t0 = time.perf_counter()
    work()
    return time.perf_counter() - t0


def in_threads(sessions):
    threads = [threading.Thread(target=s.step, args=(TICKS,)) for s in sessions]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


DATA = bytes(range(256)) * (1 << 16)  # 16 MiB


def hash_in_threads(n):
    threads = [threading.Thread(target=lambda: hashlib.sha256(DATA).digest()) for _ in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


def hash_ratio():
    """Two hashing threads against one (best of three each): ~1 with two free cores."""
    two = min(timed(lambda: hash_in_threads(2)) for _ in range(3))
    one = min(timed(lambda: hash_in_threads(1)) for _ in range(3))
    return two / one


class ThreadsTest(unittest.TestCase):
    def test_two_sessions_in_two_threads_take_well_under_twice_one(self):
        if (os.cpu_count() or 1) < 2:
            self.skipTest("one core")
        scenario = armlab.Scenario.load(PAPER, set={"duration_s": TICKS / 1000})
        sessions = lambda n: [armlab.Session(scenario) for _ in range(n)]
        # An attempt counts when two cores were free before and after it (hashing ratio < 1.3
        # both times); it passes with the sessions' ratio < 1.5. Pass on one counted attempt
        # that passes, fail on two that fail, skip when none counts.
        passed, failed, seen = 0, 0, []
        for _ in range(6):
            before = hash_ratio()
            one = sessions(1)[0]
            t_one = timed(lambda: one.step(TICKS))
            two = sessions(2)
            t_threads = timed(lambda: in_threads(two))
            self.assertEqual([s.tick for s in two], [TICKS, TICKS])
            after = hash_ratio()
            ratio = t_threads / t_one
            seen.append(f"{ratio:.2f}x (hashing {before:.2f}x / {after:.2f}x)")
            print(f"one session {t_one:.3f} s; two in two threads {seen[-1]}")
            if max(before, after) < 1.3:
                if ratio < 1.5:
                    passed += 1
                    break
                failed += 1
                if failed == 2:
                    break
        if passed:
            return
        if failed:
            self.fail("two sessions in two threads, with two free cores: " + ", ".join(seen))
        self.skipTest("no two free cores in 6 attempts: " + ", ".join(seen))

    def test_gil_is_released_while_a_session_steps(self):
        # Deterministic, whatever the machine's load: with a switch interval of 1000 s a thread
        # keeps the GIL until it releases it itself. The main thread starts a worker stepping
        # 3000 ticks in one call, then spins in Python for 0.2 s: it can only run if the worker
        # released the GIL inside step(), and the worker, done with its first batch, then waits
        # for the GIL: it is parked between two batches (a multiple of 200 ticks), not done.
        s = armlab.Session(armlab.Scenario.load(PAPER, set={"duration_s": TICKS / 1000}))
        old = sys.getswitchinterval()
        sys.setswitchinterval(1000.0)
        try:
            worker = threading.Thread(target=s.step, args=(TICKS,))
            worker.start()
            t0 = time.perf_counter()
            spins = 0
            while time.perf_counter() - t0 < 0.2:
                spins += 1
            parked = s.tick
        finally:
            sys.setswitchinterval(old)
        worker.join()
        self.assertGreater(spins, 0)
        self.assertGreater(parked, 0)
        self.assertLess(parked, TICKS)
        self.assertEqual(parked % 200, 0)
        self.assertEqual(s.tick, TICKS)

    def test_one_session_in_two_threads_is_refused_not_raced(self):
        s = armlab.Session(armlab.Scenario.load(PAPER, set={"duration_s": 10,
                                                            "trajectory.rise_m_s": 0}))
        worker = threading.Thread(target=s.step, args=(10000,))
        worker.start()
        deadline = time.monotonic() + 30
        while s.tick == 0 and time.monotonic() < deadline:
            time.sleep(0.001)
        busy = s.tick < 10000
        if busy:
            with self.assertRaises(RuntimeError) as e:
                s.step(1)
            self.assertIn("in use by another thread", str(e.exception))
        worker.join()
        self.assertTrue(busy, "the worker finished before the second call")
        self.assertEqual(s.tick, 10000)


if __name__ == "__main__":
    unittest.main()
