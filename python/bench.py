"""Speed of linkage_rs against vectorised numpy implementations of the same model, in one process.

    .venv/bin/python python/bench.py            # table
    .venv/bin/python python/bench.py --check    # also exit 1 if a target ratio is missed

- Batch IK of 10^6 poses: ``linkage_rs.ik`` vs the paper's eqs. (7)-(10) in numpy (target >= 20x).
- Workspace on the paper's grid (101 x 101): ``linkage_rs.evaluate_workspace`` vs the numpy workspace of
  ``tests/numpy_reference.py`` (target >= 100x). Both compute W and eta; the numpy one also returns its
  valid map, so it is compared against both the summary-only call and the call with all six maps.

Each figure is the best of several runs (the machine is shared; the minimum is the least disturbed).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "tests"))

import linkage_rs as lr  # noqa: E402
from numpy_reference import paper_ik, workspace  # noqa: E402

A, B, C, L2 = 60.0, 68.4, 3.0, 62.0  # Table 1, solution 2


def best(f, repeat: int, min_time: float = 0.0) -> float:
    """Smallest wall time of ``repeat`` calls (more calls until ``min_time`` seconds were spent)."""
    times = []
    spent = 0.0
    while len(times) < repeat or spent < min_time:
        t = time.perf_counter()
        f()
        dt = time.perf_counter() - t
        times.append(dt)
        spent += dt
    return min(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true", help="exit 1 if a target ratio is missed")
    parser.add_argument("--poses", type=int, default=1_000_000)
    args = parser.parse_args()

    design = lr.Design(A, C, L2, b=B)
    phi = np.random.default_rng(0).uniform(np.radians(-25), np.radians(25), size=(args.poses, 2))

    # Same numbers first: the comparison is only fair if both compute the same thing.
    alpha_rs, ok = lr.ik(design, phi)
    alpha_np = paper_ik(A, B, C, L2, phi)
    assert np.array_equal(ok, ~np.isnan(alpha_np).any(axis=1))
    assert np.nanmax(np.abs(alpha_rs - alpha_np)) < 1e-10
    ws_rs = lr.evaluate_workspace(design, maps=False)
    w_np, eta_np, _ = workspace(A, B, C, L2)
    assert abs(ws_rs.w - w_np) < 1e-3 and abs(ws_rs.eta - eta_np) < 1e-3 * eta_np

    t_ik_np = best(lambda: paper_ik(A, B, C, L2, phi), 5)
    t_ik_rs = best(lambda: lr.ik(design, phi), 10)
    t_ws_np = best(lambda: workspace(A, B, C, L2), 20, 1.0)
    t_ws_rs = best(lambda: lr.evaluate_workspace(design, maps=False), 50, 0.5)
    t_ws_rs_maps = best(lambda: lr.evaluate_workspace(design), 50, 0.5)

    rows = [
        (f"ik, {args.poses:.0e} poses", t_ik_np, t_ik_rs, 20),
        ("workspace 101x101, summary", t_ws_np, t_ws_rs, 100),
        ("workspace 101x101, + 6 maps", t_ws_np, t_ws_rs_maps, 100),
    ]
    threads = os.environ.get("RAYON_NUM_THREADS", str(os.cpu_count()))
    print(f"linkage_rs {lr.__version__}, numpy {np.__version__}, {threads} threads; best of several runs")
    print(f"{'task':<30} {'numpy':>12} {'linkage_rs':>12} {'speed-up':>9} {'target':>7}")
    missed = False
    for name, t_np, t_rs, target in rows:
        ratio = t_np / t_rs
        mark = "" if ratio >= target else "  (missed)"
        missed |= ratio < target
        print(f"{name:<30} {t_np * 1e3:>9.3f} ms {t_rs * 1e3:>9.3f} ms {ratio:>8.1f}x {target:>6}x{mark}")
    print(f"per pose: numpy {t_ik_np / args.poses * 1e9:.1f} ns, linkage_rs {t_ik_rs / args.poses * 1e9:.1f} ns")
    return 1 if (args.check and missed) else 0


if __name__ == "__main__":
    sys.exit(main())
