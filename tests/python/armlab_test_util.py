"""Shared helpers of the Python tests: paths from ctest's environment, the real command line,
and the 10-significant-digit comparison of a log with log.csv."""
import json
import os
import shutil
import subprocess
import tempfile

import numpy as np

SOURCE = os.environ.get("ARMLAB_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
EXE = os.environ.get("ARMLAB_EXE", os.path.join(SOURCE, "build", "release", "app", "armlab"))
PAPER = os.path.join(SOURCE, "assets", "scenarios", "paper_spiral.json")
TIMING = {"wall_time", "real_time_factor", "cpu_time", "real_time_factor_cpu", "ik_time_s"}


def tmpdir(owner, name):
    """A fresh folder under ARMLAB_TEST_TMP, removed when the test (owner: the TestCase) or its
    class (owner: the class, from setUpClass) ends; ARMLAB_KEEP_TMP=1 keeps it."""
    base = os.environ.get("ARMLAB_TEST_TMP", tempfile.gettempdir())
    os.makedirs(base, exist_ok=True)
    d = tempfile.mkdtemp(prefix=name + "_", dir=base)
    if not os.environ.get("ARMLAB_KEEP_TMP"):
        if isinstance(owner, type):
            owner.addClassCleanup(shutil.rmtree, d, True)
        else:
            owner.addCleanup(shutil.rmtree, d, True)
    return d


def cli(*args, check=True):
    """Runs `armlab ARGS`; returns the CompletedProcess (text)."""
    p = subprocess.run([EXE, *args], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"armlab {' '.join(args)} exited {p.returncode}: {p.stderr}")
    return p


def cli_run(out, *args, scenario=PAPER):
    cli("run", "--scenario", scenario, "--out", out, "--quiet", "--no-plots", *args)
    with open(os.path.join(out, "metrics.json")) as f:
        return json.load(f)


def read_csv(path):
    """log.csv as (header, float64 array rows x columns)."""
    with open(path) as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def assert_equal_to_10_digits(test, values, csv_values, what):
    """values (full doubles) written with 10 significant digits give csv_values: the difference
    is within half a unit of the 10th digit, |v - c| <= 5e-10 |v| (0 stays 0)."""
    values = np.asarray(values, dtype=float)
    csv_values = np.asarray(csv_values, dtype=float)
    test.assertEqual(values.shape, csv_values.shape, what)
    bound = 5e-10 * np.abs(values) * (1 + 1e-6) + 1e-300
    bad = np.flatnonzero(~(np.abs(values - csv_values) <= bound))
    if bad.size:
        i = bad[0]
        test.fail(f"{what}: {bad.size} values differ beyond 10 digits, first at {i}: "
                  f"{values.flat[i]!r} vs csv {csv_values.flat[i]!r}")
