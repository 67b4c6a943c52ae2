"""IK against the paper's expanded eqs. (7)-(10) in numpy, and the closure against eqs. (5)-(6)."""

from __future__ import annotations

import numpy as np
import pytest

import linkage_rs as lr
from numpy_reference import paper_coefficients, paper_ik, paper_residuals


def test_ik_matches_paper_equations(design, design_params, poses):
    a, b, c, l2 = design_params
    alpha, ok = lr.ik(design, poses)
    ref = paper_ik(a, b, c, l2, poses)
    ref_ok = ~np.isnan(ref).any(axis=1)
    assert alpha.shape == (len(poses), 2) and alpha.dtype == np.float64
    assert ok.shape == (len(poses),) and ok.dtype == np.bool_
    np.testing.assert_array_equal(ok, ref_ok)
    assert 0 < ok.sum() < len(poses), "the pose set must contain reachable and unreachable rows"
    np.testing.assert_allclose(alpha[ok], ref[ok], rtol=0, atol=1e-11)
    assert np.isnan(alpha[~ok]).all()


def test_physical_root_is_the_minus_root_of_eq10(design, design_params, poses):
    """The literal eq. (10), t = (-e1 - sqrt(e1^2 - (e3 - e2)(e3 + e2))) / (e3 - e2), where it is well defined."""
    a, b, c, l2 = design_params
    alpha, ok = lr.ik(design, poses)
    (a1, a2, a3), (b1, b2, b3) = paper_coefficients(a, b, c, l2, poses[:, 0], poses[:, 1])
    for col, (e1, e2, e3) in ((0, (b1, b2, b3)), (1, (a1, a2, a3))):
        well = ok & (np.abs(e3 - e2) > 1e-3 * np.abs(e1))
        disc = e1[well] ** 2 - (e3[well] - e2[well]) * (e3[well] + e2[well])
        t = (-e1[well] - np.sqrt(disc)) / (e3[well] - e2[well])
        np.testing.assert_allclose(alpha[well, col], 2 * np.arctan(t), rtol=0, atol=1e-9)


def test_ik_closes_the_paper_equations(design, design_params, poses):
    a, b, c, l2 = design_params
    alpha, ok = lr.ik(design, poses)
    eq1, eq2 = paper_residuals(a, b, c, l2, poses[ok, 0], poses[ok, 1], alpha[ok, 0], alpha[ok, 1])
    scale = (a + c + b + l2) ** 2
    assert np.abs(eq1).max() < 1e-11 * scale and np.abs(eq2).max() < 1e-11 * scale


def test_closure_residuals_equal_paper_eqs_5_6_at_any_pair(design, design_params):
    a, b, c, l2 = design_params
    rng = np.random.default_rng(11)
    phi = rng.uniform(-1, 1, size=(500, 2))
    alpha = rng.uniform(-1, 1, size=(500, 2))
    res = lr.closure_residuals(design, phi, alpha)
    eq1, eq2 = paper_residuals(a, b, c, l2, phi[:, 0], phi[:, 1], alpha[:, 0], alpha[:, 1])
    scale = (a + c + b + l2) ** 2
    np.testing.assert_allclose(res[:, 0], eq1, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(res[:, 1], eq2, rtol=0, atol=1e-10 * scale)
    assert np.abs(eq1).max() > 1.0, "random pairs must not close: the check would be empty"


def test_neutral_pose_and_unreachable_rows():
    d = lr.Design.preset("paper-2")
    alpha, ok = lr.ik(d, np.radians([[0.0, 0.0], [80.0, 80.0], [5.0, -10.0], [-89.0, 89.0]]))
    assert ok.tolist() == [True, False, True, False]
    assert np.abs(alpha[0]).max() < 1e-14
    assert np.isnan(alpha[[1, 3]]).all() and np.isfinite(alpha[[0, 2]]).all()


def _rot(phi1, phi2):
    c1, s1, c2, s2 = np.cos(phi1), np.sin(phi1), np.cos(phi2), np.sin(phi2)
    ry = np.array([[c1, 0, s1], [0, 1, 0], [-s1, 0, c1]])
    rz = np.array([[c2, -s2, 0], [s2, c2, 0], [0, 0, 1]])
    return ry @ rz


def _rodrigues(n, angle, v):
    n = np.asarray(n, float) / np.linalg.norm(n)
    return v * np.cos(angle) + np.cross(n, v) * np.sin(angle) + n * np.dot(n, v) * (1 - np.cos(angle))


def test_general_linkage_closes_its_rods():
    """An asymmetric linkage (tilted servo axes, different cranks and rods): |q(alpha) - R(phi) p| = l."""
    chains = [
        dict(s=(40.0, -5.0, 60.0), n=(0.1, 0.05, 1.0), r=(0.0, 55.0, 4.0), p=(0.0, 50.0, 62.0), l=41.0),
        dict(s=(45.0, -8.0, -55.0), n=(-0.05, 0.1, 1.0), r=(2.0, 62.0, 0.0), p=(0.0, 57.0, -58.0), l=46.0),
    ]
    link = lr.Linkage(*(lr.Chain(**ch) for ch in chains))
    rng = np.random.default_rng(3)
    phi = rng.uniform(-0.4, 0.4, size=(300, 2))
    alpha, ok = lr.ik(link, phi)
    assert ok.sum() > 100
    for (p1, p2), al in zip(phi[ok], alpha[ok]):
        for k, ch in enumerate(chains):
            q = np.array(ch["s"]) + _rodrigues(ch["n"], al[k], np.array(ch["r"]))
            rod = q - _rot(p1, p2) @ np.array(ch["p"])
            assert abs(np.linalg.norm(rod) - ch["l"]) < 1e-9 * ch["l"]
    # The physical branch passes through the neutral assembly: continuity from phi = 0.
    small, _ = lr.ik(link, np.array([[0.0, 0.0], [1e-4, -1e-4]]))
    assert np.abs(small[1] - small[0]).max() < 1e-2


def test_linkage_from_chain_vectors_equals_design(design_params, poses):
    """The SPEC table's chains give the same linkage as Design."""
    a, b, c, l2 = design_params
    z = (0.0, 0.0, 1.0)
    link = lr.Linkage(
        lr.Chain((l2, -c, b), z, (0.0, a + c, 0.0), (0.0, a, b), l2),
        lr.Chain((l2, -c, -b), z, (0.0, a + c, 0.0), (0.0, a, -b), l2),
    )
    d = lr.Design(a, c, l2, b=b)
    assert link == d.linkage
    np.testing.assert_array_equal(lr.ik(link, poses)[0], lr.ik(d, poses)[0])


@pytest.mark.parametrize("name", ["paper-1", "paper-2", "paper-3", "paper-fig4"])
def test_presets_neutral_is_zero(name):
    d = lr.Design.preset(name)
    assert d.linkage.neutral_servo_angles == pytest.approx((0.0, 0.0), abs=1e-14)


def test_many_blocks_match_one_block_and_report_the_first_bad_row():
    """More rows than one parallel block (4096): the pool path gives the numbers of the one-block path
    (and of numpy), and a NaN far into the array fails that row alone."""
    a, b, c, l2 = 60.0, 68.4, 3.0, 62.0
    d = lr.Design(a, c, l2, b=b)
    n = 3 * 4096 + 17
    phi = np.random.default_rng(5).uniform(-0.6, 0.6, size=(n, 2))
    alpha, ok = lr.ik(d, phi)
    ref = paper_ik(a, b, c, l2, phi)
    np.testing.assert_array_equal(ok, ~np.isnan(ref).any(axis=1))
    np.testing.assert_allclose(alpha[ok], ref[ok], rtol=0, atol=1e-11)
    for start in (0, 4090, n - 100):
        alpha_part, ok_part = lr.ik(d, phi[start:start + 100])
        np.testing.assert_array_equal(alpha_part, alpha[start:start + 100])
        np.testing.assert_array_equal(ok_part, ok[start:start + 100])
    jac = lr.jacobian(d, phi)
    np.testing.assert_array_equal(jac[n - 100:], lr.jacobian(d, phi[n - 100:]))
    bad = phi.copy()
    bad[9000, 1] = np.nan
    bad[12000, 0] = np.inf
    # Non-finite rows far into the array (inside a block of the pool path) fail alone: NaN and False; every
    # other row is the clean array's.
    alpha_bad, ok_bad = lr.ik(d, bad)
    keep = np.ones(n, bool)
    keep[[9000, 12000]] = False
    assert not ok_bad[9000] and not ok_bad[12000] and np.isnan(alpha_bad[[9000, 12000]]).all()
    np.testing.assert_array_equal(alpha_bad[keep], alpha[keep])
    np.testing.assert_array_equal(ok_bad[keep], ok[keep])
    jac_bad = lr.jacobian(d, bad)
    assert np.isnan(jac_bad[[9000, 12000]]).all()
    np.testing.assert_array_equal(jac_bad[keep], jac[keep])
