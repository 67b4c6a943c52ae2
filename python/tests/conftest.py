"""Shared fixtures: seeded random paper designs and poses (deterministic across runs), and the `linkage` CLI
of this tree."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))

import linkage_rs as lr  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def build_linkage_cli() -> str:
    """The path of the `linkage` CLI built from this tree by `cargo build --release` (a no-op when it is up
    to date; honours CARGO_TARGET_DIR): a test that needs the CLI runs it, never skips for want of it, and
    never runs a build older than the sources."""
    r = subprocess.run(
        ["cargo", "build", "--release", "--bin", "linkage", "--message-format=json"],
        cwd=ROOT, capture_output=True, text=True, timeout=3600,
    )
    assert r.returncode == 0, f"cargo build --release --bin linkage failed:\n{r.stderr[-4000:]}"
    for line in r.stdout.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg["target"]["name"] == "linkage" and msg.get("executable"):
            return msg["executable"]
    raise AssertionError("cargo built no linkage executable")


@pytest.fixture(scope="session")
def linkage_cli() -> str:
    """The `linkage` CLI: $LINKAGE_BIN if set (it must exist), else built from this tree now."""
    given = os.environ.get("LINKAGE_BIN")
    if given:
        assert Path(given).is_file() and os.access(given, os.X_OK), f"LINKAGE_BIN={given} is not an executable"
        return given
    return build_linkage_cli()


def random_designs(seed: int, n: int):
    """Seeded paper designs ``(a, b, c, l2)`` spanning the paper's ranges (and some B other than 68.4)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        a, c, l2 = rng.uniform(40, 75), rng.uniform(0, 15), rng.uniform(28, 80)
        b = 68.4 if len(out) % 2 == 0 else rng.uniform(45, 90)
        out.append((a, b, c, l2))
    return out


@pytest.fixture(params=random_designs(2026, 6), ids=lambda d: "a{:.1f}_b{:.1f}_c{:.1f}_l{:.1f}".format(*d))
def design_params(request):
    return request.param


@pytest.fixture
def design(design_params):
    a, b, c, l2 = design_params
    return lr.Design(a, c, l2, b=b)


@pytest.fixture
def poses():
    """Poses inside and beyond the workspace, radians (many rows unreachable at the edges)."""
    rng = np.random.default_rng(7)
    return rng.uniform(-0.9, 0.9, size=(4000, 2))
