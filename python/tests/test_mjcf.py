"""The MJCF exporter (``Linkage.to_mjcf``) against MuJoCo: the model loads and runs without warnings, settles to
the library's kinematics, its actuators hold the library's servo torques, and its loops stay closed.

One simulation per design and pose is shared by the tests (module-scoped fixture), so that the file stays fast;
``pytest -s`` prints the worst errors.
"""

from __future__ import annotations

import pathlib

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
    """The exported model of one design, with the addresses the tests read."""

    def __init__(self, linkage: lr.Linkage, rod_joints: str = "ball"):
        self.linkage = linkage
        self.xml = linkage.to_mjcf(rod_joints=rod_joints)
        self.m = mujoco.MjModel.from_xml_string(self.xml)
        self.d = mujoco.MjData(self.m)
        m = self.m
        jid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)  # noqa: E731
        self.foot_joints = [jid(n) for n in linkage.names]
        self.servo_joints = [jid(f"servo{k}") for k in (1, 2)]
        self.foot_qadr = np.array([m.jnt_qposadr[j] for j in self.foot_joints])
        self.foot_dadr = np.array([m.jnt_dofadr[j] for j in self.foot_joints])
        self.servo_qadr = np.array([m.jnt_qposadr[j] for j in self.servo_joints])
        # The servo hinges' assembled angles (their `ref`): the ramps start there, so nothing jerks at t = 0.
        self.servo_q0 = m.qpos0[self.servo_qadr].copy()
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

    def run(self, alpha_model: np.ndarray) -> dict:
        """From the assembled pose, ramp the servo targets to ``alpha_model``, rest, then load the foot and rest."""
        m, d = self.m, self.d
        mujoco.mj_resetData(m, d)
        steps = round(RAMP_S / m.opt.timestep)
        n_ramp = 100
        for i in range(1, n_ramp + 1):
            d.ctrl[:] = self.servo_q0 + (alpha_model - self.servo_q0) * (i / n_ramp)
            mujoco.mj_step(m, d, nstep=steps // n_ramp)
        out = {"qvel": self.settle()}
        mujoco.mj_forward(m, d)
        out["q"] = d.qpos[self.foot_qadr].copy()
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
        assert m.actuator_trnid[a, 0] == model.servo_joints[k - 1]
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
    for j in model.servo_joints:
        assert m.dof_damping[m.jnt_dofadr[j]] == pytest.approx(2.0)
        assert m.dof_armature[m.jnt_dofadr[j]] == pytest.approx(0.01)
    # The foot hinges' ranges are the design file's grid.
    ws = lr.evaluate_workspace(linkage)
    for j, grid in zip(model.foot_joints, (ws.phi1, ws.phi2)):
        assert m.jnt_limited[j]
        np.testing.assert_allclose(m.jnt_range[j], [grid[0], grid[-1]], atol=1e-12)
    # At rest (servos held at the assembled angles) for a few hundred steps: still assembled, no warning.
    mujoco.mj_resetData(m, d)
    d.ctrl[:] = model.servo_q0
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
