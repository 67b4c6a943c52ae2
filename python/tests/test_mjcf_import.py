"""The MJCF import (``Linkage.from_mjcf``, ``linkage import mjcf``) against MuJoCo: for models written for these
tests (tests/data/mjcf) and the exports of designs/, the library's IK closes each loop as MuJoCo places the
bodies. At several poses, the foot hinges' qpos and the servo hinges' qpos (our servo angles) are set and
``mj_kinematics`` run; then, in the world frame, MuJoCo's crank-side joint centre is our crank tip, MuJoCo's
foot-side connect point is our foot joint, and their distance is our rod, each to 1e-9 m.
"""

from __future__ import annotations

import pathlib
import subprocess
import warnings

import mujoco
import numpy as np
import pytest

import linkage_rs as lr
import test_mjcf

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "mjcf"
ANKLE = ("ankle_pitch", "ankle_roll")
MODELS = {
    "right_ankle.xml": ANKLE,
    "left_ankle.xml": ANKLE,
    "knee_bent.xml": ANKLE,
    "included.xml": ANKLE,
    "classes.xml": ANKLE,
    "rotated_deg.xml": ANKLE,
    "rotated_rad.xml": ANKLE,
    "tilted_deg.xml": ANKLE,
    "tilted_rad.xml": ANKLE,
    "refs.xml": ANKLE,
    "offset_sites.xml": ("pitch", "roll"),
    "open_sites.xml": ("pitch", "roll"),
}
TOL_M = 1e-9


def rotate(axis: np.ndarray, angle: float, v: np.ndarray) -> np.ndarray:
    """``v`` turned by ``angle`` about the unit ``axis`` (Rodrigues)."""
    c, s = np.cos(angle), np.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * axis.dot(v) * (1 - c)


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


class Imported:
    """A model read by MuJoCo and by the import, with the addresses the checks read."""

    def __init__(self, xml: str, joints: tuple[str, str], path: pathlib.Path | None = None):
        self.model = mujoco.MjModel.from_xml_path(str(path)) if path else mujoco.MjModel.from_xml_string(xml)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.linkage = lr.Linkage.from_mjcf(path if path else xml, joints=joints)
        m = self.model
        d = self.linkage.to_dict()  # the file's units
        self.d = d
        self.metres = 1e-3 if d.get("units", "mm") == "mm" else 1.0
        self.radians = (lambda x: np.radians(x)) if d.get("angle_units", "deg") == "deg" else np.asarray
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in joints]
        self.foot_qpos = [m.jnt_qposadr[j] for j in jid]
        self.shank = m.body_parentid[m.jnt_bodyid[jid[0]]]
        self.foot = m.jnt_bodyid[jid[1]]
        self.servo_qpos, self.tip_joint = [], []
        for k, c in enumerate(d["chain"]):
            # The servo's name: the hinge's (the file leaves out the default names, servo1 and servo2).
            servo = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, c.get("servo_name", f"servo{k + 1}"))
            assert servo >= 0, c
            self.servo_qpos.append(m.jnt_qposadr[servo])
            # The rod's shank-side joint: the first joint after the servo's (the next body down its branch).
            after = [j for j in range(m.njnt) if self.below(m.jnt_bodyid[j], m.jnt_bodyid[servo]) and j != servo]
            self.tip_joint.append(min(after))
        self.connects = [e for e in range(m.neq) if m.eq_type[e] == mujoco.mjtEq.mjEQ_CONNECT]

    def below(self, body: int, top: int) -> bool:
        """Whether ``body`` is ``top`` or under it."""
        while body != top and body != 0:
            body = self.model.body_parentid[body]
        return body == top

    def connect_points(self, data: mujoco.MjData, e: int) -> list[tuple[int, np.ndarray]]:
        """Each side of connect ``e``: its body and its point in the world."""
        m = self.model
        out = []
        for k, obj in enumerate([m.eq_obj1id[e], m.eq_obj2id[e]]):
            if m.eq_objtype[e] == mujoco.mjtObj.mjOBJ_SITE:
                out.append((m.site_bodyid[obj], data.site_xpos[obj].copy()))
            else:
                anchor = m.eq_data[e, 3 * k : 3 * k + 3]
                out.append((obj, data.xpos[obj] + data.xmat[obj].reshape(3, 3) @ anchor))
        return out

    def check(self, q: np.ndarray) -> float | None:
        """The largest of the three errors at the foot pose ``q`` (radians), metres; None out of reach."""
        m, d = self.model, self.d
        alpha, ok = lr.ik(self.linkage, q[None, :])
        if not ok[0]:
            return None
        data = mujoco.MjData(m)
        data.qpos[:] = m.qpos0
        for a, v in zip(self.foot_qpos, q):
            data.qpos[a] = v
        for a, v in zip(self.servo_qpos, alpha[0]):
            data.qpos[a] = v
        mujoco.mj_kinematics(m, data)
        pos, rot = data.xpos[self.shank], data.xmat[self.shank].reshape(3, 3)
        world = lambda x: pos + rot @ (np.asarray(x) * self.metres)  # noqa: E731
        j = d["joint"]
        a1, a2 = unit(j["axis1"]), unit(j["axis2"])
        a, o = np.asarray(j.get("axis1_point", [0, 0, 0]), float), np.asarray(j["offset"], float)
        worst = 0.0
        # The chains in the connects' order, as the import reads them.
        for k, (c, e) in enumerate(zip(d["chain"], self.connects)):
            s, n = np.asarray(c["axis_point"], float), unit(c["axis"])
            tip = world(s + rotate(n, alpha[0][k], np.asarray(c["crank_tip"], float) - s))
            x = np.asarray(c["foot_joint"], float)
            foot = world(a + rotate(a1, q[0], o - a + rotate(a2, q[1], x - o)))
            mj_tip = data.xanchor[self.tip_joint[k]]
            (foot_side,) = [p for b, p in self.connect_points(data, e) if self.below(b, self.foot)]
            rod = c["rod"] * self.metres
            worst = max(worst, np.linalg.norm(mj_tip - tip), np.linalg.norm(foot_side - foot))
            worst = max(worst, abs(np.linalg.norm(mj_tip - foot_side) - rod))
        return worst

    def poses(self) -> list[np.ndarray]:
        """The neutral pose and a 3 x 3 grid over the inner 60 % of the workspace box (radians)."""
        w = self.d["workspace"]
        q1, q2 = self.radians(w["q1_deg"]), self.radians(w["q2_deg"])
        out = [np.zeros(2)]
        for u in (0.2, 0.5, 0.8):
            for v in (0.2, 0.5, 0.8):
                out.append(np.array([q1[0] + u * (q1[1] - q1[0]), q2[0] + v * (q2[1] - q2[0])]))
        return out


@pytest.mark.parametrize("name", sorted(MODELS))
def test_our_ik_closes_the_loops_as_mujoco_places_the_bodies(name):
    imp = Imported("", MODELS[name], DATA / name)
    errors = [e for e in map(imp.check, imp.poses()) if e is not None]
    print(f"{name}: largest error {max(errors):.2e} m over {len(errors)} poses")
    assert len(errors) >= 5 and max(errors) <= TOL_M


@pytest.mark.parametrize("design", ["paper-2", "humanoid-example"])
def test_an_export_imported_closes_its_loops_in_mujoco(design):
    linkage = lr.Linkage.from_file(ROOT / "designs" / f"{design}.toml")
    imp = Imported(linkage.to_mjcf(), tuple(linkage.to_dict()["joint"]["names"]))
    errors = [e for e in map(imp.check, imp.poses()) if e is not None]
    assert len(errors) >= 5 and max(errors) <= TOL_M, errors


def test_the_text_and_the_path_give_the_same_linkage_and_the_cli_agrees(tmp_path, linkage_cli):
    path = DATA / "right_ankle.xml"
    a = lr.Linkage.from_mjcf(path, joints=ANKLE)
    b = lr.Linkage.from_mjcf(path.read_text(), joints=list(ANKLE))
    c = lr.Linkage.from_mjcf(str(path), joints=ANKLE)
    assert a.to_dict() == b.to_dict() == c.to_dict()
    assert [c["servo_name"] for c in a.to_dict()["chain"]] == ["servo_upper", "servo_lower"]
    out = tmp_path / "ankle.toml"
    run = subprocess.run([linkage_cli, "import", "mjcf", path, "--joints", ",".join(ANKLE), "--out", out], capture_output=True)
    assert run.returncode == 0, run.stderr
    assert lr.Linkage.from_file(out).to_dict() == a.to_dict()


def test_a_loop_open_at_qpos0_warns_with_the_gap_and_keeps_its_rod():
    with pytest.warns(UserWarning, match=r"loop_a.*not closed at qpos0: its sites are 1\.0000e-3 apart"):
        open_ = lr.Linkage.from_mjcf(DATA / "open_sites.xml", joints=("pitch", "roll"))
    closed = lr.Linkage.from_mjcf(DATA / "offset_sites.xml", joints=("pitch", "roll"))
    assert open_.to_dict()["chain"][0]["rod"] == closed.to_dict()["chain"][0]["rod"]


def test_refusals_raise_linkage_error_naming_the_element():
    with pytest.raises(lr.LinkageError, match=r'no joint is named "yaw"'):
        lr.Linkage.from_mjcf(DATA / "right_ankle.xml", joints=("ankle_pitch", "yaw"))
    with pytest.raises(ValueError, match=r'<joint name="rod1_ball"> \(right_ankle.xml:\d+\).*ball joint'):
        lr.Linkage.from_mjcf(DATA / "right_ankle.xml", joints=("rod1_ball", "ankle_roll"))
    with pytest.raises(lr.LinkageError, match="malformed XML"):
        lr.Linkage.from_mjcf("<mujoco><worldbody></mujoco>", joints=ANKLE)
    with pytest.raises(ValueError, match="two joint names"):
        lr.Linkage.from_mjcf(DATA / "right_ankle.xml", joints=("ankle_pitch",))
    with pytest.raises(ValueError, match="two joint names"):
        lr.Linkage.from_mjcf(DATA / "right_ankle.xml", joints="ankle_pitch,ankle_roll")
    with pytest.raises(lr.LinkageError, match="no_such.xml"):
        lr.Linkage.from_mjcf(DATA / "no_such.xml", joints=ANKLE)


def test_at_the_model_as_written_the_servos_are_at_their_refs_and_the_ball_at_its_reference():
    """refs.xml is written at qpos0 = the joints' refs (servo_upper 15 degrees, the foot at (10, -5)): there our
    IK gives the servo its ref, and the crank-side ball, whose range MuJoCo measures from qpos0, is at angle 0
    from its housing."""
    linkage = lr.Linkage.from_mjcf(DATA / "refs.xml", joints=ANKLE)
    q = np.radians([[10.0, -5.0]])
    alpha, ok = lr.ik(linkage, q)
    assert ok[0]
    assert abs(alpha[0][0] - np.radians(15.0)) <= 1e-13 and abs(alpha[0][1]) <= 1e-13
    assert abs(lr.joint_angles(linkage, q)[0][0]) <= 1e-7
    assert "crank_housing" in linkage.to_dict()["limits"]["chain"][0]


def rz(deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def text(v) -> str:
    return " ".join(repr(float(x)) for x in v)


# A linear ankle written by hand, not in the exporter's layout (shank frame, m): the shank turned in the world, the
# foot's frame turned 90 degrees about z, site connects named otherwise; the left cylinder hung on two hinges with its
# slide's qpos the extension from the model as written (no ref), the right one on a ball with its slide pointing
# from the foot to the base (qpos grows as the actuator shortens) and a ref.
ANKLE_AT = np.array([0.0, 0.0, -0.35])
FOOT_AT = np.array([0.0, 0.0, -0.015])  # under the talus
FOOT_TURN = rz(90.0)
BASES = [np.array([-0.045, 0.035, -0.12]), np.array([-0.04, -0.035, -0.10])]
HEELS = [np.array([-0.05, 0.035, -0.39]), np.array([-0.052, -0.035, -0.385])]
RIGHT_REF = 0.05
TRAVEL = 0.03  # each slide's travel either side of the model as written, m


def hand_written_linear_ankle() -> str:
    """The model's MJCF, its loops closed as written (the foot hinges at 0, the slides at their qpos0)."""
    heel = [FOOT_TURN.T @ (h - ANKLE_AT - FOOT_AT) for h in HEELS]
    d = [(h - b) / np.linalg.norm(h - b) for h, b in zip(HEELS, BASES)]
    # The left piston's body 4 cm down the line, turned 30 degrees about z; the right piston at the base, unturned.
    left_at, left_turn = 0.04 * d[0], rz(30.0)
    left_eye = left_turn.T @ (HEELS[0] - BASES[0] - left_at)
    right_eye = HEELS[1] - BASES[1]
    return f"""<mujoco model="hand-written linear ankle">
  <compiler angle="radian"/>
  <option timestep="0.0005" gravity="0 0 0" integrator="implicitfast" solver="Newton" iterations="100" tolerance="1e-12"/>
  <default>
    <joint damping="0.1" armature="0.001"/>
    <geom contype="0" conaffinity="0" size="0.003" mass="0.01"/>
    <equality solref="0.001 1" solimp="0.9999 0.9999 0.001 0.5 2"/>
  </default>
  <worldbody>
    <body name="tibia" pos="0.1 -0.2 0.8" euler="0 0 0.5">
      <geom type="sphere" size="0.006" mass="1"/>
      <body name="talus" pos="{text(ANKLE_AT)}">
        <joint name="ank_y" axis="0 1 0" range="-0.6 0.4"/>
        <geom type="sphere" mass="0.001"/>
        <body name="sole" pos="{text(FOOT_AT)}" quat="{np.cos(np.pi / 4)} 0 0 {np.sin(np.pi / 4)}">
          <joint name="ank_x" axis="0 -1 0" range="-0.3 0.3"/>
          <geom type="capsule" fromto="0 0 0 {text(heel[0])}" mass="0.025"/>
          <geom type="capsule" fromto="0 0 0 {text(heel[1])}" mass="0.025"/>
          <site name="heel_l" pos="{text(heel[0])}"/>
          <site name="heel_r" pos="{text(heel[1])}"/>
        </body>
      </body>
      <body name="barrel_l" pos="{text(BASES[0])}">
        <joint name="bl_pitch" axis="0 1 0" damping="0.01" armature="0" range="-0.8 0.8"/>
        <joint name="bl_roll" axis="1 0 0" damping="0.01" armature="0" range="-0.8 0.8"/>
        <geom type="capsule" fromto="0 0 0 {text(0.1 * d[0])}"/>
        <body name="piston_l" pos="{text(left_at)}" quat="{np.cos(np.pi / 12)} 0 0 {np.sin(np.pi / 12)}">
          <joint name="screw_l" type="slide" axis="{text(left_turn.T @ d[0])}" range="{-TRAVEL} {TRAVEL}" damping="1000" armature="5"/>
          <geom type="capsule" fromto="0 0 0 {text(left_eye)}"/>
          <site name="eye_l" pos="{text(left_eye)}"/>
        </body>
      </body>
      <body name="barrel_r" pos="{text(BASES[1])}">
        <joint name="br_ball" type="ball" damping="0.01" armature="0"/>
        <geom type="capsule" fromto="0 0 0 {text(0.1 * d[1])}"/>
        <body name="piston_r">
          <joint name="screw_r" type="slide" axis="{text(-d[1])}" ref="{RIGHT_REF}" range="{RIGHT_REF - TRAVEL} {RIGHT_REF + TRAVEL}" damping="1000" armature="5"/>
          <geom type="capsule" fromto="{text(0.5 * right_eye)} {text(right_eye)}"/>
          <site name="eye_r" pos="{text(right_eye)}"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="loop_l" site1="eye_l" site2="heel_l"/>
    <connect name="loop_r" site1="heel_r" site2="eye_r"/>
  </equality>
  <actuator>
    <position name="drive_l" joint="screw_l" kp="100000"/>
    <position name="drive_r" joint="screw_r" kp="100000"/>
  </actuator>
</mujoco>
"""


class HandWritten(test_mjcf.Model):
    """The hand-written ankle in MuJoCo, driven by test_mjcf.Model's ramps; its loops close on its own sites."""

    def closure(self) -> np.ndarray:
        d = self.d
        return np.array([np.linalg.norm(d.site(f"eye_{s}").xpos - d.site(f"heel_{s}").xpos) for s in "lr"])

    def lengths(self) -> np.ndarray:
        """Each actuator's length, base joint centre to the heel, m."""
        d = self.d
        return np.array([np.linalg.norm(d.site(f"heel_{s}").xpos - d.body(f"barrel_{s}").xpos) for s in "lr"])


def test_a_hand_written_linear_ankle_settles_where_our_ik_says():
    """Import the hand-written ankle, drive its slides to the imported linkage's IK positions (the import's
    convention: the firmware position in mm is the slide's qpos), and MuJoCo's foot rests at the commanded pose;
    the actuators' lengths are then ours (length = position_sign * firmware + position_zero)."""
    xml = hand_written_linear_ankle()
    linkage = lr.Linkage.from_mjcf(xml, joints=("ank_y", "ank_x"))
    chains = linkage.to_dict()["chain"]
    assert [c["kind"] for c in chains] == ["linear", "linear"]
    assert [c["servo_name"] for c in chains] == ["screw_l", "screw_r"]
    assert [c.get("position_sign", 1.0) for c in chains] == [1.0, -1.0]
    l0 = [np.linalg.norm(h - b) for h, b in zip(HEELS, BASES)]
    for k, c in enumerate(chains):
        np.testing.assert_allclose(c["stroke"], [l0[k] - TRAVEL, l0[k] + TRAVEL], rtol=0, atol=1e-15)
        np.testing.assert_allclose(c["base_joint"], BASES[k], rtol=0, atol=1e-15)
        np.testing.assert_allclose(c["foot_joint"], HEELS[k], rtol=0, atol=1e-15)
    model = HandWritten(linkage, actuator_names=("screw_l", "screw_r"), xml=xml)
    sign = np.array([float(c.get("position_sign", 1.0)) for c in chains])
    zero = np.array([float(c.get("position_zero", 0.0)) for c in chains])
    q = test_mjcf.sample_poses(linkage, 12, 2028)
    fw, ok = lr.ik(linkage, q)
    assert np.all(ok)
    worst, worst_length = 0.0, 0.0
    for qi, f in zip(q, fw):
        res = model.run(np.asarray(f) / 1000.0)
        assert res["warnings"] == {} and max(res["qvel"], res["qvel_loaded"]) < test_mjcf.REST_QVEL
        worst = max(worst, np.degrees(np.abs(res["q"] - qi)).max())
        # At rest under the load, where the foot moved to: MuJoCo's lengths (base joint to heel) and its slides' qpos
        # against our IK there, through the file's convention (length = position_sign * qpos + position_zero).
        mujoco.mj_forward(model.m, model.d)
        f_loaded, ok = lr.ik(linkage, model.d.qpos[model.foot_qadr][None, :])
        assert ok[0]
        ours = sign * np.asarray(f_loaded[0]) / 1000.0 + zero
        worst_length = max(worst_length, np.abs(model.lengths() - ours).max())
        worst_length = max(worst_length, np.abs(sign * model.d.qpos[model.act_qadr] + zero - ours).max())
    print(f"\nhand-written linear ankle: foot vs the commanded pose, max error {worst:.3g} deg over {len(q)} poses; "
          f"lengths and slides vs our IK under load {worst_length:.3g} m")
    assert worst < 0.01
    assert worst_length < 1e-6
