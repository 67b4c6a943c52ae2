"""Workspace maps are read-only: neither they nor their base arrays can be made writeable, also after a
pickle or a deep copy."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

import linkage_rs as lr


def array_chain(a):
    """``a`` and every ndarray in its ``base`` chain."""
    out = []
    while isinstance(a, np.ndarray):
        out.append(a)
        a = a.base
    return out


def assert_cannot_be_made_writeable(ws):
    arrays = [ws.real, ws.valid, ws.lambda_, ws.max_joint_angle, ws.det_jx, ws.det_jq, ws.phi1, ws.phi2]
    assert all(a is not None for a in arrays)
    first = [a.copy() for a in arrays]
    for a in arrays:
        for x in array_chain(a):
            with pytest.raises(ValueError):
                x.setflags(write=True)
            with pytest.raises(ValueError):
                x.flags.writeable = True
            with pytest.raises(ValueError):
                x.reshape(-1)[0] = 1
        if isinstance(a.base, np.ndarray):
            with pytest.raises(ValueError):
                a.base.setflags(write=True)
    second = [ws.real, ws.valid, ws.lambda_, ws.max_joint_angle, ws.det_jx, ws.det_jq, ws.phi1, ws.phi2]
    for a, b in zip(first, second):
        np.testing.assert_array_equal(a, b)
        assert not b.flags.writeable


def test_workspace_maps_and_their_base_cannot_be_made_writeable():
    ws = lr.evaluate_workspace(lr.Design(60, 3, 62))
    assert isinstance(ws.lambda_.base, np.ndarray)  # a view of the float block, which is refused too
    assert_cannot_be_made_writeable(ws)
    assert_cannot_be_made_writeable(pickle.loads(pickle.dumps(ws)))
    assert_cannot_be_made_writeable(copy.deepcopy(ws))
