"""linkage_rs: kinematics and optimal design of two-servo parallel ankle/hip linkages (2-RSU + U).

Radians and millimetres throughout. Each vectorised function takes a design (a :class:`Design` or a
general :class:`Linkage`) and an ``(N, 2)`` array of poses, and returns numpy arrays with one row per
pose; rows where the quantity does not exist (unreachable pose, singular Jacobian, a row with NaN or
infinity such as ``fk`` returns for a pose it could not solve) are NaN (and False in the ``ok`` flags),
never an exception, so that ``ik(d, fk(d, alpha)[0])`` carries a failed row through. Inputs may be any
array-like of real numbers (lists, int or float32 arrays, views): they are converted to C-contiguous
float64 here; complex, string or object arrays or a wrong shape raise ``ValueError``; so does NaN or
infinity where a whole input must be finite (``optimize``'s ``cover``). Errors of the model raise
:class:`LinkageError` (a ``ValueError``); an output too large for memory raises ``MemoryError``.

The heavy work runs in Rust (linkage-core) without the GIL. Batch calls (``ik`` and the other per-pose
functions, ``evaluate_workspaces``, ``optimize``, ``pareto``) run in parallel on the module's threads:
``set_num_threads(n)`` sets how many (default: ``RAYON_NUM_THREADS`` up to the number of cores, else the
number of cores); they also work in a process made by ``fork``. Small batches, and one design's
``evaluate_workspace``, run on the calling thread.

>>> import numpy as np, linkage_rs as lr
>>> d = lr.Design(a=60, c=3, l2=62)
>>> alpha, ok = lr.ik(d, np.radians([[5.0, -10.0], [80.0, 80.0]]))
>>> ok.tolist()
[True, False]
>>> round(lr.evaluate_workspace(d).eta, 3)
0.696
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from . import _linkage_rs
from . import sweep
from ._linkage_rs import (
    JOINT_LIMIT_TOLERANCE,
    Chain,
    Design,
    DesignProblem,
    LinearChain,
    Linkage,
    LinkageError,
    Optimum,
    ParetoFront,
    PolynomialFit,
    Workspace,
    evaluate_workspace,
    evaluate_workspaces,
    fit_polynomial,
    read_gait,
    get_num_threads,
    real_region,
    set_num_threads,
)

__version__: str = _linkage_rs.__version__

__all__ = [
    "JOINT_LIMIT_TOLERANCE",
    "Chain",
    "Design",
    "DesignProblem",
    "LinearChain",
    "Linkage",
    "LinkageError",
    "Optimum",
    "ParetoFront",
    "PolynomialFit",
    "Workspace",
    "__version__",
    "closure_jacobians",
    "closure_residuals",
    "evaluate_workspace",
    "evaluate_workspaces",
    "fit_polynomial",
    "fk",
    "fk_modes",
    "get_num_threads",
    "ik",
    "jacobian",
    "joint_angles",
    "optimize",
    "pareto",
    "read_gait",
    "real_region",
    "servo_loads",
    "set_num_threads",
    "sweep",
    "torque_ratio",
]


def _as_float64(x: Any, name: str) -> np.ndarray:
    """``x`` as a C-contiguous float64 array; ValueError for anything that is not real-valued numbers."""
    arr = np.asarray(x)
    if arr.dtype.kind not in "biuf":
        raise ValueError(f"{name} must be an array of real numbers (converted to float64), got dtype {arr.dtype}")
    return np.ascontiguousarray(arr, dtype=np.float64)


def ik(design: Design | Linkage, phi: Any) -> tuple[np.ndarray, np.ndarray]:
    """Servo angles on the physical branch (paper eqs. 7-10) for foot poses ``phi`` ``(N, 2)``, radians.

    Returns ``(alpha (N, 2), reachable (N,) bool)``: servo angles in the design's firmware convention
    (``servo_sign * alpha + servo_zero`` of its design file; the model's angles for the paper's designs).
    Unreachable rows, and rows with NaN or infinity, are NaN in ``alpha`` and False in ``reachable``.
    Every function that takes or returns servo angles (``fk``,
    ``closure_*``, ``jacobian``) uses the same convention.
    """
    return _linkage_rs.ik(design, _as_float64(phi, "phi"))


def servo_loads(design: Design | Linkage, t_s: Any, q: Any, moments: Any, **limits: Any) -> dict[str, Any]:
    """Servo sizing along a gait with joint moments (as ``linkage torque``): ``t_s`` ``(N,)`` seconds, ``q``
    ``(N, 2)`` radians, ``moments`` ``(N, 2)`` N m about the two angles, scaled by ``mass / 62`` (``mass=``, kg).
    Returns numpy arrays ``alpha``, ``speed``, ``torque``, ``power`` (W), all ``(N, 2)`` in the firmware
    convention (NaN where undefined; a servo's column in rad, rad/s and N m, a linear actuator's in mm, mm/s and
    N, as ``units`` says), ``reachable`` and ``inside``, and ``servos``: per actuator its peak effort, speed and
    power with their samples, RMS effort, and margins against a servo's ``servo_torque`` (N m),
    ``servo_speed_deg_s``, ``stall_torque`` with ``no_load_speed_deg_s``, or a linear actuator's
    ``linear_force`` (N), ``linear_speed_mm_s``, ``linear_stall_force`` with ``linear_no_load_speed_mm_s``;
    ``unreachable``, ``outside`` (a joint beyond its limit), ``beyond_servo`` (an actuator beyond its travel)
    and ``singular`` list the samples that are not carried. A gait file gives ``q`` and ``moments`` in the design's joint angles by its ``[anatomy]``:
    ``g = read_gait(design, path, moments=True)``, then ``servo_loads(design, g["time"], g["q"], g["moments"])``.
    """
    t = _as_float64(t_s, "t_s").ravel().tolist()
    return _linkage_rs.servo_loads(design, t, _as_float64(q, "q"), _as_float64(moments, "moments"), **limits)


def jacobian(design: Design | Linkage, phi: Any) -> np.ndarray:
    """Velocity Jacobian ``J = -Jx^-1 Jq`` (``phi' = J alpha'``) at foot poses ``(N, 2)``: ``(N, 2, 2)``.

    NaN where the pose is unreachable or ``Jx`` is singular. Servo torques are ``J^T T_a``.
    """
    return _linkage_rs.jacobian(design, _as_float64(phi, "phi"))


def joint_angles(design: Design | Linkage, phi: Any) -> np.ndarray:
    """The four spherical-joint angles (radians) at foot poses ``(N, 2)``: ``(N, 4)``.

    Columns ``[crank 1, foot 1, crank 2, foot 2]``; NaN where the pose is unreachable.
    """
    return _linkage_rs.joint_angles(design, _as_float64(phi, "phi"))


def torque_ratio(design: Design | Linkage, phi: Any) -> np.ndarray:
    """Torque ratio ``lambda`` for unit foot torques (paper eq. 15) at foot poses ``(N, 2)``: ``(N,)``.

    NaN where the pose is unreachable, ``inf`` where ``Jx`` is singular.
    """
    return _linkage_rs.torque_ratio(design, _as_float64(phi, "phi"))


def closure_residuals(design: Design | Linkage, phi: Any, alpha: Any) -> np.ndarray:
    """Closure residuals ``[eq1, eq2]`` (mm^2, paper eqs. 5-6) at ``(phi, alpha)`` pairs: ``(N, 2)``.

    ``eq1`` is the chain of ``alpha2``, ``eq2`` the chain of ``alpha1``; both zero iff the rods close.
    """
    return _linkage_rs.closure_residuals(design, _as_float64(phi, "phi"), _as_float64(alpha, "alpha"))


def closure_jacobians(design: Design | Linkage, phi: Any, alpha: Any) -> tuple[np.ndarray, np.ndarray]:
    """Analytic ``(Jx, Jq)`` of the closure equations (paper eq. 17) at ``(phi, alpha)`` pairs, each ``(N, 2, 2)``."""
    return _linkage_rs.closure_jacobians(design, _as_float64(phi, "phi"), _as_float64(alpha, "alpha"))


def fk(
    design: Design | Linkage,
    alpha: Any,
    method: str = "newton",
    *,
    start: Any = None,
    fit: PolynomialFit | None = None,
    tolerance: float | None = None,
    max_iterations: int | None = None,
    full_output: bool = False,
) -> tuple[np.ndarray, ...]:
    """Foot angles from servo angles ``alpha`` ``(N, 2)``, radians (the paper's section 3 solvers).

    ``method``: ``"newton"`` (default), ``"lm"`` (Levenberg-Marquardt, like Matlab's fsolve), ``"poly"``
    (the fitted polynomial of eqs. 11-13: ``fit``, or the paper's degree-2 fit made on the fly),
    ``"poly-newton"`` (polynomial plus one Newton step) or ``"exact"`` (the assembly mode nearest
    ``start``). ``start`` ``(N, 2)``: warm starts, default the neutral pose. ``tolerance`` (rad) and
    ``max_iterations`` tune ``"newton"`` and ``"lm"``.

    Returns ``(phi (N, 2), ok (N,) bool)``; with ``full_output=True`` also ``iterations (N,)`` (-1 where
    failed) and ``residual (N,)`` (larger rod-length error, mm, at the pose returned). Failed rows, and rows
    of ``alpha`` or ``start`` with NaN or infinity, are NaN and False.
    """
    start_arr = None if start is None else _as_float64(start, "start")
    return _linkage_rs.fk(
        design,
        _as_float64(alpha, "alpha"),
        method,
        start_arr,
        fit,
        tolerance,
        max_iterations,
        full_output,
    )


def fk_modes(design: Design | Linkage, alpha: Any) -> tuple[np.ndarray, np.ndarray]:
    """Every real assembly mode for servo angles ``alpha`` ``(N, 2)`` (exact elimination).

    Returns ``(modes (N, 16, 2), count (N,))``: the first ``count[i]`` rows of ``modes[i]`` are poses
    ``(phi1, phi2)`` in order of increasing ``phi2``, the rest NaN.
    """
    return _linkage_rs.fk_modes(design, _as_float64(alpha, "alpha"))


def optimize(w_min: float | None = None, *, cover: Any = None, **options: Any) -> Optimum:
    """Minimise ``eta`` over ``(A, C, L2)`` subject to ``W >= w_min`` and/or every pose of ``cover``
    (``(N, 2)`` radians, e.g. a gait, at least one pose) being valid; as ``linkage optimize``.

    Options (defaults as the CLI, shown in the signature): ``bounds_a``, ``bounds_c``, ``bounds_l2`` (mm,
    any sequence of two numbers), ``b``, ``range_deg``, ``step_deg``, ``joint_limit_deg``, ``starts``,
    ``seed``, ``max_evaluations`` (per start). Deterministic for a seed; runs without the GIL.
    """
    cover_arr = None if cover is None else _as_float64(cover, "cover")
    return _linkage_rs.optimize(w_min, cover=cover_arr, **options)


def pareto(w_mins: Any = None, *, cover: Any = None, **options: Any) -> ParetoFront:
    """The Pareto front of ``eta`` against ``W_min`` (default ``0.20, 0.21, ..., 0.40``), as ``linkage pareto``.

    Same options as :func:`optimize`, but 4 starts a row by default (``starts=8`` gives each row the starts
    of :func:`optimize`), no polish run, and each row but the lowest one more start from the row below's
    optimum. Rows are sorted by ``W_min`` and ``eta`` is non-decreasing.
    """
    w = None if w_mins is None else [float(v) for v in np.asarray(w_mins, dtype=np.float64).ravel()]
    cover_arr = None if cover is None else _as_float64(cover, "cover")
    return _linkage_rs.pareto(w, cover=cover_arr, **options)


# The wrappers forward their options to the native functions: show the native signatures, whose defaults are
# the real ones (the wrappers' own would be ``**options``).
optimize.__signature__ = inspect.signature(_linkage_rs.optimize)  # type: ignore[attr-defined]
pareto.__signature__ = inspect.signature(_linkage_rs.pareto)  # type: ignore[attr-defined]
servo_loads.__signature__ = inspect.signature(_linkage_rs.servo_loads)  # type: ignore[attr-defined]
