"""``python -m linkage_rs``: the ``linkage`` command line itself, run through the extension (one parser)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import linkage_rs as lr

ROOT = Path(__file__).resolve().parents[2]
HUMANOID = str(ROOT / "designs" / "humanoid-example.toml")
GAIT = str(ROOT / "data" / "gait" / "angles_moments_falisse2019_subject1_gait15.csv")


def run(*args):
    return subprocess.run([sys.executable, "-m", "linkage_rs", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    "args",
    [
        ("workspace", "--a", "60", "--c", "3", "--l2", "62"),
        ("workspace", "--design", "paper-3", "--json"),
        ("workspace", "--linkage", HUMANOID, "--json"),
        ("ik", "--linkage", HUMANOID, "--phi1", "10", "--phi2", "-5"),
        ("fk", "--design", "paper-2", "--alpha1", "5", "--alpha2", "-3", "--method", "exact", "--json"),
        ("design", "--design", "paper-2"),
        ("torque", "--design", "paper-3", "--gait", GAIT, "--mass", "30", "--joint-limit", "40", "--json"),
        # Errors: the same messages and codes (2 a bad argument, 1 a model's "no").
        ("workspace", "--a", "-1", "--c", "3", "--l2", "62"),
        ("workspace", "--a", "x", "--c", "3", "--l2", "62"),
        ("workspace", "--design", "paper-2", "--a", "60"),
        ("workspace", "--design", "paper-2", "--step", "1e8"),
        ("ik", "--design", "paper-1", "--phi1", "80", "--phi2", "0"),
        ("workspace", "--linkage", "no-such-file.toml"),
        ("no-such-command",),
    ],
)
def test_python_m_is_the_linkage_binary(args, linkage_cli):
    """Byte for byte the binary's stdout and exit code, and its stderr but for the program name."""
    py = run(*args)
    rust = subprocess.run([linkage_cli, *args], capture_output=True, text=True, timeout=120)
    assert (py.returncode, py.stdout) == (rust.returncode, rust.stdout), py.stderr
    assert py.stderr.replace("python -m linkage_rs", "linkage") == rust.stderr


def test_exit_codes_and_messages():
    ok = run("workspace", "--design", "paper-3", "--json")
    assert ok.returncode == 0, ok.stderr
    out = json.loads(ok.stdout)
    ws = lr.evaluate_workspace(lr.Design.preset("paper-3"))
    assert out["w"] == ws.w and out["eta"] == ws.eta and out["n_total"] == 10201
    bad = run("workspace", "--a", "-1", "--c", "3", "--l2", "62")
    assert bad.returncode == 2 and "--a" in bad.stderr and "-1" in bad.stderr
    unreachable = run("ik", "--design", "paper-1", "--phi1", "80", "--phi2", "0")
    assert unreachable.returncode == 1 and unreachable.stderr.startswith("error:")
    usage = run("--help")
    assert usage.returncode == 0 and "Usage: python -m linkage_rs" in usage.stdout
    assert all(c in usage.stdout for c in ("workspace", "torque", "gait", "optimize", "export", "import"))


def test_main_returns_the_code_in_process(capfd):
    from linkage_rs.__main__ import main

    assert main(["workspace", "--design", "paper-2", "--range", "5", "--step", "1", "--json"]) == 0
    assert json.loads(capfd.readouterr().out)["n_total"] == 121
    assert main(["workspace", "--step", "0"]) == 2
    assert "--step" in capfd.readouterr().err


def test_the_linkage_cli_fixture_is_the_binary_of_this_tree(linkage_cli):
    """The CLI the tests compare with is built from these sources (cargo's own path), not skipped when
    missing: it runs and knows the subcommands of src/commands."""
    from conftest import build_linkage_cli

    assert build_linkage_cli() == linkage_cli or "LINKAGE_BIN" in __import__("os").environ
    r = subprocess.run([linkage_cli, "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert all(c in r.stdout for c in ("workspace", "torque", "gait", "optimize", "export"))
