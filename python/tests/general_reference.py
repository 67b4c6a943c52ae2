"""Independent numpy reference of the *general* linkage model, read from a design-file dict.

Written from the model's equations (docs/model.md and the design-file keys), not from the Rust code, and
vectorised over poses. Nothing here calls linkage_rs. Shank frame, mm and radians inside; the dict's
lengths are mm, or m with ``units = "m"``.

- Foot pose: a foot point ``x`` (shank frame, neutral pose) is at ``X(q) = R1(q1) (o + R2(q2) (x - o))``,
  ``R1`` about ``unit(axis1)`` through the origin, ``R2`` about ``unit(axis2)`` (as at the neutral pose)
  through ``o = offset``.
- Chain: crank tip ``c(a) = s + Rot(n, a) r`` (Rodrigues), foot joint ``P = X(q) p``, closure
  ``|c(a) - P| = l``; closed-form IK ``e1 sin a + e2 cos a + e3 = 0`` on the branch (sign of the square root
  in the tan-half formula) whose root is nearer ``a = 0`` at ``q = 0``.
- Firmware servo angle ``servo_sign * a + radians(servo_zero_deg)``.
- ``Jx``, ``Jq`` of ``(eq1, eq2)`` (``eq1`` the chain of servo 2), ``J = -Jx^-1 Jq`` (model angles),
  ``J_fw = J diag(servo_sign)``; ``lambda = |J^T (1, 1)| / sqrt 2``, ``inf`` where ``Jx`` is singular.
- Joint angles ``[crank 1, foot 1, crank 2, foot 2]``: the angle between the rod ``w = c - P`` and the
  housing axis (crank housing turned with the crank, foot housing turned with the foot).
- Workspace grid: real (``D >= 0`` on both chains), valid (real and every joint angle within its limit
  plus ``JOINT_LIMIT_TOLERANCE``), ``W``, ``eta`` and the maps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

# Restated here from the model's description (the reference does not read linkage_rs).
JOINT_LIMIT_TOLERANCE = 1e-9
SINGULAR_RELATIVE_DET = 1e-12
DEFAULT_JOINT_LIMIT_DEG = 21.0
DEFAULT_GRID = ((-25.0, 25.0), (-25.0, 25.0), 0.5)


# ---------------------------------------------------------------------------------------------------------
# Small vector helpers (broadcasting over a leading pose axis)


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def dot(a, b) -> np.ndarray:
    return np.sum(np.asarray(a) * np.asarray(b), axis=-1)


def rotate(n, angle, v) -> np.ndarray:
    """Rodrigues: ``v`` turned by ``angle`` about the unit axis ``n`` (right-hand rule).

    ``n`` (3,) or (N, 3), ``angle`` scalar or (N,), ``v`` (3,) or (N, 3).
    """
    n = np.asarray(n, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    angle = np.asarray(angle, dtype=np.float64)[..., None]
    nv = dot(n, v)[..., None]
    return v * np.cos(angle) + np.cross(n, v) * np.sin(angle) + n * nv * (1.0 - np.cos(angle))


def rotation_matrices(n, angle) -> np.ndarray:
    """``Rot(n, angle)`` as matrices, ``(N, 3, 3)`` (``n`` a unit (3,) axis, ``angle`` (N,))."""
    n = np.asarray(n, dtype=np.float64)
    k = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
    angle = np.asarray(angle, dtype=np.float64)[:, None, None]
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def _limit_rad(value, key: str):
    """A limit value of the file: degrees in (0, 180) -> radians, ``"none"`` -> inf, ``None`` -> None."""
    if value is None:
        return None
    if isinstance(value, str):
        if value != "none":
            raise ValueError(f"{key}: degrees or 'none', got {value!r}")
        return math.inf
    value = float(value)
    if not (0.0 < value < 180.0):
        raise ValueError(f"{key}: must be in (0, 180) degrees, got {value}")
    return math.radians(value)


def grid_axis(lo_deg: float, hi_deg: float, step_deg: float) -> np.ndarray:
    """Grid values, radians: ``radians(lo) + i radians(step)``, both ends included."""
    n = int(round((hi_deg - lo_deg) / step_deg)) + 1
    return math.radians(lo_deg) + math.radians(step_deg) * np.arange(n)


# ---------------------------------------------------------------------------------------------------------
# The model


@dataclass
class ChainRef:
    """One chain, shank frame, mm: axis ``n`` (unit) through ``s``, crank ``r``, foot joint ``p`` (neutral), rod ``l``."""

    s: np.ndarray
    n: np.ndarray
    r: np.ndarray
    p: np.ndarray
    l: float
    servo_sign: float = 1.0
    servo_zero: float = 0.0  # radians
    crank_limit: float | None = None  # radians, inf = none, None = the default
    foot_limit: float | None = None
    crank_housing_given: np.ndarray | None = None  # unit, at a = 0
    foot_housing_given: np.ndarray | None = None  # unit, neutral pose
    # Fixed by the neutral pose.
    branch: float = field(default=1.0)
    a0: float = field(default=0.0)
    crank_housing0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    foot_housing0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    neutral_disc_rel: float = field(default=0.0)
    neutral_other_root: float = field(default=0.0)


class GeneralModel:
    """The general linkage of a design-file dict, with its limits and workspace grid."""

    def __init__(self, axis1, axis2, offset, chains, joint_limit=math.radians(DEFAULT_JOINT_LIMIT_DEG), grid=DEFAULT_GRID):
        self.u1 = unit(axis1)
        self.u2 = unit(axis2)
        self.o = np.asarray(offset, dtype=np.float64)
        self.chains = list(chains)
        if len(self.chains) != 2:
            raise ValueError("exactly two chains")
        self.joint_limit = float(joint_limit)
        self.grid = grid
        q0 = np.zeros((1, 2))
        for ch in self.chains:
            e1, e2, e3 = (x[0] for x in self._coefficients(ch, self.foot_point(ch.p, q0)))
            disc = e1 * e1 + (e2 - e3) * (e2 + e3)
            if not disc > 0:
                raise ValueError(f"chain does not assemble at the neutral pose (D = {disc})")
            roots = {}
            for sgn in (1.0, -1.0):
                a = float(_root(np.array([e1]), np.array([e2]), np.array([e3]), sgn)[0])
                roots[sgn] = a
            ch.branch = 1.0 if abs(roots[1.0]) <= abs(roots[-1.0]) else -1.0
            ch.a0 = roots[ch.branch]
            ch.neutral_other_root = roots[-ch.branch]
            ch.neutral_disc_rel = disc / (e1 * e1 + e2 * e2)
            w0 = self.crank_tip(ch, np.array([ch.a0]))[0] - ch.p
            u0 = w0 / np.linalg.norm(w0)
            ch.crank_housing0 = ch.crank_housing_given if ch.crank_housing_given is not None else rotate(ch.n, -ch.a0, u0)
            ch.foot_housing0 = ch.foot_housing_given if ch.foot_housing_given is not None else u0

    # --- construction from the design file ---

    @classmethod
    def from_dict(cls, d: dict[str, Any], joint_limit_deg=None) -> "GeneralModel":
        """``joint_limit_deg`` (degrees or ``"none"``) replaces ``limits.joint_deg`` when given."""
        units = d.get("units", "mm")
        scale = {"mm": 1.0, "m": 1000.0}[units]
        joint = d.get("joint", {})
        axis1 = np.asarray(joint.get("axis1", [0.0, 1.0, 0.0]), dtype=np.float64)
        axis2 = np.asarray(joint.get("axis2", [0.0, 0.0, 1.0]), dtype=np.float64)
        offset = np.asarray(joint.get("offset", [0.0, 0.0, 0.0]), dtype=np.float64) * scale
        limits = d.get("limits", {}) or {}
        chain_limits = limits.get("chain", []) or []
        if len(chain_limits) not in (0, 2):
            raise ValueError("limits.chain: none or exactly two")
        if len(d["chain"]) != 2:
            raise ValueError("exactly two chains")
        chains = []
        for k, c in enumerate(d["chain"]):
            s = np.asarray(c["axis_point"], dtype=np.float64) * scale
            tip = np.asarray(c["crank_tip"], dtype=np.float64) * scale
            p = np.asarray(c["foot_joint"], dtype=np.float64) * scale
            rod = c.get("rod")
            l = float(rod) * scale if rod is not None else float(np.linalg.norm(tip - p))
            sign = float(c.get("servo_sign", 1))
            if sign not in (1.0, -1.0):
                raise ValueError("servo_sign must be +-1")
            ch = ChainRef(s=s, n=unit(c["axis"]), r=tip - s, p=p, l=l, servo_sign=sign,
                          servo_zero=math.radians(float(c.get("servo_zero_deg", 0.0))))
            if chain_limits:
                lim = chain_limits[k] or {}
                ch.crank_limit = _limit_rad(lim.get("crank_joint_deg"), "crank_joint_deg")
                ch.foot_limit = _limit_rad(lim.get("foot_joint_deg"), "foot_joint_deg")
                if lim.get("crank_housing") is not None:
                    ch.crank_housing_given = unit(lim["crank_housing"])
                if lim.get("foot_housing") is not None:
                    ch.foot_housing_given = unit(lim["foot_housing"])
            chains.append(ch)
        if joint_limit_deg is None:
            joint_limit_deg = limits.get("joint_deg")
        joint_limit = _limit_rad(joint_limit_deg, "joint_deg")
        if joint_limit is None:
            joint_limit = math.radians(DEFAULT_JOINT_LIMIT_DEG)
        ws = d.get("workspace")
        grid = DEFAULT_GRID if ws is None else (tuple(ws["q1_deg"]), tuple(ws["q2_deg"]), float(ws["step_deg"]))
        return cls(axis1, axis2, offset, chains, joint_limit, grid)

    # --- kinematics ---

    def foot_rotation_matrices(self, q) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(q, dtype=np.float64)
        return rotation_matrices(self.u1, q[:, 0]), rotation_matrices(self.u2, q[:, 1])

    def foot_point(self, x, q) -> np.ndarray:
        """``X(q) x = R1 (o + R2 (x - o))``, ``(N, 3)``."""
        r1, r2 = self.foot_rotation_matrices(q)
        inner = self.o + np.einsum("nij,j->ni", r2, np.asarray(x, dtype=np.float64) - self.o)
        return np.einsum("nij,nj->ni", r1, inner)

    def foot_vector(self, v, q) -> np.ndarray:
        """A direction carried by the foot (rotation only): ``R1 R2 v``, ``(N, 3)``."""
        r1, r2 = self.foot_rotation_matrices(q)
        return np.einsum("nij,nj->ni", r1, np.einsum("nij,j->ni", r2, np.asarray(v, dtype=np.float64)))

    @staticmethod
    def crank_tip(ch: ChainRef, a) -> np.ndarray:
        return ch.s + rotate(ch.n, a, ch.r)

    @staticmethod
    def _coefficients(ch: ChainRef, P) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r_par = ch.n * dot(ch.n, ch.r)
        r_perp = ch.r - r_par
        d = ch.s + r_par - P
        e1 = 2.0 * dot(d, np.cross(ch.n, ch.r))
        e2 = 2.0 * dot(d, r_perp)
        e3 = dot(d, d) + dot(r_perp, r_perp) - ch.l**2
        return e1, e2, e3

    def coefficients(self, q) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """``(e1, e2, e3)`` of each chain at the poses ``q`` ``(N, 2)``."""
        return [self._coefficients(ch, self.foot_point(ch.p, q)) for ch in self.chains]

    def discriminants(self, q) -> tuple[np.ndarray, np.ndarray]:
        """``D`` of each chain ``(N, 2)`` and ``D / (e1^2 + e2^2)`` (relative, scale-free)."""
        ds, rel = [], []
        for e1, e2, e3 in self.coefficients(q):
            disc = e1 * e1 + (e2 - e3) * (e2 + e3)
            ds.append(disc)
            rel.append(disc / (e1 * e1 + e2 * e2))
        return np.stack(ds, axis=1), np.stack(rel, axis=1)

    def ik_model(self, q) -> np.ndarray:
        """Model servo angles ``(N, 2)`` on the physical branch; NaN where ``D < 0``."""
        q = np.asarray(q, dtype=np.float64)
        out = np.empty_like(q)
        for k, (ch, (e1, e2, e3)) in enumerate(zip(self.chains, self.coefficients(q))):
            out[:, k] = _root(e1, e2, e3, ch.branch)
        return out

    def to_firmware(self, a) -> np.ndarray:
        sign = np.array([ch.servo_sign for ch in self.chains])
        zero = np.array([ch.servo_zero for ch in self.chains])
        return sign * np.asarray(a) + zero

    def from_firmware(self, fw) -> np.ndarray:
        sign = np.array([ch.servo_sign for ch in self.chains])
        zero = np.array([ch.servo_zero for ch in self.chains])
        return sign * (np.asarray(fw) - zero)

    def ik(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Firmware servo angles ``(N, 2)`` (NaN where unreachable) and reachable ``(N,)``."""
        a = self.ik_model(q)
        ok = ~np.isnan(a).any(axis=1)
        fw = self.to_firmware(a)
        fw[~ok] = np.nan
        return fw, ok

    def rods(self, q, a) -> list[np.ndarray]:
        """Rod vectors ``w = c(a) - P`` of both chains at ``(q, a)`` (model angles), each ``(N, 3)``."""
        return [self.crank_tip(ch, a[:, k]) - self.foot_point(ch.p, q) for k, ch in enumerate(self.chains)]

    def closure_residuals(self, q, a) -> np.ndarray:
        """``[eq1, eq2]`` ``(N, 2)``: ``eq1`` the chain of servo 2, ``eq2`` of servo 1 (model angles)."""
        w = self.rods(q, a)
        return np.stack([dot(w[1], w[1]) - self.chains[1].l ** 2, dot(w[0], w[0]) - self.chains[0].l ** 2], axis=1)

    def closure_jacobians(self, q, a) -> tuple[np.ndarray, np.ndarray]:
        """Analytic ``Jx = d(eq1, eq2)/d(q1, q2)`` and ``Jq = d(eq1, eq2)/d(a1, a2)`` (model), ``(N, 2, 2)``.

        ``dX/dq1 = u1 x X`` (axis through the origin), ``dX/dq2 = (R1 u2) x (X - R1 o)``,
        ``dc/da = n x (c - s)``; ``d eq/dq = -2 w . dX/dq``, ``d eq/da = 2 w . dc/da``.
        """
        q = np.asarray(q, dtype=np.float64)
        a = np.asarray(a, dtype=np.float64)
        r1, _ = self.foot_rotation_matrices(q)
        u2_now = np.einsum("nij,j->ni", r1, self.u2)
        o_now = np.einsum("nij,j->ni", r1, self.o)
        n = len(q)
        jx = np.zeros((n, 2, 2))
        jq = np.zeros((n, 2, 2))
        for k, ch in enumerate(self.chains):
            row = 1 if k == 0 else 0  # eq2 is chain 1 (servo 1), eq1 is chain 2
            P = self.foot_point(ch.p, q)
            c = self.crank_tip(ch, a[:, k])
            w = c - P
            jx[:, row, 0] = -2.0 * dot(w, np.cross(self.u1, P))
            jx[:, row, 1] = -2.0 * dot(w, np.cross(u2_now, P - o_now))
            jq[:, row, k] = 2.0 * dot(w, np.cross(ch.n, c - ch.s))
        return jx, jq

    def analysis(self, q) -> dict[str, np.ndarray]:
        """Everything per pose: ``alpha`` (firmware), ``ok``, ``disc_rel`` (N, 2), ``jx``, ``jq``, ``J`` (model),
        ``J_fw``, ``det_jx``, ``singular``, ``lambda`` (NaN unreachable, inf singular), ``joint_angles`` (N, 4)."""
        q = np.asarray(q, dtype=np.float64)
        a = self.ik_model(q)
        ok = ~np.isnan(a).any(axis=1)
        a_safe = np.where(np.isnan(a), 0.0, a)
        _, disc_rel = self.discriminants(q)
        jx, jq = self.closure_jacobians(q, a_safe)
        det = jx[:, 0, 0] * jx[:, 1, 1] - jx[:, 0, 1] * jx[:, 1, 0]
        frob2 = np.sum(jx * jx, axis=(1, 2))
        singular = np.abs(det) <= SINGULAR_RELATIVE_DET * frob2
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.empty_like(jx)
            inv[:, 0, 0], inv[:, 0, 1] = jx[:, 1, 1] / det, -jx[:, 0, 1] / det
            inv[:, 1, 0], inv[:, 1, 1] = -jx[:, 1, 0] / det, jx[:, 0, 0] / det
            j = -inv @ jq
            cond = frob2 / np.abs(det)  # ||Jx||_F^2 / |det| >= 2 cond_2(Jx)
        sign = np.array([ch.servo_sign for ch in self.chains])
        j_fw = j * sign[None, None, :]
        t = np.stack([j[:, 0, 0] + j[:, 1, 0], j[:, 0, 1] + j[:, 1, 1]], axis=1)  # J^T (1, 1)
        lam = np.sqrt(dot(t, t)) / math.sqrt(2.0)
        lam = np.where(singular, np.inf, lam)
        lam = np.where(ok, lam, np.nan)
        for arr in (j, j_fw):
            arr[~ok] = np.nan
        fw = self.to_firmware(a)
        fw[~ok] = np.nan
        return {
            "alpha": fw,
            "alpha_model": a,
            "ok": ok,
            "disc_rel": disc_rel,
            "jx": jx,
            "jq": jq,
            "J": j,
            "J_fw": j_fw,
            "det_jx": np.where(ok, det, np.nan),
            "det_jq": np.where(ok, jq[:, 0, 0] * jq[:, 1, 1] - jq[:, 0, 1] * jq[:, 1, 0], np.nan),
            "cond_jx": cond,
            "singular": singular,
            "lambda": lam,
            "joint_angles": self._joint_angles(q, a_safe, ok),
        }

    def _joint_angles(self, q, a, ok) -> np.ndarray:
        out = np.empty((len(q), 4))
        for k, ch in enumerate(self.chains):
            w = self.crank_tip(ch, a[:, k]) - self.foot_point(ch.p, q)
            h_crank = rotate(ch.n, a[:, k], ch.crank_housing0)
            h_foot = self.foot_vector(ch.foot_housing0, q)
            out[:, 2 * k] = _angle_between(w, h_crank)
            out[:, 2 * k + 1] = _angle_between(w, h_foot)
        out[~ok] = np.nan
        return out

    def joint_angles(self, q) -> np.ndarray:
        """``[crank 1, foot 1, crank 2, foot 2]`` radians ``(N, 4)``, NaN where unreachable."""
        q = np.asarray(q, dtype=np.float64)
        a = self.ik_model(q)
        ok = ~np.isnan(a).any(axis=1)
        return self._joint_angles(q, np.where(np.isnan(a), 0.0, a), ok)

    def jacobian(self, q) -> np.ndarray:
        """``J_fw`` ``(N, 2, 2)`` (``q' = J_fw alpha_fw'``), NaN where unreachable."""
        return self.analysis(q)["J_fw"]

    def torque_ratio(self, q) -> np.ndarray:
        return self.analysis(q)["lambda"]

    def joint_limits(self) -> np.ndarray:
        """The limit of each joint ``[crank 1, foot 1, crank 2, foot 2]``, radians (inf = none)."""
        out = []
        for ch in self.chains:
            for own in (ch.crank_limit, ch.foot_limit):
                out.append(self.joint_limit if own is None else own)
        return np.array(out)

    # --- workspace ---

    def workspace(self, q1_deg=None, q2_deg=None, step_deg=None, borderline_angle=1e-9, borderline_disc=1e-9):
        """The grid's counts and maps. Without arguments the file's ``[workspace]`` (or the paper's grid).

        Also returns ``borderline`` ``(n1, n2)``: real poses with a relative discriminant within
        ``borderline_disc`` of 0, or a joint angle within ``borderline_angle`` of its bound
        ``limit + JOINT_LIMIT_TOLERANCE``, where another implementation's rounding may decide otherwise.
        """
        g1, g2, gs = self.grid
        q1_deg = g1 if q1_deg is None else q1_deg
        q2_deg = g2 if q2_deg is None else q2_deg
        step_deg = gs if step_deg is None else step_deg
        phi1 = grid_axis(q1_deg[0], q1_deg[1], step_deg)
        phi2 = grid_axis(q2_deg[0], q2_deg[1], step_deg)
        n1, n2 = len(phi1), len(phi2)
        p1, p2 = np.meshgrid(phi1, phi2, indexing="ij")
        q = np.stack([p1.ravel(), p2.ravel()], axis=1)
        an = self.analysis(q)
        real = an["ok"]
        angles = an["joint_angles"]
        bound = self.joint_limits() + JOINT_LIMIT_TOLERANCE
        with np.errstate(invalid="ignore"):
            within = np.all(angles <= bound, axis=1)
            near_limit = np.any(np.abs(angles - bound) <= borderline_angle, axis=1)
        valid = real & within
        near_disc = np.any(np.abs(an["disc_rel"]) <= borderline_disc, axis=1)
        borderline = near_disc | (real & near_limit)
        n_valid = int(valid.sum())
        lam = an["lambda"]
        eta = float(lam[valid].mean()) if n_valid else None
        shape = (n1, n2)
        return {
            "phi1": phi1,
            "phi2": phi2,
            "q": q,
            "n_total": n1 * n2,
            "n_real": int(real.sum()),
            "n_valid": n_valid,
            "n_valid_singular": int((valid & an["singular"]).sum()),
            "w": n_valid / (n1 * n2),
            "eta": eta,
            "real": real.reshape(shape),
            "valid": valid.reshape(shape),
            "lambda": lam.reshape(shape),
            "max_joint_angle": np.where(real, np.max(np.where(real[:, None], angles, 0.0), axis=1), np.nan).reshape(shape),
            "det_jx": an["det_jx"].reshape(shape),
            "det_jq": an["det_jq"].reshape(shape),
            "cond_jx": an["cond_jx"].reshape(shape),
            "borderline": borderline.reshape(shape),
        }


def _root(e1, e2, e3, sgn) -> np.ndarray:
    """The root ``a = 2 atan(t)`` of ``e1 sin a + e2 cos a + e3 = 0`` with square-root sign ``sgn``:
    ``t = (-e1 - sgn sqrt D) / (e3 - e2) = (e2 + e3) / (-e1 + sgn sqrt D)``, in ``(-pi, pi]``; NaN where ``D < 0``.

    Of the two equal forms, the one whose sum does not cancel: the second when ``sgn e1 <= 0``.
    """
    e1, e2, e3 = (np.asarray(x, dtype=np.float64) for x in (e1, e2, e3))
    disc = e1 * e1 + (e2 - e3) * (e2 + e3)
    sq = np.sqrt(np.where(disc >= 0, disc, 0.0))
    use_second = sgn * e1 <= 0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(use_second, (e2 + e3) / (-e1 + sgn * sq), (-e1 - sgn * sq) / (e3 - e2))
        a = 2.0 * np.arctan(t)
    a = np.where(a <= -math.pi, a + 2 * math.pi, a)  # -pi (t = -inf) is pi
    return np.where(disc >= 0, a, np.nan)


def _angle_between(u, v) -> np.ndarray:
    """Angle between rows of ``u`` and ``v``, from atan2 (accurate near 0 and pi)."""
    u = np.asarray(u)
    v = np.asarray(v)
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), dot(u, v))


# ---------------------------------------------------------------------------------------------------------
# Design-file helpers


def paper_design_dict(a: float, c: float, l2: float, b: float = 68.4, joint_deg: float = 21.0) -> dict:
    """The paper's ``(A, B, C, L2)`` as a design-file dict (crank tip ``(L2, A, +-B)``), paper grid."""
    return {
        "name": f"paper A{a} C{c} L2{l2}",
        "units": "mm",
        "joint": {"axis1": [0.0, 1.0, 0.0], "axis2": [0.0, 0.0, 1.0], "offset": [0.0, 0.0, 0.0], "names": ["phi1", "phi2"]},
        "chain": [
            {"axis_point": [l2, -c, b], "axis": [0.0, 0.0, 1.0], "crank_tip": [l2, a, b], "foot_joint": [0.0, a, b], "rod": l2},
            {"axis_point": [l2, -c, -b], "axis": [0.0, 0.0, 1.0], "crank_tip": [l2, a, -b], "foot_joint": [0.0, a, -b], "rod": l2},
        ],
        "limits": {"joint_deg": joint_deg},
        "workspace": {"q1_deg": [-25.0, 25.0], "q2_deg": [-25.0, 25.0], "step_deg": 0.5},
    }


def rotate_design(d: dict, rot: np.ndarray) -> dict:
    """The same design with every point and direction turned by the proper rotation ``rot`` (a relabelling
    of the shank frame): the foot angles, servo angles, joint angles, ``W`` and ``eta`` are unchanged."""
    import copy

    out = copy.deepcopy(d)

    def turn(v):
        return [float(x) for x in rot @ np.asarray(v, dtype=np.float64)]

    joint = out.setdefault("joint", {})
    joint["axis1"] = turn(joint.get("axis1", [0.0, 1.0, 0.0]))
    joint["axis2"] = turn(joint.get("axis2", [0.0, 0.0, 1.0]))
    joint["offset"] = turn(joint.get("offset", [0.0, 0.0, 0.0]))
    for c in out["chain"]:
        for key in ("axis_point", "axis", "crank_tip", "foot_joint"):
            c[key] = turn(c[key])
    for lim in (out.get("limits") or {}).get("chain", []) or []:
        for key in ("crank_housing", "foot_housing"):
            if lim.get(key) is not None:
                lim[key] = turn(lim[key])
    return out


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random proper rotation matrix."""
    m, r = np.linalg.qr(rng.normal(size=(3, 3)))
    m = m * np.sign(np.diag(r))
    if np.linalg.det(m) < 0:
        m[:, 0] = -m[:, 0]
    return m
