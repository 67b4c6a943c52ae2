"""Long calls stop on Ctrl-C (SIGINT) within seconds, with KeyboardInterrupt."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

INTERRUPT_SCRIPT = textwrap.dedent("""
    import signal, sys, time, linkage_rs as lr
    # A shell without job control starts background jobs with SIGINT ignored, and Python then installs no
    # handler: the child asks for Python's own, whatever the test runner inherited.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    print("start", flush=True)
    t = time.perf_counter()
    try:
        eval(sys.argv[1])
        print("finished", flush=True)
    except KeyboardInterrupt:
        print(f"interrupted after {time.perf_counter() - t:.2f}", flush=True)
""")


def seconds_to_stop_on_ctrl_c(call: str, after_s: float) -> float:
    """Run `call` in a child, send it SIGINT after `after_s` and return how long it took to stop."""
    import signal
    import time
    # Two threads whatever the machine has, so that the calls take as long on many cores.
    env = {**os.environ, "RAYON_NUM_THREADS": "2"}
    p = subprocess.Popen([sys.executable, "-c", INTERRUPT_SCRIPT, call], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env)
    assert p.stdout.readline().strip() == "start"
    time.sleep(after_s)
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert "interrupted after" in out, (out, err)
    return time.perf_counter() - sent


def test_a_long_workspace_call_stops_on_ctrl_c():
    # 25,001 x 25,001 = 6.25e8 poses: tens of seconds of work.
    call = 'lr.evaluate_workspace(lr.Design.preset("paper-2"), range_deg=25.0, step_deg=0.002, maps=False)'
    waited = seconds_to_stop_on_ctrl_c(call, 1.0)
    assert waited < 5.0, f"Ctrl-C took {waited:.1f} s to act"


def test_pareto_stops_on_ctrl_c():
    # 401 rows of 8 starts: several seconds even on a fast machine.
    waited = seconds_to_stop_on_ctrl_c("lr.pareto([0.20 + 0.0005 * k for k in range(401)], starts=8)", 0.5)
    assert waited < 3.0, f"Ctrl-C took {waited:.1f} s to act"
