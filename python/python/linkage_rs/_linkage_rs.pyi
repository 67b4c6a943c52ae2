# Hand-written stubs of the native module (python/src/*.rs). Radians and millimetres throughout.
# The native functions take float64 numpy arrays only; the package's wrappers (linkage_rs.ik, ...)
# convert any array-like first.
from __future__ import annotations

import os
from typing import Any, Iterable, Literal, Sequence, TypedDict, Union

# A stub is read by type checkers only, which all ship typing_extensions (typing.Unpack is Python 3.11+).
from typing_extensions import Unpack

import numpy as np
import numpy.typing as npt

__version__: str

# How far (radians) a spherical-joint angle may exceed the joint limit and still count as within it
# (linkage_core::JOINT_LIMIT_TOLERANCE): poses exactly on the limit are not left to rounding.
JOINT_LIMIT_TOLERANCE: float

F64 = npt.NDArray[np.float64]
Bool = npt.NDArray[np.bool_]
Vec3 = tuple[float, float, float]
# Any sequence of two numbers (tuple, list, numpy array): bounds and axis ranges.
Pair = Union[Sequence[float], npt.NDArray[np.floating[Any]], npt.NDArray[np.integer[Any]]]

class LinkageError(ValueError):
    """An error of the linkage model (invalid parameter, no assembly at the neutral pose, invalid grid, ...)."""

class Chain:
    """One servo-crank-rod chain, shank frame, mm: servo axis through ``s`` along ``n``, crank ``r`` at
    ``alpha = 0``, foot joint ``p`` (foot frame), rod length ``l``."""

    def __init__(self, s: Any, n: Any, r: Any, p: Any, l: float) -> None:
        """``s``, ``n``, ``r``, ``p``: any sequence of three numbers. Pickles; equal to what it was built from."""
    @property
    def s(self) -> Vec3: ...
    @property
    def n(self) -> Vec3:
        """The servo axis, normalised."""
    @property
    def r(self) -> Vec3: ...
    @property
    def p(self) -> Vec3: ...
    @property
    def l(self) -> float: ...

class LinearChain:
    """One linear-actuator chain (2-SPU), mm: base joint ``base`` (shank frame), foot joint ``p`` (foot frame),
    ``stroke = (lo, hi)``, the lengths the actuator allows between the two joint centres (``0 < lo < hi``)."""

    def __init__(self, base: Any, p: Any, stroke: Any) -> None:
        """``base``, ``p``: any sequence of three numbers; ``stroke`` of two. Pickles; equal to what it was built from."""
    @property
    def base(self) -> Vec3: ...
    @property
    def p(self) -> Vec3: ...
    @property
    def stroke(self) -> tuple[float, float]: ...

class Linkage:
    """A validated linkage: any two-axis joint and two chains, with the design file's servo conventions,
    housings, travel and workspace grid. ``Linkage(chain1, chain2)`` puts two chains on the paper's joint;
    raises LinkageError if they do not assemble at the neutral pose. Pickles; equal to what it was built from."""

    def __init__(self, chain1: Chain | LinearChain, chain2: Chain | LinearChain) -> None: ...
    @staticmethod
    def from_file(path: str | os.PathLike[str]) -> Linkage:
        """Read a design file (TOML; JSON if the name ends in .json); errors name the key."""
    @staticmethod
    def from_dict(d: dict[str, Any]) -> Linkage:
        """A design from a dict with the design file's keys."""
    @staticmethod
    def from_toml(text: str) -> Linkage: ...
    @staticmethod
    def from_mjcf(model: str | os.PathLike[str], joints: tuple[str, str] | list[str]) -> Linkage:
        """A closed-loop MuJoCo model (a path, or the MJCF text) whose joint is the two named hinges, first the
        shank side (docs/import.md). The shank body's frame at qpos = 0, the model's units. A loop not closed at
        qpos0 warns (UserWarning); a model it cannot take raises LinkageError naming the element."""
    def to_dict(self) -> dict[str, Any]:
        """The design file as a dict (mm, degrees), with the workspace grid and joint limit."""
    def to_toml(self) -> str: ...
    def to_mjcf(
        self,
        name: str | None = None,
        *,
        crank_mass: float = 0.01,
        rod_mass: float = 0.01,
        foot_mass: float = 0.05,
        radius: float = 0.003,
        servo_kp: float = 200.0,
        linear_kp: float = 1e5,
        timestep: float = 0.0005,
        rod_joints: Literal["ball", "hinges"] = "ball",
    ) -> str:
        """The linkage as a MuJoCo model (MJCF): a closed loop; names and the servo-angle mapping in docs/mujoco.md.

        A linear actuator is a slide whose qpos is its length in m. ``servo_kp`` in N m/rad, ``linear_kp`` in N/m.
        ``rod_joints``: a ball joint at each crank tip (or actuator base), or a universal joint of two hinges there
        (for MJX).
        Masses at least 1e-6 kg, ``radius`` at least 1e-4 m."""
    def mirrored(self, normal: Any) -> Linkage:
        """The mirror image in the plane through the origin with this normal (left leg to right leg)."""
    @property
    def chain1(self) -> Chain | LinearChain:
        """Chain of servo 1, in the joint's frame (the shank frame for the paper's joint)."""
    @property
    def chain2(self) -> Chain | LinearChain: ...
    @property
    def neutral_servo_angles(self) -> tuple[float, float]:
        """Radians, firmware convention."""
    @property
    def names(self) -> tuple[str, str]:
        """The two foot angles' names."""
    @property
    def name(self) -> str | None: ...

class Design:
    """The paper's design ``(A, B, C, L2)``, mm: ``a``, ``b``, ``l2`` from 1e-6 to 1e6 mm, ``c`` from 0 to 1e6
    mm, and the crank radius ``a + c`` at most 1e6 mm (else ``LinkageError``)."""

    def __init__(self, a: float, c: float, l2: float, b: float = 68.4) -> None: ...
    @staticmethod
    def preset(name: str) -> Design:
        """``"paper-1"``, ``"paper-2"``, ``"paper-3"`` (Table 1) or ``"paper-fig4"``."""
    @property
    def a(self) -> float: ...
    @property
    def b(self) -> float: ...
    @property
    def c(self) -> float: ...
    @property
    def l2(self) -> float: ...
    @property
    def linkage(self) -> Linkage: ...
    def to_dict(self) -> dict[str, float]: ...
    def to_file_dict(self) -> dict[str, Any]:
        """This design as a design file (the paper's grid and joints)."""

class DesignProblem:
    """A design file's [optimize] problem: free parameters, score(x), evaluate(x), solve()."""

    @staticmethod
    def from_file(path: str | os.PathLike[str]) -> DesignProblem: ...
    @property
    def parameters(self) -> list[tuple[str, float, float]]: ...
    @property
    def bounds(self) -> list[tuple[float, float]]: ...
    @property
    def notices(self) -> list[str]:
        """How the gait was read: no [anatomy], the other leg's columns, columns overriding it."""
    def start(self) -> list[float]: ...
    def score(self, x: Iterable[float]) -> float: ...
    def evaluate(self, x: Iterable[float]) -> dict[str, Any]:
        """feasible, objective, violation, w, eta, gait counts; peak_torque and rms_torque (N m, crank chains;
        None without one), peak_force and rms_force (N, linear chains; None without one), min_relative_det."""
    def linkage_at(self, x: Iterable[float]) -> Linkage: ...
    def solve(self) -> dict[str, Any]: ...

class Workspace:
    """Result of ``evaluate_workspace``; maps are read-only ``(n_phi1, n_phi2)`` arrays, ``None`` with ``maps=False``.
    Neither the maps nor their ``base`` can be made writeable. Pickles (maps included)."""

    @property
    def design(self) -> Design | Linkage:
        """The design evaluated."""
    @property
    def w(self) -> float: ...
    @property
    def eta(self) -> float | None: ...
    @property
    def n_real(self) -> int: ...
    @property
    def n_valid(self) -> int: ...
    @property
    def n_total(self) -> int: ...
    @property
    def n_valid_singular(self) -> int: ...
    @property
    def n_beyond_servo(self) -> int:
        """Real points where a servo angle is outside its chain's ``servo_range_deg`` (not valid)."""
    @property
    def range_deg(self) -> float | None:
        """Half-width of a square symmetric grid, else None."""
    @property
    def q1_deg(self) -> tuple[float, float]: ...
    @property
    def q2_deg(self) -> tuple[float, float]: ...
    @property
    def step_deg(self) -> float: ...
    @property
    def joint_limit_deg(self) -> float: ...
    @property
    def phi1(self) -> F64:
        """Row axis, radians."""
    @property
    def phi2(self) -> F64:
        """Column axis, radians."""
    @property
    def real(self) -> Bool | None: ...
    @property
    def valid(self) -> Bool | None: ...
    @property
    def beyond_servo(self) -> Bool | None: ...
    @property
    def lambda_(self) -> F64 | None:
        """Torque ratio (NaN where not real, inf where Jx is singular); key ``"lambda"`` in ``to_dict()``."""
    @property
    def max_joint_angle(self) -> F64 | None: ...
    @property
    def det_jx(self) -> F64 | None: ...
    @property
    def det_jq(self) -> F64 | None: ...
    def to_dict(self, maps: bool = False) -> dict[str, Any]:
        """As ``linkage workspace --json``: ``design`` (the design's ``to_dict()``), ``settings`` (``q1_deg``,
        ``q2_deg`` as ``[min, max]``, ``step_deg``, ``joint_limit_deg`` (``"none"`` for no limit), ``n_phi1``,
        ``n_phi2``, ``range_deg`` when square and symmetric), ``w``, ``eta``, ``n_valid``, ``n_real``,
        ``n_total``, ``n_valid_singular``, ``n_beyond_servo``. ``maps=True`` adds ``maps``: ``phi1``, ``phi2``,
        ``real``, ``valid``, ``beyond_servo``, ``lambda``, ``max_joint_angle``, ``det_jx``, ``det_jq`` (``None`` when not computed)."""

def ik(design: Design | Linkage, phi: F64) -> tuple[F64, Bool]:
    """Servo angles in the design's firmware convention. Rows with NaN or infinity give NaN and False, as in
    every per-pose function (jacobian, joint_angles, torque_ratio, closure_*, fk, fk_modes)."""
def jacobian(design: Design | Linkage, phi: F64) -> F64: ...
def joint_angles(design: Design | Linkage, phi: F64) -> F64: ...
def torque_ratio(design: Design | Linkage, phi: F64) -> F64: ...
def closure_residuals(design: Design | Linkage, phi: F64, alpha: F64) -> F64: ...
def closure_jacobians(design: Design | Linkage, phi: F64, alpha: F64) -> tuple[F64, F64]: ...
def evaluate_workspace(
    design: Design | Linkage,
    range_deg: float | None = None,
    step_deg: float | None = None,
    joint_limit_deg: float | Literal["none"] | None = None,
    maps: bool = True,
    q1_deg: Pair | None = None,
    q2_deg: Pair | None = None,
) -> Workspace:
    """Arguments not given come from the design file, else the paper's grid ([-25, 25], step 0.5, 21 deg)."""
def evaluate_workspaces(
    designs: Iterable[Design | Linkage],
    range_deg: float | None = None,
    step_deg: float | None = None,
    joint_limit_deg: float | Literal["none"] | None = None,
    q1_deg: Pair | None = None,
    q2_deg: Pair | None = None,
) -> list[Workspace]: ...
def servo_loads(
    design: Design | Linkage,
    t_s: Iterable[float],
    q: F64,
    moments: F64,
    *,
    mass: float = 62.0,
    joint_limit_deg: float | None = None,
    servo_torque: float | None = None,
    servo_speed_deg_s: float | None = None,
    stall_torque: float | None = None,
    no_load_speed_deg_s: float | None = None,
    linear_force: float | None = None,
    linear_speed_mm_s: float | None = None,
    linear_stall_force: float | None = None,
    linear_no_load_speed_mm_s: float | None = None,
) -> dict[str, Any]:
    """Actuator values, speeds, efforts (servo torque N m, linear force N), powers (firmware convention) along
    a gait with joint moments, their ``units``, and the per-actuator summary (peaks, RMS, margins, within)."""
def read_gait(
    design: Design | Linkage,
    path: str | os.PathLike[str],
    *,
    moments: bool = False,
    joint: Literal["ankle", "hip"] | None = None,
    angle_cols: tuple[str, str] | None = None,
    moment_cols: tuple[str, str] | None = None,
) -> dict[str, Any]:
    """A gait CSV in the design's joint angles by its ``[anatomy]`` (as every command reads it): ``time``,
    ``time_column``, ``q (N, 2)`` radians, ``moments (N, 2)`` N m or None, ``columns``, ``moment_columns``,
    ``joint`` and ``notices``; columns given override the anatomy."""
def set_num_threads(n: int) -> None: ...
def get_num_threads() -> int: ...
def real_region(design: Design | Linkage, range_deg: float = 90.0, step_deg: float = 1.0) -> tuple[F64, F64, Bool]: ...

class PolynomialFit:
    """Fitted polynomial FK (paper eqs. 11-13); make one with ``fit_polynomial``."""

    @property
    def degree(self) -> int: ...
    @property
    def range_deg(self) -> float: ...
    @property
    def step_deg(self) -> float: ...
    @property
    def fit_error(self) -> dict[str, float]:
        """``{"max_deg", "rms_deg", "points"}`` on the fitting grid."""
    @property
    def test_error(self) -> dict[str, float]:
        """The same on the grid offset by half a step."""
    @property
    def servo_box(self) -> tuple[tuple[float, float], tuple[float, float]]: ...
    def to_json(self) -> str: ...
    @staticmethod
    def from_json(text: str) -> PolynomialFit: ...

def fit_polynomial(
    design: Design | Linkage, degree: int = 2, range_deg: float = 15.0, step_deg: float = 0.5
) -> PolynomialFit: ...
def fk(
    design: Design | Linkage,
    alpha: F64,
    method: str = "newton",
    start: F64 | None = None,
    fit: PolynomialFit | None = None,
    tolerance: float | None = None,
    max_iterations: int | None = None,
    full_output: bool = False,
) -> tuple[F64, Bool] | tuple[F64, Bool, npt.NDArray[np.int64], F64]: ...
def fk_modes(design: Design | Linkage, alpha: F64) -> tuple[F64, npt.NDArray[np.int64]]: ...

class Optimum:
    """Result of ``optimize``. Pickles (infinities and NaN included) and compares with ``==``."""

    @property
    def feasible(self) -> bool: ...
    @property
    def w_min(self) -> float | None: ...
    @property
    def design(self) -> Design | None: ...
    @property
    def w(self) -> float | None: ...
    @property
    def eta(self) -> float | None: ...
    @property
    def closest(self) -> Design | None: ...
    @property
    def evaluations(self) -> int: ...
    def to_dict(self) -> dict[str, Any]:
        """The serde serialisation of linkage-opt's ``PaperOptimum``: ``best``, ``closest``, ``evaluations``,
        ``starts`` (non-finite numbers are ``None``, as in JSON)."""

class ParetoFront:
    """Result of ``pareto``: one ``Optimum`` per ``W_min``, ascending. Pickles and compares with ``==``."""

    @property
    def w_min(self) -> F64: ...
    @property
    def eta(self) -> F64: ...
    @property
    def w(self) -> F64: ...
    @property
    def rows(self) -> list[Optimum]: ...
    def __len__(self) -> int: ...
    def to_dict(self) -> dict[str, Any]:
        """``{"rows": [{"w_min": float, "optimum": <Optimum.to_dict()>}, ...]}``."""

class SearchOptions(TypedDict, total=False):
    """The keywords ``optimize`` and ``pareto`` share (python/src/opt.rs ``SearchOptions``); the defaults are
    ``linkage optimize``'s and each signature shows them."""

    cover: F64 | Sequence[Sequence[float]] | None  # (N, 2) radians, at least one pose
    bounds_a: Pair | None  # (40.0, 60.0) mm
    bounds_c: Pair | None  # (0.0, 20.0) mm
    bounds_l2: Pair | None  # (30.0, 70.0) mm
    b: float  # 68.4 mm
    range_deg: float  # 25.0
    step_deg: float  # 0.5
    joint_limit_deg: float  # 21.0
    starts: int  # 8 to optimize, 4 a Pareto row
    seed: int  # 1
    max_evaluations: int  # 400, per start

def optimize(w_min: float | None = None, **options: Unpack[SearchOptions]) -> Optimum: ...
def pareto(w_mins: list[float] | None = None, **options: Unpack[SearchOptions]) -> ParetoFront: ...
def run_cli(argv: list[str]) -> int:
    """Run the ``linkage`` command line on ``argv`` (first entry: the program name); return its exit code."""
    ...
def _design_grid(base: Linkage | Design | dict[str, Any], params: dict[str, Iterable[Any]]) -> list[Linkage]:
    """``linkage_rs.sweep.design_grid``: each path parsed once by the design file's parameter parser, each
    combination (``itertools.product`` order) built from ``base``'s design file with the values set."""
    ...
