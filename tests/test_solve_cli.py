"""``taopdp solve``: exit codes say what happened; result files say how to reproduce them."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from taopdp.cli import EXIT_NO_PLAN, app
from taopdp.instance import load_instance

runner = CliRunner()


@pytest.mark.parametrize("backend", ["cpsat", "enum", "greedy", "highs"])
def test_no_plan_exits_3(sioux_doc, write_json, backend):
    for u in sioux_doc["uavs"]:
        u["budget"] = 10.0                       # 4 -> 22 takes minutes at 1000 m/min
    res = runner.invoke(app, ["solve", str(write_json(sioux_doc)), "-b", backend])
    assert res.exit_code == EXIT_NO_PLAN, res.output
    assert "no_solution" in res.output


def test_result_file_records_provenance(tmp_path, sioux_doc, write_json):
    path = write_json(sioux_doc)
    out = tmp_path / "r.json"
    res = runner.invoke(app, ["solve", str(path), "-b", "cpsat", "-f", "otop-rv", "--beta", "0.7",
                              "--time-limit", "60", "--seed", "3", "-o", str(out)])
    assert res.exit_code == 0, res.output
    prov = json.loads(out.read_text())["provenance"]
    assert prov["instance_hash"] == load_instance(path).content_hash
    assert prov["formulation"] == {"name": "otop-rv", "parameters": {"beta": 0.7},
                                   "declaration": prov["formulation"]["declaration"]}
    assert "beta = 0.7" in prov["formulation"]["declaration"]
    assert prov["backend"]["name"] == "cpsat"
    assert prov["backend"]["options"]["time_limit"] == 60 and prov["backend"]["options"]["seed"] == 3
    assert prov["versions"]["solver"] and prov["versions"]["taopdp"]


def test_content_hash_changes_with_the_content(sioux_doc, write_json):
    a = load_instance(write_json(sioux_doc, "a.json")).content_hash
    sioux_doc["decay"] = 1800.0
    b = load_instance(write_json(sioux_doc, "b.json")).content_hash
    sioux_doc["decay"] = 900.0
    c = load_instance(write_json(sioux_doc, "c.json")).content_hash
    assert a != b and a == c
