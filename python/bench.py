"""Speed of linkage_rs against vectorised numpy implementations of the same model, in one process.

    .venv/bin/python python/bench.py            # table
    .venv/bin/python python/bench.py --check    # also exit 1 if a median ratio misses its target

- Batch IK of 10^6 poses: ``linkage_rs.ik`` vs the paper's eqs. (7)-(10) in numpy (target >= 20x).
- A design sweep, ``linkage_rs.evaluate_workspaces`` over 1,000 designs (the R3 sequence of
  ``benches/kinematics.rs``'s ``workspace/designs_1000_*``, the same designs): the time is printed beside
  the Rust bench's, which it should be within 1.1x of (run both with the same ``RAYON_NUM_THREADS``).
- Workspace on the paper's grid (101 x 101), target >= 100x: ``linkage_rs.evaluate_workspace(maps=False)``
  vs the numpy ``workspace`` of ``tests/numpy_reference.py`` (W, eta and the valid map), and the default
  call, with its six maps, vs the numpy ``workspace_maps`` (the same six maps).

Each time is the best of several calls (the machine is shared; the minimum is the least disturbed), numpy's
and linkage_rs's calls taken in turns so that both minima come from the same stretch of time; the whole
comparison is repeated in rounds: a ratio is taken within a round, and the table shows the smallest, median
and largest ratio over the rounds.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "tests"))

import linkage_rs as lr  # noqa: E402
from numpy_reference import paper_ik, workspace, workspace_maps  # noqa: E402

A, B, C, L2 = 60.0, 68.4, 3.0, 62.0  # Table 1, solution 2


def sweep_designs(n: int) -> list:
    """The R3 low-discrepancy designs of ``benches/kinematics.rs`` (the same formula, the same numbers)."""
    g = 1.324717957244746
    return [
        lr.Design(40.0 + 20.0 * ((0.5 + i / g) % 1.0), 20.0 * ((0.5 + i / (g * g)) % 1.0), 30.0 + 40.0 * ((0.5 + i / (g * g * g)) % 1.0))
        for i in range(n)
    ]


def best_time(f, min_time: float) -> float:
    """Smallest wall time of ``f`` over at least three calls and ``min_time`` seconds."""
    times: list[float] = []
    while len(times) < 3 or sum(times) < min_time:
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def best_pair(f_np, f_rs, min_time: float) -> tuple[float, float]:
    """Smallest wall time of each of ``f_np`` and ``f_rs``, called in turns for at least ``min_time`` seconds.

    The machine is shared and its speed drifts within seconds, so the two are interleaved: after each call
    of ``f_np``, ``f_rs`` is called for about as long, and both minima come from the same stretch of time.
    Each gets about the same wall time, so the faster one is timed more often (for the workspace about a
    hundred times as often), which lets its minimum sit slightly nearer its floor.
    """
    t_np, t_rs = [], []
    spent = 0.0
    while len(t_np) < 3 or spent < min_time:
        t = time.perf_counter()
        f_np()
        dt = time.perf_counter() - t
        t_np.append(dt)
        spent_rs = 0.0
        while spent_rs < dt or len(t_rs) < 3 * len(t_np):
            t = time.perf_counter()
            f_rs()
            d = time.perf_counter() - t
            t_rs.append(d)
            spent_rs += d
        spent += dt + spent_rs
    return min(t_np), min(t_rs)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true", help="exit 1 if a target ratio is missed")
    parser.add_argument("--poses", type=int, default=1_000_000)
    parser.add_argument("--rounds", type=int, default=7, help="repeat the comparison; the median ratio counts")
    args = parser.parse_args()

    design = lr.Design(A, C, L2, b=B)
    phi = np.random.default_rng(0).uniform(np.radians(-25), np.radians(25), size=(args.poses, 2))

    # Same numbers first: the comparison is only fair if both compute the same thing.
    alpha_rs, ok = lr.ik(design, phi)
    alpha_np = paper_ik(A, B, C, L2, phi)
    assert np.array_equal(ok, ~np.isnan(alpha_np).any(axis=1))
    assert np.nanmax(np.abs(alpha_rs - alpha_np)) < 1e-10
    ws_rs = lr.evaluate_workspace(design)
    w_np, eta_np, valid_np = workspace(A, B, C, L2)
    assert ws_rs.w == w_np and abs(ws_rs.eta - eta_np) < 1e-9 * eta_np and np.array_equal(ws_rs.valid, valid_np)
    maps_np = workspace_maps(A, B, C, L2)
    for name in ("lambda", "max_joint_angle", "det_jx", "det_jq"):
        assert np.allclose(ws_rs.to_dict(maps=True)["maps"][name], maps_np[name], rtol=1e-9, atol=1e-7, equal_nan=True), name

    tasks = [
        (f"ik, {args.poses:.0e} poses", lambda: paper_ik(A, B, C, L2, phi), lambda: lr.ik(design, phi), 20),
        ("workspace 101x101, summary", lambda: workspace(A, B, C, L2), lambda: lr.evaluate_workspace(design, maps=False), 100),
        ("workspace 101x101, 6 maps", lambda: workspace_maps(A, B, C, L2), lambda: lr.evaluate_workspace(design), 100),
    ]
    # The machine's speed drifts (shared VM), so each round times numpy and linkage_rs in turns and the
    # ratio is taken within the round; the rounds show how much it moves.
    results = {name: [] for name, *_ in tasks}
    for _ in range(args.rounds):
        for name, f_np, f_rs, _target in tasks:
            results[name].append(best_pair(f_np, f_rs, 0.4))

    threads = os.environ.get("RAYON_NUM_THREADS", str(os.cpu_count()))
    print(f"linkage_rs {lr.__version__}, numpy {np.__version__}, {threads} threads; "
          f"{args.rounds} rounds, best of several calls in each")
    print(f"{'task':<30} {'numpy':>10} {'linkage_rs':>12} {'speed-up min / median / max':>29} {'target':>7}")
    missed = False
    for name, *_rest, target in tasks:
        runs = results[name]
        ratios = sorted(t_np / t_rs for t_np, t_rs in runs)
        median = ratios[len(ratios) // 2]
        t_np, t_rs = min(r[0] for r in runs), min(r[1] for r in runs)
        mark = "" if median >= target else "  (missed)"
        missed |= median < target
        spread = f"{ratios[0]:.1f} / {median:.1f} / {ratios[-1]:.1f}x"
        print(f"{name:<30} {t_np * 1e3:>7.3f} ms {t_rs * 1e3:>9.3f} ms {spread:>29} {target:>6}x{mark}")
    t_ik = min(r[1] for r in results[tasks[0][0]])
    t_ik_np = min(r[0] for r in results[tasks[0][0]])
    print(f"per pose (best): numpy {t_ik_np / args.poses * 1e9:.1f} ns, linkage_rs {t_ik / args.poses * 1e9:.1f} ns")
    designs = sweep_designs(1000)
    sweep = best_time(lambda: lr.evaluate_workspaces(designs), 2.0)
    one = best_time(lambda: lr.evaluate_workspace(design, maps=False), 0.5)
    print(f"evaluate_workspaces, 1000 designs: {sweep * 1e3:.1f} ms on {lr.get_num_threads()} threads "
          f"(compare: cargo bench --bench kinematics -- designs_1000); one design alone {one * 1e6:.1f} us")
    return 1 if (args.check and missed) else 0


if __name__ == "__main__":
    sys.exit(main())
