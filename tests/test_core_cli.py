"""The core commands end to end: solve → verify, listings, schema, import-tntp."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from taopdp.cli import app

ROOT = Path(__file__).resolve().parents[1]
SIOUX = str(ROOT / "instances" / "sioux.json")
runner = CliRunner()


def test_solve_writes_a_result_that_verify_accepts_and_a_tampered_one_it_rejects(tmp_path):
    out = tmp_path / "r.json"
    res = runner.invoke(app, ["solve", SIOUX, "-b", "enum", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "verifier: plan OK" in res.output and "optimal" in res.output
    data = json.loads(out.read_text())
    assert data["status"] == "optimal" and set(data["plan"]) == {"uav1", "uav2"}
    assert runner.invoke(app, ["verify", SIOUX, str(out)]).exit_code == 0
    data["plan"]["uav2"] = data["plan"]["uav1"]            # wrong start/end, pairs used twice
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    res = runner.invoke(app, ["verify", SIOUX, str(bad)])
    assert res.exit_code == 1 and "violation" in res.output


def test_export_model_writes_lp_and_mps(tmp_path):
    for suffix in (".lp", ".mps"):
        path = tmp_path / f"p1{suffix}"
        res = runner.invoke(app, ["solve", SIOUX, "-f", "taop", "-b", "highs", "--model-variant", "strengthened",
                                  "--export-model", str(path)])
        assert res.exit_code == 0, res.output
        assert path.stat().st_size > 1000


def test_listings_and_schema():
    res = runner.invoke(app, ["formulations"])
    assert res.exit_code == 0 and all(f in res.output for f in ("taop-dp", "taop", "otop-rv", "top"))
    res = runner.invoke(app, ["backends"])
    assert res.exit_code == 0 and all(b in res.output for b in ("highs", "cpsat", "enum", "greedy"))
    res = runner.invoke(app, ["schema"])
    assert res.exit_code == 0 and json.loads(res.output)["$schema"].startswith("https://json-schema.org/")


def test_import_tntp_reproduces_the_shipped_chicago_instance(tmp_path):
    out = tmp_path / "c.json"
    res = runner.invoke(app, ["import-tntp", str(ROOT / "data" / "tntp" / "Chicago-Sketch"), "--reach", "0.5",
                              "--name", "chicago-sketch", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert out.read_text() == (ROOT / "instances" / "chicago-sketch.json").read_text()
