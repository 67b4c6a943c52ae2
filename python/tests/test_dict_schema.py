"""One schema for dicts: `to_dict()` of the results is the JSON the `linkage` CLI prints (built by the
`linkage_cli` fixture), plus or minus its input echo."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import linkage_rs as lr
import pytest

ROOT = Path(__file__).resolve().parents[2]
QUICK = dict(starts=1, max_evaluations=40)


EVALUATION_KEYS = {"design", "w", "eta", "n_valid", "n_total", "feasible", "w_violation", "cover_violation",
                   "cover_valid"}


def test_optimum_dict_is_the_serde_paper_optimum(linkage_cli):
    o = lr.optimize(0.25, **QUICK)
    d = o.to_dict()
    assert set(d) == {"best", "closest", "evaluations", "starts", "interrupted"} and d["interrupted"] is False
    assert set(d["best"]) == EVALUATION_KEYS and d["closest"] is None
    # The CLI prints the same dict plus its input echo, `settings`.
    r = subprocess.run([linkage_cli, "optimize", "--w-min", "0.25", "--json"], capture_output=True, text=True,
                       timeout=120)
    cli = json.loads(r.stdout)
    assert set(cli) - {"settings"} == set(d) and set(cli["best"]) == EVALUATION_KEYS
    assert cli["best"]["eta"] == lr.optimize(0.25).eta
    assert set(d["best"]["design"]) == {"a", "b", "c", "l2"}
    assert d["best"]["design"] == o.design.to_dict() and d["best"]["eta"] == o.eta and d["evaluations"] == o.evaluations
    assert all(set(s) == {"start", "end", "score", "best_feasible_eta", "evaluations", "rounds", "stop"} for s in d["starts"])
    assert json.loads(json.dumps(d)) == d  # plain JSON values only
    infeasible = lr.optimize(0.99, **QUICK).to_dict()
    assert infeasible["best"] is None and set(infeasible["closest"]) == EVALUATION_KEYS


def test_pareto_dict_rows_hold_optimum_dicts():
    front = lr.pareto([0.3, 0.2], **QUICK)
    d = front.to_dict()
    assert set(d) == {"rows", "interrupted"} and d["interrupted"] is False
    assert d["rows"] == [{"w_min": r.w_min, "optimum": r.to_dict()} for r in front.rows]
    assert [r["w_min"] for r in d["rows"]] == [0.2, 0.3] and json.loads(json.dumps(d)) == d


def keys_and_nesting(x):
    if isinstance(x, dict):
        return {k: keys_and_nesting(v) for k, v in x.items()}
    if isinstance(x, list):
        return [keys_and_nesting(v) for v in x]
    return type(x).__name__ if x is not None else "null"


@pytest.mark.parametrize(
    "cli, kwargs",
    [
        ([], {}),
        (["--joint-limit", "none"], dict(joint_limit_deg="none")),
        (["--range", "30", "--step", "1", "--joint-limit", "25"], dict(range_deg=30, step_deg=1.0, joint_limit_deg=25)),
        (["--q1-range=-10:20", "--q2-range=-5:5", "--step", "0.5"], dict(q1_deg=(-10, 20), q2_deg=(-5, 5), step_deg=0.5)),
    ],
)
def test_workspace_dict_is_the_cli_workspace_json(cli, kwargs, linkage_cli):
    r = subprocess.run([linkage_cli, "workspace", "--a", "60", "--c", "3", "--l2", "62", *cli, "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    expected = json.loads(r.stdout)
    got = lr.evaluate_workspace(lr.Design(60, 3, 62), maps=False, **kwargs).to_dict()
    assert got == expected
    assert lr.evaluate_workspace(lr.Design(60, 3, 62), **kwargs).to_dict() == expected  # maps stay out


def test_workspace_dict_of_a_design_file_has_the_cli_keys(linkage_cli):
    path = ROOT / "designs" / "humanoid-example.toml"
    r = subprocess.run([linkage_cli, "workspace", "--linkage", str(path), "--json"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    expected = json.loads(r.stdout)
    got = lr.evaluate_workspace(lr.Linkage.from_file(path), maps=False).to_dict()
    assert set(got) == set(expected) and keys_and_nesting(got["settings"]) == keys_and_nesting(expected["settings"])
    assert {k: v for k, v in got.items() if k != "design"} == {k: v for k, v in expected.items() if k != "design"}
    assert lr.Linkage.from_dict(got["design"]) == lr.Linkage.from_dict(expected["design"])


def test_workspace_dict_maps_are_an_extra_key():
    ws = lr.evaluate_workspace(lr.Design(60, 3, 62), range_deg=5, step_deg=1.0)
    d = ws.to_dict(maps=True)
    assert {k: v for k, v in d.items() if k != "maps"} == ws.to_dict()
    assert d["maps"]["lambda"] is ws.lambda_ and d["maps"]["phi1"].shape == (11,)
    assert lr.evaluate_workspace(lr.Design(60, 3, 62), maps=False).to_dict(maps=True)["maps"]["real"] is None
