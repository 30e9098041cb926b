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


    def test_session_restore_and_step_reproduces_the_same_record(self):
        # state() at 1.9 s, 0.5 s across the 10 N step at 2 s, restore(), the same 0.5 s again:
        # the record and the metrics are the same, bit for bit; a fresh session restored from
        # the same bytes continues with the same rows.
        s = armlab.Session(short(2.6, **{"disturbances.q_noise_rad": 1e-6}))
        s.step(1900)
        state = s.state()
        self.assertIsInstance(state, bytes)
        s.step(500)
        first, metrics = s.record(), s.metrics
        s.restore(state)
        self.assertEqual((s.tick, len(s.record()["time"])), (1900, 1900))
        s.step(500)
        again = s.record()
        self.assertEqual(list(again), list(first))
        for name in first:
            np.testing.assert_array_equal(again[name], first[name], err_msg=name)
        for k, v in metrics.items():
            if k not in TIMING:
                self.assertEqual(s.metrics[k], v, k)
        other = armlab.Session(short(2.6, **{"disturbances.q_noise_rad": 1e-6}))
        other.restore(state)
        other.step(500)
        np.testing.assert_array_equal(other.record()["tau_2_Nm"], first["tau_2_Nm"][1900:])
        with self.assertRaises(ValueError) as e:
            armlab.Session(short(2.6), controller="ctc").restore(state)
        self.assertIn("controller rbf_ndo", str(e.exception))
        with self.assertRaises(ValueError):
            s.restore(state[:-10])


if __name__ == "__main__":
    unittest.main()
