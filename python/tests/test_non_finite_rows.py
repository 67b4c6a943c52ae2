"""NaN and infinite rows of a batch: NaN out and False in the flags, the other rows as without them."""

from __future__ import annotations

import numpy as np
import pytest

import linkage_rs as lr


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
