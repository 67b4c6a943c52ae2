"""Parallel calls: many designs at once, the thread setting, and processes made by fork."""

from __future__ import annotations

import multiprocessing
import os
import subprocess
import sys

import numpy as np
import pytest

import linkage_rs as lr


def sweep_designs(n: int = 40):
    rng = np.random.default_rng(5)
    return [lr.Design(rng.uniform(40, 60), rng.uniform(0, 20), rng.uniform(30, 70)) for _ in range(n)]


def summary(ws):
    return (ws.w, ws.eta, ws.n_real, ws.n_valid, ws.n_total, ws.n_valid_singular)


@pytest.fixture
def restore_threads():
    yield
    lr.set_num_threads(0)


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_evaluate_workspaces_equals_one_call_per_design_in_order(threads, restore_threads):
    lr.set_num_threads(threads)
    assert lr.get_num_threads() == threads
    designs = sweep_designs()
    designs.append(lr.Design.preset("paper-2").linkage)  # a general Linkage is taken too
    many = lr.evaluate_workspaces(designs, range_deg=30, step_deg=1.0, joint_limit_deg=25)
    one_by_one = [lr.evaluate_workspace(d, range_deg=30, step_deg=1.0, joint_limit_deg=25, maps=False) for d in designs]
    assert [summary(w) for w in many] == [summary(w) for w in one_by_one]
    assert len({summary(w) for w in many}) > len(designs) // 2  # the designs differ, so order matters
    assert all(w.lambda_ is None and w.step_deg == 1.0 for w in many)
    assert lr.evaluate_workspaces([]) == []


def test_evaluate_workspaces_names_the_bad_design_and_settings():
    with pytest.raises(TypeError, match=r"designs\[1\]"):
        lr.evaluate_workspaces([lr.Design.preset("paper-1"), "paper-2"])
    with pytest.raises(lr.LinkageError):
        lr.evaluate_workspaces(sweep_designs(3), step_deg=90.0)
    with pytest.raises(TypeError):
        lr.evaluate_workspaces(3)


def test_thread_setting_is_validated(restore_threads):
    with pytest.raises(ValueError, match="at most 1024"):
        lr.set_num_threads(5000)
    with pytest.raises(OverflowError):
        lr.set_num_threads(-1)
    lr.set_num_threads(0)
    assert lr.get_num_threads() >= 1


def parallel_calls():
    """One of each parallel call, with results that can be compared exactly."""
    d = lr.Design.preset("paper-2")
    phi = np.random.default_rng(3).uniform(-0.5, 0.5, size=(20_000, 2))  # several blocks of the batch IK
    alpha, ok = lr.ik(d, phi)
    lam = lr.torque_ratio(d, phi)
    sweep = lr.evaluate_workspaces(sweep_designs(16))
    ws = lr.evaluate_workspace(d)
    opt = lr.optimize(0.25, starts=2, max_evaluations=60)
    front = lr.pareto([0.25, 0.3], starts=2, max_evaluations=60)
    return {
        "ik": (alpha.tobytes(), ok.tobytes()),
        "torque_ratio": lam.tobytes(),
        "evaluate_workspaces": [summary(w) for w in sweep],
        "evaluate_workspace": (summary(ws), ws.lambda_.tobytes()),
        "optimize": repr(opt.to_dict()),
        "pareto": repr(front.to_dict()),
    }


def _child(queue, parent):
    try:
        queue.put(parallel_calls() == parent)
    except BaseException as e:  # noqa: BLE001 - reported to the parent
        queue.put(repr(e))


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
@pytest.mark.parametrize("threads", [0, 1])
def test_a_process_made_by_fork_after_parallel_calls_does_not_hang(threads, restore_threads):
    lr.set_num_threads(threads)
    parent = parallel_calls()  # the parent's pool threads are alive when it forks
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=_child, args=(queue, parent))
    child.start()
    child.join(timeout=120)
    if child.is_alive():
        child.kill()
        child.join()
        pytest.fail("the forked child hung in a parallel call")
    assert child.exitcode == 0
    assert queue.get(timeout=10) is True


# The pool: capped at the cores, small batches on the calling thread.


def test_rayon_num_threads_is_capped_at_the_cores():
    code = "import linkage_rs as lr, os; print(lr.get_num_threads(), len(os.sched_getaffinity(0)))"
    for env in ("256", "1", "junk"):
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                           env={**os.environ, "RAYON_NUM_THREADS": env})
        assert r.returncode == 0, r.stderr
        threads, cores = map(int, r.stdout.split())
        assert threads == (1 if env == "1" else cores), (env, threads, cores)
    # An explicit request is honoured.
    r = subprocess.run([sys.executable, "-c", "import linkage_rs as lr; lr.set_num_threads(3); print(lr.get_num_threads())"],
                       capture_output=True, text=True, timeout=60, env={**os.environ, "RAYON_NUM_THREADS": "256"})
    assert r.stdout.split() == ["3"], r.stderr


def test_small_batches_use_no_helper_thread():
    import time

    d = lr.Design(60, 3, 62)
    phi = np.random.default_rng(1).uniform(-0.3, 0.3, size=(8192, 2))
    lr.ik(d, phi)
    c0, t0 = time.process_time(), time.thread_time()
    for _ in range(300):
        lr.ik(d, phi)
        lr.jacobian(d, phi[:4000])
        lr.closure_residuals(d, phi, phi)
    helper = (time.process_time() - c0) - (time.thread_time() - t0)
    assert helper < 0.05, helper  # before: the pool's threads took about as much CPU as the calls
