"""Forward kinematics against scipy.optimize.fsolve on the paper's eqs. (5)-(6), and the polynomial of
eqs. (11)-(13) against numpy.linalg.pinv."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import fsolve

import linkage_rs as lr
from numpy_reference import paper_ik, paper_residuals


@pytest.fixture
def servo_poses(design_params):
    a, b, c, l2 = design_params
    rng = np.random.default_rng(21)
    phi = rng.uniform(-0.3, 0.3, size=(60, 2))
    alpha = paper_ik(a, b, c, l2, phi)
    keep = ~np.isnan(alpha).any(axis=1)
    return phi[keep], alpha[keep]


def _fsolve(a, b, c, l2, alpha, x0):
    scale = (a + c + b + l2) ** 2

    def f(x):
        return np.array(paper_residuals(a, b, c, l2, x[0], x[1], alpha[0], alpha[1])) / scale

    x, info, ier, _ = fsolve(f, x0, full_output=True, xtol=1e-13)
    return x, ier == 1


@pytest.mark.parametrize("method", ["newton", "lm", "exact"])
def test_fk_matches_fsolve_on_eqs_5_6(design, design_params, servo_poses, method):
    a, b, c, l2 = design_params
    phi_true, alpha = servo_poses
    phi, ok = lr.fk(design, alpha, method)
    assert phi.shape == alpha.shape and ok.dtype == np.bool_
    compared = 0
    for k in range(len(alpha)):
        x, converged = _fsolve(a, b, c, l2, alpha[k], np.zeros(2))
        if not converged or np.abs(x - phi_true[k]).max() > 1e-6:
            continue  # fsolve went to another assembly mode: no reference for this row
        assert ok[k]
        np.testing.assert_allclose(phi[k], x, atol=1e-8)
        compared += 1
    assert compared >= 0.8 * len(alpha)


@pytest.mark.parametrize("method", ["newton", "lm", "exact", "poly-newton"])
def test_fk_inverts_ik(design, servo_poses, method):
    phi_true, alpha = servo_poses
    inside = np.abs(phi_true).max(axis=1) < np.radians(14)
    phi, ok = lr.fk(design, alpha[inside], method)
    assert ok.all()
    tol = 1e-4 if method == "poly-newton" else 1e-9
    np.testing.assert_allclose(phi, phi_true[inside], atol=tol)


def _pinv_fit(a, b, c, l2):
    """Eqs. (12)-(13): A x = B over the reachable poses of the [-15, 15] deg grid, step 0.5 deg."""
    axis = np.radians(np.arange(-15, 15.25, 0.5))
    p1, p2 = (g.ravel() for g in np.meshgrid(axis, axis, indexing="ij"))
    phi = np.stack([p1, p2], 1)
    alpha = paper_ik(a, b, c, l2, phi)
    keep = ~np.isnan(alpha).any(axis=1)
    al, phi = alpha[keep], phi[keep]
    A = np.stack([np.ones(len(al)), al[:, 0], al[:, 1], al[:, 0] ** 2, al[:, 1] ** 2, al[:, 0] * al[:, 1]], 1)
    x = np.linalg.pinv(A) @ phi  # (6, 2): the a and b coefficients of eq. (11)
    return x, al, phi


def _poly(x, al):
    A = np.stack([np.ones(len(al)), al[:, 0], al[:, 1], al[:, 0] ** 2, al[:, 1] ** 2, al[:, 0] * al[:, 1]], 1)
    return A @ x


def test_polynomial_matches_pinv_of_eqs_11_13(design, design_params):
    a, b, c, l2 = design_params
    x, al, phi = _pinv_fit(a, b, c, l2)
    fit = lr.fit_polynomial(design)
    assert fit.degree == 2 and (fit.range_deg, fit.step_deg) == (15.0, 0.5)
    got, ok = lr.fk(design, al, "poly", fit=fit)
    assert ok.all()
    np.testing.assert_allclose(got, _poly(x, al), atol=1e-9)
    # Same fitting error as numpy's fit, in degrees.
    err = np.degrees(np.linalg.norm(_poly(x, al) - phi, axis=1))
    assert fit.fit_error["points"] == len(al)
    assert fit.fit_error["max_deg"] == pytest.approx(err.max(), rel=1e-6)
    # The default fit of method="poly" is this one.
    np.testing.assert_array_equal(lr.fk(design, al[:50], "poly")[0], got[:50])
    # Outside the fitted servo box the polynomial refuses rather than extrapolates.
    (lo1, hi1), _ = fit.servo_box
    out, ok_out = lr.fk(design, np.array([[hi1 + 0.1, 0.0]]), "poly", fit=fit)
    assert not ok_out[0] and np.isnan(out).all()


def test_polynomial_json_round_trip():
    d = lr.Design.preset("paper-2")
    fit = lr.fit_polynomial(d, degree=4)
    again = lr.PolynomialFit.from_json(fit.to_json())
    al = lr.ik(d, np.radians([[3.0, -7.0], [-10.0, 12.0]]))[0]
    np.testing.assert_array_equal(lr.fk(d, al, "poly", fit=fit)[0], lr.fk(d, al, "poly", fit=again)[0])
    assert fit.test_error["max_deg"] < lr.fit_polynomial(d, degree=2).test_error["max_deg"]
    with pytest.raises(lr.LinkageError):
        lr.PolynomialFit.from_json("{}")
    with pytest.raises(lr.LinkageError):
        lr.fit_polynomial(d, degree=0)
    with pytest.raises(ValueError, match="another linkage"):
        lr.fk(lr.Design.preset("paper-3"), al, "poly", fit=fit)


def test_all_modes_close_the_paper_equations(design, design_params, servo_poses):
    a, b, c, l2 = design_params
    phi_true, alpha = servo_poses
    modes, count = lr.fk_modes(design, alpha)
    assert modes.shape == (len(alpha), 16, 2) and count.dtype == np.int64
    scale = (a + c + b + l2) ** 2
    for k in range(len(alpha)):
        m = modes[k, : count[k]]
        assert count[k] >= 1 and np.isnan(modes[k, count[k]:]).all()
        eq1, eq2 = paper_residuals(a, b, c, l2, m[:, 0], m[:, 1], alpha[k, 0], alpha[k, 1])
        assert np.abs(eq1).max() < 1e-8 * scale and np.abs(eq2).max() < 1e-8 * scale
        assert np.abs(m - phi_true[k]).max(axis=1).min() < 1e-9  # the physical pose is one of them


def test_fk_options_and_errors():
    d = lr.Design.preset("paper-2")
    alpha = lr.ik(d, np.radians([[5.0, -10.0], [12.0, 8.0]]))[0]
    phi, ok, it, res = lr.fk(d, alpha, full_output=True)
    # The residual is measured at the pose returned (test_fk_residual_is_that_of_the_returned_pose checks it against closure_residuals).
    assert it.dtype == np.int64 and (it >= 1).all() and (res < 1e-4).all()
    warm, ok_w, it_w, _ = lr.fk(d, alpha, start=lr.fk(d, alpha)[0], full_output=True)
    assert ok_w.all() and (it_w <= it).all()
    with pytest.raises(ValueError, match="unknown method"):
        lr.fk(d, alpha, "bisection")
    with pytest.raises(ValueError, match="one row per row"):
        lr.fk(d, alpha, start=np.zeros((3, 2)))
    # NaN or infinity in alpha or start: that row fails (NaN, False, -1), the others are solved.
    phi_nan, ok_nan = lr.fk(d, [[np.nan, 0.0]])
    assert not ok_nan[0] and np.isnan(phi_nan).all()
    phi_s, ok_s, it_s, res_s = lr.fk(d, alpha, start=[[0.0, 0.0], [np.inf, 0.0]], full_output=True)
    assert ok_s.tolist() == [True, False] and it_s[1] == -1 and np.isnan(res_s[1]) and np.isnan(phi_s[1]).all()
    with pytest.raises(ValueError, match="tolerance"):
        lr.fk(d, alpha, "exact", tolerance=1e-9)
    with pytest.raises(lr.LinkageError):
        lr.fk(d, alpha, "newton", tolerance=0.0)
    # Servo angles no pose can produce: NaN and False, not an exception.
    phi, ok = lr.fk(d, np.array([[1.5, 1.5]]), "newton")
    assert not ok[0] and np.isnan(phi).all()
    phi, ok = lr.fk(d, np.array([[1.5, 1.5]]), "exact")
    assert not ok[0]
    assert lr.fk_modes(d, np.array([[1.5, 1.5]]))[1][0] == 0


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
