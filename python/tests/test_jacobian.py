"""Jacobians against finite differences of independent numpy routes; torque ratio and joint angles."""

from __future__ import annotations

import numpy as np

import linkage_rs as lr
from numpy_reference import paper_ik, paper_residuals


def test_closure_jacobians_match_finite_differences_of_eqs_5_6(design, design_params):
    a, b, c, l2 = design_params
    rng = np.random.default_rng(5)
    phi = rng.uniform(-0.6, 0.6, size=(300, 2))
    alpha = rng.uniform(-0.6, 0.6, size=(300, 2))
    jx, jq = lr.closure_jacobians(design, phi, alpha)
    assert jx.shape == jq.shape == (300, 2, 2)
    h = 1e-6

    def eqs(p, al):
        return np.stack(paper_residuals(a, b, c, l2, p[:, 0], p[:, 1], al[:, 0], al[:, 1]), axis=1)

    scale = (a + c + b + l2) ** 2
    for j in range(2):
        dp = np.zeros_like(phi)
        dp[:, j] = h
        fd_x = (eqs(phi + dp, alpha) - eqs(phi - dp, alpha)) / (2 * h)
        fd_q = (eqs(phi, alpha + dp) - eqs(phi, alpha - dp)) / (2 * h)
        np.testing.assert_allclose(jx[:, :, j], fd_x, rtol=0, atol=1e-6 * scale)
        np.testing.assert_allclose(jq[:, :, j], fd_q, rtol=0, atol=1e-6 * scale)
    # Jq is anti-diagonal: eq1 depends on alpha2 only, eq2 on alpha1 only.
    assert np.abs(jq[:, 0, 0]).max() == 0 and np.abs(jq[:, 1, 1]).max() == 0


def test_velocity_jacobian_is_the_inverse_of_the_ik_derivative(design, design_params):
    """J = dphi/dalpha = (dalpha/dphi)^-1, with dalpha/dphi from central differences of the numpy IK."""
    a, b, c, l2 = design_params
    rng = np.random.default_rng(9)
    phi = rng.uniform(-0.3, 0.3, size=(400, 2))
    j = lr.jacobian(design, phi)
    ok = np.isfinite(j).all(axis=(1, 2))
    assert ok.sum() > 50
    h = 1e-6
    k = np.empty((len(phi), 2, 2))
    for col in range(2):
        dp = np.zeros_like(phi)
        dp[:, col] = h
        k[:, :, col] = (paper_ik(a, b, c, l2, phi + dp) - paper_ik(a, b, c, l2, phi - dp)) / (2 * h)
    fine = ok & np.isfinite(k).all(axis=(1, 2)) & (np.abs(np.linalg.det(np.where(np.isfinite(k), k, 0))) > 1e-3)
    expected = np.linalg.inv(k[fine])
    np.testing.assert_allclose(j[fine], expected, rtol=1e-5, atol=1e-6)


def test_torque_ratio_from_jacobian(design, poses):
    lam = lr.torque_ratio(design, poses)
    j = lr.jacobian(design, poses)
    _, ok = lr.ik(design, poses)
    assert lam.shape == (len(poses),) and lam.dtype == np.float64
    expected = np.linalg.norm(np.swapaxes(j, 1, 2) @ np.ones(2), axis=1) / np.sqrt(2)
    finite = np.isfinite(j).all(axis=(1, 2))
    np.testing.assert_allclose(lam[finite], expected[finite], rtol=1e-12)
    assert np.isnan(lam[~ok]).all()


def test_joint_angles_match_numpy(design, design_params, poses):
    """Housing axes along the neutral rod (+x): Rz(alpha) x on the crank, R(phi) x on the foot."""
    a, b, c, l2 = design_params
    ang = lr.joint_angles(design, poses)
    alpha, ok = lr.ik(design, poses)
    assert ang.shape == (len(poses), 4)
    assert np.isnan(ang[~ok]).all()
    p1, p2 = poses[ok, 0], poses[ok, 1]
    c1, s1, c2, s2 = np.cos(p1), np.sin(p1), np.cos(p2), np.sin(p2)
    k = a + c
    for chain, z in ((0, b), (1, -b)):
        al = alpha[ok, chain]
        rp = np.stack([c1 * (-s2 * a) + s1 * z, c2 * a, -s1 * (-s2 * a) + c1 * z], 1)
        q = np.stack([l2 - k * np.sin(al), -c + k * np.cos(al), np.full_like(al, z)], 1)
        w = q - rp
        w /= np.linalg.norm(w, axis=1, keepdims=True)
        crank = np.arccos(np.clip(w[:, 0] * np.cos(al) + w[:, 1] * np.sin(al), -1, 1))
        foot = np.arccos(np.clip(w[:, 0] * c1 * c2 + w[:, 1] * s2 - w[:, 2] * s1 * c2, -1, 1))
        np.testing.assert_allclose(ang[ok, 2 * chain], crank, atol=1e-7)
        np.testing.assert_allclose(ang[ok, 2 * chain + 1], foot, atol=1e-7)
