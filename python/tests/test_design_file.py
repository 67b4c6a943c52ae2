"""Design files from Python: loading, dict/TOML round trips, pickling of linkages, designs and results,
mirrored legs, errors that name the key, and the firmware convention of the servo angles."""

import pathlib
import pickle

import numpy as np
import pytest

import linkage_rs as lr

DESIGNS = pathlib.Path(__file__).resolve().parents[2] / "designs"


def test_paper_files_give_the_presets_numbers():
    for name in ["paper-1", "paper-2", "paper-3", "paper-fig4"]:
        f = lr.Linkage.from_file(DESIGNS / f"{name}.toml")
        d = lr.Design.preset(name)
        a, b = lr.evaluate_workspace(f, maps=False), lr.evaluate_workspace(d, maps=False)
        assert (a.n_valid, a.n_real, a.eta) == (b.n_valid, b.n_real, b.eta)
        phi = np.radians([[5.0, -10.0], [-12.0, 3.0]])
        assert np.array_equal(lr.ik(f, phi)[0], lr.ik(d, phi)[0])
        assert f == lr.Linkage.from_dict({**d.to_file_dict(), "name": f.name})


def test_files_are_written_back_as_read_bit_for_bit():
    """A linkage read from a file writes that file back (its units, its angle unit, its numbers); one derived
    from it (mirrored) writes the shortest decimals that read back to the same bits, never -0.0."""
    import random
    import tomllib

    text = (DESIGNS / "humanoid-example.toml").read_text()
    rng = random.Random(7)
    for _ in range(200):
        zero = rng.uniform(-90.0, 90.0)
        h = lr.Linkage.from_toml(text.replace("servo_zero_deg = 0", f"servo_zero_deg = {zero!r}", 1))
        assert tomllib.loads(h.to_toml())["chain"][0]["servo_zero_deg"] == zero
        assert lr.Linkage.from_toml(h.to_toml()) == h and lr.Linkage.from_dict(h.to_dict()) == h
        m = h.mirrored([0.0, 1.0, 0.0])
        assert lr.Linkage.from_toml(m.to_toml()) == m and lr.Linkage.from_dict(m.to_dict()) == m
        assert "-0.0," not in m.to_toml() and "= -0.0\n" not in m.to_toml()
    paper = (DESIGNS / "paper-2.toml").read_text()
    r = lambda d: repr(float(np.radians(d)))
    rad_text = ('angle_units = "rad"\n' + paper).replace("joint_deg = 21.0", f"joint_deg = {r(21.0)}")
    rad_text = rad_text.replace("[-25.0, 25.0]", f"[{r(-25.0)}, {r(25.0)}]").replace("step_deg = 0.5", f"step_deg = {r(0.5)}")
    rad = lr.Linkage.from_toml(rad_text)
    assert tomllib.loads(rad.to_toml())["angle_units"] == "rad" and rad.to_dict()["angle_units"] == "rad"
    assert pickle.loads(pickle.dumps(rad)).to_toml() == rad.to_toml()
    a, b = lr.evaluate_workspace(rad, maps=False), lr.evaluate_workspace(lr.Linkage.from_toml(paper), maps=False)
    assert (a.n_valid, a.n_real, a.n_total) == (b.n_valid, b.n_real, b.n_total)


def test_round_trips_and_pickles():
    h = lr.Linkage.from_file(DESIGNS / "humanoid-example.toml")
    assert h.names == ("pitch", "roll") and h.name == "humanoid-like example ankle"
    assert lr.Linkage.from_dict(h.to_dict()) == h
    assert lr.Linkage.from_toml(h.to_toml()) == h
    assert pickle.loads(pickle.dumps(h)) == h
    d = lr.Design.preset("paper-3")
    assert pickle.loads(pickle.dumps(d)) == d
    ws = lr.evaluate_workspace(h)
    back = pickle.loads(pickle.dumps(ws))
    assert (back.w, back.eta, back.n_valid, back.q1_deg, back.q2_deg) == (ws.w, ws.eta, ws.n_valid, (-40.0, 25.0), (-20.0, 20.0))
    assert np.array_equal(back.valid, ws.valid) and np.array_equal(back.phi1, ws.phi1)
    assert ws.range_deg is None and ws.valid.shape == (131, 81)
    fit = lr.fit_polynomial(h, degree=3)
    assert pickle.loads(pickle.dumps(fit)) == fit
    summary = pickle.loads(pickle.dumps(lr.evaluate_workspace(h, maps=False)))
    assert summary.valid is None and summary.n_valid == ws.n_valid


def test_the_file_grid_and_overrides():
    h = lr.Linkage.from_file(DESIGNS / "humanoid-example.toml")
    ws = lr.evaluate_workspace(h, q1_deg=(-10, 5), q2_deg=(-3, 3), step_deg=1, joint_limit_deg="none", maps=False)
    assert ws.n_total == 16 * 7 and ws.joint_limit_deg == float("inf")
    sq = lr.evaluate_workspace(h, range_deg=10, step_deg=1, maps=False)
    assert sq.n_total == 21 * 21 and sq.range_deg == 10
    many = lr.evaluate_workspaces([h, h.mirrored((0, 1, 0))])
    assert many[0].n_total == 131 * 81 and many[0].n_valid == many[1].n_valid
    with pytest.raises(ValueError, match="q1_deg and q2_deg"):
        lr.evaluate_workspace(h, q1_deg=(-1, 1))
    with pytest.raises(lr.LinkageError, match="joint_limit_deg"):
        lr.evaluate_workspace(h, joint_limit_deg=0)


def test_firmware_convention():
    h = lr.Linkage.from_file(DESIGNS / "humanoid-example.toml")
    d = h.to_dict()
    d["chain"][0]["servo_zero_deg"] = 30.0
    d["chain"][0]["servo_sign"] = -1
    shifted = lr.Linkage.from_dict(d)
    q = np.radians([[-20.0, 10.0], [5.0, -3.0]])
    a, ok = lr.ik(h, q)
    b, ok2 = lr.ik(shifted, q)
    assert ok.all() and ok2.all()
    np.testing.assert_allclose(b[:, 0], -a[:, 0] + np.radians(30.0), atol=1e-14)
    np.testing.assert_allclose(b[:, 1], a[:, 1], atol=0)
    # fk takes the firmware angles back to the pose; the Jacobian's first column flips with the sign.
    phi, ok = lr.fk(shifted, b, start=q + 0.01)
    assert ok.all()
    np.testing.assert_allclose(phi, q, atol=1e-10)
    ja, jb = lr.jacobian(h, q), lr.jacobian(shifted, q)
    np.testing.assert_allclose(jb[:, :, 0], -ja[:, :, 0], rtol=1e-12)
    np.testing.assert_allclose(jb[:, :, 1], ja[:, :, 1], rtol=1e-12)
    assert shifted.neutral_servo_angles == pytest.approx((np.radians(30.0), 0.0))


def test_mirrored_leg_moves_as_the_mirror_image():
    h = lr.Linkage.from_file(DESIGNS / "humanoid-example.toml")
    m = h.mirrored((0, 1, 0))
    q = np.radians([[-20.0, 10.0], [5.0, -3.0], [12.0, 15.0]])
    np.testing.assert_allclose(lr.ik(m, q)[0], lr.ik(h, q)[0], atol=1e-12)
    np.testing.assert_allclose(lr.joint_angles(m, q), lr.joint_angles(h, q), atol=1e-9)
    with pytest.raises(lr.LinkageError):
        h.mirrored((0, 0, 0))


@pytest.mark.parametrize(
    "edit, key",
    [
        (lambda d: d.pop("chain"), "chain"),
        (lambda d: d["chain"].append(d["chain"][0]), "chain"),
        (lambda d: d.update(wheels=4), "wheels"),
        (lambda d: d["joint"].update(axis2=[0, 2, 0]), "joint.axis2"),
        (lambda d: d["chain"][1].update(rod=float("nan")), "rod"),
        (lambda d: d["chain"][0].update(rod=900), "chain[1]"),
        (lambda d: d.update(units="inch"), "units"),
        (lambda d: d["chain"][1].update(servo_sign=2), "chain[2].servo_sign"),
    ],
)
def test_bad_dicts_name_the_key(edit, key):
    d = lr.Linkage.from_file(DESIGNS / "humanoid-example.toml").to_dict()
    edit(d)
    with pytest.raises(lr.LinkageError, match=key.replace("[", r"\[").replace("]", r"\]").replace(".", r"\.")):
        lr.Linkage.from_dict(d)


def test_bad_files_raise_linkage_error(tmp_path):
    with pytest.raises(lr.LinkageError, match="no/such"):
        lr.Linkage.from_file("/no/such/file.toml")
    p = tmp_path / "bad.toml"
    p.write_text("units = 3\n")
    with pytest.raises(lr.LinkageError, match="bad.toml"):
        lr.Linkage.from_file(p)
    with pytest.raises(TypeError):
        lr.Linkage.from_dict([1, 2])


def test_design_problem_from_python(tmp_path):
    """The general problem of a design file's [optimize] section: score, evaluate, a short solve that improves
    on the start, and the optimum as a design file every function takes."""
    text = (DESIGNS / "humanoid-optimize.toml").read_text()
    text = text.replace("../data/gait", str(DESIGNS.parent / "data/gait")).replace("seed = 1", "seed = 1\npopulation = 24\nmax_generations = 10")
    path = tmp_path / "problem.toml"
    path.write_text(text)
    p = lr.DesignProblem.from_file(path)
    assert len(p.parameters) == 8 and p.parameters[0][0] == "chain[1].axis_point[2]"
    x0 = p.start()
    e0 = p.evaluate(x0)
    assert e0["feasible"] and e0["objective"] == pytest.approx(e0["peak_torque"])
    assert p.score(x0) == e0["objective"]
    r = p.solve()
    assert r["evaluation"]["feasible"] and r["evaluation"]["objective"] < e0["objective"]
    best = lr.Linkage.from_dict(r["design"])
    assert lr.evaluate_workspace(best, maps=False).w == pytest.approx(r["evaluation"]["w"])
    assert p.linkage_at(r["x"]) == best
    with pytest.raises(ValueError, match="x needs 8"):
        p.score([1.0])
    with pytest.raises(lr.LinkageError, match="optimize"):
        lr.DesignProblem.from_file(DESIGNS / "paper-2.toml")


def _problem_text(edit):
    text = (DESIGNS / "humanoid-optimize.toml").read_text()
    return edit(text.replace("../data/gait", str(DESIGNS.parent / "data/gait")))


@pytest.mark.parametrize(
    "edit, key",
    [
        (lambda t: t.replace("seed = 1", "seed = 1\npopulation = 3"), "optimize.population"),
        (lambda t: t.replace("seed = 1", "seed = 1\npopulation = 100000000000"), "optimize.population"),
        (lambda t: t.replace("seed = 1", "seed = 1\nmax_generations = 0"), "optimize.max_generations"),
        (lambda t: t.replace('objective = "peak_torque"', "objective = {}"), "optimize.objective"),
        (lambda t: t.replace("[[-80, 80], [-80, 80]]", "[[80, -80], [-80, 80]]"), "optimize.servo_travel_deg"),
        (lambda t: t.replace('"chain[1].rod" = [120, 200]', '"chain[1].rod" = [120, 1e300]'), "1e300"),
        (
            lambda t: t.replace('"chain[1].rod" = [120, 200]', '"chain[1].rod" = [120, 200]\n"chain[1].crank_tip" = [[-75, -30], [20, 30], [140, 160]]'),
            "chain[1].crank_tip[0]",
        ),
    ],
)
def test_design_problem_refuses_bad_optimize_sections(tmp_path, edit, key):
    """Issue 31 items 13-19 from Python: the same checks as the CLI, as LinkageError naming the key."""
    path = tmp_path / "problem.toml"
    path.write_text(_problem_text(edit))
    with pytest.raises(lr.LinkageError, match=key.replace("[", r"\[").replace("]", r"\]").replace(".", r"\.")):
        lr.DesignProblem.from_file(path)


def test_design_problem_starts_at_the_files_own_design(tmp_path):
    """Issue 31 item 16: leaving `rod` out (its default equals the value written) gives the same start."""
    written = tmp_path / "written.toml"
    written.write_text(_problem_text(lambda t: t))
    left_out = tmp_path / "left-out.toml"
    left_out.write_text(_problem_text(lambda t: t.replace("rod = 178\n", "").replace("rod = 133\n", "")))
    a, b = lr.DesignProblem.from_file(written), lr.DesignProblem.from_file(left_out)
    assert a.start() == b.start()
    assert b.evaluate(b.start())["feasible"]
