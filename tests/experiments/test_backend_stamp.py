"""Cached rows record their backend's version and settings; a row of another one is reported."""

from __future__ import annotations

import logging

from taopdp.experiments import grid
from taopdp.experiments.grid import backend_stamp, run_grid
from taopdp.experiments.spec import RunSpec


def test_rows_record_the_backend_and_a_changed_backend_is_reported(grid_instance, grid_gt, tmp_path,
                                                                     monkeypatch, caplog):
    runs = [RunSpec("s", 0.0, "ours", 0.0, 0, "greedy", 1), RunSpec("s", 0.0, "linear", 0.0, 0, "greedy", 1)]
    first = run_grid(runs, grid_instance, grid_gt, serial=True, cache_dir=tmp_path)
    assert first.executed == 2 and first.stale == []
    assert [r["backend_stamp"] for r in first.rows] == [backend_stamp("greedy")] * 2
    assert "patience" in backend_stamp("alns")["settings"]  # a heuristic's settings are recorded

    again = run_grid(runs, grid_instance, grid_gt, serial=True, cache_dir=tmp_path)
    assert again.cached == 2 and again.stale == []

    real = grid.backend_stamp
    monkeypatch.setattr(grid, "backend_stamp", lambda name: real(name) | {"version": "new"})
    with caplog.at_level(logging.WARNING, logger="taopdp.experiments"):
        changed = run_grid(runs, grid_instance, grid_gt, serial=True, cache_dir=tmp_path)
    assert changed.cached == 2 and changed.executed == 0
    assert changed.stale == changed.keys
    assert "2 cached run(s) were made by another version or settings" in caplog.text


def test_rows_of_older_caches_without_a_stamp_are_not_stale(grid_instance, grid_gt, tmp_path, monkeypatch):
    runs = [RunSpec("s", 0.0, "ours", 0.0, 0, "greedy", 1)]
    real = grid.execute_run

    def unstamped(*args, **kw):
        row = real(*args, **kw)
        del row["backend_stamp"]
        return row

    run_grid(runs, grid_instance, grid_gt, serial=True, cache_dir=tmp_path, run_fn=unstamped)
    assert run_grid(runs, grid_instance, grid_gt, serial=True, cache_dir=tmp_path).stale == []


def test_cli_warns_about_rows_of_another_backend_version(tmp_path, monkeypatch):
    import typer
    from typer.testing import CliRunner

    from taopdp.experiments.cli import register

    app = typer.Typer()
    register(app)
    app.command("noop")(lambda: None)
    args = ["experiment", "--instance", "sioux-gv", "--dataset", "synthetic:3:40", "--scenarios", "1",
            "--flights", "1", "--policies", "ours", "--backends", "greedy", "--serial", "--quiet",
            "--no-figures", "-o", str(tmp_path / "out")]
    first = CliRunner().invoke(app, args)
    assert first.exit_code == 0, first.output
    assert "warning" not in first.output
    real = grid.backend_stamp
    monkeypatch.setattr(grid, "backend_stamp", lambda name: real(name) | {"version": "9"})
    second = CliRunner().invoke(app, args)
    assert second.exit_code == 0, second.output
    assert "warning: 1 of the cached runs were made by another version or settings of their backend " \
           "(greedy version " in second.output
    assert "→ 9); --fresh repeats every run" in second.output
