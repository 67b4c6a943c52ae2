"""The MJCF exporter (``Linkage.to_mjcf``) against MuJoCo: the model loads and runs without warnings, settles to
the library's kinematics, its actuators hold the library's servo torques, and its loops stay closed.

One simulation per design and pose is shared by the tests (module-scoped fixture), so that the file stays fast;
``pytest -s`` prints the worst errors.
"""

from __future__ import annotations

import pathlib
import re

import mujoco
import numpy as np
import pytest

import linkage_rs as lr

ROOT = pathlib.Path(__file__).resolve().parents[2]
DESIGNS = ["paper-2", "humanoid-example"]
ROD_JOINTS = ["ball", "hinges"]
N_POSES = 50
SEED = 2026
TA = np.array([0.3, -0.2])  # generalized torque applied on the two foot hinges, N m
RAMP_S = 0.5  # servo targets ramped from the assembled pose over this time, s
MIN_REST_S = 1.0  # at least this long before looking for rest, s
MAX_REST_S = 3.0  # and at most this long (per phase), s
REST_QVEL = 1e-8  # "at rest": max |qvel| below this (rad/s, m/s)

BODIES = ["shank", "cross", "foot", "crank1", "crank2", "rod1", "rod2"]
SITES = ["foot_joint1", "foot_joint2", "rod1_end", "rod2_end"]
N_WARNINGS = int(mujoco.mjtWarning.mjNWARNING)


def load(name: str) -> lr.Linkage:
    return lr.Linkage.from_file(ROOT / "designs" / f"{name}.toml")


def firmware(linkage: lr.Linkage):
    """Per-chain ``servo_sign`` and ``servo_zero_deg`` (radians) of the design file: firmware = sign * qpos + zero."""
    chains = linkage.to_dict()["chain"]
    sign = np.array([float(c.get("servo_sign", 1.0)) for c in chains])
    zero = np.radians([float(c.get("servo_zero_deg", 0.0)) for c in chains])
    return sign, zero


def rod_lengths_m(linkage: lr.Linkage) -> np.ndarray:
    d = linkage.to_dict()
    scale = 1e-3 if d.get("units", "mm") == "mm" else 1.0
    return np.array([c["rod"] * scale for c in d["chain"]])


def warnings_of(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: int(data.warning[i].number) for i in range(N_WARNINGS) if data.warning[i].number}


class Model:
    """The exported model of one design (or the model ``xml`` of it: test_mjcf_import.py), with the addresses the tests
    read; its actuated joints (servo hinges, or a linear actuator's slide: test_mjcf_linear.py) are named
    ``actuator_names``, by default ``servo1``, ``servo2``, and driven by the model's actuators in that order."""

    def __init__(self, linkage: lr.Linkage, rod_joints: str = "ball", actuator_names=("servo1", "servo2"), xml=None):
        self.linkage = linkage
        self.xml = linkage.to_mjcf(rod_joints=rod_joints) if xml is None else xml
        self.m = mujoco.MjModel.from_xml_string(self.xml)
        self.d = mujoco.MjData(self.m)
        m = self.m
        jid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)  # noqa: E731
        self.foot_joints = [jid(n) for n in linkage.names]
        self.act_joints = [jid(n) for n in actuator_names]
        self.foot_qadr = np.array([m.jnt_qposadr[j] for j in self.foot_joints])
        self.foot_dadr = np.array([m.jnt_dofadr[j] for j in self.foot_joints])
        self.act_qadr = np.array([m.jnt_qposadr[j] for j in self.act_joints])
        # The actuated joints' assembled qpos (their `ref`): the ramps start there, so nothing jerks at t = 0.
        self.act_q0 = m.qpos0[self.act_qadr].copy()
        self.sign, self.zero = firmware(linkage)

    def settle(self) -> float:
        """Step until at rest (max |qvel| < REST_QVEL / 100 after MIN_REST_S) or MAX_REST_S; the final max |qvel|."""
        m, d = self.m, self.d
        chunk = 100
        t0 = d.time
        while True:
            mujoco.mj_step(m, d, nstep=chunk)
            elapsed = d.time - t0
            v = float(np.abs(d.qvel).max())
            if (elapsed >= MIN_REST_S and v < 1e-2 * REST_QVEL) or elapsed >= MAX_REST_S:
                return v

    def run(self, target: np.ndarray) -> dict:
        """From the assembled pose, ramp the actuators' targets to ``target`` (qpos: a servo's model angle, a slide's
        length), rest, then load the foot and rest."""
        m, d = self.m, self.d
        mujoco.mj_resetData(m, d)
        steps = round(RAMP_S / m.opt.timestep)
        n_ramp = 100
        for i in range(1, n_ramp + 1):
            d.ctrl[:] = self.act_q0 + (target - self.act_q0) * (i / n_ramp)
            mujoco.mj_step(m, d, nstep=steps // n_ramp)
        out = {"qvel": self.settle()}
        mujoco.mj_forward(m, d)
        out["q"] = d.qpos[self.foot_qadr].copy()
        out["act_q"] = d.qpos[self.act_qadr].copy()
        out["closure"] = self.closure()
        out["limits"] = self.active_limits()
        d.qfrc_applied[self.foot_dadr] = TA
        out["qvel_loaded"] = self.settle()
        mujoco.mj_forward(m, d)
        out["q_loaded"] = d.qpos[self.foot_qadr].copy()
        out["actuator_force"] = d.actuator_force.copy()
        out["closure_loaded"] = self.closure()
        out["limits_loaded"] = self.active_limits()
        out["warnings"] = warnings_of(d)
        return out

    def closure(self) -> np.ndarray:
        d = self.d
        return np.array([np.linalg.norm(d.site(f"rod{k}_end").xpos - d.site(f"foot_joint{k}").xpos) for k in (1, 2)])

    def active_limits(self) -> int:
        """Joint limits engaged (the foot hinges' ranges, the crank-side balls' cones): none, inside the workspace."""
        return int(np.sum(self.d.efc_type[: self.d.nefc] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT))


def sample_poses(linkage: lr.Linkage, n: int, seed: int) -> np.ndarray:
    """``n`` seeded valid poses of the design file's grid, not on its edge (where the foot hinges' ranges end)."""
    ws = lr.evaluate_workspace(linkage)
    valid = np.array(ws.valid, dtype=bool)
    valid[[0, -1], :] = False
    valid[:, [0, -1]] = False
    idx = np.argwhere(valid)
    assert len(idx) >= n
    pick = idx[np.random.default_rng(seed).choice(len(idx), n, replace=False)]
    return np.stack([ws.phi1[pick[:, 0]], ws.phi2[pick[:, 1]]], axis=1)


@pytest.fixture(scope="module", params=[(d, r) for d in DESIGNS for r in ROD_JOINTS], ids=lambda p: "-".join(p))
def sim(request):
    """One simulation per pose of one design and rod-joint kind: the poses, the commanded servo angles and what
    the model did."""
    design, rod_joints = request.param
    linkage = load(design)
    model = Model(linkage, rod_joints)
    q = sample_poses(linkage, N_POSES, SEED)
    alpha_fw, ok = lr.ik(linkage, q)
    assert np.all(ok)
    alpha_model = (alpha_fw - model.zero) * model.sign  # firmware = sign * model + zero
    runs = [model.run(a) for a in alpha_model]
    res = {k: np.array([r[k] for r in runs]) for k in runs[0] if k != "warnings"}
    res["warnings"] = [r["warnings"] for r in runs]
    return "-".join(request.param), linkage, model, q, res


@pytest.mark.parametrize("rod_joints", ROD_JOINTS)
@pytest.mark.parametrize("name", DESIGNS)
def test_loads_and_runs_without_warnings(name, rod_joints):
    linkage = load(name)
    model = Model(linkage, rod_joints)
    m, d = model.m, model.d
    # 2 foot hinges + 2 servo hinges + per rod a ball (4 qpos, 3 dofs) or two hinges; one actuator per servo; one
    # connect per rod.
    assert (m.nq, m.nv, m.nu, m.neq) == ((12, 10, 2, 2) if rod_joints == "ball" else (8, 8, 2, 2))
    rod = ["rod1_ball", "rod2_ball"] if rod_joints == "ball" else ["rod1_u1", "rod1_u2", "rod2_u1", "rod2_u2"]
    for n in [*linkage.names, "servo1", "servo2", *rod]:
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) != -1, n
    assert [m.jnt_type[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in linkage.names] == [mujoco.mjtJoint.mjJNT_HINGE] * 2
    kind = mujoco.mjtJoint.mjJNT_BALL if rod_joints == "ball" else mujoco.mjtJoint.mjJNT_HINGE
    for n in rod:
        assert m.jnt_type[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] == kind
    for k in (1, 2):
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo{k}")
        assert a != -1
        assert m.actuator_trnid[a, 0] == model.act_joints[k - 1]
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"close{k}") != -1
    for n in BODIES:
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) != -1, n
    for n in SITES:
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n) != -1, n
    # The foot-side joint centres are on the foot.
    foot = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "foot")
    assert [m.site_bodyid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"foot_joint{k}")] for k in (1, 2)] == [foot, foot]
    # The baked-in settings.
    assert m.opt.timestep == pytest.approx(0.0005)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    np.testing.assert_array_equal(m.opt.gravity, 0.0)
    np.testing.assert_allclose(m.eq_solref, [[0.001, 1.0]] * 2)
    np.testing.assert_allclose(m.eq_solimp, [[0.9999, 0.9999, 0.001, 0.5, 2.0]] * 2)
    np.testing.assert_allclose(m.actuator_gainprm[:, 0], 200.0)
    for j in model.act_joints:
        assert m.dof_damping[m.jnt_dofadr[j]] == pytest.approx(2.0)
        assert m.dof_armature[m.jnt_dofadr[j]] == pytest.approx(0.01)
    # The foot hinges' ranges are the design file's grid.
    ws = lr.evaluate_workspace(linkage)
    for j, grid in zip(model.foot_joints, (ws.phi1, ws.phi2)):
        assert m.jnt_limited[j]
        np.testing.assert_allclose(m.jnt_range[j], [grid[0], grid[-1]], atol=1e-12)
    # At rest (servos held at the assembled angles) for a few hundred steps: still assembled, no warning.
    mujoco.mj_resetData(m, d)
    d.ctrl[:] = model.act_q0
    mujoco.mj_step(m, d, nstep=400)
    assert warnings_of(d) == {}
    assert np.all(np.isfinite(d.qpos))
    assert np.abs(d.qpos[model.foot_qadr]).max() < 1e-6
    mujoco.mj_forward(m, d)
    assert np.all(model.closure() < 1e-6 * rod_lengths_m(linkage))


def test_sims_without_warnings_or_limits(sim):
    name, _, _, _, res = sim
    assert all(w == {} for w in res["warnings"]), [w for w in res["warnings"] if w]
    # No joint limit engaged: the torque map below holds only if the loop alone carries the load.
    engaged = np.flatnonzero(np.maximum(res["limits"], res["limits_loaded"]))
    assert engaged.size == 0, f"{name}: joint limits engaged at rest in poses {engaged.tolist()}"


def test_kinematics(sim):
    name, _, _, q, res = sim
    v = max(res["qvel"].max(), res["qvel_loaded"].max())
    err = np.degrees(np.abs(res["q"] - q)).max()
    print(f"\n{name}: foot angles vs the library's pose, max error {err:.3g} deg over {len(q)} poses; max |qvel| at rest {v:.3g}")
    assert v < REST_QVEL
    assert err < 0.05


def test_torque_map(sim):
    name, linkage, model, _, res = sim
    # The servo torque the library predicts for the load TA, at the foot pose the loaded model rested at.
    jac_fw = np.asarray(lr.jacobian(linkage, res["q_loaded"]))  # (n, 2, 2): d(foot angles)/d(firmware angles)
    jac_model = jac_fw * model.sign[None, None, :]  # per model angle: column k times sign k
    t_m = np.einsum("nij,i->nj", jac_model, TA)  # T_M = J^T T_a
    # Sign: by virtual work at rest (the constraints do no work), T_a . dq + tau . dalpha = 0 for every motion of
    # the loop, so the actuators' generalized force is tau = -J^T T_a: actuator_force = -T_M.
    rel = np.abs(res["actuator_force"] + t_m).max(axis=1) / np.abs(t_m).max(axis=1)
    print(f"\n{name}: actuator_force vs -J^T T_a, max relative error {rel.max():.3g} (|T_M| up to {np.abs(t_m).max():.3g} N m)")
    assert rel.max() < 0.01


def test_closure(sim):
    name, linkage, _, _, res = sim
    rel = np.maximum(res["closure"], res["closure_loaded"]) / rod_lengths_m(linkage)[None, :]
    print(f"\n{name}: |rod end - foot joint| / rod length, max {rel.max():.3g} (unloaded {(res['closure'] / rod_lengths_m(linkage)).max():.3g})")
    assert rel.max() < 1e-6


@pytest.mark.parametrize(
    "kwargs",
    [
        {"crank_mass": -1},
        {"crank_mass": 0},
        {"rod_mass": float("nan")},
        {"foot_mass": -0.05},
        {"radius": 0},
        {"servo_kp": float("inf")},
        {"timestep": 0},
        {"timestep": -0.001},
    ],
    ids=lambda k: next(iter(k)) + "=" + str(next(iter(k.values()))),
)
def test_bad_options(kwargs):
    linkage = load("paper-2")
    with pytest.raises(lr.LinkageError):
        linkage.to_mjcf(**kwargs)
    assert issubclass(lr.LinkageError, ValueError)


def test_name_and_defaults():
    linkage = load("humanoid-example")
    xml = linkage.to_mjcf("my ankle")
    assert mujoco.MjModel.from_xml_string(xml) is not None
    assert 'model="my ankle"' in xml
    m = mujoco.MjModel.from_xml_string(linkage.to_mjcf(crank_mass=0.02, rod_mass=0.03, foot_mass=0.2, timestep=0.001))
    mass = lambda n: m.body_mass[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)]  # noqa: E731
    assert [mass(n) for n in ("crank1", "crank2", "rod1", "rod2", "foot")] == pytest.approx([0.02, 0.02, 0.03, 0.03, 0.2])
    assert m.opt.timestep == pytest.approx(0.001)
    assert linkage.to_mjcf() == linkage.to_mjcf(
        crank_mass=0.01, rod_mass=0.01, foot_mass=0.05, radius=0.003, servo_kp=200.0, timestep=0.0005
    )


# --- Exact closure and Jacobians through MuJoCo's kinematics, on the paper's, the humanoid and a maker's frame ---

MAKER_SHIFT = np.array([31.0, -7.0, 412.0])  # mm: the joint far from the maker's origin


def rotation(axis, deg: float) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    t = np.radians(deg)
    return np.eye(3) + np.sin(t) * k + (1 - np.cos(t)) * k @ k


MAKER_ROT = rotation([0.3, -0.5, 1.0], 35.0) @ rotation([1, 0, 0], -12.0)


def maker_linkage() -> lr.Linkage:
    """The humanoid example in a robot maker's frame: turned and moved so that no axis passes through the origin
    (`axis1_point`), with named servos, firmware zeros and signs, and servo travel that cuts the workspace."""
    d = load("humanoid-example").to_dict()
    point = lambda v: (MAKER_ROT @ np.asarray(v, float) + MAKER_SHIFT).tolist()  # noqa: E731
    vector = lambda v: (MAKER_ROT @ np.asarray(v, float)).tolist()  # noqa: E731
    j = d["joint"]
    j["axis1"], j["axis2"], j["offset"] = vector(j["axis1"]), vector(j["axis2"]), point(j["offset"])
    j["axis1_point"] = MAKER_SHIFT.tolist()
    for c in d["chain"]:
        c["axis_point"], c["axis"] = point(c["axis_point"]), vector(c["axis"])
        c["crank_tip"], c["foot_joint"] = point(c["crank_tip"]), point(c["foot_joint"])
    for c in d["limits"]["chain"]:
        c["foot_housing"] = vector(c["foot_housing"])
    # Crank 1's housing tilted 6 degrees from its neutral rod (foot joint to crank tip), about the servo axis.
    c1 = d["chain"][0]
    rod = np.subtract(c1["crank_tip"], c1["foot_joint"])
    d["limits"]["chain"][0]["crank_housing"] = (rotation(c1["axis"], 6.0) @ rod).tolist()
    c1, c2 = d["chain"]
    c1.update(servo_name="left_ankle_motor", servo_zero_deg=90.0, servo_sign=1.0, servo_range_deg=[55.0, 200.0])
    c2.update(servo_name="right_ankle_motor", servo_zero_deg=-30.0, servo_sign=-1.0, servo_range_deg=[-60.0, 30.0])
    d["name"] = "maker's frame"
    # Turned 28 degrees off the anatomical axes: its [anatomy] no longer holds, and the export does not need one.
    d.pop("anatomy", None)
    return lr.Linkage.from_dict(d)


CLOSURE_DESIGNS = ["paper-2", "humanoid-example", "maker"]


def linkage_of(name: str) -> lr.Linkage:
    return maker_linkage() if name == "maker" else load(name)


def servo_info(linkage: lr.Linkage):
    """Per chain: (name, sign, zero rad, range rad or None) from the design file."""
    chains = linkage.to_dict()["chain"]
    out = []
    for k, c in enumerate(chains):
        r = c.get("servo_range_deg")
        out.append(
            (
                c.get("servo_name", f"servo{k + 1}"),
                float(c.get("servo_sign", 1.0)),
                np.radians(float(c.get("servo_zero_deg", 0.0))),
                None if r is None else np.radians(r),
            )
        )
    return out


class Kinematic:
    """The exported model posed by hand: foot hinges and servo hinges set, the rods' joints turned to point at the
    foot joints. Only MuJoCo's forward kinematics then say whether the loop closes."""

    def __init__(self, linkage: lr.Linkage, rod_joints: str):
        self.linkage, self.rod_joints = linkage, rod_joints
        self.m = mujoco.MjModel.from_xml_string(linkage.to_mjcf(rod_joints=rod_joints))
        self.d = mujoco.MjData(self.m)
        m = self.m
        self.jid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)  # noqa: E731
        self.info = servo_info(linkage)
        self.foot = [self.jid(n) for n in linkage.names]
        self.servo = [self.jid(i[0]) for i in self.info]
        assert -1 not in self.foot + self.servo

    def eq_residual(self) -> np.ndarray:
        """MuJoCo's equality-constraint residual (the connects' position errors), after mj_forward, per connect, m."""
        d = self.d
        rows = d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        pos = d.efc_pos[: d.nefc][rows]
        assert pos.size == 6
        return np.linalg.norm(pos.reshape(2, 3), axis=1)

    def pose(self, q: np.ndarray, alpha_model: np.ndarray) -> None:
        m, d = self.m, self.d
        qpos = m.qpos0.copy()
        for j, v in zip(self.foot, q):
            qpos[m.jnt_qposadr[j]] = v
        for j, a in zip(self.servo, alpha_model):
            ref = m.qpos0[m.jnt_qposadr[j]]
            qpos[m.jnt_qposadr[j]] = a + 2 * np.pi * np.round((ref - a) / (2 * np.pi))  # the hinge's turn
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        for k in (1, 2):
            rod = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"rod{k}")
            crank = m.body_parentid[rod]
            assert not m.body_quat[rod].any() or np.allclose(m.body_quat[rod], [1, 0, 0, 0])
            u = d.site(f"foot_joint{k}").xpos - d.xpos[rod]
            u = d.xmat[crank].reshape(3, 3).T @ (u / np.linalg.norm(u))  # in the crank's frame
            d0 = m.site_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"rod{k}_end")]
            d0 = d0 / np.linalg.norm(d0)
            if self.rod_joints == "ball":
                axis = np.cross(d0, u)
                angle = np.arctan2(np.linalg.norm(axis), d0 @ u)
                quat = np.r_[np.cos(angle / 2), np.sin(angle / 2) * axis / max(np.linalg.norm(axis), 1e-300)]
                qpos[m.jnt_qposadr[self.jid(f"rod{k}_ball")] :][:4] = quat
            else:
                a1, a2 = (m.jnt_axis[self.jid(f"rod{k}_u{i}")] for i in (1, 2))
                # A universal joint across the rod: axes perpendicular to each other and to the neutral rod.
                np.testing.assert_allclose([a1 @ a2, a1 @ d0, a2 @ d0], 0.0, atol=1e-15)
                np.testing.assert_allclose(np.cross(d0, a1), a2, atol=1e-15)
                # R(a1, t1) R(a2, t2) d0 = cos t2 (cos t1 d0 - sin t1 a2) + sin t2 a1
                t2 = np.arcsin(np.clip(u @ a1, -1, 1))
                t1 = np.arctan2(-(u @ a2), u @ d0)
                qpos[m.jnt_qposadr[self.jid(f"rod{k}_u1")]] = t1
                qpos[m.jnt_qposadr[self.jid(f"rod{k}_u2")]] = t2
        d.qpos[:] = qpos
        mujoco.mj_forward(m, d)

    def fd_jacobian(self, h: float = 1e-6) -> np.ndarray:
        """d(foot angles)/d(model servo angles) of the closed loop, from MuJoCo's connect residuals by central
        finite differences over every dof (mj_integratePos), then solving the constraint for the other dofs."""
        m, d = self.m, self.d
        q0 = d.qpos.copy()
        jc = np.zeros((6, m.nv))
        for i in range(m.nv):
            r = []
            for s in (h, -h):
                v = np.zeros(m.nv)
                v[i] = s
                q = q0.copy()
                mujoco.mj_integratePos(m, q, v, 1.0)
                d.qpos[:] = q
                mujoco.mj_forward(m, d)
                rows = d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
                r.append(d.efc_pos[: d.nefc][rows].copy())
            jc[:, i] = (r[0] - r[1]) / (2 * h)
        d.qpos[:] = q0
        mujoco.mj_forward(m, d)
        servo = [m.jnt_dofadr[j] for j in self.servo]
        foot = [m.jnt_dofadr[j] for j in self.foot]
        other = [i for i in range(m.nv) if i not in servo]
        # Jc_other dx = -Jc_servo dalpha; the balls' spin about the rod is free (least squares picks none of it).
        x = np.linalg.lstsq(jc[:, other], -jc[:, servo], rcond=None)[0]
        return x[[other.index(f) for f in foot]]


def closure_poses(linkage: lr.Linkage, n: int) -> np.ndarray:
    ws = lr.evaluate_workspace(linkage)
    idx = np.argwhere(np.array(ws.valid, dtype=bool))
    pick = idx[np.random.default_rng(SEED).choice(len(idx), n, replace=False)]
    return np.stack([ws.phi1[pick[:, 0]], ws.phi2[pick[:, 1]]], axis=1)


@pytest.mark.parametrize("rod_joints", ROD_JOINTS)
@pytest.mark.parametrize("name", CLOSURE_DESIGNS)
def test_closed_at_qpos0_and_at_ik_poses(name, rod_joints):
    """The exported loop is closed, to MuJoCo's own residual, at qpos0 and wherever our IK puts the servos."""
    linkage = linkage_of(name)
    k = Kinematic(linkage, rod_joints)
    mujoco.mj_forward(k.m, k.d)
    # MuJoCo computes a body connect's foot-side anchor from qpos0, so its residual there is zero by construction:
    # qpos0 is closed when that anchor is the foot joint and the rod's end meets it.
    site = lambda n: mujoco.mj_name2id(k.m, mujoco.mjtObj.mjOBJ_SITE, n)  # noqa: E731
    for c in (1, 2):
        np.testing.assert_allclose(k.m.eq_data[c - 1, 3:6], k.m.site_pos[site(f"foot_joint{c}")], atol=1e-15)
        np.testing.assert_allclose(k.m.eq_data[c - 1, 0:3], k.m.site_pos[site(f"rod{c}_end")], atol=0)
    at0 = max(np.linalg.norm(k.d.site(f"rod{c}_end").xpos - k.d.site(f"foot_joint{c}").xpos) for c in (1, 2))
    q = closure_poses(linkage, 40)
    alpha_fw, ok = lr.ik(linkage, q)
    assert np.all(ok)
    sign = np.array([i[1] for i in k.info])
    zero = np.array([i[2] for i in k.info])
    worst = 0.0
    for qi, a in zip(q, (alpha_fw - zero) * sign):
        k.pose(qi, a)
        np.testing.assert_allclose(k.d.qpos[k.m.jnt_qposadr[k.foot]], qi, atol=0)
        worst = max(worst, k.eq_residual().max())
    print(
        f"\n{name}-{rod_joints}: |rod end - foot joint| at qpos0 {at0:.3g} m; "
        f"connect residual over {len(q)} IK poses max {worst:.3g} m"
    )
    assert at0 < 1e-9
    assert worst < 1e-9
    # Not a test that cannot fail: a servo angle one millidegree off opens the loop by far more than 1e-9 m.
    k.pose(q[0], (alpha_fw[0] - zero) * sign + np.radians([1e-3, 0.0]))
    assert k.eq_residual().max() > 1e-7


@pytest.mark.parametrize("rod_joints", ROD_JOINTS)
@pytest.mark.parametrize("name", CLOSURE_DESIGNS)
def test_jacobian_against_mujoco_finite_differences(name, rod_joints):
    linkage = linkage_of(name)
    k = Kinematic(linkage, rod_joints)
    q = closure_poses(linkage, 8)
    alpha_fw, _ = lr.ik(linkage, q)
    sign = np.array([i[1] for i in k.info])
    zero = np.array([i[2] for i in k.info])
    jac = np.asarray(lr.jacobian(linkage, q)) * sign[None, None, :]  # per model angle
    worst = 0.0
    for i, (qi, a) in enumerate(zip(q, (alpha_fw - zero) * sign)):
        k.pose(qi, a)
        fd = k.fd_jacobian()
        worst = max(worst, np.abs(fd - jac[i]).max() / np.abs(jac[i]).max())
    print(f"\n{name}-{rod_joints}: Jacobian vs MuJoCo finite differences, max relative error {worst:.3g}")
    assert worst < 1e-7


def test_maker_frame_is_exported_as_given():
    """The shank frame is the maker's: the first hinge passes through axis1_point, the foot hinge through offset."""
    linkage = maker_linkage()
    d = linkage.to_dict()
    m = mujoco.MjModel.from_xml_string(linkage.to_mjcf())
    data = mujoco.MjData(m)
    mujoco.mj_forward(m, data)
    j = d["joint"]
    for n, point, axis in zip(linkage.names, (j["axis1_point"], j["offset"]), (j["axis1"], j["axis2"])):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)
        np.testing.assert_allclose(data.xanchor[jid], np.array(point) * 1e-3, atol=1e-15)
        np.testing.assert_allclose(data.xaxis[jid], np.array(axis) / np.linalg.norm(axis), atol=1e-15)
    for c, k in zip(d["chain"], (1, 2)):
        np.testing.assert_allclose(data.site(f"foot_joint{k}").xpos, np.array(c["foot_joint"]) * 1e-3, atol=1e-15)
    assert np.linalg.norm(MAKER_SHIFT) > 100


def test_servo_names_and_travel():
    """Servo hinges and actuators carry the servos' names; the travel (firmware) is the hinge's range and the
    actuator's ctrlrange in qpos: qpos = (firmware - zero) * sign, and the library and the range agree on which
    poses are beyond a servo."""
    linkage = maker_linkage()
    m = mujoco.MjModel.from_xml_string(linkage.to_mjcf())
    info = servo_info(linkage)
    assert [i[0] for i in info] == ["left_ankle_motor", "right_ankle_motor"]
    for k, (name, sign, zero, travel) in enumerate(info):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        assert j != -1 and a != -1
        assert m.actuator_trnid[a, 0] == j
        assert m.jnt_limited[j] and m.actuator_ctrllimited[a]
        np.testing.assert_array_equal(m.actuator_ctrlrange[a], m.jnt_range[j])
        # The ends in firmware are the travel's ends.
        np.testing.assert_allclose(np.sort(sign * m.jnt_range[j] + zero), travel, atol=1e-14)
        assert m.jnt_range[j][0] <= m.qpos0[m.jnt_qposadr[j]] <= m.jnt_range[j][1]
    for n in ("servo1", "servo2"):
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) == -1
    # Every reachable pose: beyond a servo (the library) exactly when the hinge angle is outside its range.
    ws = lr.evaluate_workspace(linkage)
    real = np.array(ws.real, dtype=bool)
    beyond = np.array(ws.beyond_servo, dtype=bool)
    assert 0 < beyond.sum() < real.sum()
    idx = np.argwhere(real)
    q = np.stack([ws.phi1[idx[:, 0]], ws.phi2[idx[:, 1]]], axis=1)
    alpha_fw, ok = lr.ik(linkage, q)
    outside = np.zeros(len(q), dtype=bool)
    for k, (name, sign, zero, _) in enumerate(info):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        ref = m.qpos0[m.jnt_qposadr[j]]
        a = (alpha_fw[:, k] - zero) * sign
        a = a + 2 * np.pi * np.round((ref - a) / (2 * np.pi))
        lo, hi = m.jnt_range[j]
        outside |= (a < lo - 1e-9) | (a > hi + 1e-9)
    # The library widens the travel by its joint-limit tolerance; poses that close to an end may differ.
    assert np.array_equal(outside, beyond[idx[:, 0], idx[:, 1]])
    # Without a travel, no range.
    m2 = mujoco.MjModel.from_xml_string(load("humanoid-example").to_mjcf())
    for n in ("servo1", "servo2"):
        assert not m2.jnt_limited[mujoco.mj_name2id(m2, mujoco.mjtObj.mjOBJ_JOINT, n)]
    assert not m2.actuator_ctrllimited.any()


def with_names(linkage: lr.Linkage, names=None, servo_names=None, name=None) -> lr.Linkage:
    d = linkage.to_dict()
    if names is not None:
        d["joint"]["names"] = names
    if servo_names is not None:
        for c, n in zip(d["chain"], servo_names):
            c["servo_name"] = n
    if name is not None:
        d["name"] = name
    return lr.Linkage.from_dict(d)


@pytest.mark.parametrize(
    "rod_joints, names, servo_names, key, other_loads",
    [
        ("ball", ["servo1", "roll"], None, "joint.names[0]", False),
        ("ball", ["pitch", "rod2_ball"], None, "joint.names[1]", True),
        ("ball", None, ["rod1_ball", "m2"], "chain[1].servo_name", True),
        ("hinges", ["pitch", "rod1_u2"], None, "joint.names[1]", True),
        ("hinges", None, ["m1", "rod2_u1"], "chain[2].servo_name", True),
        ("ball", ["pitch", "roll"], ["roll", "m2"], "joint.names[1]", False),
    ],
)
def test_name_clashes_are_refused(rod_joints, names, servo_names, key, other_loads):
    """MuJoCo refuses a repeated joint name; the export refuses it first, naming the design's key. A name that
    clashes only with the other kind's generated names exports and loads."""
    linkage = with_names(load("humanoid-example"), names, servo_names)
    with pytest.raises(lr.LinkageError, match=re.escape(key) + ".*distinct"):
        linkage.to_mjcf(rod_joints=rod_joints)
    other = "hinges" if rod_joints == "ball" else "ball"
    if other_loads:
        assert mujoco.MjModel.from_xml_string(linkage.to_mjcf(rod_joints=other)) is not None
    else:
        with pytest.raises(lr.LinkageError, match=re.escape(key)):
            linkage.to_mjcf(rod_joints=other)


@pytest.mark.parametrize("bad", ["a\u0000b", "tab\there", "line\nbreak", "del\u007f", "\ufffe"])
def test_names_xml_cannot_hold_are_refused(bad):
    linkage = load("humanoid-example")
    with pytest.raises(lr.LinkageError, match="name"):
        linkage.to_mjcf(bad)
    with pytest.raises(lr.LinkageError):
        # Through the design file, or through the export: either refuses, naming the key.
        with_names(linkage, servo_names=[bad, "m2"]).to_mjcf()


def test_names_with_markup_characters_are_escaped():
    name = 'a "quoted" <ankle> & more \u00e9\u4e2d'
    linkage = with_names(load("humanoid-example"), names=['pi<t>ch', 'r"o&ll'], servo_names=["m<1>", "m&2"])
    m = mujoco.MjModel.from_xml_string(linkage.to_mjcf(name))
    assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, 0) is not None
    for n in ['pi<t>ch', 'r"o&ll', "m<1>", "m&2"]:
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) != -1, n
    for n in ["m<1>", "m&2"]:
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n) != -1, n


@pytest.mark.parametrize("rod_joints", ROD_JOINTS)
def test_least_masses_and_radius_load_and_step(rod_joints):
    """Every mass and the radius at their least together: MuJoCo loads the model and steps it, closed."""
    linkage = load("humanoid-example")
    least = dict(crank_mass=1e-6, rod_mass=1e-6, foot_mass=1e-6, radius=1e-4)
    m = mujoco.MjModel.from_xml_string(linkage.to_mjcf(rod_joints=rod_joints, **least))
    d = mujoco.MjData(m)
    d.ctrl[:] = m.qpos0[[m.jnt_qposadr[m.actuator_trnid[a, 0]] for a in range(m.nu)]]
    mujoco.mj_step(m, d, nstep=400)
    assert warnings_of(d) == {}
    assert np.all(np.isfinite(d.qpos))
    # A tenth of the least mass (with the least radius) is what MuJoCo refuses: the bound is not arbitrary.
    xml, n = re.subn(
        r'(name="(?:crank|rod|foot)\d" type="capsule" fromto="[^"]*" mass=")([^"]+)"',
        lambda g: f'{g[1]}{float(g[2]) / 10}"',
        linkage.to_mjcf(rod_joints=rod_joints, **least),
    )
    assert n == 6
    with pytest.raises(ValueError, match="mjMINVAL"):
        mujoco.MjModel.from_xml_string(xml)


@pytest.mark.parametrize(
    "kwargs, says",
    [
        ({"radius": 1e-5}, "radius: 1e-5 m is below 0.0001 m, the least with which MuJoCo loads"),
        ({"crank_mass": 1e-12}, "crank_mass: 1e-12 kg is below 1e-6 kg"),
        ({"rod_mass": 9.9e-7}, "rod_mass"),
        ({"foot_mass": 1e-12}, "foot_mass"),
        ({"rod_joints": "universal"}, "rod_joints"),
    ],
)
def test_options_below_what_loads_are_refused(kwargs, says):
    with pytest.raises(lr.LinkageError, match=says):
        load("paper-2").to_mjcf(**kwargs)


def hinge_angles(u: np.ndarray, d0: np.ndarray, a1: np.ndarray, a2: np.ndarray) -> tuple[float, float]:
    """The universal joint's angles (t1 about a1, then t2 about the turned a2) that point the rod d0 along u:
    R(a1, t1) R(a2, t2) d0 = cos t2 (cos t1 d0 - sin t1 a2) + sin t2 a1, for a2 = d0 x a1."""
    return float(np.arctan2(-(u @ a2), u @ d0)), float(np.arcsin(np.clip(u @ a1, -1, 1)))


@pytest.mark.parametrize("rod_joints", ROD_JOINTS)
@pytest.mark.parametrize("name", CLOSURE_DESIGNS)
def test_rod_joint_ranges_hold_the_travel(name, rod_joints):
    """A ball's range is the crank-side joint's travel (its rotation is the library's joint angle, with the default
    housing); the two hinges' ranges are the smallest box of their angles that holds the travel's cone, and every
    valid pose is inside them."""
    linkage = linkage_of(name)
    k = Kinematic(linkage, rod_joints)
    m, d = k.m, k.d
    spec = linkage.to_dict()
    limits = spec.get("limits", {})
    lim_chain = limits.get("chain", [{}, {}])
    q = closure_poses(linkage, 40)
    alpha_fw, _ = lr.ik(linkage, q)
    sign = np.array([i[1] for i in k.info])
    zero = np.array([i[2] for i in k.info])
    angles = np.asarray(lr.joint_angles(linkage, q))
    limit = [np.radians(float(lim_chain[c].get("crank_joint_deg", limits.get("joint_deg", 30.0)))) for c in (0, 1)]
    tilted = ["crank_housing" in lim_chain[c] for c in (0, 1)]
    assert tilted == ([True, False] if name == "maker" else [False, False])
    for i, (qi, a) in enumerate(zip(q, (alpha_fw - zero) * sign)):
        k.pose(qi, a)
        for c in (0, 1):
            if rod_joints == "ball":
                j = k.jid(f"rod{c + 1}_ball")
                quat = d.qpos[m.jnt_qposadr[j] :][:4]
                turned = 2 * np.arctan2(np.linalg.norm(quat[1:]), abs(quat[0]))
                assert bool(m.jnt_limited[j]) == (not tilted[c])
                if not tilted[c]:
                    assert m.jnt_range[j][1] == pytest.approx(limit[c], abs=1e-15)
                    assert turned == pytest.approx(angles[i, 2 * c], abs=1e-9)
                    assert turned <= m.jnt_range[j][1] + 1e-12
            else:
                for h in (1, 2):
                    j = k.jid(f"rod{c + 1}_u{h}")
                    assert m.jnt_limited[j]
                    v = d.qpos[m.jnt_qposadr[j]]
                    assert m.jnt_range[j][0] - 1e-12 <= v <= m.jnt_range[j][1] + 1e-12
    if rod_joints == "ball":
        return
    # Tight: the cone of the travel about the housing (crank frame at qpos0, rod's sense) touches each end.
    mujoco.mj_forward(m, d)
    for c in (0, 1):
        rod_site = m.site_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"rod{c + 1}_end")]
        d0 = rod_site / np.linalg.norm(rod_site)
        a1, a2 = (m.jnt_axis[k.jid(f"rod{c + 1}_u{h}")] for h in (1, 2))
        if tilted[c]:
            ch = np.asarray(lim_chain[c]["crank_housing"], float)
            a0 = m.qpos0[m.jnt_qposadr[k.servo[c]]]
            h = -rotation(spec["chain"][c]["axis"], np.degrees(a0)) @ (ch / np.linalg.norm(ch))
            assert np.degrees(np.arccos(h @ d0)) == pytest.approx(6.0, abs=1e-9)
        else:
            h = d0
        e1 = np.cross(h, a1)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(h, e1)
        ts = np.linspace(0, 2 * np.pi, 20001)
        rim = np.cos(limit[c]) * h + np.sin(limit[c]) * (np.cos(ts)[:, None] * e1 + np.sin(ts)[:, None] * e2)
        t = np.array([hinge_angles(u, d0, a1, a2) for u in rim])
        for hh in (0, 1):
            lo, hi = m.jnt_range[k.jid(f"rod{c + 1}_u{hh + 1}")]
            assert t[:, hh].min() == pytest.approx(lo, abs=1e-7)
            assert t[:, hh].max() == pytest.approx(hi, abs=1e-7)


@pytest.mark.parametrize("rod_joints", ROD_JOINTS)
@pytest.mark.parametrize("name", CLOSURE_DESIGNS)
def test_model_reads_back_as_the_same_linkage(name, rod_joints):
    """The structure an importer reads (named hinges; the servo the one hinge between shank and rod; the crank tip
    the rod's joint centre; the connect's foot-side point; the actuators' ctrlrange) gives back the linkage: the
    same points, to 1e-12 m, and the same servo angles at every pose with qpos as the firmware angle."""
    linkage = linkage_of(name)
    m = mujoco.MjModel.from_xml_string(linkage.to_mjcf(rod_joints=rod_joints))
    d = mujoco.MjData(m)
    jid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)  # noqa: E731
    bid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)  # noqa: E731
    info = servo_info(linkage)
    mujoco.mj_kinematics(m, d)
    spec = linkage.to_dict()
    scale = 1e-3 if spec.get("units", "mm") == "mm" else 1.0
    j1, j2 = (jid(n) for n in linkage.names)
    shank = m.body_parentid[m.jnt_bodyid[j1]]
    foot = m.jnt_bodyid[j2]
    assert m.body_parentid[foot] == m.jnt_bodyid[j1]
    unit = lambda v: np.asarray(v, float) / np.linalg.norm(v)  # noqa: E731
    read = {
        "axis1": d.xaxis[j1], "axis1_point": d.xanchor[j1], "axis2": d.xaxis[j2], "offset": d.xanchor[j2], "chain": [],
    }
    eq_rod = {m.eq_obj1id[e]: e for e in range(m.neq)}
    for k, (servo_name, sign, zero, travel) in enumerate(info):
        # The rod: the body a connect to the foot starts from, whose chain to the shank holds one hinge, the servo.
        rod = bid(f"rod{k + 1}")
        e = eq_rod[rod]
        assert m.eq_type[e] == mujoco.mjtEq.mjEQ_CONNECT and m.eq_obj2id[e] == foot
        crank = m.body_parentid[rod]
        assert m.body_parentid[crank] == shank
        hinges = [j for j in range(m.njnt) if m.jnt_bodyid[j] == crank]
        assert len(hinges) == 1 and m.jnt_type[hinges[0]] == mujoco.mjtJoint.mjJNT_HINGE
        servo = hinges[0]
        assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, servo) == servo_name
        rod_joints_at = [d.xanchor[j] for j in range(m.njnt) if m.jnt_bodyid[j] == rod]
        assert len(rod_joints_at) == (1 if rod_joints == "ball" else 2)
        for p in rod_joints_at:  # the joint centre: through one point, the rod body's origin
            np.testing.assert_allclose(p, d.xpos[rod], atol=1e-15)
        # The crank tip at servo angle 0: the rod's joint centre with the servo hinge at qpos 0.
        q = m.qpos0.copy()
        q[m.jnt_qposadr[servo]] = 0.0
        d2 = mujoco.MjData(m)
        d2.qpos[:] = q
        mujoco.mj_kinematics(m, d2)
        foot_joint = d.xpos[foot] + d.xmat[foot].reshape(3, 3) @ m.eq_data[e, 3:6]
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, servo_name)
        read["chain"].append(
            {
                "axis_point": d.xanchor[servo], "axis": d.xaxis[servo], "crank_tip": d2.xpos[rod],
                "foot_joint": foot_joint, "rod": np.linalg.norm(m.eq_data[e, 0:3]),
                "servo_range": m.actuator_ctrlrange[a].copy() if m.actuator_ctrllimited[a] else None,
            }
        )
    j = spec["joint"]
    np.testing.assert_allclose(read["axis1"], unit(j["axis1"]), atol=1e-15)
    np.testing.assert_allclose(read["axis2"], unit(j["axis2"]), atol=1e-15)
    on_axis = lambda p, a, pt: np.linalg.norm(np.cross(np.asarray(p) - np.asarray(pt) * scale, unit(a)))  # noqa: E731
    assert on_axis(read["axis1_point"], j["axis1"], j.get("axis1_point", [0, 0, 0])) < 1e-12
    assert on_axis(read["offset"], j["axis2"], j["offset"]) < 1e-12
    for c, r in zip(spec["chain"], read["chain"]):
        np.testing.assert_allclose(r["axis"], unit(c["axis"]), atol=1e-15)
        assert on_axis(r["axis_point"], c["axis"], c["axis_point"]) < 1e-12
        np.testing.assert_allclose(r["crank_tip"], np.asarray(c["crank_tip"]) * scale, atol=1e-12)
        np.testing.assert_allclose(r["foot_joint"], np.asarray(c["foot_joint"]) * scale, atol=1e-12)
        assert r["rod"] == pytest.approx(c["rod"] * scale, abs=1e-12)
    # The linkage read back, in metres with qpos as the firmware angle (zero 0, sign 1), travel from ctrlrange.
    back = {
        "units": "m",
        "joint": {
            "axis1": read["axis1"].tolist(), "axis2": read["axis2"].tolist(), "offset": read["offset"].tolist(),
            "axis1_point": read["axis1_point"].tolist(), "names": list(linkage.names),
        },
        "chain": [
            {
                "axis_point": r["axis_point"].tolist(),
                "axis": r["axis"].tolist(),
                "crank_tip": r["crank_tip"].tolist(),
                "foot_joint": r["foot_joint"].tolist(), "rod": float(r["rod"]), "servo_name": i[0],
                **({} if r["servo_range"] is None else {"servo_range_deg": np.degrees(r["servo_range"]).tolist()}),
            }
            for r, i in zip(read["chain"], info)
        ],
    }
    again = lr.Linkage.from_dict(back)
    ws = lr.evaluate_workspace(linkage)
    poses = np.array([[a, b] for a in ws.phi1[::7] for b in ws.phi2[::7]])
    alpha, ok = lr.ik(linkage, poses)
    alpha2, ok2 = lr.ik(again, poses)
    np.testing.assert_array_equal(ok, ok2)
    sign = np.array([i[1] for i in info])
    zero = np.array([i[2] for i in info])
    model = (alpha[ok] - zero) * sign
    diff = np.angle(np.exp(1j * (alpha2[ok] - model)))
    print(f"\n{name}-{rod_joints}: read back, servo angles differ by at most {np.abs(diff).max():.3g} rad ({ok.sum()} poses)")
    assert np.abs(diff).max() < 1e-12
    # The same poses beyond a servo's travel (the travel read back from ctrlrange).
    ws2 = lr.evaluate_workspace(again, q1_deg=ws.q1_deg, q2_deg=ws.q2_deg, step_deg=ws.step_deg)
    assert np.array_equal(np.array(ws.beyond_servo), np.array(ws2.beyond_servo))
