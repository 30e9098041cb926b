"""What armlab.Session.step(1) costs on top of the CLI's stepping (the paper scenario, 8000 ticks).

    PYTHONPATH=build/release/python /usr/bin/python3 python/bench_step.py [ROUNDS]

Each round, interleaved: `armlab run` (metrics.json's cpu_time: the thread CPU of its stepping),
one Session stepped by one step(8000) and one by 8000 calls of step(1) in a Python loop (both
time.thread_time around the call or the loop: the binding, the GIL release and reacquisition,
the Ctrl+C check and the loop itself included). Prints the medians,
the per-call overhead of step(1) (loop - step(8000), per tick; and step(1) on a finished
session, the call alone) and the ratio of the loop to the CLI's stepping CPU. CPU time, not wall: robust on a shared machine, but rerun for your own.
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import armlab

SOURCE = os.environ.get("ARMLAB_SOURCE_DIR",
                        os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXE = os.environ.get("ARMLAB_EXE", os.path.join(SOURCE, "build", "release", "app", "armlab"))
PAPER = os.path.join(SOURCE, "assets", "scenarios", "paper_spiral.json")
TICKS = 8000


def cli_cpu(out):
    subprocess.run([EXE, "run", "--scenario", PAPER, "--out", out, "--quiet", "--no-csv",
                    "--no-plots"], check=True)
    with open(os.path.join(out, "metrics.json")) as f:
        return json.load(f)["cpu_time"]


def batch_cpu(scenario):
    s = armlab.Session(scenario)
    t0 = time.thread_time()
    assert s.step(TICKS) == TICKS
    return time.thread_time() - t0


def loop_cpu(scenario):
    s = armlab.Session(scenario)
    step = s.step
    t0 = time.thread_time()
    for _ in range(TICKS):
        step(1)
    cpu = time.thread_time() - t0
    assert s.tick == TICKS
    return cpu


def call_cpu(scenario, calls=100000):
    """step(1) on a finished session: the call alone (binding, lock; nothing to step, so no GIL
    release)."""
    s = armlab.Session(armlab.Scenario.load(PAPER, set={"duration_s": 0.001}))
    s.step(1)
    step = s.step
    t0 = time.thread_time()
    for _ in range(calls):
        step(1)
    return (time.thread_time() - t0) / calls


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 7
    scenario = armlab.Scenario.load(PAPER)
    cli, batch, loop, call = [], [], [], []
    with tempfile.TemporaryDirectory() as d:
        for r in range(rounds):
            cli.append(cli_cpu(os.path.join(d, f"r{r}")))
            batch.append(batch_cpu(scenario))
            loop.append(loop_cpu(scenario))
            call.append(call_cpu(scenario))
    m_cli, m_batch, m_loop = (statistics.median(x) for x in (cli, batch, loop))
    overhead_us = (m_loop - m_batch) / TICKS * 1e6
    call_us = statistics.median(call) * 1e6
    print(f"rounds {rounds}, {TICKS} ticks each, thread CPU, medians:")
    print(f"  armlab run stepping         {m_cli * 1e3:8.1f} ms  ({m_cli / TICKS * 1e6:.2f} us/tick)")
    print(f"  Session.step({TICKS})        {m_batch * 1e3:8.1f} ms  ({m_batch / m_cli:.3f}x the CLI)")
    print(f"  {TICKS} x Session.step(1)   {m_loop * 1e3:8.1f} ms  ({m_loop / m_cli:.3f}x the CLI)")
    print(f"  step(1) overhead per call   {overhead_us:8.2f} us  (loop - step({TICKS}), per tick)")
    print(f"  step(1), no tick to step    {call_us:8.2f} us  (the call alone)")
    print(json.dumps({"cli_s": m_cli, "batch_s": m_batch, "loop_s": m_loop,
                      "overhead_us": overhead_us, "call_us": call_us, "loop_over_cli": m_loop / m_cli}))


if __name__ == "__main__":
    main()
