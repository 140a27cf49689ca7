"""``calibrate`` / ``run`` commands (registered on a fresh typer app) and the figures."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from taopdp.errors import TaopdpError
from taopdp.monitoring.cli import register

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def app():
    a = typer.Typer()
    register(a)
    return a


def test_run_scenario_with_plots(app, tmp_path):
    out = tmp_path / "rr.json"
    r = CliRunner().invoke(
        app,
        [
            "run",
            str(ROOT / "instances/scenarios/paper-rerouting.json"),
            "--dataset",
            "synthetic:7:20",
            "-o",
            str(out),
            "--quiet",
        ],
    )
    assert r.exit_code == 0, r.output
    assert "MAE=" in r.output
    data = json.loads(out.read_text())
    assert len(data["flights"]) == 2 and data["flights"][0]["event"]["vertex"] == 21
    for name in ("rr-mae-interval.csv", "rr-mae-edge.csv", "rr-routes.png", "rr-mae.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert not (tmp_path / "rr.checkpoint.jsonl").exists()  # removed after a complete run


def test_calibrate_then_run_with_curve(app, tmp_path):
    curve = tmp_path / "curve.json"
    inst = str(ROOT / "instances/sioux-gv.json")
    r = CliRunner().invoke(
        app,
        [
            "calibrate",
            "synthetic:1:100",
            "--instance",
            inst,
            "-o",
            str(curve),
            "--reps",
            "2",
            "--sizes",
            "1-5,10,20,40,76",
        ],
    )
    assert r.exit_code == 0, r.output
    assert "R²" in r.output and curve.with_suffix(".png").exists()
    r = CliRunner().invoke(
        app,
        [
            "run",
            inst,
            "--dataset",
            "synthetic:1:100",
            "--curve",
            str(curve),
            "--flights",
            "2",
            "--coverage",
            "50",
            "-o",
            str(tmp_path / "o.json"),
            "--no-plots",
            "--quiet",
        ],
    )
    assert r.exit_code == 0, r.output
    cfg = json.loads((tmp_path / "o.json").read_text())["config"]
    assert cfg["coverage"] == 0.5 and cfg["policy"]["params"]["curve"]["name"] == "calibrated-log"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--policy", "best"], "unknown policy"),
        (["--coverage", "150"], "coverage"),
        (["--policy", "noinfo", "--curve", "linear"], "--curve applies"),
    ],
)
def test_user_errors_are_taopdp_errors(app, tmp_path, args, message):
    r = CliRunner().invoke(
        app,
        [
            "run",
            str(ROOT / "instances/sioux-gv.json"),
            "--dataset",
            "synthetic:0:20",
            "--flights",
            "1",
            "-o",
            str(tmp_path / "x.json"),
            "--quiet",
            *args,
        ],
    )
    assert r.exit_code != 0
    assert isinstance(r.exception, TaopdpError) and message in str(r.exception)


def test_missing_dataset_is_a_dataset_error(app, tmp_path):
    r = CliRunner().invoke(app, ["calibrate", str(tmp_path / "nope.npz")])
    assert isinstance(r.exception, TaopdpError) and "not found" in str(r.exception)
