"""The C API's reference values (crates/linkage-capi/tests/reference.txt, checked by the Rust, C and C++
tests) from Python: the same servo angles and J in the firmware convention."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import linkage_rs as lr

ROOT = Path(__file__).resolve().parents[2]


def test_python_gives_the_c_api_reference_values():
    rows = [
        line.split()
        for line in (ROOT / "crates/linkage-capi/tests/reference.txt").read_text().splitlines()
        if line.strip() and not line.startswith("#")
    ]
    assert len(rows) == 5
    for name, *values in rows:
        v = np.array([float(x) for x in values])
        linkage = lr.Linkage.from_file(ROOT / "designs" / name)
        q = v[None, :2]
        alpha, ok = lr.ik(linkage, q)
        assert ok[0]
        np.testing.assert_allclose(alpha[0], v[2:4], rtol=0, atol=1e-13)
        np.testing.assert_allclose(lr.jacobian(linkage, q)[0].ravel(), v[4:8], rtol=0, atol=1e-13)
        phi, ok = lr.fk(linkage, alpha, start=q + 0.02)
        assert ok[0]
        np.testing.assert_allclose(phi[0], v[:2], rtol=0, atol=1e-12)
