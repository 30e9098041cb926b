# ctest-labels: unit
"""armlab.Session: stepping, gains, disturbances and the record, in-process."""
import unittest

import numpy as np

import armlab
from armlab_test_util import PAPER, TIMING


def short(duration=0.2, **kw):
    return armlab.Scenario.load(PAPER, set={"duration_s": duration, **kw})


class SessionTest(unittest.TestCase):
    def test_session_stepped_tick_by_tick_equals_run_log_and_metrics(self):
        # 8000 step(1) calls: the log and metrics of armlab.run (itself equal to `armlab run`,
        # test_python_run), bit for bit.
        scenario = armlab.Scenario.load(PAPER)
        s = armlab.Session(scenario)
        for _ in range(8000):
            s.step(1)
        self.assertEqual((s.tick, s.status), (8000, "finished"))
        self.assertEqual(s.step(5), 0)  # the scenario is over
        r = armlab.run(scenario)
        log = s.record()
        self.assertEqual(list(log), list(r.log))
        for name in r.log:
            np.testing.assert_array_equal(log[name], r.log[name], err_msg=name)
        for k, v in r.metrics.items():
            if k not in TIMING:
                self.assertEqual(s.metrics[k], v, k)

    def test_session_step_returns_ticks_and_advances_time(self):
        s = armlab.Session(short(0.05))
        self.assertEqual((s.t, s.tick, s.status), (0.0, 0, "running"))
        self.assertEqual(s.step(), 1)
        self.assertEqual(s.step(19), 19)
        self.assertAlmostEqual(s.t, 0.020, places=12)
        self.assertEqual(len(s.record()["time"]), 20)
        self.assertEqual(s.step(1000), 30)  # up to duration_s
        self.assertEqual(s.status, "finished")
        with self.assertRaises(ValueError):
            s.step(-1)
        s.reset()
        self.assertEqual((s.tick, len(s.record()["time"])), (0, 0))

    def test_session_set_gain_changes_the_gain_and_checks_it(self):
        s = armlab.Session(short())
        g = s.gains()
        self.assertIn("lambda", g)
        s.set_gain("lambda", g["lambda"] * 2)
        self.assertEqual(s.gains()["lambda"], g["lambda"] * 2)
        with self.assertRaises(ValueError) as e:
            s.set_gain("no_such_gain", 1.0)
        self.assertIn("no_such_gain", str(e.exception))
        with self.assertRaises(ValueError):
            s.set_gain("lambda", -1.0)
        self.assertEqual(s.gains()["lambda"], g["lambda"] * 2)

    def test_session_gains_equal_run_with_those_gains(self):
        a = armlab.Session(short(0.1))
        a.set_gain("lambda", 25.0)
        a.step(100)
        r = armlab.run(short(0.1), gains={"lambda": 25.0})
        np.testing.assert_array_equal(a.record()["e_x_m"], r.log["e_x_m"])

    def test_session_set_disturbance_reaches_the_plant(self):
        s = armlab.Session(short(0.1))
        s.set_disturbance("coulomb_Nm", 0.0)
        s.set_disturbance("viscous_Nms", 0.0)
        self.assertEqual(s.disturbances()["coulomb_Nm"], 0.0)
        s.step(100)
        base = armlab.Session(short(0.1))
        base.step(100)
        # The paper scenario's friction is gone from the plant's rho.
        self.assertGreater(np.abs(base.record()["rho_1_Nm"]).max(), 0.0)
        self.assertFalse(np.array_equal(s.record()["rho_1_Nm"], base.record()["rho_1_Nm"]))
        with self.assertRaises(ValueError) as e:
            s.set_disturbance("friction", 1.0)
        self.assertIn("coulomb_Nm", str(e.exception))

    def test_session_record_has_the_csv_columns_in_order(self):
        s = armlab.Session(short(0.01))
        s.step(10)
        rec = s.record()
        self.assertEqual(list(rec)[:3], ["time", "q_d_1_rad", "q_d_2_rad"])
        self.assertEqual(len(rec), 116)  # the 6-joint arm's log.csv
        self.assertTrue(all(v.shape == (10,) for v in rec.values()))


if __name__ == "__main__":
    unittest.main()
