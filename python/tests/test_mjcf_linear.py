"""The MJCF export of linear-actuator chains (a slide joint and a position actuator) against MuJoCo, as
test_mjcf.py checks the cranks: the model loads and runs without warnings, settles to the library's IK lengths'
pose, its actuators hold the library's forces J^T T, its loops stay closed, and the importer reads it back.

Designs: designs/linear-example.toml (two linear actuators), that example with its second chain a crank (named,
with a firmware sign of -1 on the linear one), and a mixed linkage built in Python from ``LinearChain`` and
``Chain``. ``pytest -s`` prints the worst errors.
"""

from __future__ import annotations

import copy
import pathlib

import mujoco
import numpy as np
import pytest

import linkage_rs as lr
import test_mjcf
from test_mjcf import REST_QVEL, TA, sample_poses, warnings_of

ROOT = pathlib.Path(__file__).resolve().parents[2]
DESIGNS = ["linear", "mixed", "mixed-python"]
ROD_JOINTS = ["ball", "hinges"]
N_POSES = 30
SEED = 2027
POSE_TOL_DEG = 0.01
FORCE_TOL = 0.01


def linkage_of(name: str) -> lr.Linkage:
    if name == "linear":
        return lr.Linkage.from_file(ROOT / "designs" / "linear-example.toml")
    if name == "mixed":
        d = lr.Linkage.from_file(ROOT / "designs" / "linear-example.toml").to_dict()
        d = copy.deepcopy(d)
        d["chain"][0].update(position_sign=-1.0, position_zero=300.0)
        d["chain"][1] = {
            "axis_point": [-12, -30, 105], "axis": [0, 1, 0], "crank_tip": [-50, -30, 105],
            "foot_joint": [-50, -30, -28], "rod": 133, "servo_name": "right_servo",
        }
        return lr.Linkage.from_dict(d)
    if name == "mixed-python":
        linear = lr.LinearChain((62, 60, 68.4), (0, 60, 68.4), (40, 90))
        crank = lr.Chain((62, -3, -68.4), (0, 0, 1), (0, 63, 0), (0, 60, -68.4), 62)
        return lr.Linkage(linear, crank)
    raise ValueError(name)


class Conventions:
    """Per chain of a linkage: its kind, actuator name and the map between the library's firmware values (radians,
    or mm for a linear actuator) and the exported joint's qpos (radians, or the actuator's length in m)."""

    def __init__(self, linkage: lr.Linkage):
        chains = linkage.to_dict()["chain"]
        self.linear = np.array([c.get("kind") == "linear" for c in chains])
        self.names = [c.get("servo_name", f"servo{k + 1}") for k, c in enumerate(chains)]
        self.sign = np.array([float(c.get("position_sign" if lin else "servo_sign", 1.0)) for c, lin in zip(chains, self.linear)])
        # A crank's servo_zero (rad); a linear actuator's position_zero (mm).
        self.zero = np.array(
            [float(c.get("position_zero", 0.0)) if lin else np.radians(float(c.get("servo_zero_deg", 0.0))) for c, lin in zip(chains, self.linear)]
        )
        self.strokes = [c.get("stroke") for c in chains]

    def qpos(self, fw: np.ndarray) -> np.ndarray:
        """Firmware values (n, 2) as qpos: crank (fw - zero) sign; linear, from fw = sign (L - zero), L / 1000."""
        return np.where(self.linear, (fw * self.sign + self.zero) / 1000.0, (fw - self.zero) * self.sign)

    def dfw_dqpos(self) -> np.ndarray:
        """d firmware / d qpos per chain: sign, and sign * 1000 mm/m for a linear actuator."""
        return self.sign * np.where(self.linear, 1000.0, 1.0)


class Model(test_mjcf.Model):
    """The exported model of one linkage, with the addresses the tests read (test_mjcf.py's, its actuated joints
    named by the linkage's actuators) and its chains' conventions."""

    def __init__(self, linkage: lr.Linkage, rod_joints: str = "ball"):
        self.conv = Conventions(linkage)
        super().__init__(linkage, rod_joints, self.conv.names)

    def lengths(self) -> np.ndarray:
        """Each chain's distance from its actuator-side joint centre to the rod end, m."""
        d = self.d
        out = []
        for k in (1, 2):
            body = f"cyl{k}" if self.conv.linear[k - 1] else f"rod{k}"
            out.append(np.linalg.norm(d.site(f"rod{k}_end").xpos - d.body(body).xpos))
        return np.array(out)


@pytest.fixture(scope="module", params=[(d, r) for d in DESIGNS for r in ROD_JOINTS], ids=lambda p: "-".join(p))
def sim(request):
    design, rod_joints = request.param
    linkage = linkage_of(design)
    model = Model(linkage, rod_joints)
    q = sample_poses(linkage, N_POSES, SEED)
    fw, ok = lr.ik(linkage, q)
    assert np.all(ok)
    runs = [model.run(a) for a in model.conv.qpos(fw)]
    res = {k: np.array([r[k] for r in runs]) for k in runs[0] if k != "warnings"}
    res["warnings"] = [r["warnings"] for r in runs]
    return "-".join(request.param), linkage, model, q, fw, res


@pytest.mark.parametrize("rod_joints", ROD_JOINTS)
@pytest.mark.parametrize("name", DESIGNS)
def test_loads_and_runs_without_warnings(name, rod_joints):
    linkage = linkage_of(name)
    model = Model(linkage, rod_joints)
    m, d, conv = model.m, model.d, model.conv
    assert conv.linear[0] and conv.linear[1] == (name == "linear")
    # Per chain a ball (4 qpos, 3 dofs) or two hinges, and the slide or the servo hinge: the crank's counts.
    assert (m.nq, m.nv, m.nu, m.neq) == ((12, 10, 2, 2) if rod_joints == "ball" else (8, 8, 2, 2))
    for k in (1, 2):
        lin = conv.linear[k - 1]
        prefix = f"cyl{k}" if lin else f"rod{k}"
        names = [f"{prefix}_ball"] if rod_joints == "ball" else [f"{prefix}_u1", f"{prefix}_u2"]
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, prefix)
        for n in names:
            j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)
            assert j != -1 and m.jnt_bodyid[j] == body, n
        j = model.act_joints[k - 1]
        assert j != -1
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, conv.names[k - 1])
        assert m.actuator_trnid[a, 0] == j
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"close{k}") != -1
        rod = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"rod{k}")
        crank = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"crank{k}")
        assert m.body_parentid[rod] == body if lin else (m.body_parentid[rod] == crank and crank != -1)
        if lin:
            # The slide in rod{k} inside cyl{k}, limited to the stroke (m) with the actuator; kp in N/m; qpos0 is the
            # neutral length, which is the library's IK at the neutral pose.
            assert m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE and m.jnt_bodyid[j] == rod
            stroke = np.asarray(conv.strokes[k - 1], float) / 1000.0
            assert m.jnt_limited[j] and m.actuator_ctrllimited[a]
            np.testing.assert_allclose(m.jnt_range[j], stroke, rtol=1e-15)
            np.testing.assert_allclose(m.actuator_ctrlrange[a], stroke, rtol=1e-15)
            assert m.actuator_gainprm[a, 0] == pytest.approx(1e5)
            assert m.dof_damping[m.jnt_dofadr[j]] == pytest.approx(1000.0)
            assert m.dof_armature[m.jnt_dofadr[j]] == pytest.approx(5.0)
        else:
            assert m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
            assert m.actuator_gainprm[a, 0] == pytest.approx(200.0)
    fw0, _ = lr.ik(linkage, np.zeros((1, 2)))
    np.testing.assert_allclose(model.act_q0, conv.qpos(fw0)[0], rtol=0, atol=1e-15)
    # At qpos0 the rods end on the foot joints, and a linear chain's length is its slide's qpos.
    mujoco.mj_forward(m, d)
    assert np.all(model.closure() < 1e-15)
    lin = conv.linear
    np.testing.assert_allclose(model.lengths()[lin], model.act_q0[lin], rtol=0, atol=1e-15)
    # Held at the assembled values for a few hundred steps: still assembled, no warning.
    mujoco.mj_resetData(m, d)
    d.ctrl[:] = model.act_q0
    mujoco.mj_step(m, d, nstep=400)
    assert warnings_of(d) == {}
    assert np.all(np.isfinite(d.qpos))
    assert np.abs(d.qpos[model.foot_qadr]).max() < 1e-6
    mujoco.mj_forward(m, d)
    assert np.all(model.closure() < 1e-6 * model.lengths())


def test_sims_without_warnings_or_limits(sim):
    name, _, _, _, _, res = sim
    assert all(w == {} for w in res["warnings"]), [w for w in res["warnings"] if w]
    engaged = np.flatnonzero(np.maximum(res["limits"], res["limits_loaded"]))
    assert engaged.size == 0, f"{name}: joint limits engaged at rest in poses {engaged.tolist()}"


def test_kinematics(sim):
    """Driven to the library's IK lengths (and servo angles), the foot rests at the commanded pose."""
    name, _, model, q, fw, res = sim
    v = max(res["qvel"].max(), res["qvel_loaded"].max())
    err = np.degrees(np.abs(res["q"] - q)).max()
    # The slides rest where commanded: the unloaded actuators hold no force.
    slide = np.abs(res["act_q"] - model.conv.qpos(fw))[:, model.conv.linear].max()
    print(f"\n{name}: foot angles vs the commanded pose, max error {err:.3g} deg over {len(q)} poses; slides off "
          f"their targets by {slide:.3g} m; max |qvel| at rest {v:.3g}")
    assert v < REST_QVEL
    assert err < POSE_TOL_DEG
    assert slide < 1e-9


def test_force_map(sim):
    """With the torque TA on the foot hinges, the actuators hold -J^T TA: N for a linear actuator (J per m), N m for
    a servo (J per rad), J the library's Jacobian per firmware value turned into per qpos."""
    name, linkage, model, _, _, res = sim
    jac_fw = np.asarray(lr.jacobian(linkage, res["q_loaded"]))  # rad/mm (linear) or rad/rad, per firmware value
    jac_q = jac_fw * model.conv.dfw_dqpos()[None, None, :]  # per qpos: rad/m, rad/rad
    f = np.einsum("nij,i->nj", jac_q, TA)  # J^T TA: N, N m
    rel = np.abs(res["actuator_force"] + f) / np.abs(f)
    worst = rel.max(axis=0)
    print(f"\n{name}: actuator_force vs -J^T T_a, max relative error per actuator {worst} (|F| up to "
          f"{np.abs(f).max(axis=0)} N or N m)")
    assert rel.max() < FORCE_TOL


def test_closure(sim):
    name, _, model, _, _, res = sim
    length = model.lengths()  # after the last run: the rods' lengths barely move
    rel = np.maximum(res["closure"], res["closure_loaded"]) / length[None, :]
    print(f"\n{name}: |rod end - foot joint| / length, max {rel.max():.3g}")
    assert rel.max() < 1e-6


@pytest.mark.parametrize("rod_joints", ROD_JOINTS)
@pytest.mark.parametrize("name", DESIGNS)
def test_import_reads_the_export_back(name, rod_joints):
    """The importer reads an exported linear chain back: the same kinds, names, strokes and IK lengths, and a
    firmware position that is the slide's qpos in mm (the exported qpos is the length)."""
    linkage = linkage_of(name)
    conv = Conventions(linkage)
    back = lr.Linkage.from_mjcf(linkage.to_mjcf(rod_joints=rod_joints), joints=tuple(linkage.names))
    chains = back.to_dict()["chain"]
    assert [c.get("kind") == "linear" for c in chains] == list(conv.linear)
    assert [c["servo_name"] for c in chains] == conv.names
    for c, stroke in zip(chains, conv.strokes):
        if stroke is not None:
            np.testing.assert_allclose(np.asarray(c["stroke"]) * 1000.0, stroke, rtol=1e-15)
    q = sample_poses(linkage, N_POSES, SEED)
    fw, ok = lr.ik(linkage, q)
    fw_back, ok_back = lr.ik(back, q)
    assert np.all(ok) and np.all(ok_back)
    # The exported joints' qpos (a servo's model angle, a slide's length in m) are the imported firmware values.
    np.testing.assert_allclose(fw_back, np.where(conv.linear, 1000.0, 1.0) * conv.qpos(fw), rtol=0, atol=1e-9)


def test_linear_options_and_names():
    linkage = linkage_of("mixed")
    m = mujoco.MjModel.from_xml_string(linkage.to_mjcf(linear_kp=3e4, crank_mass=0.02, rod_mass=0.03))
    a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "left_actuator")
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "right_servo")
    assert m.actuator_gainprm[a, 0] == pytest.approx(3e4) and m.actuator_gainprm[b, 0] == pytest.approx(200.0)
    mass = lambda n: m.body_mass[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)]  # noqa: E731
    assert [mass(n) for n in ("cyl1", "rod1", "crank2", "rod2")] == pytest.approx([0.02, 0.03, 0.02, 0.03])
    for bad in (0.0, -1.0, float("nan"), 1e6):
        with pytest.raises(lr.LinkageError, match="linear_kp"):
            linkage.to_mjcf(linear_kp=bad)
    # A name that clashes with a linear chain's generated joint is refused naming the key; the crank's generated
    # names are free on a linear chain.
    d = linkage.to_dict()
    d["chain"][1]["servo_name"] = "cyl1_ball"
    with pytest.raises(lr.LinkageError, match=r"chain\[2\]\.servo_name.*distinct"):
        lr.Linkage.from_dict(d).to_mjcf()
    assert mujoco.MjModel.from_xml_string(lr.Linkage.from_dict(d).to_mjcf(rod_joints="hinges")) is not None
    d["chain"][0]["servo_name"] = "rod1_ball"
    d["chain"][1]["servo_name"] = "m2"
    assert mujoco.MjModel.from_xml_string(lr.Linkage.from_dict(d).to_mjcf()) is not None


def turn_to(d0: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The quaternion (w, x, y, z) of the least rotation taking the unit vector d0 to the unit vector u."""
    axis = np.cross(d0, u)
    s = np.linalg.norm(axis)
    angle = np.arctan2(s, d0 @ u)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis / s]) if s > 0 else np.array([1.0, 0, 0, 0])


@pytest.mark.parametrize("rod_joints", ROD_JOINTS)
@pytest.mark.parametrize("name", DESIGNS)
def test_ik_lengths_close_the_loops_kinematically(name, rod_joints):
    """No simulation: the foot hinges at a pose, each slide at the library's IK length (m), the base joint turned to
    point the actuator at the foot joint (a crank's rod likewise at its IK angle), then mj_kinematics: every rod end
    is on its foot joint, and the base ball turned by the library's base-joint angle, within its range."""
    from test_mjcf import hinge_angles

    linkage = linkage_of(name)
    model = Model(linkage, rod_joints)
    m, d, conv = model.m, model.d, model.conv
    jid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)  # noqa: E731
    q = sample_poses(linkage, 40, SEED + 1)
    fw, ok = lr.ik(linkage, q)
    assert np.all(ok)
    angles = np.asarray(lr.joint_angles(linkage, q))
    worst = 0.0
    for qi, target, ang in zip(q, conv.qpos(fw), angles):
        d.qpos[:] = m.qpos0
        d.qpos[model.foot_qadr] = qi
        d.qpos[model.act_qadr] = target
        mujoco.mj_kinematics(m, d)
        for k in (1, 2):
            body = f"cyl{k}" if conv.linear[k - 1] else f"rod{k}"
            site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"rod{k}_end")
            # The rod end in the joint's body at qpos0 (rod{k} sits at cyl{k}'s origin at the neutral length), and
            # where it must point now, in that body's frame (its ball or hinges still at qpos0).
            b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)
            d0 = m.site_pos[site] / np.linalg.norm(m.site_pos[site])
            u_local = d.xmat[b].reshape(3, 3).T @ (d.site(f"foot_joint{k}").xpos - d.xpos[b])
            u_local /= np.linalg.norm(u_local)
            if rod_joints == "ball":
                j = jid(f"cyl{k}_ball" if conv.linear[k - 1] else f"rod{k}_ball")
                quat = turn_to(d0, u_local)
                d.qpos[m.jnt_qposadr[j] : m.jnt_qposadr[j] + 4] = quat
                if conv.linear[k - 1]:
                    turned = 2 * np.arctan2(np.linalg.norm(quat[1:]), quat[0])
                    assert turned == pytest.approx(ang[2 * (k - 1)], abs=1e-9)
                    assert turned <= m.jnt_range[j][1]
            else:
                p = "cyl" if conv.linear[k - 1] else "rod"
                a1, a2 = (m.jnt_axis[jid(f"{p}{k}_u{h}")] for h in (1, 2))
                t = hinge_angles(u_local, d0, a1, a2)
                for h in (1, 2):
                    j = jid(f"{p}{k}_u{h}")
                    d.qpos[m.jnt_qposadr[j]] = t[h - 1]
                    assert m.jnt_range[j][0] - 1e-12 <= t[h - 1] <= m.jnt_range[j][1] + 1e-12
        mujoco.mj_kinematics(m, d)
        worst = max(worst, model.closure().max())
    print(f"\n{name}-{rod_joints}: |rod end - foot joint| at 40 IK poses, max {worst:.3g} m")
    assert worst < 1e-12


@pytest.mark.parametrize("rod_joints", ROD_JOINTS)
@pytest.mark.parametrize("name", DESIGNS)
def test_least_masses_and_radius_load_and_step(name, rod_joints):
    """The least masses (cylinders' included, as crank_mass) and radius the options allow: loads and steps."""
    least = dict(crank_mass=1e-6, rod_mass=1e-6, foot_mass=1e-6, radius=1e-4)
    m = mujoco.MjModel.from_xml_string(linkage_of(name).to_mjcf(rod_joints=rod_joints, **least))
    d = mujoco.MjData(m)
    d.ctrl[:] = m.qpos0[[m.jnt_qposadr[m.actuator_trnid[a, 0]] for a in range(m.nu)]]
    mujoco.mj_step(m, d, nstep=400)
    assert warnings_of(d) == {}
    assert np.all(np.isfinite(d.qpos))
