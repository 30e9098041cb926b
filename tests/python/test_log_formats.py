# ctest-labels: slow
"""`armlab run --log-format h5|mat` read by the real clients (h5py, scipy.io.loadmat): every
column equal to log.csv's to its 10 significant digits, with units and the run's attributes."""
import json
import os
import signal
import subprocess
import time
import unittest

import h5py
import numpy as np
import scipy.io

from armlab_test_util import EXE, PAPER, TIMING, assert_equal_to_10_digits, cli, cli_run, read_csv, tmpdir


class LogFormatsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        d = tmpdir(cls, "log_formats")
        cls.dirs = {f: os.path.join(d, f) for f in ("csv", "h5", "mat")}
        cls.metrics = {f: cli_run(cls.dirs[f], "--log-format", f, "--set", "gains.lambda=30")
                       for f in cls.dirs}
        cls.header, cls.rows = read_csv(os.path.join(cls.dirs["csv"], "log.csv"))

    def test_h5_log_equals_csv_to_10_digits_with_units_and_attributes(self):
        path = os.path.join(self.dirs["h5"], "log.h5")
        self.assertFalse(os.path.exists(os.path.join(self.dirs["h5"], "log.csv")))
        with h5py.File(path, "r") as f:
            seen = []
            for name, ds in f.items():
                if not isinstance(ds, h5py.Dataset):
                    continue
                columns = list(ds.attrs["columns"])
                data = ds[()].reshape(ds.shape[0], -1)
                self.assertEqual(ds.dtype, np.float64)
                self.assertIsNotNone(ds.chunks, name)
                self.assertEqual(ds.compression, "gzip", name)
                self.assertTrue(ds.shuffle, name)
                for k, col in enumerate(columns):
                    c = self.header.index(col)
                    assert_equal_to_10_digits(self, data[:, k], self.rows[:, c], f"{name}/{col}")
                seen += columns
            self.assertEqual(sorted(seen), sorted(self.header))
            self.assertEqual(f["q"].shape, (8000, 6))
            self.assertEqual(f["time"].shape, (8000,))
            self.assertEqual(f["q"].attrs["units"], "rad")
            self.assertEqual(f["tau"].attrs["units"], "N m")
            self.assertEqual(list(f["p"].attrs["columns"]), ["x_m", "y_m", "z_m"])
            self.assertEqual(f.attrs["scenario"], "paper_spiral")
            self.assertEqual(f.attrs["controller"], "rbf_ndo")
            self.assertEqual(json.loads(f.attrs["overrides"]), ["gains.lambda=30"])
            with open(PAPER) as src:
                self.assertEqual(f.attrs["scenario_json"], src.read())
            self.assertEqual(f["gains"].attrs["lambda"], 30.0)
        size_h5 = os.path.getsize(path)
        size_csv = os.path.getsize(os.path.join(self.dirs["csv"], "log.csv"))
        print(f"log.h5 {size_h5} bytes, log.csv {size_csv} bytes: {size_h5 / size_csv:.3f}")
        self.assertLess(size_h5, size_csv)

    def test_mat_log_equals_csv_to_10_digits_with_units(self):
        path = os.path.join(self.dirs["mat"], "log.mat")
        m = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
        log, units, info, gains = m["log"], m["units"], m["info"], m["gains"]
        self.assertEqual(list(log._fieldnames), self.header)
        for c, name in enumerate(self.header):
            assert_equal_to_10_digits(self, getattr(log, name), self.rows[:, c], name)
        self.assertEqual(units.q_1_rad, "rad")
        self.assertEqual(units.tau_1_Nm, "N m")
        self.assertEqual(info.scenario, "paper_spiral")
        self.assertEqual(info.controller, "rbf_ndo")
        self.assertEqual(gains.__dict__["lambda"], 30.0)
        print(f"log.mat {os.path.getsize(path)} bytes")

    def test_log_formats_do_not_change_the_run(self):
        for f in ("h5", "mat"):
            for k, v in self.metrics["csv"].items():
                if k not in TIMING and k != "log":  # the log block names its file
                    self.assertEqual(self.metrics[f][k], v, k)
            self.assertEqual(self.metrics[f]["log"]["file"], "log." + f)
            self.assertEqual(self.metrics[f]["log"]["rows"], 8000)


class InterruptedLogFormatsTest(unittest.TestCase):
    """A run stopped by SIGINT: its streamed log.h5 / log.mat hold the rows so far, as many as
    metrics.json's "log" block says, whole, and say "interrupted" in their attributes."""

    def interrupted(self, fmt):
        out = os.path.join(tmpdir(self, "log_int_" + fmt), "run")
        wave = os.path.join(os.path.dirname(PAPER), "real_arm_wave.json")
        p = subprocess.Popen([EXE, "run", "--scenario", wave, "--set", "duration_s=120",
                              "--log-format", fmt, "--no-plots", "--quiet", "--out", out],
                             stderr=subprocess.PIPE, text=True)
        time.sleep(1.5)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        self.assertEqual(p.returncode, 1, err)
        with open(os.path.join(out, "metrics.json")) as f:
            m = json.load(f)
        self.assertEqual(m["status"], "interrupted")
        self.assertFalse(m["log"]["complete"])
        self.assertEqual(m["log"]["file"], "log." + fmt)
        rows = m["log"]["rows"]
        self.assertGreater(rows, 0)
        self.assertLess(rows, 120000)
        return out, rows

    def test_interrupted_h5_log_holds_the_rows_so_far_marked_interrupted(self):
        out, rows = self.interrupted("h5")
        with h5py.File(os.path.join(out, "log.h5"), "r") as f:
            self.assertEqual(f.attrs["status"], "interrupted")
            self.assertEqual(f["time"].shape, (rows,))
            self.assertEqual(f["q"].shape, (rows, 7))
            t = f["time"][()]
            np.testing.assert_allclose(np.diff(t), 0.001, rtol=0, atol=1e-9)

    def test_interrupted_mat_log_holds_the_rows_so_far_marked_interrupted(self):
        out, rows = self.interrupted("mat")
        self.assertEqual([n for n in os.listdir(out) if n.endswith(".tmp")], [])
        m = scipy.io.loadmat(os.path.join(out, "log.mat"), squeeze_me=True, struct_as_record=False)
        self.assertEqual(m["info"].status, "interrupted")
        self.assertEqual(m["log"].time.shape, (rows,))
        self.assertEqual(m["log"].q_7_rad.shape, (rows,))
        np.testing.assert_allclose(np.diff(m["log"].time), 0.001, rtol=0, atol=1e-9)


class LogFormatOptionTest(unittest.TestCase):
    def test_unknown_log_format_exits_2_naming_the_option(self):
        p = cli("run", "--scenario", PAPER, "--out", tmpdir(self, "log_bad"), "--log-format",
                "xlsx", check=False)
        self.assertEqual(p.returncode, 2)
        self.assertIn("--log-format", p.stderr)


if __name__ == "__main__":
    unittest.main()
