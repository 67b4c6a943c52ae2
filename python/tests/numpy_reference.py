"""Independent numpy implementations of the paper's model, for the cross-checks and the benchmark.

Nothing here calls linkage_rs: the IK is the paper's expanded equations (7)-(10) with the coefficients
a1..a3, b1..b3 written out as printed, the closure is the paper's expanded eqs. (5)-(6), and the
workspace follows SPEC sections 5-6 in plain vector algebra. Angles in radians, lengths in mm.
"""

from __future__ import annotations

import numpy as np

# How far (radians) a joint angle may exceed the joint limit and still count as within it: the library's
# tolerance, restated here (the reference does not read linkage_rs; a test checks that the two agree).
JOINT_LIMIT_TOLERANCE = 1e-9


def paper_coefficients(a, b, c, l2, phi1, phi2):
    """The paper's (a1, a2, a3) of eq. (7) (servo 2) and (b1, b2, b3) of eq. (8) (servo 1), as printed."""
    A, B, C, L2 = a, b, c, l2
    c1, s1, c2, s2 = np.cos(phi1), np.sin(phi1), np.cos(phi2), np.sin(phi2)
    a1 = -2 * A * L2 - 2 * C * L2 - 2 * A * C * c1 * s2 - 2 * C * B * s1 - 2 * A**2 * c1 * s2 - 2 * A * B * s1
    a2 = -2 * C**2 - 2 * A**2 * c2 - 2 * A * C - 2 * C * A * c2
    a3 = (
        2 * C**2 + 2 * A * C * c2 + 2 * A * C + 2 * B * L2 * s1 + L2**2 + 2 * B**2 - 2 * B**2 * c1
        + 2 * A * L2 * c1 * s2 + 2 * A * B * s1 * s2 + 2 * A**2 - L2**2
    )
    b1 = -2 * A * L2 - 2 * C * L2 - 2 * A * C * c1 * s2 + 2 * C * B * s1 - 2 * A**2 * c1 * s2 + 2 * A * B * s1
    b2 = -2 * C**2 - 2 * A**2 * c2 - 2 * A * C - 2 * C * A * c2
    b3 = (
        2 * C**2 + 2 * A * C * c2 + 2 * A * C - 2 * B * L2 * s1 + L2**2 + 2 * B**2 - 2 * B**2 * c1
        + 2 * A * L2 * c1 * s2 - 2 * A * B * s1 * s2 + 2 * A**2 - L2**2
    )
    return (a1, a2, a3), (b1, b2, b3)


def physical_root(e1, e2, e3):
    """The minus root of eq. (10), t = (-e1 - sqrt(D)) / (e3 - e2), as alpha = 2 atan(t); NaN where D < 0.

    Written as (e2 + e3) / (sqrt(D) - e1), the same number without the 0/0 of eq. (10) when e3 = e2.
    """
    disc = e1 * e1 - (e3 - e2) * (e3 + e2)
    with np.errstate(invalid="ignore"):
        t = (e2 + e3) / (np.sqrt(disc) - e1)
    return np.where(disc >= 0, 2 * np.arctan(t), np.nan)


def paper_ik(a, b, c, l2, phi):
    """Eqs. (7)-(10): ``phi (N, 2)`` -> ``alpha (N, 2)`` (columns alpha1, alpha2), NaN where unreachable."""
    phi = np.asarray(phi, dtype=np.float64)
    (a1, a2, a3), (b1, b2, b3) = paper_coefficients(a, b, c, l2, phi[:, 0], phi[:, 1])
    alpha = np.empty_like(phi)
    alpha[:, 0] = physical_root(b1, b2, b3)
    alpha[:, 1] = physical_root(a1, a2, a3)
    return alpha


def paper_residuals(a, b, c, l2, phi1, phi2, alpha1, alpha2):
    """The left-hand sides of the paper's expanded eqs. (5) (servo 2) and (6) (servo 1), as printed."""
    (a1, a2, a3), (b1, b2, b3) = paper_coefficients(a, b, c, l2, phi1, phi2)
    eq1 = a1 * np.sin(alpha2) + a2 * np.cos(alpha2) + a3
    eq2 = b1 * np.sin(alpha1) + b2 * np.cos(alpha1) + b3
    return eq1, eq2


def _workspace_terms(a, b, c, l2, range_deg, step_deg, joint_limit_deg):
    """What both workspace functions need, per grid point: ``(n, real, ok, joint_cosines, det_jx, jq, lam)``.

    IK from eqs. (7)-(10); rods, spherical-joint angles (housings along the neutral rods, carried by the
    crank and by the foot) and ``lambda = |J^T (1, 1)| / sqrt 2`` with ``J = -Jx^-1 Jq`` in vector form.
    """
    n = int(round(2 * range_deg / step_deg)) + 1
    axis = np.radians(np.linspace(-range_deg, range_deg, n))
    phi1, phi2 = (g.ravel() for g in np.meshgrid(axis, axis, indexing="ij"))
    c1, s1, c2, s2 = np.cos(phi1), np.sin(phi1), np.cos(phi2), np.sin(phi2)
    alpha = paper_ik(a, b, c, l2, np.stack([phi1, phi2], axis=1))
    real = ~np.isnan(alpha).any(axis=1)
    k = a + c  # crank radius
    # Within the limit up to JOINT_LIMIT_TOLERANCE beyond it, as linkage_rs counts (poses exactly on it, then,
    # on both sides).
    cos_limit = np.cos(np.radians(joint_limit_deg) + JOINT_LIMIT_TOLERANCE)
    ok = real.copy()
    joint_cosines = []
    jx = np.zeros((phi1.size, 2, 2))
    jq = np.zeros((phi1.size, 2, 2))
    # Rows of Jx, Jq: eq1 is the chain of alpha2 (foot joint z = -B), eq2 the chain of alpha1 (z = +B).
    for chain, (z, row) in enumerate(((b, 1), (-b, 0))):
        al = np.where(real, alpha[:, chain], 0.0)
        ca, sa = np.cos(al), np.sin(al)
        # Foot joint R(phi) p with p = (0, A, z), R = Ry(phi1) Rz(phi2).
        px, py, pz = -s2 * a, c2 * a, np.full_like(phi1, z)
        rpx, rpy, rpz = c1 * px + s1 * pz, py, -s1 * px + c1 * pz
        # Crank joint q = s + Rz(alpha) (0, A + C, 0), s = (L2, -C, z).
        qx, qy, qz = l2 - k * sa, -c + k * ca, np.full_like(phi1, z)
        wx, wy, wz = qx - rpx, qy - rpy, qz - rpz
        wn = np.sqrt(wx * wx + wy * wy + wz * wz)
        # Housings: the neutral rod (+x) turned with the crank, Rz(alpha) x, and with the foot, R(phi) x.
        cos_crank = (wx * ca + wy * sa) / wn
        cos_foot = (wx * c1 * c2 + wy * s2 - wz * s1 * c2) / wn
        ok &= (cos_crank >= cos_limit) & (cos_foot >= cos_limit)
        joint_cosines += [cos_crank, cos_foot]
        # d(Rp)/dphi1 = y x Rp; d(Rp)/dphi2 = (Ry(phi1) z) x Rp = (s1, 0, c1) x Rp.
        d1 = (rpz, np.zeros_like(rpx), -rpx)
        d2 = (-c1 * rpy, c1 * rpx - s1 * rpz, s1 * rpy)
        jx[:, row, 0] = -2 * (wx * d1[0] + wy * d1[1] + wz * d1[2])
        jx[:, row, 1] = -2 * (wx * d2[0] + wy * d2[1] + wz * d2[2])
        # dq/dalpha = z x (q - s) = (-k cos(alpha), -k sin(alpha), 0).
        jq[:, row, chain] = 2 * (wx * (-k * ca) + wy * (-k * sa))
    det = jx[:, 0, 0] * jx[:, 1, 1] - jx[:, 0, 1] * jx[:, 1, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.stack(
            [np.stack([jx[:, 1, 1], -jx[:, 0, 1]], -1), np.stack([-jx[:, 1, 0], jx[:, 0, 0]], -1)], 1
        ) / det[:, None, None]
    j = -inv @ jq
    torques = j.transpose(0, 2, 1) @ np.ones(2)
    lam = np.linalg.norm(torques, axis=1) / np.sqrt(2)
    return n, real, ok, joint_cosines, det, jq, lam


def workspace(a, b, c, l2, range_deg=25.0, step_deg=0.5, joint_limit_deg=21.0):
    """Vectorised workspace of a paper design (SPEC sections 5-6): returns ``(w, eta, valid (n, n))``."""
    n, _, ok, _, _, _, lam = _workspace_terms(a, b, c, l2, range_deg, step_deg, joint_limit_deg)
    n_valid = int(ok.sum())
    eta = float(lam[ok].mean()) if n_valid else None
    return n_valid / ok.size, eta, ok.reshape(n, n)


def workspace_maps(a, b, c, l2, range_deg=25.0, step_deg=0.5, joint_limit_deg=21.0):
    """The workspace with the per-point maps of ``linkage_rs.evaluate_workspace``: a dict of ``w``, ``eta``
    and the ``(n, n)`` maps ``real``, ``valid``, ``lambda``, ``max_joint_angle`` (radians), ``det_jx`` and
    ``det_jq``, the float maps NaN where not real.
    """
    n, real, ok, joint_cosines, det_jx, jq, lam = _workspace_terms(a, b, c, l2, range_deg, step_deg, joint_limit_deg)
    n_valid = int(ok.sum())
    nan_unless_real = lambda v: np.where(real, v, np.nan).reshape(n, n)  # noqa: E731
    smallest_cos = np.min(joint_cosines, axis=0)
    return {
        "w": n_valid / ok.size,
        "eta": float(lam[ok].mean()) if n_valid else None,
        "real": real.reshape(n, n),
        "valid": ok.reshape(n, n),
        "lambda": nan_unless_real(lam),
        "max_joint_angle": nan_unless_real(np.arccos(np.clip(smallest_cos, -1.0, 1.0))),
        "det_jx": nan_unless_real(det_jx),
        # Jq is anti-diagonal (each servo moves its own chain's rod).
        "det_jq": nan_unless_real(-jq[:, 0, 1] * jq[:, 1, 0]),
    }
