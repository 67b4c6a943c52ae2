"""Linear-actuator (2-SPU) chains through the Python API, against a numpy reference written from the
equations (docs/model.md, The linear chain): the length ``L = |b - X(q) p|``, the firmware position
``position_sign * (L - position_zero)``, ``J = -Jx^-1 Jq`` with ``Jq = -2 L``, ``lambda`` with each linear
column scaled by its lever arm, and FK back to the pose. Values are in the file's length unit (mm here)."""

from __future__ import annotations

import copy
import math
import pathlib
import re

import numpy as np
import pytest

import linkage_rs as lr
from general_reference import rotation_matrices, unit

ROOT = pathlib.Path(__file__).resolve().parents[2]
LINEAR = ROOT / "designs" / "linear-example.toml"

# designs/linear-example.toml as a dict (test_the_file_is_this_dict checks that they agree).
EXAMPLE = {
    "name": "linear-actuator example ankle",
    "units": "mm",
    "anatomy": {"joint": "ankle", "side": "right", "x": "forward", "y": "left", "z": "up"},
    "joint": {"axis1": [0, 1, 0], "axis2": [1, 0, 0], "offset": [0, 0, -18], "names": ["pitch", "roll"]},
    "chain": [
        {"kind": "linear", "base_joint": [-42, 30, 230], "foot_joint": [-50, 30, -28], "stroke": [215, 300],
         "position_zero": 215, "servo_name": "left_actuator"},
        {"kind": "linear", "base_joint": [-42, -30, 230], "foot_joint": [-50, -30, -28], "stroke": [215, 300],
         "position_zero": 215, "servo_name": "right_actuator"},
    ],
    "limits": {"joint_deg": 30, "chain": [{"foot_joint_deg": 32, "foot_housing": [0.2, 0, 1]}] * 2},
    "workspace": {"q1_deg": [-40, 25], "q2_deg": [-20, 20], "step_deg": 0.5},
}


def load() -> dict:
    return copy.deepcopy(EXAMPLE)


def test_the_file_is_this_dict():
    assert lr.Linkage.from_file(LINEAR) == lr.Linkage.from_dict(load())


def mixed() -> dict:
    """The example with its second chain a crank (a servo on the back of the shank)."""
    d = load()
    d["chain"][1] = {
        "axis_point": [-12, -30, 105], "axis": [0, 1, 0], "crank_tip": [-50, -30, 105],
        "foot_joint": [-50, -30, -28], "rod": 133, "servo_name": "right_servo",
    }
    return d


def foot_points(d: dict, p, q) -> np.ndarray:
    """``X(q) p``: the foot point ``p`` (shank frame, neutral pose) at the poses ``q`` (N, 2), radians."""
    j = d["joint"]
    o = np.asarray(j["offset"], dtype=float)
    r1 = rotation_matrices(unit(j["axis1"]), q[:, 0])
    r2 = rotation_matrices(unit(j["axis2"]), q[:, 1])
    return np.einsum("nij,nj->ni", r1, o + np.einsum("nij,j->ni", r2, np.asarray(p, dtype=float) - o))


def reference_lengths(d: dict, q) -> np.ndarray:
    """Each linear chain's length at the poses (NaN for a crank chain)."""
    out = np.full((len(q), 2), np.nan)
    for k, c in enumerate(d["chain"]):
        if c.get("kind") == "linear":
            out[:, k] = np.linalg.norm(np.asarray(c["base_joint"], dtype=float) - foot_points(d, c["foot_joint"], q), axis=1)
    return out


def poses(n=400, seed=3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.6, 0.4, n), rng.uniform(-0.3, 0.3, n)])


def test_ik_is_the_distance_between_the_joints_less_position_zero():
    d = load()
    link = lr.Linkage.from_dict(d)
    q = poses()
    alpha, ok = lr.ik(link, q)
    assert ok.all()
    want = reference_lengths(d, q) - 215.0
    err = np.abs(alpha - want).max()
    assert err < 1e-10, err
    # A sign of -1 and another zero: position = sign (L - zero).
    d2 = copy.deepcopy(d)
    d2["chain"][0]["position_sign"] = -1
    d2["chain"][0]["position_zero"] = 250
    a2, _ = lr.ik(lr.Linkage.from_dict(d2), q)
    np.testing.assert_allclose(a2[:, 0], -(reference_lengths(d, q)[:, 0] - 250.0), rtol=0, atol=1e-10)


def test_jacobian_inverts_differences_of_the_reference_ik():
    """J (firmware: rad per mm of position) against central differences of the reference lengths."""
    d = load()
    link = lr.Linkage.from_dict(d)
    q = poses(200, 5)
    jac = lr.jacobian(link, q)
    h = 1e-6
    k = np.empty((len(q), 2, 2))
    for col in range(2):
        dq = np.zeros_like(q)
        dq[:, col] = h
        k[:, :, col] = (reference_lengths(d, q + dq) - reference_lengths(d, q - dq)) / (2 * h)
    fd = np.linalg.inv(k)
    rel = np.abs(jac - fd).max(axis=(1, 2)) / np.linalg.norm(fd, axis=(1, 2))
    assert rel.max() < 1e-6, rel.max()


def lever_arms(d: dict) -> np.ndarray:
    """Each linear chain's lever arm: the distance from the joint centre (the origin, on axis1) to its line
    at the neutral pose; 1 for a crank."""
    out = np.ones(2)
    for k, c in enumerate(d["chain"]):
        if c.get("kind") == "linear":
            p, b = np.asarray(c["foot_joint"], dtype=float), np.asarray(c["base_joint"], dtype=float)
            out[k] = np.linalg.norm(np.cross(p, unit(b - p)))
    return out


@pytest.mark.parametrize("which", ["linear", "mixed"])
def test_torque_ratio_scales_linear_columns_by_their_lever_arm(which):
    d = load() if which == "linear" else mixed()
    link = lr.Linkage.from_dict(d)
    q = poses(200, 7)
    jac = lr.jacobian(link, q)  # firmware; lambda is sign-blind per column
    lam = lr.torque_ratio(link, q)
    forces = np.einsum("nji,j->ni", jac, np.ones(2)) * lever_arms(d)
    want = np.linalg.norm(forces, axis=1) / math.sqrt(2.0)
    np.testing.assert_allclose(lam, want, rtol=1e-9)


@pytest.mark.parametrize("which", ["linear", "mixed"])
def test_fk_returns_the_pose_and_every_exact_mode_closes(which):
    d = load() if which == "linear" else mixed()
    link = lr.Linkage.from_dict(d)
    q = poses(100, 9)
    alpha, ok = lr.ik(link, q)
    assert ok.all()
    back, ok = lr.fk(link, alpha)
    assert ok.all()
    assert np.abs(back - q).max() < 1e-9
    exact, ok = lr.fk(link, alpha, method="exact", start=q)
    assert ok.all() and np.abs(exact - q).max() < 1e-9
    modes, counts = lr.fk_modes(link, alpha[:10])
    for i in range(10):
        m = modes[i, : counts[i]]
        a, ok = lr.ik(link, m)
        assert ok.all() and np.abs(a - alpha[i]).max() < 1e-7


def test_the_grid_and_its_counts():
    link = lr.Linkage.from_dict(load())
    w = lr.evaluate_workspace(link)
    assert 0.5 < w.w <= 1.0 and math.isfinite(w.eta)
    d = load()
    d["chain"][0]["stroke"] = [255, 262]
    narrow = lr.evaluate_workspace(lr.Linkage.from_dict(d))
    assert narrow.n_beyond_servo > 0 and narrow.n_valid < w.n_valid


def test_bad_linear_chains_are_value_errors_naming_the_key():
    for key, value, want in [
        ("stroke", [300, 215], "chain[1].stroke"),
        ("base_joint", [-50, 30, -28], "chain[1].base_joint"),
        ("axis", [0, 1, 0], "chain[1].axis: is not a key of a linear chain"),
    ]:
        d = load()
        d["chain"][0][key] = value
        with pytest.raises(ValueError, match=__import__("re").escape(want)):
            lr.Linkage.from_dict(d)
    with pytest.raises(ValueError, match="stroke"):
        lr.LinearChain((0, 0, 100), (0, 10, 0), (90, 80))
    with pytest.raises(TypeError, match="chain1 must be a Chain or a LinearChain"):
        lr.Linkage("crank", lr.LinearChain((60, 40, 30), (0, 30, 30), (40, 80)))


def test_linear_chains_in_python():
    """``LinearChain`` builds, pickles and compares; a mixed linkage of a ``Chain`` and a ``LinearChain`` on the
    paper's joint is the linkage of the same numbers; ``chain1``/``chain2`` give each kind back."""
    import pickle

    linear = lr.LinearChain((62, 60, 68.4), (0, 60, 68.4), (40, 90))
    assert linear.base == (62.0, 60.0, 68.4) and linear.stroke == (40.0, 90.0)
    assert pickle.loads(pickle.dumps(linear)) == linear
    crank = lr.Chain((62, -3, -68.4), (0, 0, 1), (0, 63, 0), (0, 60, -68.4), 62)
    mixed = lr.Linkage(linear, crank)
    assert isinstance(mixed.chain1, lr.LinearChain) and isinstance(mixed.chain2, lr.Chain)
    assert mixed.chain1 == linear and "LinearChain(base=" in repr(mixed)
    assert pickle.loads(pickle.dumps(mixed)) == mixed
    alpha, ok = lr.ik(mixed, np.zeros((1, 2)))
    assert ok.all() and abs(alpha[0, 0] - 62.0) < 1e-12  # the neutral length |base - p|
    link = lr.Linkage.from_dict(load())
    assert isinstance(link.chain1, lr.LinearChain) and link.chain1.stroke == (215.0, 300.0)


GAIT = ROOT / "data" / "gait" / "angles_moments_falisse2019_subject1_gait15.csv"


@pytest.mark.parametrize("which", ["linear", "mixed", "linear, position_sign -1"])
def test_servo_loads_give_linear_forces_in_newtons(which):
    """Each actuator's effort is ``scale K^-T T`` with ``K = d alpha / dq`` from central differences of the
    IK (firmware values: a servo's rad, a linear actuator's mm): a servo's torque in N m (scale 1), a linear
    actuator's force in N (J^T T is N m per mm: scale 1000). Speeds are mm/s, powers W, and the actuators'
    power is the joint's."""
    d = mixed() if which == "mixed" else load()
    if "position_sign" in which:  # firmware speeds and forces flip with the sign; K from the firmware IK does too
        d["chain"][0]["position_sign"] = -1
    link = lr.Linkage.from_dict(d)
    g = lr.read_gait(link, GAIT, moments=True)
    r = lr.servo_loads(link, g["time"], g["q"], g["moments"], mass=31.0, joint_limit_deg=40)
    linear = [k for k, c in enumerate(d["chain"]) if c.get("kind") == "linear"]
    assert r["units"]["torque"] == ["N" if k in linear else "N m" for k in range(2)]
    assert r["units"]["speed"] == ["mm/s" if k in linear else "rad/s" for k in range(2)]
    ok = ~np.isnan(r["torque"]).any(axis=1)
    assert ok.sum() > 100
    q, t = g["q"][ok], 0.5 * g["moments"][ok]
    h = 1e-6
    kmat = np.empty((len(q), 2, 2))
    for col in range(2):
        dq = np.zeros_like(q)
        dq[:, col] = h
        kmat[:, :, col] = (lr.ik(link, q + dq)[0] - lr.ik(link, q - dq)[0]) / (2 * h)
    if len(linear) == 2:  # and the lengths of the reference agree
        kref = np.empty_like(kmat)
        for col in range(2):
            dq = np.zeros_like(q)
            dq[:, col] = h
            kref[:, :, col] = (reference_lengths(d, q + dq) - reference_lengths(d, q - dq)) / (2 * h)
        signs = np.array([c.get("position_sign", 1) for c in d["chain"]], dtype=float)
        np.testing.assert_allclose(kmat, kref * signs[None, :, None], rtol=1e-6, atol=1e-6)
    scale = np.array([1000.0 if k in linear else 1.0 for k in range(2)])
    want = np.einsum("nji,nj->ni", np.linalg.inv(kmat), t) * scale
    np.testing.assert_allclose(r["torque"][ok], want, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(r["power"][ok], r["torque"][ok] * r["speed"][ok] * [
        1e-3 if k in linear else 1.0 for k in range(2)], rtol=1e-12, atol=1e-12)
    # Virtual work: the actuators' power is the joint's, with the pose's rates from differences of the gait.
    t_s = np.asarray(g["time"], dtype=float)
    qdot = np.gradient(g["q"], t_s, axis=0)
    joint = (0.5 * g["moments"] * qdot).sum(axis=1)
    inner = ok.copy()
    inner[[0, -1]] = False
    err = np.abs(r["power"][inner].sum(axis=1) - joint[inner])
    assert (err <= 0.03 * np.maximum(np.abs(joint[inner]), 1.0)).all(), err.max()
    peak = r["servos"][linear[0]]["peak_torque"]
    assert 100 < peak < 2000, peak
    # Limits per kind: a force limit below the peak is the linear actuator's "no"; a servo's limit on an
    # all-linear linkage is a ValueError naming it.
    tight = lr.servo_loads(link, g["time"], g["q"], g["moments"], mass=31.0, joint_limit_deg=40,
                           linear_force=0.5 * peak)
    assert tight["servos"][linear[0]]["within"] is False
    if len(linear) == 2:
        with pytest.raises(ValueError, match="servo_torque = 10"):
            lr.servo_loads(link, g["time"], g["q"], g["moments"], servo_torque=10.0)



def _problem(tmp_path, name: str, objective: str, extra: str = "") -> pathlib.Path:
    """``designs/{name}.toml`` with a short [optimize] section of ``objective`` along the gait."""
    text = (ROOT / "designs" / f"{name}.toml").read_text()
    text += (
        f'\n[optimize]\nobjective = {objective}\ngait = "{GAIT}"\nmass_kg = 40\nseed = 3\npopulation = 12\n'
        f'max_generations = 6\n{extra}[optimize.free]\n"chain[1].foot_joint[0]" = [-60, -40]\n'
        '"chain[2].foot_joint[0]" = [-60, -40]\n'
    )
    path = tmp_path / "problem.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("name", ["linear-example", "mixed-example"])
def test_design_problem_weighs_linear_forces(tmp_path, name):
    """DesignProblem on a linear and a mixed design: ``evaluate``'s ``peak_force`` and ``rms_force`` (N) are
    ``servo_loads``' largest over the linear chains, ``peak_torque`` (N m) the crank's (None without one), the
    objective their weighted sum, and a short seeded solve lowers the score."""
    p = lr.DesignProblem.from_file(_problem(tmp_path, name, "{ peak_force = 1, rms_force = 0.5 }"))
    x0 = p.start()
    e = p.evaluate(x0)
    link = p.linkage_at(x0)
    g = lr.read_gait(link, GAIT, moments=True)
    r = lr.servo_loads(link, g["time"], g["q"], g["moments"], mass=40.0, joint_limit_deg=30)
    linear = [k for k, c in enumerate([link.chain1, link.chain2]) if isinstance(c, lr.LinearChain)]
    crank = [k for k in range(2) if k not in linear]
    assert e["peak_force"] == pytest.approx(max(r["servos"][k]["peak_torque"] for k in linear), rel=1e-12)
    assert e["rms_force"] == pytest.approx(max(r["servos"][k]["rms_torque"] for k in linear), rel=1e-12)
    if crank:
        assert e["peak_torque"] == pytest.approx(r["servos"][crank[0]]["peak_torque"], rel=1e-12)
    else:
        assert e["peak_torque"] is None and e["rms_torque"] is None
    assert e["objective"] == pytest.approx(e["peak_force"] + 0.5 * e["rms_force"], rel=1e-12)
    s = p.solve()
    assert p.score(s["x"]) < p.score(x0)
    assert s["evaluation"]["peak_force"] > 100  # newtons


@pytest.mark.parametrize(
    "objective, extra, key",
    [
        ('"peak_torque"', "", 'optimize.objective: "peak_torque" weighs a servo\'s torque'),
        ("{ peak_force = 1, rms_torque = 2 }", "", "optimize.objective.rms_torque: (got 2)"),
        ("{ peak_force = -1 }", "", "optimize.objective.peak_force: must be a weight >= 0 (got -1)"),
        (
            '"peak_force"',
            "servo_travel_deg = [[-80, 80], [-80, 80]]\n",
            "optimize.servo_travel_deg: (got [[-80, 80], [-80, 80]]) is a servo's travel, but the linkage has no servo",
        ),
    ],
)
def test_design_problem_refuses_loads_a_linear_linkage_lacks(tmp_path, objective, extra, key):
    """A servo's torque or travel asked of a linkage of linear actuators, or a negative force weight, is a
    ValueError naming the key and its value."""
    with pytest.raises(ValueError, match=re.escape(key)):
        lr.DesignProblem.from_file(_problem(tmp_path, "linear-example", objective, extra))
