"""linkage_rs.sweep: design grids, chunked maps over executors, and sweeps on a dask cluster."""

from __future__ import annotations

import logging
import multiprocessing
import os
import pickle
import re
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

import linkage_rs as lr
from linkage_rs.sweep import default_chunk_size, design_grid, evaluate_sweep, map_designs

HUMANOID = os.path.join(os.path.dirname(__file__), "..", "..", "designs", "humanoid-example.toml")


@pytest.fixture(scope="module")
def base():
    return lr.Linkage.from_file(HUMANOID)


@pytest.fixture(scope="module")
def grid(base):
    """5 x 5 x 4 = 100 humanoid designs: both rods and the second crank tip's x."""
    return design_grid(
        base,
        {
            "chain[1].rod": [174, 176, 178, 180, 182],
            "chain[2].rod": [129, 131, 133, 135, 137],
            "chain[2].crank_tip[0]": [-54, -52, -50, -48],
        },
    )


def summary(workspaces):
    return [(w.w, w.eta, w.n_valid) for w in workspaces]


# Module-level so that worker processes can unpickle them.
def rods(chunk):
    return [(d.chain1.l, d.chain2.l) for d in chunk]


def chunk_sizes(chunk):
    return [len(chunk)] * len(chunk)


def fail_on_second_rod_131(chunk):
    if any(d.chain2.l == 131 for d in chunk):
        raise RuntimeError("boom")
    return [None] * len(chunk)


# --- design_grid -----------------------------------------------------------------------------------------


def test_grid_order_first_key_slowest(base, grid):
    assert len(grid) == 100
    got = [(d.chain1.l, d.chain2.l, d.to_dict()["chain"][1]["crank_tip"][0]) for d in grid]
    want = [(a, b, x) for a in [174, 176, 178, 180, 182] for b in [129, 131, 133, 135, 137] for x in [-54, -52, -50, -48]]
    assert got == [tuple(map(float, w)) for w in want]
    # Everything else is the base's.
    d = grid[0].to_dict()
    ref = base.to_dict()
    d["chain"][0]["rod"], d["chain"][1]["rod"], d["chain"][1]["crank_tip"][0] = 178.0, 133.0, -50.0
    assert d == ref
    assert all(isinstance(x, lr.Linkage) for x in grid)


def test_grid_paths(base):
    designs = design_grid(
        base.to_dict(),
        {
            "joint.offset[2]": [-18, -20],
            "limits.joint_deg": [28.0, "none"],
            "workspace.step_deg": [1.0],
            "limits.chain[2].foot_joint_deg": [30],
            "workspace.q1_deg": [[-30, 20]],
            "chain[1].crank_tip": [np.array([-48.0, 26.0, 150.0])],  # numpy values become numbers
        },
    )
    assert len(designs) == 4
    d = designs[3].to_dict()
    assert d["joint"]["offset"] == [0.0, 0.0, -20.0]
    assert "joint_deg" not in d["limits"] or d["limits"]["joint_deg"] == "none"
    # to_dict gives the grid back through radians: -30 comes back as -29.999999999999996.
    assert d["workspace"] == {"q1_deg": pytest.approx([-30.0, 20.0]), "q2_deg": [-20.0, 20.0], "step_deg": 1.0}
    assert d["limits"]["chain"][1]["foot_joint_deg"] == pytest.approx(30.0)
    assert d["chain"][0]["crank_tip"] == [-48.0, 26.0, 150.0]
    assert abs(designs[0].to_dict()["limits"]["joint_deg"] - 28.0) < 1e-9
    # A Design is a base too, and numpy scalars are values.
    paper = design_grid(lr.Design.preset("paper-2"), {"chain[1].rod": np.array([60.0, 62.0])})
    assert [d.chain1.l for d in paper] == [60.0, 62.0]
    assert design_grid(base, {}) == [base]
    assert design_grid(base, {"chain[1].rod": []}) == []


def test_grid_does_not_modify_base_dict(base):
    d = base.to_dict()
    before = pickle.dumps(d)
    design_grid(d, {"chain[1].rod": [176], "chain[2].crank_tip[2]": [100]})
    assert pickle.dumps(d) == before


@pytest.mark.parametrize(
    "path, match",
    [
        ("chain[3].rod", r"^chain\[3\]\.rod: a design has chains 1 and 2 \(got chain\[3\]\)"),
        ("chain[0].rod", r"^chain\[0\]\.rod: a design has chains 1 and 2"),
        ("chain[1].crank_tip[3]", r"^chain\[1\]\.crank_tip\[3\]: component \[3\] out of range: crank_tip has 3 \(from 0\)"),
        ("chain[1].rodd", r"^chain\[1\]\.rodd: names no number of the design file \(keys here: axis_point, axis, .*rod"),
        ("workspace.stepdeg", r"^workspace\.stepdeg: .*keys here: q1_deg, q2_deg, step_deg, n\)"),
        ("limits.joint_deg[0]", r"^limits\.joint_deg\[0\]: joint_deg is a number, not a vector"),
        ("chain.rod", r"^chain\.rod: needs a chain, as in chain\[1\]"),
        ("chain[1].crank_tip[x]", r"bad index in \"crank_tip\[x\]\""),
        ("joint..offset", r"^joint\.\.offset: is not a parameter path like chain\[1\]\.rod"),
        ("chain[1]rod", r"^chain\[1\]rod: is not a parameter path"),
        ("[1].rod", r"is not a parameter path"),
        ("units", r"^units: is not a parameter path.*workspace\.step_deg"),  # not a number of the design
    ],
)
def test_grid_bad_paths(base, path, match):
    with pytest.raises(ValueError, match=match):
        design_grid(base, {path: [1.0]})


def test_grid_bad_values_name_path_and_value(base):
    for params, err, match in [
        ({"chain[1].crank_tip": [[1, 2]]}, ValueError, r"^chain\[1\]\.crank_tip: takes a list of 3 numbers \(got \[1, 2\]\)"),
        ({"chain[1].crank_tip[0]": [[1]]}, ValueError, r"^chain\[1\]\.crank_tip\[0\]: takes a number \(got \[1\]\)"),
        ({"chain[1].rod": ["abc"]}, ValueError, r'^chain\[1\]\.rod: takes a number \(got "abc"\)'),
        ({"limits.joint_deg": [[1, 2]]}, ValueError, r'takes a number or "none" \(got \[1, 2\]\)'),
        ({"workspace.n": [[10, 1.5]]}, ValueError, r"^workspace\.n: takes whole numbers of grid values \(got \[10, 1\.5\]\)"),
        ({"chain[1].rod": [object()]}, TypeError, r"params\[\"chain\[1\]\.rod\"\]: a value must be a number.*object object"),
        ({"chain[1].rod": [True]}, TypeError, r"params\[\"chain\[1\]\.rod\"\].*got True"),
        ({"chain[1].rod": [None]}, TypeError, r"got None"),
        ({"chain[1].crank_tip": [[1, "a", 3]]}, TypeError, r"got \[1, 'a', 3\]"),
        ({"chain[1].rod": [10**400]}, TypeError, r"params\[\"chain\[1\]\.rod\"\]"),
        ({5: [1.0]}, TypeError, r"parameter path must be a str, got int: 5"),
    ]:
        with pytest.raises(err, match=match):
            design_grid(base, params)
    # A word the file does not take is the file's to refuse, for the design that has it.
    with pytest.raises(lr.LinkageError, match=r'design 1 \(limits\.joint_deg="nonsense"\): limits\.joint_deg: must be an angle or "none"'):
        design_grid(base, {"limits.joint_deg": [28, "nonsense"]})


def test_grid_bad_arguments(base):
    with pytest.raises(ValueError, match=r"parameter paths 'chain\[1\]\.rod' and 'chain\[01\]\.rod' name the same value"):
        design_grid(base, {"chain[1].rod": [1], "chain[01].rod": [3]})
    with pytest.raises(ValueError, match=r"parameter path 'chain\[1\]\.crank_tip\[0\]' lies inside 'chain\[1\]\.crank_tip'"):
        design_grid(base, {"chain[1].crank_tip": [[-50, 26, 150]], "chain[1].crank_tip[0]": [-49]})
    with pytest.raises(ValueError, match=r"parameter path 'workspace\.q1_deg\[1\]' lies inside 'workspace\.q1_deg'"):
        design_grid(base, {"workspace.q1_deg[1]": [20], "workspace.q1_deg": [[-30, 20]]})
    for spacing in [{"workspace.step_deg": [1], "workspace.n": [[11, 21]]}, {"workspace.n[1]": [21], "workspace.step_deg": [1]}]:
        first, second = spacing
        with pytest.raises(ValueError, match=rf"parameter paths '{re.escape(first)}' and '{re.escape(second)}' both give the grid's spacing"):
            design_grid(base, spacing)
    with pytest.raises(TypeError, match="sequence of values"):
        design_grid(base, {"chain[1].rod": 178})
    with pytest.raises(TypeError, match="sequence of values"):
        design_grid(base, {"limits.joint_deg": "none"})
    with pytest.raises(TypeError, match="base"):
        design_grid("designs/humanoid-example.toml", {})
    with pytest.raises(TypeError, match="params must be a dict"):
        design_grid(base, [("chain[1].rod", [178])])


def test_grid_names_failing_combination(base):
    with pytest.raises(lr.LinkageError, match=r"design 2 \(chain\[1\]\.rod=10, chain\[2\]\.rod=131\).*chain\[1\]: does not assemble"):
        design_grid(base, {"chain[1].rod": [178, 10], "chain[2].rod": [131, 133]})
    with pytest.raises(lr.LinkageError, match=r"design 1 \(chain\[2\]\.rod=NaN\)"):
        design_grid(base, {"chain[2].rod": [133, float("nan")]})


def test_grid_equals_hand_patched_dicts(base):
    # An independent route: each combination's design-file dict patched by hand, built by Linkage.from_dict.
    tips = [[-50.0, -26.0, 105.0], np.array([-49.0, -27.0, 104.0])]
    got = design_grid(
        base,
        {
            "chain[2].crank_tip": tips,
            "limits.joint_deg": [28.0, "none"],
            "workspace.q1_deg[0]": [-35],
            "limits.chain[1].foot_joint_deg": [np.float64(31.0)],
            "chain[1].servo_zero_deg": np.array([5.0]),  # a key base's file sets (to 0)
            "chain[2].servo_range_deg": [(-70, 80)],  # likewise: a range the file has not
            "workspace.step_deg": [1.0, 0.5],
        },
    )
    want = []
    for tip in tips:
        for limit in [28.0, "none"]:
            for step in [1.0, 0.5]:
                d = base.to_dict()
                assert d["chain"][0]["servo_zero_deg"] == 0 and "servo_range_deg" not in d["chain"][1]
                d["chain"][1]["crank_tip"] = [float(x) for x in tip]
                d["limits"]["joint_deg"] = limit
                d["workspace"]["q1_deg"][0] = -35.0
                d["limits"]["chain"][0]["foot_joint_deg"] = 31.0
                d["chain"][0]["servo_zero_deg"] = 5.0
                d["chain"][1]["servo_range_deg"] = [-70.0, 80.0]
                d["workspace"]["step_deg"] = step
                want.append(lr.Linkage.from_dict(d))
    assert len(got) == 8
    assert got == want
    assert [g.to_dict() for g in got] == [w.to_dict() for w in want]
    assert len({g.to_toml() for g in got}) == 8
    # A Design's file, and a file without [workspace] (its grid the paper's until a key of it is set).
    paper = lr.Design.preset("paper-2")
    d = paper.to_file_dict()
    d["chain"][1]["rod"] = 61.5
    assert design_grid(paper, {"chain[2].rod": [61.5]}) == [lr.Linkage.from_dict(d)]
    bare = base.to_dict()
    del bare["workspace"]
    hand = dict(bare, workspace={"q1_deg": [-25.0, 25.0], "q2_deg": [-25.0, 25.0], "step_deg": 1.0})
    assert design_grid(bare, {"workspace.step_deg": [1.0]}) == [lr.Linkage.from_dict(hand)]
    hand["workspace"] = {"q1_deg": [-25.0, 25.0], "q2_deg": [-25.0, 25.0], "n": [11, 31]}
    assert design_grid(bare, {"workspace.n": [np.array([11, 31])]}) == [lr.Linkage.from_dict(hand)]


# --- map_designs -----------------------------------------------------------------------------------------


def test_map_designs_local_and_threads(grid):
    want = [(d.chain1.l, d.chain2.l) for d in grid]
    assert map_designs(rods, grid) == want
    assert map_designs(chunk_sizes, grid) == [100] * 100  # locally: one chunk
    assert map_designs(rods, grid, chunk_size=7) == want
    with ThreadPoolExecutor(3) as ex:
        assert map_designs(rods, grid, ex) == want
        assert map_designs(chunk_sizes, grid, ex) == [9] * 99 + [1]  # ceil(100 / (4 * 3)) = 9
        assert map_designs(rods, iter(grid), ex, chunk_size=1000) == want
        assert map_designs(rods, [], ex) == []
        with pytest.raises(RuntimeError, match="boom"):
            map_designs(fail_on_second_rod_131, grid, ex)


def test_map_designs_process_pool(grid):
    want = [(d.chain1.l, d.chain2.l) for d in grid]
    with ProcessPoolExecutor(2) as ex:
        assert map_designs(rods, grid, ex) == want
        assert map_designs(chunk_sizes, grid, ex, chunk_size=30) == [30] * 90 + [10] * 10


class MapOnly:
    """An executor with only .map (and no worker count): the default chunk is 64 designs."""

    def map(self, fn, iterable):
        return map(fn, iterable)


def test_map_designs_map_only_executor_and_checks(grid):
    assert map_designs(chunk_sizes, grid, MapOnly()) == [64] * 64 + [36] * 36
    assert default_chunk_size(100, MapOnly()) == 64
    assert default_chunk_size(100, None) == 100
    with pytest.raises(TypeError, match="executor"):
        map_designs(rods, grid, object())
    with pytest.raises(ValueError, match="2 results for chunk 0 of 3"):
        map_designs(lambda c: [1, 2], grid[:3])
    for bad, err in [(0, ValueError), (-1, ValueError), (2.0, TypeError), (True, TypeError), ("4", TypeError)]:
        with pytest.raises(err, match="chunk_size"):
            map_designs(rods, grid, chunk_size=bad)
    with pytest.raises(TypeError, match="callable"):
        map_designs(None, grid)
    with pytest.raises(TypeError, match="sequence"):
        map_designs(rods, 5)


# --- evaluate_sweep --------------------------------------------------------------------------------------


def test_evaluate_sweep_matches_local(grid):
    local = summary(lr.evaluate_workspaces(grid))
    assert summary(evaluate_sweep(grid)) == local
    assert summary(evaluate_sweep(grid, chunk_size=9)) == local
    kw = dict(range_deg=15.0, step_deg=1.0, joint_limit_deg=32.0)
    with ThreadPoolExecutor(2) as ex:
        assert summary(evaluate_sweep(grid, ex, **kw)) == summary(lr.evaluate_workspaces(grid, **kw))
    # Designs (the paper's grid) and linkages mixed.
    mixed = [lr.Design.preset("paper-2"), *grid[:5], lr.Design(55, 5, 60)]
    assert summary(evaluate_sweep(mixed, chunk_size=2)) == summary(lr.evaluate_workspaces(mixed))


def test_evaluate_sweep_gives_each_design_its_own_grid_in_every_chunk(base):
    # Designs with different grids: as evaluate_workspaces, each is measured on its own file's grid, the
    # same one whatever chunk it lands in, and the same as evaluating it alone.
    designs = design_grid(base, {"workspace.step_deg": [1.0, 0.5], "chain[1].rod": [176, 178]})
    local = summary(lr.evaluate_workspaces(designs))
    assert local == [summary([lr.evaluate_workspace(d, maps=False)])[0] for d in designs]
    assert summary(evaluate_sweep(designs, chunk_size=1)) == local
    assert summary(evaluate_sweep(designs, chunk_size=3)) == local
    assert [w.step_deg for w in evaluate_sweep(designs, chunk_size=1)] == [1.0, 1.0, 0.5, 0.5]


def test_evaluate_sweep_process_pool_spawn(grid):
    # spawn: the workers import linkage_rs afresh and unpickle designs and results.
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=ctx, initializer=lr.set_num_threads, initargs=(1,)) as ex:
        assert summary(evaluate_sweep(grid, ex)) == summary(lr.evaluate_workspaces(grid))


def test_evaluate_sweep_argument_errors(grid):
    with pytest.raises(TypeError, match=r"designs\[1\] must be a linkage_rs.Design or linkage_rs.Linkage"):
        evaluate_sweep([grid[0], "paper-2"])
    with pytest.raises(TypeError, match="unexpected keyword argument.*'step'"):
        evaluate_sweep(grid, step=1.0)
    with pytest.raises(ValueError, match="chunk_size"):
        evaluate_sweep(grid, chunk_size=0)
    with pytest.raises(TypeError, match="designs must be a sequence"):
        evaluate_sweep(grid[0])
    assert evaluate_sweep([]) == []
    with pytest.raises(lr.LinkageError):  # from the worker, with its own type
        with ThreadPoolExecutor(2) as ex:
            evaluate_sweep(grid, ex, step_deg=-1.0)


class TimedExecutor:
    """An Executor-like wrapper whose futures give up after ``timeout`` seconds (no hang in CI)."""

    def __init__(self, executor, timeout, workers):
        self.executor, self.timeout, self._max_workers = executor, timeout, workers

    def submit(self, fn, *args):
        future = self.executor.submit(fn, *args)
        timeout = self.timeout

        class Timed:
            def result(self):
                return future.result(timeout=timeout)

            def cancel(self):
                return future.cancel()

        return Timed()


def test_evaluate_sweep_dask_local_cluster(grid):
    distributed = pytest.importorskip("distributed")
    local = summary(lr.evaluate_workspaces(grid))
    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
        env={"RAYON_NUM_THREADS": "1"},
        timeout=20,
    )
    try:
        with distributed.Client(cluster, timeout=20) as client:
            executor = client.get_executor()
            assert default_chunk_size(100, executor) == 13  # 2 workers, 4 chunks each
            assert summary(evaluate_sweep(grid, TimedExecutor(executor, 20, 2))) == local
            assert summary(evaluate_sweep(grid, executor, chunk_size=40)) == local
            assert summary(evaluate_sweep(grid, client)) == local  # the Client itself is Executor-like
            assert client.run(lr.get_num_threads) == {w: 1 for w in client.scheduler_info()["workers"]}
    finally:
        cluster.close(timeout=10)
