"""Every public class pickles and deep-copies to an equal object, across processes too; an Optimum's state
keeps infinity, NaN and None."""

from __future__ import annotations

import copy
import math
import pickle
from pathlib import Path

import numpy as np
import pytest

import linkage_rs as lr

ROOT = Path(__file__).resolve().parents[2]
QUICK = dict(starts=1, max_evaluations=40)


def round_trips(x):
    return [pickle.loads(pickle.dumps(x, protocol=p)) for p in (2, pickle.HIGHEST_PROTOCOL)] + [copy.deepcopy(x)]


def same(a, b):
    """Equal, NaN equal to NaN, through nested tuples and lists."""
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    return a == b


def test_optimum_and_pareto_front_pickle():
    o = lr.optimize(0.25, **QUICK)
    front = lr.pareto([0.2, 0.3], **QUICK)
    for x in (o, front):
        for y in round_trips(x):
            assert y == x and y.to_dict() == x.to_dict() and type(y) is type(x)
    infeasible = lr.optimize(0.99, **QUICK)
    assert not infeasible.feasible
    for y in round_trips(infeasible):
        assert y == infeasible and y.closest == infeasible.closest and y.design is None


def test_optimum_state_keeps_infinity_nan_and_none():
    o = lr.optimize(0.25, **QUICK)
    func, (state,) = o.__reduce__()
    best = list(state[0])
    best[2] = math.inf  # eta
    best[6] = math.nan  # w_violation
    best[8] = None  # cover_valid
    starts = [(*s[:2], math.inf, None, *s[4:]) for s in state[3]]
    odd = func((tuple(best), state[1], state[2], starts, None, False))
    assert odd.eta == math.inf and odd.w_min is None
    assert odd.to_dict()["best"]["eta"] is None  # JSON has no infinity: as serde_json writes it
    for y in round_trips(odd):
        assert same(y.__reduce__()[1][0], odd.__reduce__()[1][0])
        assert y.eta == math.inf and math.isnan(y.to_dict()["best"]["w_violation"] or math.nan)
    with pytest.raises(ValueError, match="Optimum state"):
        func(("not", "a", "state"))


def test_every_public_class_pickles():
    d = lr.Design(60, 3, 62)
    link = lr.Linkage.from_file(ROOT / "designs" / "humanoid-example.toml")
    linear = lr.Linkage.from_file(ROOT / "designs" / "linear-example.toml")
    objects = [
        d, d.linkage, link, d.linkage.chain1, link.chain2, linear.chain1,
        lr.evaluate_workspace(d), lr.evaluate_workspace(d, maps=False, joint_limit_deg="none"),
        lr.evaluate_workspace(link, maps=False), lr.fit_polynomial(d),
        lr.DesignProblem.from_file(ROOT / "designs" / "humanoid-optimize.toml"),
    ]
    for x in objects:
        for y in round_trips(x):
            assert type(y) is type(x) and y == x, type(x)
    ws = objects[6]
    for y in round_trips(ws):
        for name in ("real", "valid", "lambda_", "max_joint_angle", "det_jx", "det_jq"):
            np.testing.assert_array_equal(getattr(y, name), getattr(ws, name))
        assert y.to_dict() == ws.to_dict()
    assert objects[7].joint_limit_deg == math.inf and round_trips(objects[7])[0].joint_limit_deg == math.inf
    problem = objects[-1]
    x0 = problem.start()
    assert all(p.score(x0) == problem.score(x0) and p.bounds == problem.bounds for p in round_trips(problem))
    err = pickle.loads(pickle.dumps(lr.LinkageError("bad a")))
    assert type(err) is lr.LinkageError and str(err) == "bad a"
    # Every class the module exports is covered above.
    classes = {name for name in lr.__all__ if isinstance(getattr(lr, name), type)}
    covered = {type(x).__name__ for x in objects} | {"LinkageError", "Optimum", "ParetoFront"}
    assert classes <= covered, classes - covered


def _identity(x):
    return x


@pytest.mark.parametrize("method", ["spawn", "fork"])
def test_results_cross_process_boundaries(method):
    import multiprocessing

    if method not in multiprocessing.get_all_start_methods():
        pytest.skip(f"no {method}")
    o = lr.optimize(0.25, **QUICK)
    chain = lr.Design(60, 3, 62).linkage.chain1
    with multiprocessing.get_context(method).Pool(1) as pool:
        got = pool.apply(_identity, ((o, chain),))
    assert got == (o, chain)
