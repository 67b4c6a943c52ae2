"""Signatures with the real defaults: no `...` in any public signature, the written-out defaults equal to
what a call without them uses."""

from __future__ import annotations

import inspect
import pydoc

import pytest

import linkage_rs as lr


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
