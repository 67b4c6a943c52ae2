"""evaluate_workspace / real_region against the vectorised numpy workspace of numpy_reference."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

import linkage_rs as lr
from numpy_reference import JOINT_LIMIT_TOLERANCE
from numpy_reference import workspace as numpy_workspace
from numpy_reference import workspace_maps as numpy_workspace_maps


def test_workspace_matches_numpy(design, design_params):
    a, b, c, l2 = design_params
    ws = lr.evaluate_workspace(design)
    w, eta, valid = numpy_workspace(a, b, c, l2)
    # Both count a joint within the limit up to the same tolerance beyond it: no pose is left for rounding to
    # decide.
    assert lr.JOINT_LIMIT_TOLERANCE == JOINT_LIMIT_TOLERANCE == 1e-9
    assert np.array_equal(ws.valid, valid)
    assert ws.w == w
    if ws.n_valid == 0:
        assert ws.eta is None and eta is None
    else:
        assert ws.eta == pytest.approx(eta, rel=1e-9)


def test_maps_match_numpy(design, design_params):
    """Every map against the numpy workspace's, computed in plain vector algebra (not the kernel's frames)."""
    a, b, c, l2 = design_params
    ws = lr.evaluate_workspace(design)
    ref = numpy_workspace_maps(a, b, c, l2)
    real = ws.real
    assert np.array_equal(real, ref["real"]) and np.array_equal(ws.valid, ref["valid"])
    for name in ("lambda_", "max_joint_angle", "det_jx", "det_jq"):
        assert np.isnan(getattr(ws, name)[~real]).all()
    # lambda: +inf where linkage_rs judges Jx singular; numpy's inverse is then huge or not finite.
    finite = real & np.isfinite(ws.lambda_)
    assert not (np.isfinite(ref["lambda"][real & ~finite]) & (ref["lambda"][real & ~finite] < 1e6)).any()
    np.testing.assert_allclose(ws.lambda_[finite], ref["lambda"][finite], rtol=1e-9)
    # From a cosine: near 0 deg one ulp of it is 1.5e-8 rad of angle (both sides compute it so).
    np.testing.assert_allclose(ws.max_joint_angle[real], ref["max_joint_angle"][real], rtol=0, atol=1e-7)
    for name in ("det_jx", "det_jq"):
        mine, theirs = getattr(ws, name)[real], ref[name][real]
        np.testing.assert_allclose(mine, theirs, rtol=1e-9, atol=1e-12 * np.abs(theirs).max())


@pytest.mark.parametrize("a, c, l2, n_valid", [(60, 0, 34, 2939), (60, 3, 62, 3388), (60, 11.2, 70, 3946)])
def test_paper_designs_match_numpy_pose_for_pose(a, c, l2, n_valid):
    """Table 1's designs; design 1 has two poses exactly on the joint limit, which both count in."""
    ws = lr.evaluate_workspace(lr.Design(a, c, l2))
    _, eta, valid = numpy_workspace(a, 68.4, c, l2)
    assert ws.n_valid == n_valid
    assert np.array_equal(ws.valid, valid)
    assert ws.eta == pytest.approx(eta, rel=1e-9)


def test_paper_table_1_solution_2_cost():
    """eta of Table 1 solution 2 (paper: 0.691) within 1 %."""
    ws = lr.evaluate_workspace(lr.Design(60, 3, 62))
    assert ws.eta == pytest.approx(0.691, rel=0.01)


def test_maps_shapes_dtypes_and_consistency():
    ws = lr.evaluate_workspace(lr.Design.preset("paper-2"), range_deg=20, step_deg=1.0)
    n = 41
    assert ws.n_total == n * n
    for name in ("real", "valid"):
        m = getattr(ws, name)
        assert m.shape == (n, n) and m.dtype == np.bool_
    for name in ("lambda_", "max_joint_angle", "det_jx", "det_jq"):
        m = getattr(ws, name)
        assert m.shape == (n, n) and m.dtype == np.float64
        assert np.isnan(m[~ws.real]).all() and not np.isnan(m[ws.real]).any()
    np.testing.assert_allclose(ws.phi1, np.radians(np.arange(-20, 21)), atol=1e-14)
    assert ws.real.sum() == ws.n_real and ws.valid.sum() == ws.n_valid
    assert not (ws.valid & ~ws.real).any()
    assert ws.eta == pytest.approx(ws.lambda_[ws.valid].mean(), rel=1e-12)
    assert (ws.max_joint_angle[ws.valid] <= np.radians(21) + lr.JOINT_LIMIT_TOLERANCE).all()
    # The maps agree with the per-pose functions at the grid points.
    p1, p2 = np.meshgrid(ws.phi1, ws.phi2, indexing="ij")
    phi = np.stack([p1.ravel(), p2.ravel()], 1)
    np.testing.assert_allclose(ws.lambda_.ravel(), lr.torque_ratio(ws_design := lr.Design.preset("paper-2"), phi), rtol=1e-12)
    ang = lr.joint_angles(ws_design, phi).max(axis=1)
    np.testing.assert_allclose(ws.max_joint_angle.ravel(), ang, atol=1e-7)


def test_maps_are_views_of_two_blocks_and_calls_do_not_fault_pages_in():
    """The four float maps are views of one block, the three flag maps of another. As seven arrays of their own
    (each under glibc's 128 KiB mmap threshold) they were trimmed from the heap whenever a result was freed,
    and each call faulted about 60 pages back in: 2.5x slower in a loop."""
    d = lr.Design.preset("paper-2")
    ws = lr.evaluate_workspace(d)
    floats = [ws.lambda_, ws.max_joint_angle, ws.det_jx, ws.det_jq]
    assert all(m.base is floats[0].base for m in floats) and floats[0].base.shape == (4, 101, 101)
    assert ws.real.base is ws.valid.base is ws.beyond_servo.base and ws.real.base.shape == (3, 101, 101)
    assert all(m.flags.c_contiguous and not m.flags.writeable for m in [*floats, ws.real, ws.valid])
    # Map k is block[k] (the views are made through numpy's C API, not by indexing).
    for maps in (floats, [ws.real, ws.valid]):
        block = maps[0].base
        assert not block.flags.writeable
        for k, m in enumerate(maps):
            assert m.shape == (101, 101) and m.dtype == block.dtype
            assert m.__array_interface__["data"][0] == block.__array_interface__["data"][0] + k * m.nbytes
            assert np.array_equal(m, block[k], equal_nan=True)
            with pytest.raises(ValueError):
                m.flags.writeable = True  # a view of a read-only block stays read-only
    if sys.platform.startswith("linux"):
        def minor_faults():
            # Field 10 of /proc/self/stat, the process's minor page faults (every thread's).
            return int(open("/proc/self/stat").read().rsplit(")", 1)[1].split()[7])

        for _ in range(100):
            lr.evaluate_workspace(d)
        before = minor_faults()
        for _ in range(1000):
            lr.evaluate_workspace(d)
        assert minor_faults() - before < 1000


def test_maps_are_read_only_and_summary_only_mode():
    d = lr.Design.preset("paper-3")
    ws = lr.evaluate_workspace(d)
    with pytest.raises(ValueError):
        ws.lambda_[0, 0] = 1.0
    with pytest.raises(AttributeError):
        ws.w = 1.0
    quick = lr.evaluate_workspace(d, maps=False)
    assert (quick.w, quick.eta, quick.n_valid, quick.n_real) == (ws.w, ws.eta, ws.n_valid, ws.n_real)
    assert quick.real is None and quick.lambda_ is None
    d_ = ws.to_dict(maps=True)
    assert set(d_["maps"]) == {
        "lambda", "valid", "real", "beyond_servo", "phi1", "phi2", "det_jx", "det_jq", "max_joint_angle"
    }
    assert d_["maps"]["lambda"] is ws.lambda_ and "maps" not in ws.to_dict() and "Workspace(w=" in repr(ws)


def test_servo_travel_limits_the_workspace():
    """A chain's servo_range_deg makes the poses whose servo angle falls outside it not valid: the map and the
    count agree with the servo angles of ik, and a pickle keeps them."""
    import pickle

    root = os.path.join(os.path.dirname(__file__), "..", "..")
    text = open(os.path.join(root, "designs", "paper-2.toml")).read()
    held = lr.Linkage.from_toml(text.replace("rod = 62.0", "rod = 62.0\nservo_range_deg = [-10.0, 12.5]", 1))
    free = lr.evaluate_workspace(lr.Linkage.from_toml(text))
    ws = lr.evaluate_workspace(held)
    assert ws.n_real == free.n_real and ws.n_beyond_servo == int(ws.beyond_servo.sum()) > 500
    assert not (ws.valid & ws.beyond_servo).any() and ws.n_valid == int(ws.valid.sum()) < free.n_valid
    p1, p2 = np.meshgrid(ws.phi1, ws.phi2, indexing="ij")
    alpha, ok = lr.ik(held, np.stack([p1.ravel(), p2.ravel()], axis=1))
    outside = ok & ((alpha[:, 0] < np.radians(-10.0) - 1e-9) | (alpha[:, 0] > np.radians(12.5) + 1e-9))
    assert (outside == ws.beyond_servo.ravel()).all()
    assert free.n_beyond_servo == 0 and not free.beyond_servo.any()
    back = pickle.loads(pickle.dumps(ws))
    assert back == ws and back.n_beyond_servo == ws.n_beyond_servo and (back.beyond_servo == ws.beyond_servo).all()


def test_real_region_is_figure_4_grid():
    d = lr.Design.preset("paper-fig4")
    phi1, phi2, real = lr.real_region(d)
    assert real.shape == (181, 181) and real.dtype == np.bool_ and phi1.shape == (181,)
    assert real[90, 90] and not real.all() and real.any()
    ws = lr.evaluate_workspace(d, range_deg=90, step_deg=1.0)
    np.testing.assert_array_equal(real, ws.real)


def test_a_step_is_the_largest_step_between_any_ends():
    ws = lr.evaluate_workspace(lr.Design.preset("paper-2"), q1_deg=(-49.85, 20.05), q2_deg=(-20, 20), step_deg=0.5, maps=True)
    assert ws.phi1.shape == (141,) and ws.phi2.shape == (81,)
    assert abs(ws.phi1[0] - np.radians(-49.85)) < 1e-15 and abs(ws.phi1[-1] - np.radians(20.05)) < 1e-14
    assert np.diff(ws.phi1).max() <= np.radians(0.5) + 1e-15


@pytest.mark.parametrize(
    "kwargs",
    [dict(step_deg=1e8), dict(step_deg=0.0), dict(range_deg=-1.0), dict(joint_limit_deg=0.0), dict(joint_limit_deg=200.0),
     dict(range_deg=float("nan"))],
)
def test_invalid_grid_raises_linkage_error(kwargs):
    with pytest.raises(lr.LinkageError):
        lr.evaluate_workspace(lr.Design.preset("paper-2"), **kwargs)


def test_huge_grids_are_refused_for_maps_not_allocated():
    d = lr.Design.preset("paper-2")
    with pytest.raises(ValueError, match="too large for per-point maps"):
        lr.evaluate_workspace(d, range_deg=90, step_deg=0.01)
    with pytest.raises(ValueError, match="too large"):
        lr.real_region(d, range_deg=90, step_deg=0.01)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_a_forked_child_evaluates_like_its_parent():
    # The module pool's threads do not exist in a child made by fork, as with
    # multiprocessing's "fork" start method: the child must still finish, and alone give the same numbers.
    d = lr.Design(60, 3, 62)
    parent = lr.evaluate_workspace(d)
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: report and leave without running pytest's teardown
        try:
            ws = lr.evaluate_workspace(d)
            ok = ws.w == parent.w and ws.eta == parent.eta and np.array_equal(ws.lambda_, parent.lambda_, equal_nan=True)
            os.write(write, b"same" if ok else b"differs")
        finally:
            os._exit(0)
    os.close(write)
    with os.fdopen(read, "rb") as f:
        answer = f.read()
    _, status = os.waitpid(pid, 0)
    assert os.WIFEXITED(status) and answer == b"same", answer
