"""Servo sizing from Python against an independent route: J^T T from the module's own Jacobian, the
CLI's report, and virtual work."""

import json
import pathlib
import subprocess

import numpy as np
import pytest

import linkage_rs as lr

ROOT = pathlib.Path(__file__).resolve().parents[2]
GAIT = ROOT / "data/gait/angles_moments_falisse2019_subject1_gait15.csv"


def gait():
    data = np.genfromtxt(GAIT, delimiter=",", names=True)
    t = data["time_s"]
    q = np.radians(np.stack([data["subtalar_inversion_r_deg"], data["ankle_dorsiflexion_r_deg"]], 1))
    m = np.stack([data["subtalar_inversion_r_moment_nm"], data["ankle_dorsiflexion_r_moment_nm"]], 1)
    return t, q, m


def test_torques_are_the_jacobian_transpose_times_the_scaled_moments():
    d = lr.Design.preset("paper-3")
    t, q, m = gait()
    r = lr.servo_loads(d, t, q, m, mass=31.0, joint_limit_deg=40)
    j = lr.jacobian(d, q)
    expected = np.einsum("nij,ni->nj", j, 0.5 * m)  # J^T (m * 31 / 62)
    ok = ~np.isnan(r["torque"][:, 0])
    assert ok.sum() > 100
    np.testing.assert_allclose(r["torque"][ok], expected[ok], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(r["power"][ok], r["torque"][ok] * r["speed"][ok], rtol=1e-12)
    s1 = r["servos"][0]
    assert s1["peak_torque"] == pytest.approx(np.nanmax(np.abs(r["torque"][:, 0])))
    assert s1["rms_torque"] == pytest.approx(np.sqrt(np.nanmean(r["torque"][:, 0] ** 2)))
    assert s1["within"] is None
    # The file's own times (100 Hz) set the speeds: twice the time, half the speed.
    slow = lr.servo_loads(d, 2 * t, q, m, mass=31.0, joint_limit_deg=40)
    np.testing.assert_allclose(slow["speed"], 0.5 * r["speed"], rtol=1e-12)


def test_limits_and_the_cli_agree(linkage_cli):
    d = lr.Design.preset("paper-3")
    t, q, m = gait()
    r = lr.servo_loads(d, t, q, m, mass=30.0, joint_limit_deg=40, servo_torque=10.0, servo_speed_deg_s=400.0)
    assert [s["within"] for s in r["servos"]] == [False, False]
    out = subprocess.run(
        [linkage_cli, "torque", "--design", "paper-3", "--gait", str(GAIT), "--mass", "30", "--joint-limit", "40",
         "--servo-torque", "10", "--servo-speed", "400", "--json"],
        capture_output=True, text=True,
    )
    assert out.returncode == 1  # the servos cannot carry it: a "no"
    cli = json.loads(out.stdout)
    for k in range(2):
        assert cli["servos"][k]["peak_torque_nm"] == pytest.approx(r["servos"][k]["peak_torque"], rel=1e-12)
        assert cli["servos"][k]["torque_margin"] == pytest.approx(r["servos"][k]["torque_margin"], rel=1e-12)


def test_firmware_signs_flip_torques_and_speeds():
    h = lr.Linkage.from_file(ROOT / "designs/humanoid-example.toml")
    d = h.to_dict()
    d["chain"][0]["servo_sign"] = -1
    flipped = lr.Linkage.from_dict(d)
    t, q, m = gait()
    q = q[:, ::-1]  # (dorsiflexion, inversion) as (pitch, roll): any gait shows the signs' effect
    m = m[:, ::-1]
    a = lr.servo_loads(h, t, q, m, mass=40)
    b = lr.servo_loads(flipped, t, q, m, mass=40)
    np.testing.assert_allclose(b["torque"][:, 0], -a["torque"][:, 0], rtol=1e-12)
    np.testing.assert_allclose(b["speed"][:, 0], -a["speed"][:, 0], rtol=1e-12)
    np.testing.assert_allclose(b["power"], a["power"], rtol=1e-12)
    assert not a["unreachable"]


def test_bad_inputs():
    d = lr.Design.preset("paper-2")
    t, q, m = gait()
    with pytest.raises(ValueError, match="one row per sample"):
        lr.servo_loads(d, t[:-1], q, m)
    with pytest.raises(lr.LinkageError, match="mass"):
        lr.servo_loads(d, t, q, m, mass=-1)
    with pytest.raises(lr.LinkageError):
        lr.servo_loads(d, t, q, m, stall_torque=1.0)
    # A limit is named as given, in its unit (not as the radians it becomes).
    with pytest.raises(ValueError, match=r"servo_speed_deg_s = -5(\.0)?: must be finite and > 0"):
        lr.servo_loads(d, t, q, m, servo_speed_deg_s=-5.0)
    bad = q.copy()
    bad[3, 0] = np.nan
    with pytest.raises(ValueError, match="sample 3"):
        lr.servo_loads(d, t, bad, m)


def test_read_gait_maps_by_the_designs_anatomy_and_servo_loads_match_the_cli(linkage_cli):
    """The humanoid example declares a right ankle with x forward, y left, z up: +pitch is plantarflexion, so
    pitch reads the dorsiflexion column negated and roll the inversion column; the servo loads of the gait
    read that way are the CLI's."""
    h = lr.Linkage.from_file(str(ROOT / "designs/humanoid-example.toml"))
    g = lr.read_gait(h, GAIT, moments=True)
    assert g["columns"] == ["-ankle_dorsiflexion_r_deg", "subtalar_inversion_r_deg"]
    assert g["notices"] == [] and g["joint"] == "ankle"
    data = np.genfromtxt(GAIT, delimiter=",", names=True)
    np.testing.assert_allclose(g["q"][:, 0], -np.radians(data["ankle_dorsiflexion_r_deg"]), rtol=1e-15)
    np.testing.assert_allclose(g["moments"][:, 1], data["subtalar_inversion_r_moment_nm"], rtol=0)
    r = lr.servo_loads(h, g["time"], g["q"], g["moments"], mass=40.0)
    cli = subprocess.run(
        [linkage_cli, "torque", "--linkage", str(ROOT / "designs/humanoid-example.toml"), "--gait", str(GAIT),
         "--mass", "40", "--json"],
        capture_output=True, text=True,
    )
    assert cli.returncode == 0, cli.stderr
    c = json.loads(cli.stdout)
    for k in range(2):
        assert r["servos"][k]["peak_torque"] == pytest.approx(c["servos"][k]["peak_torque_nm"], rel=1e-12)
    # A design without [anatomy] reads the defaults and says so; columns given override, and say so.
    d = lr.Design.preset("paper-3")
    g = lr.read_gait(d, GAIT)
    assert g["columns"] == ["subtalar_inversion_r_deg", "ankle_dorsiflexion_r_deg"] and g["moments"] is None
    assert len(g["notices"]) == 1 and "no [anatomy]" in g["notices"][0]
    g = lr.read_gait(h, GAIT, angle_cols=("ankle_dorsiflexion_r_deg", "subtalar_inversion_r_deg"))
    assert any("override" in n for n in g["notices"])
    with pytest.raises(ValueError, match="hip"):
        lr.read_gait(h, GAIT, joint="hip")
    with pytest.raises(ValueError, match="knee"):
        lr.read_gait(h, GAIT, joint="knee")


def test_rms_of_huge_moments_is_finite_and_overflowing_moments_are_refused():
    """Moments of 1e200 N m: the RMS torque is 1e200 times that of the unscaled moments (a sum of squares
    would overflow to inf); moments whose torques overflow are a LinkageError naming them."""
    d = lr.Design.preset("paper-3")
    t, q, m = gait()
    plain = lr.servo_loads(d, t, q, m, joint_limit_deg=40)
    huge = lr.servo_loads(d, t, q, m * 1e200, joint_limit_deg=40)
    for k in range(2):
        rms = huge["servos"][k]["rms_torque"]
        assert np.isfinite(rms) and rms / 1e200 == pytest.approx(plain["servos"][k]["rms_torque"], rel=1e-12)
    with pytest.raises(lr.LinkageError, match=r"largest joint moment .* is too large"):
        lr.servo_loads(d, t, q, m * 1e300, mass=1e8, joint_limit_deg=40)
