"""Regression tests of the issue's items: signatures, bounds, non-finite rows, read-only maps, empty cover,
pickling, one dict schema, out of memory, the pool, the FK residual."""

from __future__ import annotations

import copy
import inspect
import json
import math
import os
import pickle
import pydoc
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import linkage_rs as lr

ROOT = Path(__file__).resolve().parents[2]
QUICK = dict(starts=1, max_evaluations=40)

# ---------------------------------------------------------------------------------------------------------
# 1. Signatures with real defaults


SIGNED = [
    lr.Design, lr.Chain, lr.Linkage, lr.evaluate_workspace, lr.evaluate_workspaces, lr.optimize, lr.pareto,
    lr.fk, lr.ik, lr.fk_modes, lr.fit_polynomial, lr.jacobian, lr.joint_angles, lr.torque_ratio,
    lr.closure_residuals, lr.closure_jacobians, lr.real_region, lr.servo_loads, lr.set_num_threads,
    lr.get_num_threads, lr.Linkage.to_mjcf, lr.Workspace.to_dict, lr.Design.preset,
]


@pytest.mark.parametrize("obj", SIGNED, ids=lambda o: getattr(o, "__qualname__", str(o)))
def test_signatures_have_no_ellipsis_defaults(obj):
    sig = inspect.signature(obj)
    for p in sig.parameters.values():  # (a return annotation may say tuple[np.ndarray, ...])
        assert p.default is not Ellipsis and "..." not in str(p) and "Ellipsis" not in str(p), sig


def test_every_public_callable_has_a_signature():
    no_constructor = {"Workspace", "Optimum", "ParetoFront", "PolynomialFit", "DesignProblem", "LinkageError"}
    for name in lr.__all__:
        obj = getattr(lr, name)
        if callable(obj) and name not in no_constructor:
            sig = inspect.signature(obj)
            assert all(p.default is not Ellipsis and "..." not in str(p) for p in sig.parameters.values()), (name, sig)


def test_signature_defaults_are_the_real_ones():
    design = inspect.signature(lr.Design).parameters
    assert design["b"].default == 68.4 == lr.Design(60, 3, 62).b
    opt = inspect.signature(lr.optimize).parameters
    assert opt["joint_limit_deg"].default == 21.0 and opt["b"].default == 68.4
    assert opt["bounds_a"].default == (40.0, 60.0) and opt["bounds_l2"].default == (30.0, 70.0)
    assert opt["starts"].default == 8 and opt["seed"].default == 1 and opt["max_evaluations"].default == 400
    par = inspect.signature(lr.pareto).parameters
    assert par["max_evaluations"].default == 400 and par["starts"].default == 4
    ws = inspect.signature(lr.evaluate_workspace).parameters
    assert ws["joint_limit_deg"].default is None and ws["maps"].default is True
    assert inspect.signature(lr.servo_loads).parameters["mass"].default == 62.0
    text = pydoc.render_doc(lr.Design)
    assert "b=68.4" in text and "Ellipsis" not in text
    assert "joint_limit_deg=21.0" in pydoc.render_doc(lr.optimize)


def test_default_bounds_and_starts_are_what_a_run_uses():
    # The text signature is written out by hand: a run with the defaults equals one with them spelled out.
    o = lr.optimize(0.25, starts=2, max_evaluations=40)
    sig = inspect.signature(lr.optimize).parameters
    spelled = {k: sig[k].default for k in ("bounds_a", "bounds_c", "bounds_l2", "b", "range_deg", "step_deg",
                                           "joint_limit_deg", "seed")}
    assert lr.optimize(0.25, starts=2, max_evaluations=40, **spelled) == o


def test_pareto_rows_run_four_starts_unless_told():
    # Four starts a row and no polish run: a row's evaluations are its starts' (and its warm start's from
    # the row below: the second row's fifth report).
    front = lr.pareto([0.25, 0.3], max_evaluations=40)
    rows = [r.to_dict() for r in front.rows]
    assert [len(r["starts"]) for r in rows] == [4, 5]
    assert [r["evaluations"] for r in rows] == [sum(s["evaluations"] for s in r["starts"]) for r in rows]
    assert front == lr.pareto([0.25, 0.3], starts=4, max_evaluations=40)
    assert [len(r.to_dict()["starts"]) for r in lr.pareto([0.25], starts=8, max_evaluations=40).rows] == [8]


# ---------------------------------------------------------------------------------------------------------
# 2. Bounds as any sequence of two numbers


def test_bounds_take_lists_tuples_and_arrays():
    ref = lr.optimize(0.25, bounds_a=(40, 60), **QUICK)
    assert lr.optimize(0.25, bounds_a=[40, 60], **QUICK) == ref
    assert lr.optimize(0.25, bounds_a=np.array([40.0, 60.0]), bounds_c=np.array([0, 20]), **QUICK) == ref
    assert lr.optimize(0.25, bounds_l2=[30.0, 70.0], **QUICK) == ref
    front = lr.pareto([0.25], bounds_a=[40, 60], **QUICK)
    assert front == lr.pareto([0.25], bounds_a=(40, 60), **QUICK) == lr.pareto([0.25], **QUICK)
    assert front.rows[0].feasible and front.rows[0].w >= 0.25
    d = lr.Design(60, 3, 62)
    ws = lr.evaluate_workspace(d, q1_deg=np.array([-10, 10]), q2_deg=[-5.0, 5.0], step_deg=1.0, maps=False)
    assert ws.q1_deg == (-10.0, 10.0) and ws.q2_deg == (-5.0, 5.0)
    assert lr.evaluate_workspaces([d], q1_deg=[-10, 10], q2_deg=(-5, 5), step_deg=1.0)[0].w == ws.w
    chain = d.linkage.chain1
    assert lr.Chain(*(np.array(v) for v in (chain.s, chain.n, chain.r, chain.p)), chain.l) == chain
    assert d.linkage.mirrored(np.array([0.0, 1.0, 0.0])) == d.linkage.mirrored((0, 1, 0))


@pytest.mark.parametrize("bad", [[40], [40, 50, 60], ["a", "b"], "ab", 5, None.__class__, [40, 1j], {"a": 1}])
@pytest.mark.parametrize("name", ["bounds_a", "bounds_c", "bounds_l2"])
def test_bad_bounds_are_value_errors_naming_the_argument(name, bad):
    with pytest.raises(ValueError, match=name):
        lr.optimize(0.25, **{name: bad}, **QUICK)
    with pytest.raises(ValueError, match=name):
        lr.pareto([0.25], **{name: bad}, **QUICK)


@pytest.mark.parametrize("bad", [[1, 2, 3], "ab", ["x", 1], 7])
def test_bad_axis_ranges_name_the_argument(bad):
    d = lr.Design(60, 3, 62)
    with pytest.raises(ValueError, match="q1_deg"):
        lr.evaluate_workspace(d, q1_deg=bad, q2_deg=[-5, 5])
    with pytest.raises(ValueError, match="q2_deg"):
        lr.evaluate_workspaces([d], q1_deg=[-5, 5], q2_deg=bad)
    if len(np.atleast_1d(np.asarray(bad, dtype=object))) != 3 or isinstance(bad, str):
        with pytest.raises(ValueError, match="normal"):
            d.linkage.mirrored(bad)


# ---------------------------------------------------------------------------------------------------------
# 3. NaN and infinity rows are NaN out, False in the flags


POSES = np.radians([[5.0, -10.0], [0.0, 0.0], [-8.0, 12.0]])


def with_bad_rows(x):
    """``x`` with rows NaN, +inf and -inf inserted at 1, 3 and 5; and the indices of the good rows."""
    bad = np.array([[np.nan, 0.0], [0.0, np.inf], [-np.inf, 0.1]])
    out = np.insert(x, [1, 2, 3], bad, axis=0)
    good = np.array([0, 2, 4])
    return out, good


@pytest.mark.parametrize("func", [lr.jacobian, lr.joint_angles, lr.torque_ratio])
def test_per_pose_functions_give_nan_for_non_finite_rows(func):
    d = lr.Design(60, 3, 62)
    phi, good = with_bad_rows(POSES)
    ref = func(d, POSES)
    out = func(d, phi)
    bad = np.setdiff1d(np.arange(len(phi)), good)
    assert np.isnan(out[bad]).all()  # NaN, not the inf of a singular pose
    np.testing.assert_array_equal(out[good], ref)


def test_ik_of_a_failed_fk_row_is_nan_and_false():
    d = lr.Design(60, 3, 62)
    alpha, ok = lr.ik(d, POSES)
    assert ok.all()
    alpha = np.insert(alpha, 1, [1.5, 1.5], axis=0)  # servo angles no pose produces
    phi, ok_fk = lr.fk(d, alpha)
    assert ok_fk.tolist() == [True, False, True, True] and np.isnan(phi[1]).all()
    back, ok_ik = lr.ik(d, phi)  # used to raise "inputs must be finite"
    assert ok_ik.tolist() == [True, False, True, True] and np.isnan(back[1]).all()
    np.testing.assert_allclose(back[ok_ik], alpha[ok_ik], atol=1e-9)
    phi_bad, good = with_bad_rows(POSES)
    a, ok = lr.ik(d, phi_bad)
    assert ok.tolist() == [True, False, True, False, True, False] and np.isnan(a[~ok]).all()
    np.testing.assert_array_equal(a[good], lr.ik(d, POSES)[0])


def test_pair_functions_give_nan_for_non_finite_rows_in_either_input():
    d = lr.Design(60, 3, 62)
    alpha = lr.ik(d, POSES)[0]
    phi_bad, good = with_bad_rows(POSES)
    alpha_bad, _ = with_bad_rows(alpha)
    alpha_ok = np.insert(alpha, [1, 2, 3], 0.0, axis=0)
    phi_ok = np.insert(POSES, [1, 2, 3], 0.0, axis=0)
    bad = np.setdiff1d(np.arange(6), good)
    ref = lr.closure_residuals(d, POSES, alpha)
    ref_jx, ref_jq = lr.closure_jacobians(d, POSES, alpha)
    for p, a in ((phi_bad, alpha_ok), (phi_ok, alpha_bad)):
        res = lr.closure_residuals(d, p, a)
        assert np.isnan(res[bad]).all()
        np.testing.assert_array_equal(res[good], ref)
        jx, jq = lr.closure_jacobians(d, p, a)
        assert np.isnan(jx[bad]).all() and np.isnan(jq[bad]).all()
        np.testing.assert_array_equal(jx[good], ref_jx)
        np.testing.assert_array_equal(jq[good], ref_jq)


@pytest.mark.parametrize("method", ["newton", "lm", "poly", "poly-newton", "exact"])
def test_fk_and_fk_modes_give_nan_for_non_finite_rows(method):
    d = lr.Design(60, 3, 62)
    alpha = lr.ik(d, POSES)[0]
    alpha_bad, good = with_bad_rows(alpha)
    phi, ok, it, res = lr.fk(d, alpha_bad, method, full_output=True)
    assert ok.tolist() == [True, False, True, False, True, False]
    assert np.isnan(phi[~ok]).all() and (it[~ok] == -1).all() and np.isnan(res[~ok]).all()
    ref = lr.fk(d, alpha, method)[0]
    np.testing.assert_array_equal(phi[good], ref)
    modes, count = lr.fk_modes(d, alpha_bad)
    assert (count[~ok] == 0).all() and np.isnan(modes[~ok]).all() and (count[good] >= 1).all()


def test_a_gait_cover_must_still_be_finite():
    with pytest.raises(ValueError, match=r"cover\[1\] contains NaN"):
        lr.optimize(None, cover=[[0.0, 0.0], [np.nan, 0.0]], **QUICK)


# ---------------------------------------------------------------------------------------------------------
# 4. Workspace maps cannot be made writeable


def array_chain(a):
    """``a`` and every ndarray in its ``base`` chain."""
    out = []
    while isinstance(a, np.ndarray):
        out.append(a)
        a = a.base
    return out


def assert_cannot_be_made_writeable(ws):
    arrays = [ws.real, ws.valid, ws.lambda_, ws.max_joint_angle, ws.det_jx, ws.det_jq, ws.phi1, ws.phi2]
    assert all(a is not None for a in arrays)
    first = [a.copy() for a in arrays]
    for a in arrays:
        for x in array_chain(a):
            with pytest.raises(ValueError):
                x.setflags(write=True)
            with pytest.raises(ValueError):
                x.flags.writeable = True
            with pytest.raises(ValueError):
                x.reshape(-1)[0] = 1
        if isinstance(a.base, np.ndarray):
            with pytest.raises(ValueError):
                a.base.setflags(write=True)
    second = [ws.real, ws.valid, ws.lambda_, ws.max_joint_angle, ws.det_jx, ws.det_jq, ws.phi1, ws.phi2]
    for a, b in zip(first, second):
        np.testing.assert_array_equal(a, b)
        assert not b.flags.writeable


def test_workspace_maps_and_their_base_cannot_be_made_writeable():
    ws = lr.evaluate_workspace(lr.Design(60, 3, 62))
    assert isinstance(ws.lambda_.base, np.ndarray)  # a view of the float block, which is refused too
    assert_cannot_be_made_writeable(ws)
    assert_cannot_be_made_writeable(pickle.loads(pickle.dumps(ws)))
    assert_cannot_be_made_writeable(copy.deepcopy(ws))


# ---------------------------------------------------------------------------------------------------------
# 5. An empty cover is refused


@pytest.mark.parametrize("w_min", [None, 0.25])
def test_empty_cover_is_refused(w_min):
    with pytest.raises(ValueError, match="cover"):
        lr.optimize(w_min, cover=np.zeros((0, 2)), **QUICK)
    with pytest.raises(ValueError, match="cover"):
        lr.optimize(w_min, cover=[], **QUICK)
    with pytest.raises(ValueError, match="cover"):
        lr.pareto([0.25], cover=np.zeros((0, 2)), **QUICK)


# ---------------------------------------------------------------------------------------------------------
# 6. Pickling of every public class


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
    objects = [
        d, d.linkage, link, d.linkage.chain1, link.chain2,
        lr.evaluate_workspace(d), lr.evaluate_workspace(d, maps=False, joint_limit_deg="none"),
        lr.evaluate_workspace(link, maps=False), lr.fit_polynomial(d),
        lr.DesignProblem.from_file(ROOT / "designs" / "humanoid-optimize.toml"),
    ]
    for x in objects:
        for y in round_trips(x):
            assert type(y) is type(x) and y == x, type(x)
    ws = objects[5]
    for y in round_trips(ws):
        for name in ("real", "valid", "lambda_", "max_joint_angle", "det_jx", "det_jq"):
            np.testing.assert_array_equal(getattr(y, name), getattr(ws, name))
        assert y.to_dict() == ws.to_dict()
    assert objects[6].joint_limit_deg == math.inf and round_trips(objects[6])[0].joint_limit_deg == math.inf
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


# ---------------------------------------------------------------------------------------------------------
# 7. One schema for dicts


EVALUATION_KEYS = {"design", "w", "eta", "n_valid", "n_total", "feasible", "w_violation", "cover_violation",
                   "cover_valid"}


def test_optimum_dict_is_the_serde_design_optimum():
    o = lr.optimize(0.25, **QUICK)
    d = o.to_dict()
    assert set(d) == {"best", "closest", "evaluations", "starts", "interrupted"} and d["interrupted"] is False
    assert set(d["best"]) == EVALUATION_KEYS and d["closest"] is None
    # The CLI prints the same dict plus its input echo, `settings`.
    r = subprocess.run([cli_binary(), "optimize", "--w-min", "0.25", "--json"], capture_output=True, text=True,
                       timeout=120)
    cli = json.loads(r.stdout)
    assert set(cli) - {"settings"} == set(d) and set(cli["best"]) == EVALUATION_KEYS
    assert cli["best"]["eta"] == lr.optimize(0.25).eta
    assert set(d["best"]["design"]) == {"a", "b", "c", "l2"}
    assert d["best"]["design"] == o.design.to_dict() and d["best"]["eta"] == o.eta and d["evaluations"] == o.evaluations
    assert all(set(s) == {"start", "end", "score", "best_feasible_eta", "evaluations", "rounds", "stop"} for s in d["starts"])
    assert json.loads(json.dumps(d)) == d  # plain JSON values only
    infeasible = lr.optimize(0.99, **QUICK).to_dict()
    assert infeasible["best"] is None and set(infeasible["closest"]) == EVALUATION_KEYS


def test_pareto_dict_rows_hold_optimum_dicts():
    front = lr.pareto([0.3, 0.2], **QUICK)
    d = front.to_dict()
    assert set(d) == {"rows", "interrupted"} and d["interrupted"] is False
    assert d["rows"] == [{"w_min": r.w_min, "optimum": r.to_dict()} for r in front.rows]
    assert [r["w_min"] for r in d["rows"]] == [0.2, 0.3] and json.loads(json.dumps(d)) == d


def cli_binary():
    """The `linkage` CLI: $LINKAGE_BIN, else the workspace's target/{release,debug}/linkage (built by
    `cargo build`; `scripts/test.sh` builds it before the Python suite)."""
    candidates = [os.environ.get("LINKAGE_BIN")]
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    candidates += [target / "release" / "linkage", target / "debug" / "linkage"]
    for c in candidates:
        if c and Path(c).is_file() and os.access(c, os.X_OK):
            return str(c)
    pytest.skip("the linkage CLI is not built (cargo build --release, or set LINKAGE_BIN)")


def keys_and_nesting(x):
    if isinstance(x, dict):
        return {k: keys_and_nesting(v) for k, v in x.items()}
    if isinstance(x, list):
        return [keys_and_nesting(v) for v in x]
    return type(x).__name__ if x is not None else "null"


@pytest.mark.parametrize(
    "cli, kwargs",
    [
        ([], {}),
        (["--joint-limit", "none"], dict(joint_limit_deg="none")),
        (["--range", "30", "--step", "1", "--joint-limit", "25"], dict(range_deg=30, step_deg=1.0, joint_limit_deg=25)),
        (["--q1-range=-10:20", "--q2-range=-5:5", "--step", "0.5"], dict(q1_deg=(-10, 20), q2_deg=(-5, 5), step_deg=0.5)),
    ],
)
def test_workspace_dict_is_the_cli_workspace_json(cli, kwargs):
    r = subprocess.run([cli_binary(), "workspace", "--a", "60", "--c", "3", "--l2", "62", *cli, "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    expected = json.loads(r.stdout)
    got = lr.evaluate_workspace(lr.Design(60, 3, 62), maps=False, **kwargs).to_dict()
    assert got == expected
    assert lr.evaluate_workspace(lr.Design(60, 3, 62), **kwargs).to_dict() == expected  # maps stay out
    # The Python CLI prints the same dict.
    if not kwargs or "range_deg" in kwargs:
        py = subprocess.run([sys.executable, "-m", "linkage_rs", "workspace", "--a", "60", "--c", "3", "--l2", "62",
                             *[a for a in cli if a != "none"], "--json"] if "none" not in cli else
                            [sys.executable, "-m", "linkage_rs", "workspace", "--a", "60", "--c", "3", "--l2", "62", "--json"],
                            capture_output=True, text=True, timeout=120)
        assert py.returncode == 0, py.stderr
        if "none" not in cli:
            assert json.loads(py.stdout) == expected


def test_workspace_dict_of_a_design_file_has_the_cli_keys():
    path = ROOT / "designs" / "humanoid-example.toml"
    r = subprocess.run([cli_binary(), "workspace", "--linkage", str(path), "--json"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    expected = json.loads(r.stdout)
    got = lr.evaluate_workspace(lr.Linkage.from_file(path), maps=False).to_dict()
    assert set(got) == set(expected) and keys_and_nesting(got["settings"]) == keys_and_nesting(expected["settings"])
    assert {k: v for k, v in got.items() if k != "design"} == {k: v for k, v in expected.items() if k != "design"}
    assert lr.Linkage.from_dict(got["design"]) == lr.Linkage.from_dict(expected["design"])


def test_workspace_dict_maps_are_an_extra_key():
    ws = lr.evaluate_workspace(lr.Design(60, 3, 62), range_deg=5, step_deg=1.0)
    d = ws.to_dict(maps=True)
    assert {k: v for k, v in d.items() if k != "maps"} == ws.to_dict()
    assert d["maps"]["lambda"] is ws.lambda_ and d["maps"]["phi1"].shape == (11,)
    assert lr.evaluate_workspace(lr.Design(60, 3, 62), maps=False).to_dict(maps=True)["maps"]["real"] is None


# ---------------------------------------------------------------------------------------------------------
# 8. Out of memory is MemoryError, not an abort


OOM_SCRIPT = textwrap.dedent(
    """
    import resource, sys
    import numpy as np
    import linkage_rs as lr

    d = lr.Design(60, 3, 62)
    case, n = sys.argv[1], int(sys.argv[2])
    small = np.zeros((10, 2))
    calls = {
        "ik": lambda x: lr.ik(d, x),
        "jacobian": lambda x: lr.jacobian(d, x),
        "joint_angles": lambda x: lr.joint_angles(d, x),
        "torque_ratio": lambda x: lr.torque_ratio(d, x),
        "closure_residuals": lambda x: lr.closure_residuals(d, x, x),
        "closure_jacobians": lambda x: lr.closure_jacobians(d, x, x),
        "fk": lambda x: lr.fk(d, x),
        "fk_modes": lambda x: lr.fk_modes(d, x),
    }
    grids = {
        # 7001 x 7001 points (49 M, under the 50 M map limit): 1.7 GB of maps.
        "evaluate_workspace": lambda: lr.evaluate_workspace(d, range_deg=25, step_deg=25 / 3500),
        # The same size of real map alone: 49 MB, against 16 MB of room (below).
        "real_region": lambda: lr.real_region(d, range_deg=90, step_deg=90 / 3500),
        # A grid too fine to count (the core refuses 1e7 intervals an axis).
        "overflow": lambda: lr.evaluate_workspace(d, range_deg=90, step_deg=1e-15, maps=False),
    }
    if case in calls:
        calls[case](small)  # the pool's threads exist before the limit
        x = np.zeros((n, 2))  # address space only: the pages are never touched
        run = lambda: calls[case](x)
    else:
        grids["evaluate_workspace"].__call__  # noqa
        lr.evaluate_workspace(d, range_deg=5, step_deg=1.0)
        run = grids[case]
    vm = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmSize:")) * 1024
    # Half a gigabyte more than now: every other output here needs more than a gigabyte.
    limit = vm + (16 if case == "real_region" else 512) * 2**20
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    try:
        run()
    except MemoryError as e:
        print("MemoryError:", e)
    except ValueError as e:
        print("ValueError:", e)
    else:
        print("no error")
        sys.exit(3)
    """
)

OOM_CASES = [
    ("ik", 100_000_000),  # 1.7 GB out
    ("jacobian", 64_000_000),  # 2 GB
    ("joint_angles", 64_000_000),
    ("torque_ratio", 200_000_000),  # 1.8 GB
    ("closure_residuals", 100_000_000),
    ("closure_jacobians", 40_000_000),
    ("fk", 64_000_000),
    ("fk_modes", 8_000_000),  # 2.1 GB
    ("evaluate_workspace", 0),
    ("real_region", 0),
    ("overflow", 0),
]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs RLIMIT_AS and /proc")
@pytest.mark.parametrize("case, n", OOM_CASES, ids=[c for c, _ in OOM_CASES])
def test_out_of_memory_is_a_python_error_not_an_abort(case, n):
    r = subprocess.run([sys.executable, "-c", OOM_SCRIPT, case, str(n)], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "RAYON_NUM_THREADS": "2"})
    assert r.returncode == 0, (r.returncode, r.stdout, r.stderr[-2000:])
    if case == "overflow":
        assert "ValueError:" in r.stdout and "intervals on one axis is too many" in r.stdout, r.stdout
    elif case == "evaluate_workspace":
        assert "MemoryError:" in r.stdout and "GB" in r.stdout, r.stdout
    elif case == "real_region":
        assert "MemoryError:" in r.stdout and "real-solution map" in r.stdout, r.stdout
    else:
        assert "MemoryError:" in r.stdout and "cannot allocate" in r.stdout, r.stdout


def test_a_workspace_state_whose_grid_overflows_is_refused():
    ws = lr.evaluate_workspace(lr.Design(60, 3, 62), maps=False)
    func, (state,) = ws.__reduce__()
    design, grid, summary, maps = state
    huge = (grid[0], grid[1], 2**40, grid[3], grid[4], 2**40, grid[6])
    with pytest.raises(ValueError, match=r"1099511627776 x 1099511627776 points is too large"):
        func((design, huge, summary, maps))


# ---------------------------------------------------------------------------------------------------------
# 9. The pool: capped at the cores, small batches on the calling thread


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


# ---------------------------------------------------------------------------------------------------------
# 10. fk's residual is measured at the pose returned


@pytest.mark.parametrize("method", ["newton", "lm", "poly", "poly-newton", "exact"])
def test_fk_residual_is_that_of_the_returned_pose(method):
    d = lr.Design(60, 3, 62)
    phi_in = np.radians([[10.0, -5.0], [5.0, -10.0], [-12.0, 8.0], [0.0, 0.0], [3.0, 14.0]])
    alpha, _ = lr.ik(d, phi_in)
    phi, ok, it, res = lr.fk(d, alpha, method, full_output=True)
    assert ok.all()
    eq = lr.closure_residuals(d, phi, alpha)
    # eq1 is the chain of alpha2 (chain 2), eq2 that of alpha1: rod-length errors |eq_k| / (2 l_k), mm.
    l1, l2 = d.linkage.chain1.l, d.linkage.chain2.l
    measured = np.maximum(np.abs(eq[:, 0]) / (2 * l2), np.abs(eq[:, 1]) / (2 * l1))
    np.testing.assert_allclose(res, measured, rtol=1e-12, atol=0)
    if method == "newton":
        # Newton at the pose (10, -5) deg: the residual of the returned pose (about 1e-12 mm here), not the
        # pre-step one the solver reports (6.29e-7 mm in the issue).
        assert res[0] < 1e-10


# ---- long calls stop on Ctrl-C; grids beyond any use are refused ----------------------------------------

INTERRUPT_SCRIPT = textwrap.dedent("""
    import sys, time, linkage_rs as lr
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


def test_grids_over_a_billion_poses_are_refused_with_their_size():
    d = lr.Design.preset("paper-2")
    with pytest.raises(ValueError, match="over the limit"):
        lr.evaluate_workspace(d, range_deg=25.0, step_deg=1e-5, maps=False)


def test_real_region_refusal_suggests_only_what_it_takes():
    with pytest.raises(ValueError) as e:
        lr.real_region(lr.Design.preset("paper-2"), 90.0, 0.01)
    assert "coarser step" in str(e.value) and "maps=False" not in str(e.value)


def test_a_tolerance_that_would_accept_a_rough_pose_is_refused():
    d = lr.Design.preset("paper-2")
    with pytest.raises(ValueError, match=r"tolerance = 1e300"):
        lr.fk(d, np.radians([[10.0, -5.0]]), "newton", tolerance=1e300)
