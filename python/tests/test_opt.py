"""optimize / pareto: results re-checked by evaluate_workspace, the numpy workspace and per-pose validity."""

from __future__ import annotations

import json

import numpy as np
import pytest

import linkage_rs as lr
from numpy_reference import workspace as numpy_workspace

QUICK = dict(starts=2, max_evaluations=200)


def test_optimize_result_is_feasible_and_optimal_enough():
    o = lr.optimize(0.25, **QUICK)
    assert o.feasible and o.w_min == 0.25
    d = o.design
    assert 40 <= d.a <= 60 and 0 <= d.c <= 20 and 30 <= d.l2 <= 70 and d.b == 68.4
    ws = lr.evaluate_workspace(d)
    assert ws.w >= 0.25 and ws.w == o.w and ws.eta == pytest.approx(o.eta, rel=1e-12)
    w_np, eta_np, _ = numpy_workspace(d.a, d.b, d.c, d.l2)
    assert w_np >= 0.25 - 3 / ws.n_total and eta_np == pytest.approx(o.eta, rel=1e-3)
    # The paper's solution 2 is feasible for W_min = 0.25 inside the bounds: the optimum is no worse.
    assert o.eta <= lr.evaluate_workspace(lr.Design.preset("paper-2")).eta + 1e-12
    d_ = o.to_dict()
    json.dumps(d_)
    assert d_["best"]["feasible"] and d_["best"]["eta"] == o.eta and len(d_["starts"]) == 2
    assert "Optimum(a=" in repr(o)


def test_optimize_is_deterministic():
    a = lr.optimize(0.3, seed=5, **QUICK)
    b = lr.optimize(0.3, seed=5, **QUICK)
    assert a.to_dict() == b.to_dict()


def test_cover_constraint_makes_every_pose_valid():
    cover = np.radians([[5.0, -10.0], [-8.0, 12.0], [10.0, 10.0]])
    o = lr.optimize(cover=cover.tolist(), **QUICK)
    assert o.feasible and o.w_min is None
    alpha, ok = lr.ik(o.design, cover)
    assert ok.all()
    assert (lr.joint_angles(o.design, cover).max(axis=1) <= np.radians(21) + lr.JOINT_LIMIT_TOLERANCE).all()


def test_pareto_front_is_monotone():
    front = lr.pareto([0.30, 0.22, 0.26], **QUICK)
    assert len(front) == 3
    np.testing.assert_array_equal(front.w_min, [0.22, 0.26, 0.30])
    assert np.all(np.diff(front.eta) >= 0)
    assert (front.w >= front.w_min).all()
    rows = front.rows
    assert rows[1].w_min == 0.26 and rows[1].eta == front.eta[1]
    json.dumps(front.to_dict())


@pytest.mark.parametrize(
    "call, exc",
    [
        (lambda: lr.optimize(), ValueError),
        (lambda: lr.optimize(1.5, **QUICK), lr.LinkageError),
        (lambda: lr.optimize(0.25, bounds_a=(60.0, 40.0), **QUICK), lr.LinkageError),
        (lambda: lr.optimize(0.25, starts=0), lr.LinkageError),
        (lambda: lr.optimize(0.25, step_deg=0.7, **QUICK), lr.LinkageError),
        (lambda: lr.optimize(cover=[[np.nan, 0.0]], **QUICK), ValueError),
        (lambda: lr.pareto([], **QUICK), ValueError),
        (lambda: lr.pareto([0.2, 2.0], **QUICK), lr.LinkageError),
    ],
)
def test_errors(call, exc):
    with pytest.raises(exc):
        call()


@pytest.mark.parametrize("fn, first", [(lr.optimize, 0.25), (lr.pareto, [0.25])])
def test_shared_keywords_are_checked_as_a_signature_would(fn, first):
    # The shared keywords are one options type: an unknown one or one of the wrong type is a TypeError
    # naming it, before any search.
    name = fn.__name__
    with pytest.raises(TypeError, match=rf"{name}\(\) got an unexpected keyword argument 'colour'"):
        fn(first, colour=1, **QUICK)
    with pytest.raises(TypeError, match=rf"{name}\(\) argument 'seed'"):
        fn(first, seed="one", **QUICK)
    with pytest.raises(TypeError, match=r"argument 'b'"):
        fn(first, b=None, **QUICK)
