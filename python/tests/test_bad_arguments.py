"""Bad arguments are ValueErrors naming the argument: bounds and axis ranges as any sequence of two numbers,
a cover empty or not finite, a tolerance too loose, grids beyond any use."""

from __future__ import annotations

import numpy as np
import pytest

import linkage_rs as lr

QUICK = dict(starts=1, max_evaluations=40)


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


def test_a_gait_cover_must_still_be_finite():
    with pytest.raises(ValueError, match=r"cover\[1\] contains NaN"):
        lr.optimize(None, cover=[[0.0, 0.0], [np.nan, 0.0]], **QUICK)


@pytest.mark.parametrize("w_min", [None, 0.25])
def test_empty_cover_is_refused(w_min):
    with pytest.raises(ValueError, match="cover"):
        lr.optimize(w_min, cover=np.zeros((0, 2)), **QUICK)
    with pytest.raises(ValueError, match="cover"):
        lr.optimize(w_min, cover=[], **QUICK)
    with pytest.raises(ValueError, match="cover"):
        lr.pareto([0.25], cover=np.zeros((0, 2)), **QUICK)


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
