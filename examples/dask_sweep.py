"""Sweep the humanoid example's rod lengths and a crank tip on a dask cluster, and pick the best designs.

    pip install "dask[distributed]"
    python examples/dask_sweep.py [--w-min 0.75] [--top 5]

A 5 x 5 x 4 grid (100 designs) over both rods and the second crank tip's forward coordinate, evaluated on
a local cluster of 2 worker processes through ``client.get_executor()``; a real cluster works the same
with ``Client("tcp://scheduler:8786")``. Prints the designs of lowest eta (mean torque ratio) among those
with W (valid share of the grid) at least ``--w-min``, and the time against the local call. At this size
the local call wins: a workspace costs well under a millisecond, so the cluster pays off only for many
more designs, finer grids or more machines.
"""

from __future__ import annotations

import argparse
import logging
import os
import time

import linkage_rs as lr
from linkage_rs.sweep import design_grid, evaluate_sweep

HERE = os.path.dirname(os.path.abspath(__file__))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--linkage", default=os.path.join(HERE, "..", "designs", "humanoid-example.toml"))
    parser.add_argument("--w-min", type=float, default=0.75, help="least share of valid poses (default 0.75)")
    parser.add_argument("--top", type=int, default=5)
    args = parser.parse_args()

    from dask.distributed import Client, LocalCluster

    base = lr.Linkage.from_file(args.linkage)
    params = {
        "chain[1].rod": [174, 176, 178, 180, 182],
        "chain[2].rod": [129, 131, 133, 135, 137],
        "chain[2].crank_tip[0]": [-54, -52, -50, -48],
    }
    designs = design_grid(base, params)  # first key varies slowest

    t = time.perf_counter()
    local = lr.evaluate_workspaces(designs)
    t_local = time.perf_counter() - t

    # One rayon thread per worker process: the two processes share the cores instead of each using all.
    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
        env={"RAYON_NUM_THREADS": "1"},
    ) as cluster, Client(cluster) as client:
        executor = client.get_executor()
        t = time.perf_counter()
        remote = evaluate_sweep(designs, executor)  # first call: the workers import linkage_rs
        t_first = time.perf_counter() - t
        t = time.perf_counter()
        remote = evaluate_sweep(designs, executor)
        t_remote = time.perf_counter() - t

    same = [(w.w, w.eta, w.n_valid) for w in remote] == [(w.w, w.eta, w.n_valid) for w in local]
    print(f"{len(designs)} designs on {base.name!r}, grid {remote[0].q1_deg} x {remote[0].q2_deg} step {remote[0].step_deg}")
    print(f"local evaluate_workspaces: {t_local * 1e3:.0f} ms; dask (2 workers): {t_remote * 1e3:.0f} ms "
          f"(first call {t_first * 1e3:.0f} ms); same results: {same}")

    keys = list(params)
    feasible = [(ws, d) for ws, d in zip(remote, designs) if ws.eta is not None and ws.w >= args.w_min]
    feasible.sort(key=lambda p: p[0].eta)
    print(f"{len(feasible)} designs with W >= {args.w_min}; best {min(args.top, len(feasible))} by eta:")
    print("  " + "  ".join(f"{k:>22}" for k in keys) + f"  {'W':>6}  {'eta':>6}")
    for ws, d in feasible[: args.top]:
        f = d.to_dict()
        values = [f["chain"][0]["rod"], f["chain"][1]["rod"], f["chain"][1]["crank_tip"][0]]
        print("  " + "  ".join(f"{v:>22g}" for v in values) + f"  {ws.w:6.3f}  {ws.eta:6.3f}")


if __name__ == "__main__":
    main()
