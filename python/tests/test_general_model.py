"""The general linkage model (design-file dicts) against the independent numpy reference general_reference.

Seeded random *general* designs: tilted, non-perpendicular joint axes, an offset second axis, tilted servo
axes with cranks off their axis' foot point, rods not at their neutral length, servo signs and zeros,
housings tilted from the neutral rods, per-joint limits (some "none"), lopsided grids, mm and m. Each
design assembles at the neutral pose with margin and has W >= 0.05 by the reference.

The tests print their largest differences (run pytest with -s, or -rP, to see them); after the last, the
module's `print_summary` fixture prints the largest over all designs.
"""

from __future__ import annotations

import copy
import functools
import math
import pickle

import numpy as np
import pytest

import linkage_rs as lr
from general_reference import (
    JOINT_LIMIT_TOLERANCE,
    GeneralModel,
    grid_axis,
    paper_design_dict,
    random_rotation,
    rotate,
    rotate_design,
    unit,
)

N_DESIGNS = 16
SEED = 20260
IK_TOL = 1e-9  # rad
ANGLE_TOL = 1e-9  # rad, plus what acos of a rounded cosine may lose near 0 (see angle_tolerance)
REL_TOL = 1e-9  # J, lambda, det Jx, eta (relative), plus the conditioning of Jx (see cond_tolerance)
FD_TOL = 1e-5  # J_fw against central differences (h = 1e-6 rad) of the reference IK, relative, plus 1e-9 cond(Jx)
BORDER_DISC = 1e-9  # poses with |D| / (e1^2 + e2^2) below this may be real or not by rounding
BORDER_ANGLE = 1e-9  # poses with a joint angle this close to its bound may be valid or not by rounding

# Largest differences over all tests, printed by the print_summary fixture.
SUMMARY: dict[str, float] = {}


def note(key: str, value: float) -> None:
    value = float(value) if np.isfinite(value) else float("nan")
    if not math.isnan(value):
        SUMMARY[key] = max(SUMMARY.get(key, 0.0), value)


def angle_tolerance(theta):
    """1e-9 rad, plus the error of an angle taken as acos of a cosine with a few ulps of error (up to 2e-8
    rad at 0); an atan2 form (the reference's) has no such loss."""
    theta = np.asarray(theta)
    return ANGLE_TOL + np.minimum(3e-8, 1e-15 / np.maximum(np.abs(np.sin(theta)), 1e-300))


def cond_tolerance(cond):
    """Relative tolerance of quantities through Jx^-1: 1e-9, plus rounding amplified by Jx's conditioning."""
    return REL_TOL + 1e-14 * np.where(np.isfinite(cond), cond, 1e300)


# ---------------------------------------------------------------------------------------------------------
# Random general designs


def _tilt(v, max_deg, rng):
    """``v`` (unit) tilted by a uniform angle in ``[0, max_deg]`` towards a random perpendicular direction."""
    v = unit(v)
    perp = unit(np.cross(v, unit(rng.normal(size=3))))
    return rotate(perp, math.radians(rng.uniform(0.0, max_deg)), v)


def _candidate(rng, plain=False):
    """One random design dict (maybe not assembling). ``plain``: the paper's joint (y, z, no offset), servo
    sign 1 and zero 0, no per-chain limits or housings, mm (what the Chain constructor can express)."""
    if plain:
        axis1, axis2, offset = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]), np.zeros(3)
    else:
        while True:
            axis1 = _tilt([0.0, 1.0, 0.0], 40.0, rng)
            axis2 = _tilt([0.0, 0.0, 1.0], 40.0, rng)
            between = math.degrees(math.acos(abs(float(axis1 @ axis2))))
            if between > 40.0:
                break
        offset = rng.uniform(-25.0, 25.0, size=3) if rng.random() < 0.8 else np.zeros(3)
        axis1 = axis1 * rng.uniform(0.5, 3.0)  # not unit: the file's axes are directions
    chains = []
    for side in (1.0, -1.0):
        a_, b_ = rng.uniform(30.0, 70.0), rng.uniform(40.0, 80.0)
        p = np.array([rng.uniform(-10.0, 10.0), a_, side * b_])
        u = _tilt([1.0, 0.0, 0.0], 20.0, rng)
        length = rng.uniform(30.0, 100.0)
        tip = p + length * u
        n = _tilt([0.0, 0.0, 1.0], 30.0, rng) * rng.choice([-1.0, 1.0])
        v = unit(np.cross(n, u))
        v = rotate(n, math.radians(rng.uniform(-30.0, 30.0)), v) * rng.choice([-1.0, 1.0])
        s = tip - rng.uniform(30.0, 80.0) * v + rng.uniform(-20.0, 20.0) * n
        c = {"axis_point": s.tolist(), "axis": n.tolist(), "crank_tip": tip.tolist(), "foot_joint": p.tolist()}
        x = rng.random()
        if x < 0.4:
            c["rod"] = float(np.linalg.norm(tip - p) * (1.0 + rng.uniform(-0.12, 0.12)))
        elif x < 0.7:
            c["rod"] = float(np.linalg.norm(tip - p))
        if not plain:
            if rng.random() < 0.7:
                c["servo_zero_deg"] = float(rng.uniform(-60.0, 60.0))
            if rng.random() < 0.5:
                c["servo_sign"] = -1
            elif rng.random() < 0.5:
                c["servo_sign"] = 1
        chains.append(c)
    step = float(rng.choice([0.5, 0.75, 1.0]))
    k = lambda lo, hi: int(round(rng.uniform(lo, hi) / step))  # noqa: E731
    d = {
        "name": "random general design",
        "units": "mm",
        "joint": {"axis1": axis1.tolist(), "axis2": axis2.tolist(), "offset": offset.tolist(), "names": ["q1", "q2"]},
        "chain": chains,
        "workspace": {
            "q1_deg": [-k(8.0, 35.0) * step, k(5.0, 30.0) * step],
            "q2_deg": [-k(5.0, 30.0) * step, k(8.0, 35.0) * step],
            "step_deg": step,
        },
    }
    x = rng.random()
    if x < 0.6:
        d["limits"] = {"joint_deg": float(rng.uniform(22.0, 35.0))}
    elif x < 0.7 and not plain:
        d["limits"] = {"joint_deg": "none"}
    elif x < 0.85:
        d["limits"] = {}
    return d


def _add_chain_limits(d, model, rng):
    """Per-chain limits and housings (tilted 0-15 deg from the neutral rod), from the reference's neutral pose."""
    tables = []
    for ch in model.chains:
        w0 = model.crank_tip(ch, np.array([ch.a0]))[0] - ch.p
        u0 = w0 / np.linalg.norm(w0)
        t = {}
        for key in ("crank_joint_deg", "foot_joint_deg"):
            x = rng.random()
            if x < 0.2:
                t[key] = "none"
            elif x < 0.6:
                t[key] = float(rng.uniform(20.0, 40.0))
        if rng.random() < 0.6:
            t["crank_housing"] = rotate(ch.n, -ch.a0, _tilt(u0, 15.0, rng)).tolist()
        if rng.random() < 0.6:
            t["foot_housing"] = _tilt(u0, 15.0, rng).tolist()
        tables.append(t)
    d.setdefault("limits", {})["chain"] = tables


def _in_metres(d):
    d = copy.deepcopy(d)
    d["units"] = "m"
    d["joint"]["offset"] = [x / 1000.0 for x in d["joint"]["offset"]]
    for c in d["chain"]:
        for key in ("axis_point", "crank_tip", "foot_joint"):
            c[key] = [x / 1000.0 for x in c[key]]
        if "rod" in c:
            c["rod"] = c["rod"] / 1000.0
    return d


def random_general_design(rng, plain=False):
    """A random design that assembles at the neutral pose with margin and has W >= 0.05 (reference)."""
    for _ in range(500):
        d = _candidate(rng, plain)
        try:
            model = GeneralModel.from_dict(d)
        except ValueError:
            continue
        # Neutral assembly with margin; the branch clearly decided; a neutral crank near its drawn position.
        if not all(
            ch.neutral_disc_rel > 0.05 and abs(ch.a0) < 0.8 and abs(ch.neutral_other_root) - abs(ch.a0) > 0.3
            for ch in model.chains
        ):
            continue
        if not plain and rng.random() < 0.8:
            _add_chain_limits(d, model, rng)
        if not plain and rng.random() < 0.3:
            d = rotate_design(d, random_rotation(rng))  # fully general axes
        if not plain and rng.random() < 0.25:
            d = _in_metres(d)
        model = GeneralModel.from_dict(d)
        ws = model.workspace()
        if ws["w"] < 0.05 or ws["n_valid_singular"] > 0:
            continue
        return d
    raise RuntimeError("no random design found")


@functools.lru_cache(maxsize=None)
def design(i: int) -> dict:
    return random_general_design(np.random.default_rng([SEED, i]))


@functools.lru_cache(maxsize=None)
def plain_design(i: int) -> dict:
    return random_general_design(np.random.default_rng([SEED + 1, i]), plain=True)


def fresh(d):
    """A copy, so that no test can see another's edits of the dict."""
    return copy.deepcopy(d)


def sample_poses(model: GeneralModel, rng, n=1500):
    """Poses over the design's grid and 10 degrees beyond (many unreachable), plus the neutral pose."""
    (a1, b1), (a2, b2), _ = model.grid
    q = np.column_stack([rng.uniform(a1 - 10, b1 + 10, n), rng.uniform(a2 - 10, b2 + 10, n)])
    return np.radians(np.vstack([[0.0, 0.0], q]))


DESIGNS = range(N_DESIGNS)


def _linkage(i):
    return lr.Linkage.from_dict(fresh(design(i)))


# ---------------------------------------------------------------------------------------------------------
# The module against the reference


@pytest.mark.parametrize("i", DESIGNS)
def test_ik_matches_reference(i):
    d = design(i)
    model = GeneralModel.from_dict(d)
    link = _linkage(i)
    q = sample_poses(model, np.random.default_rng(i))
    alpha, ok = lr.ik(link, q)
    ref_alpha, ref_ok = model.ik(q)
    assert alpha.shape == (len(q), 2) and ok.shape == (len(q),) and ok.dtype == np.bool_
    _, disc_rel = model.discriminants(q)
    border = np.any(np.abs(disc_rel) <= BORDER_DISC, axis=1)
    differ = ok != ref_ok
    assert not (differ & ~border).any(), f"reachability differs at {np.flatnonzero(differ & ~border)[:5]}"
    assert np.isnan(alpha[~ok]).all() and not np.isnan(alpha[ok]).any()
    both = ok & ref_ok
    assert both.sum() > 100 and ok[0] and ref_ok[0]
    err = np.abs(alpha[both] - ref_alpha[both]).max()
    print(f"design {i}: ik max |d alpha| = {err:.2e} rad over {both.sum()} poses ({differ.sum()} borderline differ)")
    note("ik |d alpha| (rad)", err)
    assert err <= IK_TOL
    # The neutral pose's firmware angles.
    neutral = np.array([model.to_firmware(np.array([c.a0 for c in model.chains]))])
    assert np.abs(alpha[0] - neutral[0]).max() <= IK_TOL
    np.testing.assert_allclose(np.asarray(link.neutral_servo_angles, dtype=float), neutral[0], rtol=0, atol=IK_TOL)


@pytest.mark.parametrize("i", DESIGNS)
def test_jacobian_matches_reference_and_finite_differences(i):
    d = design(i)
    model = GeneralModel.from_dict(d)
    link = _linkage(i)
    q = sample_poses(model, np.random.default_rng(100 + i), n=800)
    jac = lr.jacobian(link, q)
    assert jac.shape == (len(q), 2, 2)
    an = model.analysis(q)
    mine = np.isfinite(jac).all(axis=(1, 2))
    assert (np.isnan(jac[~mine])).all()
    border = np.any(np.abs(an["disc_rel"]) <= BORDER_DISC, axis=1)
    # NaN where unreachable or Jx singular; finite elsewhere (up to borderline poses).
    expected_finite = an["ok"] & ~an["singular"]
    differ = mine != expected_finite
    near_singular = an["cond_jx"] >= 1e10
    assert not (differ & ~border & ~near_singular).any()
    both = mine & expected_finite
    ref = an["J_fw"]
    scale = np.linalg.norm(ref[both], axis=(1, 2))
    rel = np.abs(jac[both] - ref[both]).max(axis=(1, 2)) / scale
    assert (rel <= cond_tolerance(an["cond_jx"][both])).all(), f"max relative J difference {rel.max():.2e}"
    # Central differences of the reference IK (firmware): dalpha/dq, whose inverse is J_fw.
    h = 1e-6
    k = np.empty((len(q), 2, 2))
    for col in range(2):
        dq = np.zeros_like(q)
        dq[:, col] = h
        k[:, :, col] = (model.ik(q + dq)[0] - model.ik(q - dq)[0]) / (2 * h)
    fine = both & (an["disc_rel"].min(axis=1) > 1e-4) & (an["cond_jx"] < 1e6) & np.isfinite(k).all(axis=(1, 2))
    assert fine.sum() > 50
    fd = np.linalg.inv(k[fine])
    fd_rel = np.abs(jac[fine] - fd).max(axis=(1, 2)) / np.linalg.norm(fd, axis=(1, 2))
    ref_fd_rel = np.abs(ref[fine] - fd).max(axis=(1, 2)) / np.linalg.norm(fd, axis=(1, 2))
    print(
        f"design {i}: J_fw max rel diff vs reference {rel.max():.2e} ({both.sum()} poses), "
        f"vs finite differences {fd_rel.max():.2e} (reference {ref_fd_rel.max():.2e}, {fine.sum()} poses)"
    )
    note("J_fw rel diff vs reference", rel.max())
    note("J_fw rel diff vs FD of IK", fd_rel.max())
    # Truncation (h^2, larger near D = 0) and rounding (eps / h, amplified by the conditioning of Jx).
    fd_tol = FD_TOL + 1e-9 * an["cond_jx"][fine]
    assert (fd_rel <= fd_tol).all() and (ref_fd_rel <= fd_tol).all()


@pytest.mark.parametrize("i", DESIGNS)
def test_joint_angles_and_torque_ratio_match_reference(i):
    d = design(i)
    model = GeneralModel.from_dict(d)
    link = _linkage(i)
    q = sample_poses(model, np.random.default_rng(200 + i))
    an = model.analysis(q)
    ang = lr.joint_angles(link, q)
    lam = lr.torque_ratio(link, q)
    assert ang.shape == (len(q), 4) and lam.shape == (len(q),)
    _, ok = lr.ik(link, q)
    assert np.isnan(ang[~ok]).all() and np.isnan(lam[~ok]).all()
    both = ok & an["ok"]
    ref_ang = an["joint_angles"][both]
    err = np.abs(ang[both] - ref_ang)
    assert (err <= angle_tolerance(ref_ang)).all(), f"max joint angle difference {err.max():.2e}"
    # Away from 0, where acos and atan2 agree to 1e-9 without an allowance.
    away = ref_ang > 1e-4
    ang_err = err[away].max() if away.any() else 0.0
    # Neutral pose: angles 0 where the housing is the default (the neutral rod).
    assert ok[0]
    # lambda: inf where singular; elsewhere relative.
    ref_lam = an["lambda"]
    fin = both & np.isfinite(lam) & np.isfinite(ref_lam)
    assert not (both & (np.isinf(lam) != np.isinf(ref_lam)) & (an["cond_jx"] < 1e10)).any()
    lam_rel = np.abs(lam[fin] - ref_lam[fin]) / ref_lam[fin]
    assert (lam_rel <= cond_tolerance(an["cond_jx"][fin])).all(), f"max lambda rel diff {lam_rel.max():.2e}"
    # lambda from the module's own J.
    jac = lr.jacobian(link, q)
    jfin = fin & np.isfinite(jac).all(axis=(1, 2))
    from_j = np.linalg.norm(np.swapaxes(jac[jfin], 1, 2) @ np.ones(2), axis=1) / math.sqrt(2)
    np.testing.assert_allclose(lam[jfin], from_j, rtol=1e-12)
    print(
        f"design {i}: joint angles max diff {err.max():.2e} rad (angles > 1e-4 rad: {ang_err:.2e}), "
        f"lambda max rel diff {lam_rel.max():.2e} ({fin.sum()} poses)"
    )
    note("joint angle diff (rad)", err.max())
    note("joint angle diff, angles > 1e-4 (rad)", ang_err)
    note("lambda rel diff", lam_rel.max())


def compare_workspace(ws, ref, label):
    """The module's workspace (with maps) against the reference's: counts exactly up to borderline poses, eta
    to 1e-9 relative, maps elementwise. Returns the largest differences."""
    n1, n2 = ref["real"].shape
    assert ws.n_total == ref["n_total"] == n1 * n2
    for name in ("phi1", "phi2"):
        np.testing.assert_allclose(getattr(ws, name), ref[name], rtol=0, atol=1e-12)
    border = ref["borderline"]
    n_border = int(border.sum())
    real, valid = np.asarray(ws.real), np.asarray(ws.valid)
    assert real.shape == valid.shape == (n1, n2)
    real_differ = real != ref["real"]
    valid_differ = valid != ref["valid"]
    assert not (real_differ & ~border).any(), f"{label}: real differs off the border"
    assert not (valid_differ & ~border).any(), f"{label}: valid differs off the border"
    assert abs(ws.n_real - ref["n_real"]) <= n_border and ws.n_real == int(real.sum())
    assert abs(ws.n_valid - ref["n_valid"]) <= n_border and ws.n_valid == int(valid.sum())
    assert ws.w == pytest.approx(ws.n_valid / ws.n_total, rel=1e-15)
    if n_border == 0:
        assert (ws.n_valid, ws.n_real) == (ref["n_valid"], ref["n_real"])
        assert ws.w == ref["w"]
    # eta: the mean of the reference's lambda over the module's valid poses (the same poses unless borderline).
    ref_lam = ref["lambda"]
    if ws.n_valid == 0:
        assert ws.eta is None or math.isnan(ws.eta)
        eta_rel = 0.0
    else:
        eta_expected = float(ref_lam[valid].mean())
        eta_rel = abs(ws.eta - eta_expected) / eta_expected
        assert eta_rel <= cond_tolerance(np.max(ref["cond_jx"][valid])), f"{label}: eta {ws.eta} vs {eta_expected}"
        if not valid_differ.any():
            assert ws.eta == pytest.approx(ref["eta"], rel=REL_TOL)
    both = real & ref["real"]
    for name in ("lambda_", "max_joint_angle", "det_jx"):
        m = np.asarray(getattr(ws, name))
        assert m.shape == (n1, n2) and np.isnan(m[~real]).all() and not np.isnan(m[real]).any(), name
    lam = np.asarray(ws.lambda_)
    fin = both & np.isfinite(lam) & np.isfinite(ref_lam)
    assert not (both & (np.isinf(lam) != np.isinf(ref_lam)) & (ref["cond_jx"] < 1e10)).any()
    lam_rel = np.abs(lam[fin] - ref_lam[fin]) / ref_lam[fin]
    assert (lam_rel <= cond_tolerance(ref["cond_jx"][fin])).all(), f"{label}: lambda {lam_rel.max():.2e}"
    mja = np.asarray(ws.max_joint_angle)[both]
    mja_err = np.abs(mja - ref["max_joint_angle"][both])
    assert (mja_err <= angle_tolerance(ref["max_joint_angle"][both])).all(), f"{label}: max joint angle"
    det = np.asarray(ws.det_jx)[both]
    ref_det = ref["det_jx"][both]
    det_scale = np.abs(ref_det).max()
    det_err = np.abs(det - ref_det).max() / det_scale
    np.testing.assert_allclose(det, ref_det, rtol=REL_TOL, atol=1e-12 * det_scale)
    out = {"lambda": lam_rel.max() if fin.any() else 0.0, "mja": mja_err.max(), "det_jx": det_err, "eta": eta_rel}
    if getattr(ws, "det_jq", None) is not None:
        # |det Jq| = |g1 g2| whether Jq is taken in model or firmware angles (a sign convention).
        djq = np.abs(np.asarray(ws.det_jq)[both])
        ref_djq = np.abs(ref["det_jq"][both])
        np.testing.assert_allclose(djq, ref_djq, rtol=REL_TOL, atol=1e-12 * ref_djq.max())
    print(
        f"{label}: n_valid {ws.n_valid} (reference {ref['n_valid']}), n_real {ws.n_real} (reference {ref['n_real']}) "
        f"of {ws.n_total}; {n_border} borderline, {int(valid_differ.sum())} valid differ; eta rel {eta_rel:.2e}, "
        f"lambda rel {out['lambda']:.2e}, max joint angle {out['mja']:.2e} rad, det Jx rel {det_err:.2e}"
    )
    note("workspace borderline differences", valid_differ.sum() + real_differ.sum())
    note("eta rel diff", eta_rel)
    note("lambda map rel diff", out["lambda"])
    note("max joint angle map diff (rad)", out["mja"])
    note("det Jx map rel diff (of max |det|)", det_err)
    return out


@pytest.mark.parametrize("i", DESIGNS)
def test_workspace_of_the_file_matches_reference(i):
    """evaluate_workspace without grid arguments: the file's [workspace] and [limits]."""
    d = design(i)
    model = GeneralModel.from_dict(d)
    ref = model.workspace(borderline_angle=BORDER_ANGLE, borderline_disc=BORDER_DISC)
    ws = lr.evaluate_workspace(_linkage(i), maps=True)
    compare_workspace(ws, ref, f"design {i} (file grid {d['workspace']})")


@pytest.mark.parametrize("i", DESIGNS[::3])
def test_workspace_with_grid_arguments_matches_reference(i):
    """An explicit grid and a float joint limit (replacing limits.joint_deg; per-chain limits still apply)."""
    d = design(i)
    rng = np.random.default_rng(300 + i)
    q1 = (-float(rng.integers(5, 30)), float(rng.integers(5, 30)))
    q2 = (-float(rng.integers(5, 30)), float(rng.integers(5, 30)))
    limit = float(rng.uniform(18.0, 40.0))
    model = GeneralModel.from_dict(d, joint_limit_deg=limit)
    ref = model.workspace(q1, q2, 1.0, borderline_angle=BORDER_ANGLE, borderline_disc=BORDER_DISC)
    ws = lr.evaluate_workspace(_linkage(i), q1_deg=q1, q2_deg=q2, step_deg=1.0, joint_limit_deg=limit, maps=True)
    compare_workspace(ws, ref, f"design {i} (grid {q1} x {q2} step 1, joints {limit:.2f} deg)")
    summary = lr.evaluate_workspace(_linkage(i), q1_deg=q1, q2_deg=q2, step_deg=1.0, joint_limit_deg=limit, maps=False)
    assert (summary.n_valid, summary.n_real, summary.n_total) == (ws.n_valid, ws.n_real, ws.n_total)
    assert summary.eta == pytest.approx(ws.eta, rel=1e-12)


@pytest.mark.parametrize("i", DESIGNS[:4])
def test_to_dict_and_pickle_round_trip(i):
    link = _linkage(i)
    again = pickle.loads(pickle.dumps(link))
    assert again == link
    d2 = link.to_dict()
    # The written file is the same design by the reference too.
    model, model2 = GeneralModel.from_dict(design(i)), GeneralModel.from_dict(d2)
    q = sample_poses(model, np.random.default_rng(400 + i), n=500)
    a, ok = model.ik(q)
    a2, ok2 = model2.ik(q)
    assert np.array_equal(ok, ok2)
    np.testing.assert_allclose(a2[ok], a[ok], rtol=0, atol=1e-9)
    np.testing.assert_allclose(model2.joint_angles(q)[ok], model.joint_angles(q)[ok], rtol=0, atol=1e-9)
    b, okb = lr.ik(lr.Linkage.from_dict(d2), q)
    assert np.array_equal(okb, lr.ik(link, q)[1])
    np.testing.assert_allclose(b[okb], lr.ik(link, q)[0][okb], rtol=0, atol=1e-12)


@pytest.mark.parametrize("i", range(6))
def test_chain_constructor_matches_reference(i):
    """Designs the Chain constructor can express (the paper's joint, sign 1, zero 0, default housings and one
    limit), general otherwise: tilted servo axes, cranks off the axis' foot point, rods off their neutral length."""
    d = plain_design(i)
    model = GeneralModel.from_dict(d)
    chains = [lr.Chain(ch.s, ch.n, ch.r, ch.p, ch.l) for ch in model.chains]
    link = lr.Linkage(*chains)
    q = sample_poses(model, np.random.default_rng(500 + i))
    alpha, ok = lr.ik(link, q)
    ref_alpha, ref_ok = model.ik(q)
    _, disc_rel = model.discriminants(q)
    border = np.any(np.abs(disc_rel) <= BORDER_DISC, axis=1)
    assert not ((ok != ref_ok) & ~border).any()
    both = ok & ref_ok
    ik_err = np.abs(alpha[both] - ref_alpha[both]).max()
    assert ik_err <= IK_TOL
    an = model.analysis(q)
    jac = lr.jacobian(link, q)
    fin = both & np.isfinite(jac).all(axis=(1, 2))
    j_rel = (np.abs(jac[fin] - an["J_fw"][fin]).max(axis=(1, 2)) / np.linalg.norm(an["J_fw"][fin], axis=(1, 2)))
    assert (j_rel <= cond_tolerance(an["cond_jx"][fin])).all()
    ang = lr.joint_angles(link, q)
    ang_err = np.abs(ang[both] - an["joint_angles"][both])
    assert (ang_err <= angle_tolerance(an["joint_angles"][both])).all()
    a_model = np.where(both[:, None], ref_alpha, 0.0)
    jx, jq = lr.closure_jacobians(link, q[both], a_model[both])
    np.testing.assert_allclose(jx, an["jx"][both], rtol=1e-9, atol=1e-9 * np.abs(an["jx"]).max())
    np.testing.assert_allclose(jq, an["jq"][both], rtol=1e-9, atol=1e-9 * np.abs(an["jq"]).max())
    print(f"plain design {i}: ik {ik_err:.2e} rad, J rel {j_rel.max():.2e}, joint angles {ang_err.max():.2e} rad")
    note("Chain constructor: ik |d alpha| (rad)", ik_err)
    note("Chain constructor: J rel diff", j_rel.max())


# ---------------------------------------------------------------------------------------------------------
# The reference by itself (no module needed)


def test_reference_paper_design_2_workspace():
    """Table 1 solution 2 in file form: W = 3388/10201 with 21-degree joints, eta close to the paper's 0.691."""
    d = paper_design_dict(60.0, 3.0, 62.0)
    assert d["chain"][0]["axis_point"] == [62.0, -3.0, 68.4] and d["chain"][1]["crank_tip"] == [62.0, 60.0, -68.4]
    model = GeneralModel.from_dict(d)
    assert [ch.a0 for ch in model.chains] == [0.0, 0.0]
    ws = model.workspace()
    print(f"paper design 2: n_valid {ws['n_valid']} / {ws['n_total']}, eta {ws['eta']:.6f}")
    assert (ws["n_valid"], ws["n_total"]) == (3388, 10201)
    assert ws["w"] == 3388 / 10201
    assert ws["eta"] == pytest.approx(0.691, rel=0.01)


@pytest.mark.parametrize("a, c, l2", [(60.0, 0.0, 34.0), (60.0, 3.0, 62.0), (60.0, 11.2, 70.0), (55.3, 0.0, 34.2)])
def test_reference_agrees_with_paper_reference(a, c, l2):
    """The general reference on the paper's designs against numpy_reference (the paper's expanded equations)."""
    from numpy_reference import paper_ik, workspace_maps

    model = GeneralModel.from_dict(paper_design_dict(a, c, l2))
    q = np.random.default_rng(3).uniform(-0.9, 0.9, size=(3000, 2))
    alpha, ok = model.ik(q)
    ref = paper_ik(a, 68.4, c, l2, q)
    assert np.array_equal(ok, ~np.isnan(ref).any(axis=1))
    np.testing.assert_allclose(alpha[ok], ref[ok], rtol=0, atol=1e-12)
    ws = model.workspace()
    maps = workspace_maps(a, 68.4, c, l2)
    assert np.array_equal(ws["real"], maps["real"]) and np.array_equal(ws["valid"], maps["valid"])
    assert ws["eta"] == pytest.approx(maps["eta"], rel=1e-12)
    r = ws["real"]
    np.testing.assert_allclose(ws["lambda"][r], maps["lambda"][r], rtol=1e-12)
    np.testing.assert_allclose(ws["max_joint_angle"][r], maps["max_joint_angle"][r], rtol=0, atol=1e-7)
    np.testing.assert_allclose(ws["det_jx"][r], maps["det_jx"][r], rtol=1e-12, atol=1e-12 * np.nanmax(np.abs(maps["det_jx"])))


def test_reference_foot_rotation_is_paper_ry_rz_by_default():
    model = GeneralModel.from_dict(paper_design_dict(60.0, 3.0, 62.0))
    q = np.random.default_rng(4).uniform(-1.0, 1.0, size=(50, 2))
    x = np.array([3.0, -7.0, 11.0])
    got = model.foot_point(x, q)
    for (p1, p2), g in zip(q, got):
        c1, s1, c2, s2 = math.cos(p1), math.sin(p1), math.cos(p2), math.sin(p2)
        ry = np.array([[c1, 0, s1], [0, 1, 0], [-s1, 0, c1]])
        rz = np.array([[c2, -s2, 0], [s2, c2, 0], [0, 0, 1]])
        np.testing.assert_allclose(g, ry @ rz @ x, atol=1e-12)


@pytest.mark.parametrize("i", DESIGNS[:6])
def test_reference_self_consistency(i):
    """On the random designs: the IK closes both rods, the neutral pose is the recorded branch, the analytic
    Jx, Jq match central differences of the closure, J_fw those of the IK, the second axis passes through the
    offset, and default housings give zero joint angles at the neutral pose."""
    d = design(i)
    model = GeneralModel.from_dict(d)
    q = sample_poses(model, np.random.default_rng(600 + i), n=600)
    a = model.ik_model(q)
    ok = ~np.isnan(a).any(axis=1)
    assert ok.sum() > 100
    res = model.closure_residuals(q[ok], a[ok])
    scale = max(ch.l for ch in model.chains) ** 2
    assert np.abs(res).max() <= 1e-9 * scale
    assert np.allclose(a[0], [ch.a0 for ch in model.chains], atol=1e-15, rtol=0)
    # Closure Jacobians against central differences, at arbitrary (q, a).
    rng = np.random.default_rng(700 + i)
    qq, aa = rng.uniform(-0.5, 0.5, size=(200, 2)), rng.uniform(-1.0, 1.0, size=(200, 2))
    jx, jq = model.closure_jacobians(qq, aa)
    h = 1e-6
    for col in range(2):
        e = np.zeros_like(qq)
        e[:, col] = h
        fdx = (model.closure_residuals(qq + e, aa) - model.closure_residuals(qq - e, aa)) / (2 * h)
        fdq = (model.closure_residuals(qq, aa + e) - model.closure_residuals(qq, aa - e)) / (2 * h)
        np.testing.assert_allclose(jx[:, :, col], fdx, rtol=0, atol=1e-6 * scale)
        np.testing.assert_allclose(jq[:, :, col], fdq, rtol=0, atol=1e-6 * scale)
    # J_fw against the inverse of the firmware IK's derivative.
    an = model.analysis(q)
    kk = np.empty((len(q), 2, 2))
    for col in range(2):
        e = np.zeros_like(q)
        e[:, col] = h
        kk[:, :, col] = (model.ik(q + e)[0] - model.ik(q - e)[0]) / (2 * h)
    fine = an["ok"] & (an["disc_rel"].min(axis=1) > 1e-4) & (an["cond_jx"] < 1e6) & np.isfinite(kk).all(axis=(1, 2))
    fd = np.linalg.inv(kk[fine])
    rel = np.abs(an["J_fw"][fine] - fd).max(axis=(1, 2)) / np.linalg.norm(fd, axis=(1, 2))
    assert (rel <= FD_TOL + 1e-9 * an["cond_jx"][fine]).all()
    # The second axis through the offset: the offset point only turns about the first axis.
    qa = np.column_stack([np.zeros(20), np.linspace(-1, 1, 20)])
    np.testing.assert_allclose(model.foot_point(model.o, qa), np.tile(model.o, (20, 1)), atol=1e-12)
    # Default housings: zero angles at the neutral pose.
    neutral = model.joint_angles(np.zeros((1, 2)))[0]
    for k, ch in enumerate(model.chains):
        if ch.crank_housing_given is None:
            assert neutral[2 * k] <= 1e-12
        if ch.foot_housing_given is None:
            assert neutral[2 * k + 1] <= 1e-12


@pytest.mark.parametrize("i", DESIGNS[:6])
def test_reference_relabelling_invariance(i):
    """Every point and direction turned by a random proper rotation: the same IK, joint angles, W and eta."""
    d = design(i)
    rng = np.random.default_rng(800 + i)
    d2 = rotate_design(d, random_rotation(rng))
    m1, m2 = GeneralModel.from_dict(d), GeneralModel.from_dict(d2)
    q = sample_poses(m1, rng, n=800)
    a1, ok1 = m1.ik(q)
    a2, ok2 = m2.ik(q)
    _, disc_rel = m1.discriminants(q)
    assert not ((ok1 != ok2) & (np.abs(disc_rel).min(axis=1) > BORDER_DISC)).any()
    both = ok1 & ok2
    np.testing.assert_allclose(a2[both], a1[both], rtol=0, atol=1e-10)
    np.testing.assert_allclose(m2.joint_angles(q)[both], m1.joint_angles(q)[both], rtol=0, atol=1e-10)
    w1, w2 = m1.workspace(), m2.workspace()
    border = w1["borderline"] | w2["borderline"]
    assert not ((w1["valid"] != w2["valid"]) & ~border).any()
    if not border.any():
        assert w1["n_valid"] == w2["n_valid"]
    assert w2["eta"] == pytest.approx(w1["eta"], rel=1e-9)


def test_reference_grid_axis_includes_both_ends():
    ax = grid_axis(-30.0, 20.0, 0.5)
    assert len(ax) == 101 and ax[0] == math.radians(-30.0)
    assert abs(ax[-1] - math.radians(20.0)) <= 1e-15


def test_poses_within_the_joint_limit_tolerance_count_as_valid():
    """The module and the reference take the same tolerance, and the module applies it: a pose whose largest
    joint angle is half the tolerance beyond the limit is valid, one twice the tolerance beyond is not."""
    assert lr.JOINT_LIMIT_TOLERANCE == JOINT_LIMIT_TOLERANCE == 1e-9
    d = lr.Design.preset("paper-2")
    q = np.radians([[a, b] for a in (5.0, 6.0) for b in (5.0, 6.0)])
    worst = lr.joint_angles(d, q).max()
    grid = dict(q1_deg=(5.0, 6.0), q2_deg=(5.0, 6.0), step_deg=1.0, maps=False)
    for beyond, n_valid in ((0.5, 4), (2.0, 3)):
        limit = math.degrees(worst - beyond * lr.JOINT_LIMIT_TOLERANCE)
        ws = lr.evaluate_workspace(d, joint_limit_deg=limit, **grid)
        assert (ws.n_total, ws.n_valid) == (4, n_valid), (beyond, ws.n_valid)


@pytest.fixture(scope="module", autouse=True)
def print_summary():
    """After the module's tests: the largest differences of those that ran (pytest -s to see them)."""
    yield
    if SUMMARY:
        print("\nlargest differences, module vs reference, over all designs:")
        for key, value in SUMMARY.items():
            print(f"  {key}: {value:.3e}")
