"""Instance arguments of run, calibrate, experiment, mfd and simulate take a shipped instance name
(`taopdp.library.resolve`), as solve/verify/compare do (issue 9)."""

from __future__ import annotations

import json

from cli_helpers import taopdp

from taopdp.cli import EXIT_BAD_INPUT


def test_run_takes_a_name(tmp_path, capsys):
    out = tmp_path / "r.json"
    code, o, err = taopdp(["run", "sioux-gv", "--dataset", "synthetic:1:20", "--flights", "1", "--no-plots",
                           "--quiet", "-o", str(out)], capsys)
    assert code == 0, err
    assert json.loads(out.read_text())["summary"]["flights"] == 1


def test_experiment_dry_run_takes_a_name(tmp_path, capsys):
    code, o, err = taopdp(["experiment", "--instance", "sioux-gv", "--dataset", "synthetic:1:40", "--scenarios", "1",
                           "--flights", "1", "--policies", "ours", "--dry-run", "-o", str(tmp_path / "g")], capsys)
    assert code == 0, err
    assert "0 of 1 runs cached" in o


def test_unknown_name_is_one_line(tmp_path, capsys):
    for argv in (["run", "no-such-city", "--dataset", "synthetic", "-o", str(tmp_path / "r.json")],
                 ["mfd", "--instance", "no-such-city", "--dataset", "synthetic", "-o", str(tmp_path / "m")],
                 ["calibrate", "synthetic", "--instance", "no-such-city", "-o", str(tmp_path / "c.json")]):
        code, _, err = taopdp(argv, capsys)
        assert code == EXIT_BAD_INPUT and "no-such-city" in err and "sioux-gv" in err, err
        assert len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_bad_plot_flights_refused_before_flying(tmp_path, capsys):
    code, _, err = taopdp(["run", "sioux-gv", "--dataset", "synthetic", "--plot-flights", "0,x",
                           "-o", str(tmp_path / "r.json")], capsys)
    assert code == EXIT_BAD_INPUT and "--plot-flights" in err
    code, _, err = taopdp(["run", "sioux-gv", "--dataset", "synthetic", "--flights", "3", "--plot-flights", "5",
                           "-o", str(tmp_path / "r.json")], capsys)
    assert code == EXIT_BAD_INPUT and "--plot-flights" in err
    assert list(tmp_path.iterdir()) == []
