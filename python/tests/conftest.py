"""Shared fixtures: seeded random paper designs and poses (deterministic across runs)."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))

import linkage_rs as lr  # noqa: E402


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
