"""``python -m linkage_rs workspace``: output, JSON, exit codes."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import linkage_rs as lr


def run(*args):
    return subprocess.run([sys.executable, "-m", "linkage_rs", *args], capture_output=True, text=True, timeout=60)


def test_workspace_text():
    r = run("workspace", "--a", "60", "--c", "3", "--l2", "62")
    assert r.returncode == 0, r.stderr
    ws = lr.evaluate_workspace(lr.Design(60, 3, 62))
    lines = r.stdout.splitlines()
    assert lines[0] == "design    A = 60 mm, B = 68.4 mm, C = 3 mm, L2 = 62 mm"
    assert f"W         {ws.w:.4f}" in lines
    assert any(line.startswith(f"eta       {ws.eta:.4f}") for line in lines)
    assert f"valid     {ws.n_valid} of 10201 poses" in r.stdout


def test_workspace_json_and_preset():
    r = run("workspace", "--design", "paper-3", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    ws = lr.evaluate_workspace(lr.Design.preset("paper-3"))
    assert out["w"] == ws.w and out["eta"] == ws.eta and out["n_total"] == 10201
    assert out["design"] == {"a": 60.0, "b": 68.4, "c": 11.2, "l2": 70.0}


@pytest.mark.parametrize(
    "args, code, text",
    [
        (("workspace", "--a", "-1", "--c", "3", "--l2", "62"), 2, "--a"),
        (("workspace", "--a", "60", "--c", "3"), 2, "--l2"),
        (("workspace", "--a", "x", "--c", "3", "--l2", "62"), 2, "not a number"),
        (("workspace", "--design", "paper-2", "--a", "60"), 2, "--design"),
        (("workspace", "--design", "paper-2", "--step", "1e8"), 1, "larger than the span"),
    ],
)
def test_errors(args, code, text):
    r = run(*args)
    assert r.returncode == code
    assert text in r.stderr


def test_the_linkage_cli_fixture_is_the_binary_of_this_tree(linkage_cli):
    """The CLI the tests compare with is built from these sources (cargo's own path), not skipped when
    missing: it runs and knows the subcommands of src/commands."""
    from conftest import build_linkage_cli

    assert build_linkage_cli() == linkage_cli or "LINKAGE_BIN" in __import__("os").environ
    r = subprocess.run([linkage_cli, "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert all(c in r.stdout for c in ("workspace", "torque", "gait", "optimize", "export"))
