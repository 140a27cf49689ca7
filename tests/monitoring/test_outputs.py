"""Files of ``run`` and ``calibrate`` (issue 9): validated first, never half-written, never
clobbered on failure; strict JSON with ``null`` and the reason; figures that stay readable."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import strict_loads, taopdp

from taopdp.cli import EXIT_BAD_INPUT
from taopdp.monitoring.outputs import NO_TRUTH, write_outputs
from taopdp.monitoring.plots import parse_flight_selection, plot_calibration, plot_edge_mae, plot_routes
from taopdp.monitoring.records import FlightRecord, RunResult

KEEP = '{"keep": "this file"}\n'


def png_size(path: Path) -> tuple[int, int]:
    w, h = struct.unpack(">II", path.read_bytes()[16:24])
    return w, h


@pytest.mark.parametrize("horizon", ["-5", "300", "nan", "0"])
def test_calibrate_failure_leaves_existing_output_alone(horizon, tmp_path, capsys):
    keep = tmp_path / "keep.json"
    keep.write_text(KEEP)
    code, _, err = taopdp(["calibrate", "synthetic:1:30", "--instance", "sioux-gv", "--reps", "1",
                           "--normalise", "horizon", "--horizon", horizon, "-o", str(keep)], capsys)
    assert code == EXIT_BAD_INPUT, err
    assert len(err.strip().splitlines()) == 1 and err.startswith("error: ")
    assert keep.read_text() == KEEP
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.json"]   # no PNG, no temporary file


def test_calibrate_writes_strict_json_and_a_figure_in_seconds(tmp_path, capsys):
    out = tmp_path / "c.json"
    code, _, err = taopdp(["calibrate", "synthetic:1:30", "--instance", "sioux-gv", "--reps", "2", "-o",
                           str(out)], capsys)
    assert code == 0, err
    doc = strict_loads(out.read_text())
    assert doc["fits"]["log"]["curve"] is not None
    assert (tmp_path / "c.png").is_file()


def test_unnormalisable_unused_fit_is_null_with_reason():
    from taopdp.monitoring.calibrate import Calibration, Fit, LossPoints

    pts = LossPoints(np.array([1, 2, 3]), np.array([1800.0, 900.0, 600.0]), np.array([3.0, 2.0, 1.0]),
                     np.zeros(3))
    fits = {"log": Fit("log", {"a": 1.0, "b": 0.0, "k": 0.0}, 1.0, 0.0),
            "exp": Fit("exp", {"A": -1.0, "B": 0.0, "tau": 100.0}, 1.0, 0.0)}      # <= 0 at T_h
    cal = Calibration(pts, fits, normalise="horizon", horizon=1800.0, use="log")
    doc = strict_loads(cal.to_json())
    assert doc["fits"]["exp"]["curve"] is None and "cannot normalise" in doc["fits"]["exp"]["curve_reason"]
    assert doc["fits"]["log"]["curve"] is not None


def _result(n_flights: int, n_edges: int = 4, nan: bool = False) -> RunResult:
    edges = tuple(f"e{k}" for k in range(n_edges))
    n_int = 3 * n_flights
    truth = np.arange(n_edges * n_int, dtype=float).reshape(n_edges, n_int)
    est = truth + 1.0
    mae_interval = np.abs(est - truth).mean(axis=0)
    mae_edge = np.abs(est - truth).mean(axis=1)
    mae = float(mae_interval.mean())
    flights = []
    for k in range(n_flights):
        flights.append(FlightRecord(index=k, leg=k, segment=0, start_time=1800.0 * k, end_time=1800.0 * (k + 1),
                                    uavs=[], weights=[], plan={}, flown={}, objective=1.0, solver={},
                                    observed_edges=["e0"], mae=float("nan") if nan and k == 0 else 1.0))
    if nan:
        mae_interval[0] = float("nan")
        mae = float("nan")
    return RunResult(config={"instance": "x", "policy": {"name": "ours"}, "backend": "enum", "coverage": 0.0,
                             "seed": 0},
                     flights=flights, edge_ids=edges, interval=600.0,
                     interval_start=600.0 * np.arange(n_int), truth=truth, estimate=est,
                     observed=np.zeros((n_edges, n_int), dtype=bool), mae_interval=mae_interval,
                     mae_edge=mae_edge, mae=mae, wall_time=1.0, solver_time=0.5)


def test_run_json_is_strict_with_null_and_reason(tmp_path):
    paths = write_outputs(_result(2, nan=True), tmp_path / "run.json")
    text = paths["json"].read_text()
    doc = strict_loads(text)
    assert doc["summary"]["mae"] is None and doc["summary"]["mae_reason"] == NO_TRUTH
    assert doc["mae_interval"][0] is None and "mae_interval_reason" in doc
    assert doc["flights"][0]["mae"] is None and doc["flights"][0]["mae_reason"] == NO_TRUTH
    rows = paths["mae_interval"].read_text().splitlines()
    assert rows[1].split(",")[2] == ""                         # empty cell, not "nan"
    assert "nan" not in paths["mae_interval"].read_text().lower()


def test_run_json_without_missing_values_has_no_reasons(tmp_path):
    doc = strict_loads(write_outputs(_result(2), tmp_path / "run.json")["json"].read_text())
    assert math.isfinite(doc["summary"]["mae"]) and "mae_reason" not in doc["summary"]


@pytest.mark.parametrize(("text", "n", "want"), [
    ("auto", 30, None), ("all", 3, [0, 1, 2]), ("1,2,20", 20, [0, 1, 19]), ("1-3,5", 9, [0, 1, 2, 4])])
def test_plot_flights_selection(text, n, want):
    assert parse_flight_selection(text, n) == want


@pytest.mark.parametrize("text", ["0", "3-1", "x", "1,,2", "21"])
def test_plot_flights_bad_values(text):
    from taopdp.errors import TaopdpError

    with pytest.raises(TaopdpError, match="--plot-flights"):
        parse_flight_selection(text, 20)


def test_routes_figure_stays_small_for_many_flights(sioux_gv, tmp_path):
    res = _result(150)
    e0 = sioux_gv.network.edges[0]
    res.edge_ids = (e0.id,) + res.edge_ids[1:]
    for f in res.flights:
        f.observed_edges = [e0.id]
    p = plot_routes(sioux_gv, res, tmp_path / "r.png")
    w, h = png_size(p)
    assert h < 2500 and w < 2500, (w, h)                      # 150 flights: 8 panels by default
    p = plot_routes(sioux_gv, res, tmp_path / "r3.png", select=[0, 1, 19])
    assert png_size(p)[1] < png_size(tmp_path / "r.png")[1]


def test_edge_mae_map(sioux_gv, tmp_path):
    res = _result(2, n_edges=sioux_gv.network.n_edges)
    res.edge_ids = tuple(e.id for e in sioux_gv.network.edges)
    res.mae_edge = np.linspace(0, 10, len(res.edge_ids))
    res.mae_edge[3] = float("nan")
    assert plot_edge_mae(sioux_gv, res, tmp_path / "m.png").stat().st_size > 10_000


def test_calibration_axis_in_the_fits_unit(tmp_path, monkeypatch):
    """The x axis is the fit's variable t in seconds (the unit of b and tau), not minutes."""
    import matplotlib.pyplot as plt

    from taopdp.library import load
    from taopdp.monitoring import plots
    from taopdp.monitoring.calibrate import calibrate
    from taopdp.monitoring.synthetic import synthetic_ground_truth

    inst = load("sioux-gv")
    cal = calibrate(synthetic_ground_truth(inst, n_intervals=30, seed=1), instance=inst, reps=1)
    seen = {}
    real_save = plots._save

    def spy(fig, path):
        ax = fig.axes[0]
        seen["xlabel"] = ax.get_xlabel()
        seen["xmax"] = max(line.get_xdata().max() for line in ax.get_lines() if len(line.get_xdata()))
        return real_save(fig, path)

    monkeypatch.setattr(plots, "_save", spy)
    plot_calibration(cal, tmp_path / "c.png")
    assert "(s)" in seen["xlabel"]
    assert seen["xmax"] == pytest.approx(cal.points.revisit.max(), rel=1e-6)
    plt.close("all")
