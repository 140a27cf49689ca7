"""``taopdp verify`` takes a result file as written: no rounding of ids, no skipped checks."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from taopdp.cli import app
from taopdp.formulations import get_formulation
from taopdp.instance import load_instance
from taopdp.plan import Plan

ROOT = Path(__file__).resolve().parents[1]
SIOUX = str(ROOT / "instances" / "sioux.json")
#: the taop-dp optimum of instances/sioux.json (docs/formulations.md)
PLAN = {"uav1": [4, 5, 9, 10, 16, 17, 19, 20, 22], "uav2": [22, 21, 24, 23, 14, 15, 10, 11, 4]}
runner = CliRunner()


def result_file(tmp_path, **changes) -> str:
    inst = load_instance(SIOUX)
    doc = {"formulation": "taop-dp", "plan": PLAN,
           "objective": get_formulation("taop-dp").evaluate(inst, Plan.from_dict(PLAN))}
    doc.update(changes)
    path = tmp_path / "result.json"
    path.write_text(json.dumps(doc))
    return str(path)


def verify(*args):
    """Run ``taopdp verify`` the way the console script does (errors: one line, exit 2)."""
    import sys

    from taopdp.cli import main
    old = sys.argv
    sys.argv = ["taopdp", "verify", *args]
    try:
        main()
    except SystemExit as exc:
        return exc.code
    finally:
        sys.argv = old
    return 0


def test_the_optimum_verifies(tmp_path):
    res = runner.invoke(app, ["verify", SIOUX, result_file(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "OK" in res.output and "19.822474" in res.output


@pytest.mark.parametrize("bad", [22.9, 22.0, "22", True, None])
def test_non_integer_vertex_ids_are_refused(tmp_path, capsys, bad):
    plan = {"uav1": [*PLAN["uav1"][:-1], bad], "uav2": PLAN["uav2"]}
    assert verify(SIOUX, result_file(tmp_path, plan=plan)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "plan: UAV 'uav1': vertex 8 is" in err and "not an integer" in err


@pytest.mark.parametrize("bad", ["19.8", [19.8], True])
def test_a_non_numeric_claimed_objective_is_refused(tmp_path, capsys, bad):
    assert verify(SIOUX, result_file(tmp_path, objective=bad)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "objective: must be a finite number" in err


def test_a_wrong_claimed_objective_fails(tmp_path):
    res = runner.invoke(app, ["verify", SIOUX, result_file(tmp_path, objective=19.9)])
    assert res.exit_code == 1 and "differs from recomputed" in res.output


def test_verifying_against_another_formulation_says_so(tmp_path):
    res = runner.invoke(app, ["verify", SIOUX, result_file(tmp_path, objective=None), "--formulation", "taop"])
    assert res.exit_code == 0, res.output
    assert "solved as 'taop-dp'; verified against 'taop'" in res.output
    assert "claims no objective" in res.output


@pytest.mark.parametrize("beta", ["5", "-1", "0"])
def test_beta_out_of_range_is_one_line(tmp_path, capsys, beta):
    assert verify(SIOUX, result_file(tmp_path), "--formulation", "otop-rv", "--beta", beta) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "beta must be in (0, 1]" in err
