"""The package surface: version, classes, validation, dtype/shape/NaN handling, errors, GIL release."""

from __future__ import annotations

import os
import threading
import time

import numpy as np
import pytest

import linkage_rs as lr
from linkage_rs import _linkage_rs

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_version_is_the_cargo_version():
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        pytest.skip("tomllib needs Python 3.11")
    with open(os.path.join(ROOT, "Cargo.toml"), "rb") as f:
        cargo = tomllib.load(f)
    assert lr.__version__ == cargo["workspace"]["package"]["version"]
    from importlib.metadata import version

    assert version("linkage-rs") == lr.__version__


def test_all_names_exist():
    for name in lr.__all__:
        assert hasattr(lr, name), name
    assert issubclass(lr.LinkageError, ValueError)


def test_design_properties_repr_and_validation():
    d = lr.Design(60, 3, 62)
    assert (d.a, d.b, d.c, d.l2) == (60.0, 68.4, 3.0, 62.0)
    assert repr(d) == "Design(a=60.0, c=3.0, l2=62.0, b=68.4)"
    assert d == lr.Design.preset("paper-2") and d != lr.Design.preset("paper-3")
    assert d.to_dict() == {"a": 60.0, "b": 68.4, "c": 3.0, "l2": 62.0}
    with pytest.raises(AttributeError):
        d.a = 1.0
    for bad in [(-1, 0, 30), (60, -1, 30), (60, 0, 0), (float("nan"), 0, 30), (60, 0, float("inf")), (2e6, 0, 30), (60, 0, 1e-9), (1e-9, 3, 30)]:
        with pytest.raises(lr.LinkageError):
            lr.Design(*bad)
    with pytest.raises(ValueError, match="unknown design"):
        lr.Design.preset("paper-9")
    assert "Chain(s=(62.0, -3.0, 68.4)" in repr(d.linkage)


def test_chain_and_linkage_validation():
    z = (0.0, 0.0, 1.0)
    ch = lr.Chain((34.0, 0.0, 68.4), (0.0, 0.0, 2.0), (0.0, 60.0, 0.0), (0.0, 60.0, 68.4), 34.0)
    assert ch.n == (0.0, 0.0, 1.0) and ch.l == 34.0
    with pytest.raises(lr.LinkageError):  # zero axis
        lr.Chain((34.0, 0.0, 68.4), (0, 0, 0), (0.0, 60.0, 0.0), (0.0, 60.0, 68.4), 34.0)
    with pytest.raises(lr.LinkageError):  # crank along the axis
        lr.Chain((34.0, 0.0, 68.4), z, (0.0, 0.0, 5.0), (0.0, 60.0, 68.4), 34.0)
    with pytest.raises(lr.LinkageError):  # NaN
        lr.Chain((float("nan"), 0.0, 68.4), z, (0.0, 60.0, 0.0), (0.0, 60.0, 68.4), 34.0)
    with pytest.raises((ValueError, TypeError)):  # not three numbers
        lr.Chain((34.0, 0.0), z, (0.0, 60.0, 0.0), (0.0, 60.0, 68.4), 34.0)
    short = lr.Chain((34.0, 0.0, 68.4), z, (0.0, 60.0, 0.0), (0.0, 60.0, 68.4), 5.0)
    with pytest.raises(lr.LinkageError, match="neutral pose"):
        lr.Linkage(short, ch)
    with pytest.raises(TypeError):
        lr.ik("not a design", np.zeros((1, 2)))


def test_array_likes_are_accepted():
    d = lr.Design.preset("paper-2")
    ref, ok = lr.ik(d, np.array([[0.1, -0.2], [0.0, 0.3]]))
    for like in ([[0.1, -0.2], [0.0, 0.3]], np.array([[0.1, -0.2], [0.0, 0.3]], dtype=np.float32)):
        got, _ = lr.ik(d, like)
        np.testing.assert_allclose(got, ref, atol=1e-6)
    ints, _ = lr.ik(d, np.array([[0, 0]], dtype=np.int64))
    assert np.abs(ints).max() < 1e-14
    # A strided view (every other row, a transposed copy) gives the same numbers as the contiguous array.
    big = np.random.default_rng(0).uniform(-0.3, 0.3, size=(100, 2))
    np.testing.assert_array_equal(lr.ik(d, big[::2])[0], lr.ik(d, big[::2].copy())[0])
    np.testing.assert_array_equal(_linkage_rs.ik(d, big.T.copy().T)[0], lr.ik(d, big)[0])
    np.testing.assert_array_equal(_linkage_rs.ik(d, big[::3])[0], lr.ik(d, big[::3].copy())[0])
    empty, ok = lr.ik(d, np.zeros((0, 2)))
    assert empty.shape == (0, 2) and ok.shape == (0,)


@pytest.mark.parametrize(
    "bad, match",
    [
        (np.zeros((3, 3)), r"shape \(N, 2\)"),
        (np.zeros(2), r"shape \(N, 2\)"),
        (np.zeros((2, 2, 2)), r"shape \(N, 2\)"),
        (np.zeros((2, 2), dtype=complex), "real numbers"),
        (np.array([["a", "b"]]), "real numbers"),
        ([[0.0, 1.0], [0.0]], "sequence"),
    ],
)
@pytest.mark.parametrize("func", [lr.ik, lr.jacobian, lr.joint_angles, lr.torque_ratio])
def test_bad_arrays_raise_value_error(func, bad, match):
    with pytest.raises(ValueError, match=match):
        func(lr.Design.preset("paper-2"), bad)


def test_native_functions_name_the_dtype():
    d = lr.Design.preset("paper-2")
    with pytest.raises(ValueError, match="float64 .* got dtype int64"):
        _linkage_rs.ik(d, np.zeros((2, 2), dtype=np.int64))
    with pytest.raises(ValueError, match="got list"):
        _linkage_rs.ik(d, [[0.0, 0.0]])


def test_pair_functions_check_both_inputs():
    d = lr.Design.preset("paper-2")
    with pytest.raises(ValueError, match="same number of rows"):
        lr.closure_residuals(d, np.zeros((3, 2)), np.zeros((2, 2)))
    # A NaN in either input makes that row NaN (test_non_finite_rows.py), not an exception.
    jx, jq = lr.closure_jacobians(d, np.zeros((2, 2)), np.array([[0.0, 0.0], [0.0, np.nan]]))
    assert np.isfinite(jx[0]).all() and np.isnan(jx[1]).all() and np.isnan(jq[1]).all()


def test_extreme_values_are_errors_not_panics():
    for bad in [(1e308, 0, 1e308), (1e-300, 0, 1e-300), (6e5, 6e5, 62)]:
        with pytest.raises(lr.LinkageError):
            lr.Design(*bad)
    # At the size limits a design is accepted and the model is scale-free: design 2 scaled by 1e4 and 1e-6.
    ref = lr.evaluate_workspace(lr.Design.preset("paper-2"), maps=False)
    phi = np.array([[0.0, 0.0], [1e6, -1e6], [1.5, 1.5]])  # neutral, far beyond the reduction range, out of reach
    ref_alpha, ref_ok = lr.ik(lr.Design.preset("paper-2"), phi)
    for k in [1e4, 1e-6]:
        d = lr.Design(60 * k, 3 * k, 62 * k, b=68.4 * k)
        alpha, ok = lr.ik(d, phi)
        assert ok.tolist() == ref_ok.tolist() == [True, ok[1], False]
        np.testing.assert_allclose(alpha, ref_alpha, rtol=0, atol=1e-12)
        ws = lr.evaluate_workspace(d, maps=False)
        assert (ws.n_valid, ws.n_real) == (ref.n_valid, ref.n_real)
        assert ws.eta == pytest.approx(ref.eta, rel=1e-9)
    d = lr.Design.preset("paper-2")
    alpha, ok = lr.ik(d, np.array([[1e300, -1e300]]))
    assert alpha.shape == (1, 2)
    with pytest.raises(lr.LinkageError):
        lr.evaluate_workspace(d, range_deg=1e9, step_deg=1e-9)


def _progress_during(call):
    """Run ``call`` while a second Python thread counts; return (ticks in the middle half of the call, duration)."""
    ticks: list[float] = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())

    worker = threading.Thread(target=count)
    worker.start()
    time.sleep(0.05)
    t0 = time.perf_counter()
    call()
    t1 = time.perf_counter()
    stop.set()
    worker.join()
    lo, hi = t0 + 0.25 * (t1 - t0), t0 + 0.75 * (t1 - t0)
    return sum(lo < t < hi for t in ticks), t1 - t0


def test_progress_check_detects_a_held_gil():
    """The check can fail: a C loop that keeps the GIL (builtin sum over a range) lets the thread do nothing."""
    n, dt = _progress_during(lambda: sum(range(10_000_000)))
    assert dt > 0.05 and n == 0


def test_gil_released_during_workspace():
    d = lr.Design.preset("paper-2")
    # The grid is made finer until the call outlasts the check's 0.05 s (9001 x 9001 poses take about
    # 0.15 s on the README's two cores; a machine with many cores needs more).
    for step in [0.02, 0.01, 0.005]:
        n, dt = _progress_during(lambda: lr.evaluate_workspace(d, range_deg=90, step_deg=step, maps=False))
        if dt > 0.05:
            break
    assert dt > 0.05, "the call must be long enough to observe"
    assert n > 0, f"no progress of the second thread during a {dt:.3f} s call"


def test_gil_released_during_ik():
    d = lr.Design.preset("paper-2")
    phi = np.random.default_rng(1).uniform(-0.5, 0.5, size=(4_000_000, 2))
    n, dt = _progress_during(lambda: lr.ik(d, phi))
    assert n > 0, f"no progress of the second thread during a {dt:.3f} s call"


def test_results_are_deterministic():
    d = lr.Design.preset("paper-1")
    a = lr.evaluate_workspace(d)
    b = lr.evaluate_workspace(d)
    assert (a.w, a.eta) == (b.w, b.eta)
    np.testing.assert_array_equal(a.lambda_, b.lambda_)


def test_docstring_examples():
    import doctest

    result = doctest.testmod(lr, raise_on_error=False)
    assert result.attempted >= 3 and result.failed == 0


def test_stubs_cover_the_native_module():
    """The hand-written _linkage_rs.pyi names every public function, class and method of the module."""
    import ast

    path = os.path.join(os.path.dirname(lr.__file__), "_linkage_rs.pyi")
    with open(path) as f:
        tree = ast.parse(f.read())
    top = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    top |= {n.target.id for n in tree.body if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)}
    runtime = {n for n in dir(_linkage_rs) if not n.startswith("_")}
    assert runtime <= top
    # A TypedDict (the keywords of a ``**options``) is a type checker's, not the module's.
    typed_dicts = {n.name for n in tree.body if isinstance(n, ast.ClassDef)
                   and any(isinstance(b, ast.Name) and b.id == "TypedDict" for b in n.bases)}
    assert "SearchOptions" in typed_dicts
    for cls in (n for n in tree.body if isinstance(n, ast.ClassDef) and n.name not in {"LinkageError", *typed_dicts}):
        stub = {f.name for f in cls.body if isinstance(f, ast.FunctionDef)}
        have = {n for n in dir(getattr(_linkage_rs, cls.name)) if not n.startswith("_")}
        assert have <= stub, (cls.name, have - stub)
    assert os.path.exists(os.path.join(os.path.dirname(lr.__file__), "py.typed"))
