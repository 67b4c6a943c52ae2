"""Out of memory is a MemoryError, not an abort; a grid too large to count is refused with its size."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

import linkage_rs as lr


OOM_SCRIPT = textwrap.dedent(
    """
    import resource, sys
    import numpy as np
    import linkage_rs as lr

    d = lr.Design(60, 3, 62)
    case, n = sys.argv[1], int(sys.argv[2])
    small = np.zeros((10, 2))
    calls = {
        "ik": lambda x: lr.ik(d, x),
        "jacobian": lambda x: lr.jacobian(d, x),
        "joint_angles": lambda x: lr.joint_angles(d, x),
        "torque_ratio": lambda x: lr.torque_ratio(d, x),
        "closure_residuals": lambda x: lr.closure_residuals(d, x, x),
        "closure_jacobians": lambda x: lr.closure_jacobians(d, x, x),
        "fk": lambda x: lr.fk(d, x),
        "fk_modes": lambda x: lr.fk_modes(d, x),
    }
    grids = {
        # 7001 x 7001 points (49 M, under the 50 M map limit): 1.7 GB of maps.
        "evaluate_workspace": lambda: lr.evaluate_workspace(d, range_deg=25, step_deg=25 / 3500),
        # The same size of real map alone: 49 MB, against 16 MB of room (below).
        "real_region": lambda: lr.real_region(d, range_deg=90, step_deg=90 / 3500),
        # A grid too fine to count (the core refuses 1e7 intervals an axis).
        "overflow": lambda: lr.evaluate_workspace(d, range_deg=90, step_deg=1e-15, maps=False),
    }
    if case in calls:
        calls[case](small)  # the pool's threads exist before the limit
        x = np.zeros((n, 2))  # address space only: the pages are never touched
        run = lambda: calls[case](x)
    else:
        grids["evaluate_workspace"].__call__  # noqa
        lr.evaluate_workspace(d, range_deg=5, step_deg=1.0)
        run = grids[case]
    vm = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmSize:")) * 1024
    # Half a gigabyte more than now: every other output here needs more than a gigabyte.
    limit = vm + (16 if case == "real_region" else 512) * 2**20
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    try:
        run()
    except MemoryError as e:
        print("MemoryError:", e)
    except ValueError as e:
        print("ValueError:", e)
    else:
        print("no error")
        sys.exit(3)
    """
)

OOM_CASES = [
    ("ik", 100_000_000),  # 1.7 GB out
    ("jacobian", 64_000_000),  # 2 GB
    ("joint_angles", 64_000_000),
    ("torque_ratio", 200_000_000),  # 1.8 GB
    ("closure_residuals", 100_000_000),
    ("closure_jacobians", 40_000_000),
    ("fk", 64_000_000),
    ("fk_modes", 8_000_000),  # 2.1 GB
    ("evaluate_workspace", 0),
    ("real_region", 0),
    ("overflow", 0),
]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs RLIMIT_AS and /proc")
@pytest.mark.parametrize("case, n", OOM_CASES, ids=[c for c, _ in OOM_CASES])
def test_out_of_memory_is_a_python_error_not_an_abort(case, n):
    r = subprocess.run([sys.executable, "-c", OOM_SCRIPT, case, str(n)], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "RAYON_NUM_THREADS": "2"})
    assert r.returncode == 0, (r.returncode, r.stdout, r.stderr[-2000:])
    if case == "overflow":
        assert "ValueError:" in r.stdout and "intervals on one axis is too many" in r.stdout, r.stdout
    elif case == "evaluate_workspace":
        assert "MemoryError:" in r.stdout and "GB" in r.stdout, r.stdout
    elif case == "real_region":
        assert "MemoryError:" in r.stdout and "real-solution map" in r.stdout, r.stdout
    else:
        assert "MemoryError:" in r.stdout and "cannot allocate" in r.stdout, r.stdout


def test_a_workspace_state_whose_grid_overflows_is_refused():
    ws = lr.evaluate_workspace(lr.Design(60, 3, 62), maps=False)
    func, (state,) = ws.__reduce__()
    design, grid, summary, maps = state
    huge = (grid[0], grid[1], 2**40, grid[3], grid[4], 2**40, grid[6])
    with pytest.raises(ValueError, match=r"1099511627776 x 1099511627776 points is too large"):
        func((design, huge, summary, maps))
