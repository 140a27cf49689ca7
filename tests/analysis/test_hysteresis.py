"""Hysteresis loop areas and the peak speed drop, against hand computation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from taopdp.analysis import hysteresis
from taopdp.analysis.hysteresis import loop_areas, shoelace_area, speed_drop, study_loops
from taopdp.analysis.mfd import MFDSeries, MFDStudy

nan = float("nan")


def test_unit_square_clockwise_is_plus_one():
    # (0,0) → (0,1) → (1,1) → (1,0): up, right, down = clockwise
    assert shoelace_area([0, 0, 1, 1], [0, 1, 1, 0]) == pytest.approx(1.0)
    assert shoelace_area([1, 1, 0, 0], [0, 1, 1, 0]) == pytest.approx(-1.0)   # counter-clockwise


def test_triangle_and_loading_unloading_branches_by_hand():
    # loading (0,0) → (2,4) → (4,6), unloading (4,6) → (2,2) → (0,0): at k = 2 the unloading flow
    # is 2 below the loading flow; area = ½ · base 4 · that gap over the chord = ½|det| per triangle
    k = [0.0, 2.0, 4.0, 2.0]
    q = [0.0, 4.0, 6.0, 2.0]
    # two triangles (0,0),(2,4),(4,6) = ½|2·6 − 4·4| = 2 and (0,0),(4,6),(2,2) = ½|4·2 − 6·2| = 2
    assert shoelace_area(k, q) == pytest.approx(4.0)
    assert shoelace_area([0, 2, 2], [0, 0, 3]) == pytest.approx(-3.0)       # right, up: counter-clockwise


def test_figure_eight_cancels_and_degenerate_inputs():
    # a 2 x 1 rectangle, clockwise
    assert shoelace_area([0, 0, 1, 2, 2, 1], [0, 1, 1, 1, 0, 0]) == pytest.approx(2.0)
    # bow tie (0,0) → (0,1) → (1,0) → (1,1) → back: a clockwise and a counter-clockwise triangle of
    # area ¼ each; the net area is 0
    assert shoelace_area([0, 0, 1, 1], [0, 1, 0, 1]) == pytest.approx(0.0)
    # stretch the right lobe (1,0) → (3,0), (1,1) → (3,2): net = −(right lobe) + left lobe, by shoelace
    # ½|Σ| terms: 0·1−0·0, 0·0−3·1, 3·2−3·0, 3·0−0·2 → Σ = 0 − 3 + 6 + 0 = 3 → A = −1.5
    assert shoelace_area([0, 0, 3, 3], [0, 1, 0, 2]) == pytest.approx(-1.5)
    assert shoelace_area([0, 1], [0, 1]) == 0.0
    # a non-finite point is dropped: the square with one NaN point in between
    assert shoelace_area([0, 0, 5, 1, 1], [0, 1, nan, 1, 0]) == pytest.approx(1.0)


def _series(label, clock, k, q, v):
    n = len(clock)
    return MFDSeries(label, np.arange(n) * 600.0, np.asarray(clock, float), np.asarray(q, float),
                     np.asarray(k, float), np.asarray(v, float))


def test_loop_areas_per_peak_window_and_speed_drop():
    # night point, a clockwise unit square in the morning window, a counter-clockwise one after 13 h
    clock = [1.0, 6.0, 7.0, 8.0, 9.0, 14.0, 15.0, 16.0, 17.0]
    k = [0.0, 0, 0, 1, 1, 1, 1, 0, 0]
    q = [0.0, 0, 1, 1, 0, 0, 1, 1, 0]
    v = [10.0, 10, 8, 6, 9, 10, 9, 5, 10]
    s = _series("truth", clock, k, q, v)
    a = loop_areas(s)
    assert a["morning_flow_density"] == pytest.approx(1.0)
    assert a["afternoon_flow_density"] == pytest.approx(-1.0)
    # speed–density morning: (0,10),(0,8),(1,6),(1,9): ½|Σ| by hand = 2.5, clockwise? (0,10)→(0,8) down
    assert a["morning_speed_density"] == pytest.approx(-0.5 * ((0 * 8 - 0 * 10) + (0 * 6 - 1 * 8)
                                                                + (1 * 9 - 1 * 6) + (1 * 10 - 0 * 9)))
    # the analysed mask drops the morning's first point: a triangle (0,1),(1,1),(1,0), area ½
    mask = np.array([True, False] + [True] * 7)
    assert loop_areas(s, mask)["morning_flow_density"] == pytest.approx(0.5)
    d = speed_drop(s)
    assert d["free_flow_speed"] == 10.0
    assert d["morning_min_speed"] == 6.0 and d["morning_drop"] == pytest.approx(0.4)
    assert d["afternoon_drop"] == pytest.approx(0.5)


def test_study_loops_relative_error():
    clock = [6.0, 7.0, 8.0, 9.0]
    truth = _series("truth", clock, [0, 0, 1, 1], [0, 1, 1, 0], [1, 1, 1, 1])
    est = _series("ours", clock, [0, 0, 1, 1], [0, 0.5, 0.5, 0], [1, 1, 1, 1])
    study = MFDStudy(truth, {"ours": est}, np.ones(4, dtype=bool), [])
    lp = study_loops(study)
    assert lp["areas"][0]["morning_flow_density"] == pytest.approx(1.0)
    assert lp["areas"][1]["morning_flow_density"] == pytest.approx(0.5)
    assert lp["areas"][1]["morning_flow_density_rel_error"] == pytest.approx(-0.5)
    assert np.isnan(lp["areas"][1]["afternoon_flow_density_rel_error"])   # truth has no loop there
    assert [p[0] for p in hysteresis.PEAKS] == ["morning", "afternoon"]


def test_space_mean_speed_by_hand_and_in_study_loops():
    # edge 0: 2 veh/km on 500 m at 10 m/s (1 vehicle); edge 1: 4 veh/km on 1000 m at 4 m/s (4 vehicles)
    # interval 2: edge 1 empty (no speed) -> only edge 0 counts; interval 3: no vehicle at all -> NaN
    density = np.array([[2.0, 2.0, 2.0, 0.0], [4.0, 0.0, 0.0, 0.0]])
    speed = np.array([[10.0, 10.0, 10.0, np.nan], [4.0, 4.0, np.nan, np.nan]])
    v = hysteresis.space_mean_speed(density, speed, np.array([500.0, 1000.0]))
    assert v[0] == pytest.approx((1 * 10 + 4 * 4) / 5)        # 5.2 m/s, not the edge mean 7
    assert v[1] == pytest.approx(10.0) and v[2] == pytest.approx(10.0) and np.isnan(v[3])
    clock = [1.0, 6.0, 7.0, 8.0]
    truth = _series("truth", clock, [0, 0, 1, 1], [0, 1, 1, 0], [10, 10, 10, 10])
    study = MFDStudy(truth, {}, np.ones(4, dtype=bool), [], {"space_mean_speed": [10.0, 8.0, 4.0, 6.0]})
    lp = study_loops(study)
    assert lp["speed_drop"]["morning_drop"] == pytest.approx(0.0)
    assert lp["speed_drop_space_mean"]["morning_drop"] == pytest.approx(0.6)


def test_mfd_cli_writes_loops_and_bad_error_model_is_one_line(tmp_path, capsys):
    import json

    from cli_helpers import strict_loads, taopdp

    from taopdp.monitoring.policies.expected_error import calibrate_error_model
    from taopdp.monitoring.synthetic import synthetic_ground_truth

    inst = str(Path(__file__).resolve().parents[2] / "instances" / "sioux-gv.json")
    base = ["mfd", "--dataset", "synthetic:2:30", "--instance", inst, "--flights", "2", "--skip-hours", "0",
            "--no-figures", "--quiet"]
    code, out, err = taopdp([*base, "--policies", "ours,expected-error", "-o", str(tmp_path / "a")], capsys)
    assert code == 2 and err.strip() == "error: --policies: expected-error needs --error-model FILE"
    bad = tmp_path / "model.json"
    bad.write_text("{not json")
    code, out, err = taopdp([*base, "--policies", "ours,expected-error", "--error-model", str(bad),
                             "-o", str(tmp_path / "b")], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "model.json" in err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
    from taopdp.instance import load_instance
    gt = synthetic_ground_truth(load_instance(inst), seed=2, n_intervals=30)
    model = calibrate_error_model(gt.flow, gt.interval, max_lag=10)
    good = tmp_path / "good.json"
    good.write_text(json.dumps(model.to_dict()))
    code, out, err = taopdp([*base, "--policies", "ours,expected-error", "--error-model", str(good),
                             "-o", str(tmp_path / "c")], capsys)
    assert code == 0, err
    assert "Hysteresis loop areas" in out and "| Expected Error |" in out
    doc = strict_loads((tmp_path / "c" / "mfd.json").read_text())
    assert [r["label"] for r in doc["loops"]["areas"]] == ["truth", "ours", "expected-error"]
    assert doc["config"]["policy_params"]["expected-error"]["model"] == str(good)
    assert (tmp_path / "c" / "mfd-loops.csv").read_text().startswith("label,morning_flow_density")
