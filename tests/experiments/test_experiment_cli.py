"""``taopdp experiment`` end to end on a tiny synthetic grid, serially and on a LocalCluster."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import typer
from typer.testing import CliRunner

from taopdp.experiments.cli import register

SIOUX_GV = Path(__file__).resolve().parents[2] / "instances" / "sioux-gv.json"


def _app():
    app = typer.Typer()
    register(app)

    @app.command("noop")
    def noop() -> None:  # a second command keeps typer from collapsing to a single-command app
        pass

    return app


def test_experiment_cli_writes_tables_and_figures(tmp_path):
    out = tmp_path / "out"
    args = ["experiment", "--instance", str(SIOUX_GV), "--dataset", "synthetic:3:40", "--scenarios", "2",
            "--spacing-min", "30", "--flights", "1", "--policies", "ours,noinfo", "--coverages", "0,100",
            "--serial", "-o", str(out)]
    res = CliRunner().invoke(_app(), args)
    assert res.exit_code == 0, res.output
    assert "8 of 8 runs finished (8 executed, 0 from the cache)" in res.output
    assert "decay c = 900 s" in res.output  # the decay constant in use, one line on start (issue 11)
    for name in ("results.csv", "results.parquet", "table.md", "table.csv", "summary.csv", "mae-edge.csv",
                 "mae-flight.csv", "grid.json", "mae-bar.png", "mae-scenario.png", "mae-edge.png",
                 "mae-iteration.png"):
        assert (out / name).is_file(), name
    t = pd.read_parquet(out / "results.parquet")
    assert len(t) == 8 and set(t["coverage_pct"]) == {0.0, 100.0}
    assert pd.read_csv(out / "results.csv")["mae"].tolist() == t["mae"].tolist()
    md = (out / "table.md").read_text()
    assert "| 0% Coverage |" in md and "Our Model" in md and "No Info" in md
    # again: everything from the cache
    res = CliRunner().invoke(_app(), args)
    assert "(0 executed, 8 from the cache)" in res.output


def test_experiment_cli_on_local_cluster_and_errors(tmp_path):
    spec = tmp_path / "g.toml"
    spec.write_text(f'name = "g"\ninstance = "{SIOUX_GV}"\ndataset = "synthetic:3:40"\nflights = 1\n'
                    'policies = ["ours"]\ncoverages = [0]\n[scenarios]\ncount = 2\nspacing_min = 60\n')
    proc = subprocess.run([sys.executable, "-m", "taopdp", "experiment", str(spec), "--workers", "2", "-o",
                           str(tmp_path / "o"), "--no-figures"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "2 of 2 runs finished (2 executed" in proc.stdout and "on 2 worker(s)" in proc.stdout
    bad = subprocess.run([sys.executable, "-m", "taopdp", "experiment", str(tmp_path / "none.toml")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stderr.strip().startswith("error:") and "not found" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
