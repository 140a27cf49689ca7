"""MFD: network averages, reconstruction by latest observation, and the error measures, by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from taopdp.analysis import mfd
from taopdp.analysis.mfd import MFDError, MFDSeries, PolicyRun
from taopdp.instance import load_instance
from taopdp.monitoring.driver import run_policy
from taopdp.monitoring.estimation import forward_fill
from taopdp.monitoring.synthetic import synthetic_ground_truth

SIOUX_GV = Path(__file__).resolve().parents[2] / "instances" / "sioux-gv.json"
nan = float("nan")


def test_network_averages_by_hand():
    flow = np.array([[10.0, 20.0, 30.0], [0.0, 4.0, 8.0]])
    density = np.array([[2.0, 4.0, 6.0], [0.0, 1.0, 3.0]])
    speed = np.array([[10.0, 8.0, nan], [nan, 12.0, nan]])
    av = mfd.network_averages(flow, density, speed)
    np.testing.assert_allclose(av["flow"], [5.0, 12.0, 19.0])
    np.testing.assert_allclose(av["density"], [1.0, 2.5, 4.5])
    # speed: mean over the edges with a defined speed; none defined → NaN
    np.testing.assert_allclose(av["speed"], [10.0, 10.0, nan])


def test_latest_observation_or_zero_by_hand():
    values = np.array([[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]])
    observed = np.array([[False, True, False, False], [False, False, False, True]])
    est = mfd.latest_observation(values, observed)
    np.testing.assert_array_equal(est, [[0.0, 2.0, 2.0, 2.0], [0.0, 0.0, 0.0, 8.0]])
    est = mfd.latest_observation(values, observed, np.array([9.0, 1.5]))
    np.testing.assert_array_equal(est, [[9.0, 2.0, 2.0, 2.0], [1.5, 1.5, 1.5, 8.0]])
    with pytest.raises(MFDError):
        mfd.latest_observation(values, observed[:, :2])


def _series(label, k, q, v):
    k = np.asarray(k, dtype=float)
    return MFDSeries(label, np.arange(len(k)) * 600.0, np.zeros(len(k)), np.asarray(q, float), k,
                     np.asarray(v, float))


def test_error_measures_by_hand():
    k = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    truth = _series("truth", k, 10 * k - k**2, 10 - k)  # exact Greenshields, v_f = 10, k_j = 10
    est = _series("est", k - 0.5, 8 * (k - 0.5) - (k - 0.5) ** 2, 10 - k + 1.0)
    e = mfd.mfd_errors(truth, est)
    assert e["rmse_density"] == pytest.approx(0.5)
    assert e["rmse_speed"] == pytest.approx(1.0)
    q_t, q_e = 10 * k - k**2, 8 * (k - 0.5) - (k - 0.5) ** 2
    assert e["rmse_flow"] == pytest.approx(np.sqrt(np.mean((q_e - q_t) ** 2)))
    assert e["nrmse_speed"] == pytest.approx(1.0 / 7.0)
    # fits recover the exact curves: q = 10k − k² (truth) and q = 8k − k² (estimate)
    np.testing.assert_allclose(e["fit_flow_density_truth"], [10.0, -1.0], atol=1e-9)
    np.testing.assert_allclose(e["fit_flow_density_estimate"], [8.0, -1.0], atol=1e-9)
    # the fitted curves differ by 2k at the true densities inside the shared range [1, 4.5], i.e.
    # k = 1..4 → RMSE = 2·sqrt(mean(k²)) = 2·sqrt(7.5)
    assert e["fit_rmse_flow_density"] == pytest.approx(2 * np.sqrt(7.5))
    assert e["fit_overlap_flow_density"] == pytest.approx(0.8)
    # speed–density: v = 10 − k vs. v = 10.5 − k … (estimate at k−0.5 is 11 − k = 10.5 − (k−0.5))
    np.testing.assert_allclose(e["fit_speed_density_estimate"], [10.5, -1.0], atol=1e-9)
    assert e["fit_rmse_speed_density"] == pytest.approx(0.5)
    assert e["q_max_truth"] == pytest.approx(25.0) and e["k_c_truth"] == pytest.approx(5.0)
    assert e["q_max_estimate"] == pytest.approx(16.0)
    # identical series → zero error
    z = mfd.mfd_errors(truth, truth)
    assert all(z[c] == pytest.approx(0.0, abs=1e-9) for c in ("rmse_flow", "fit_rmse_flow_speed"))


@pytest.fixture(scope="module")
def setting():
    inst = load_instance(SIOUX_GV)
    gt = synthetic_ground_truth(inst, n_intervals=40, seed=5)
    return inst, gt


def test_reconstruction_uses_the_runs_observed_mask(setting):
    inst, gt = setting
    res = run_policy(inst, gt, "ours", flights=3, start=1200.0, backend="enum")
    arr = mfd.reconstruct(res, gt)
    n0 = 2  # start 1200 s = interval 2
    np.testing.assert_array_equal(arr["truth"]["flow"], res.truth)
    np.testing.assert_array_equal(arr["estimate"]["flow"], res.estimate)
    np.testing.assert_array_equal(arr["truth"]["density"], gt.density[:, n0:n0 + 9])
    np.testing.assert_array_equal(arr["estimate"]["speed"],
                                  forward_fill(gt.speed[:, n0:n0 + 9], res.observed, 0.0))
    # with full historical coverage the prior is the dataset average of the quantity
    res100 = run_policy(inst, gt, "otop-rv", flights=3, start=1200.0, coverage=1.0, backend="enum")
    est = mfd.reconstruct(res100, gt)["estimate"]["density"]
    never = ~res100.observed.any(axis=1)
    assert never.any()
    np.testing.assert_allclose(est[never, 0], gt.density.mean(axis=1)[never])


def test_study_and_outputs(setting, tmp_path):
    inst, gt = setting
    study, results = mfd.run_mfd_study(inst, gt, (PolicyRun("ours"), PolicyRun("otop-rv", 1.0)), flights=4,
                                       skip_hours=0.5)
    assert set(study.estimates) == {"ours", "otop-rv-100"}
    assert study.window.sum() == 12 - 3  # 4 flights = 12 intervals, the first 30 min skipped
    t = study.truth_window()
    np.testing.assert_allclose(t.flow, gt.flow[:, 3:12].mean(axis=0))
    np.testing.assert_allclose(t.clock_h[0], 35 / 60)  # middle of the interval 30–40 min
    e = {row["label"]: row for row in study.errors}
    est = study.estimate_window("ours")
    assert e["ours"]["rmse_flow"] == pytest.approx(np.sqrt(np.mean((est.flow - t.flow) ** 2)))
    from taopdp.analysis.mfd_report import write_mfd_outputs

    paths = write_mfd_outputs(study, tmp_path)
    for key in ("averages_csv", "errors_csv", "errors_md", "flow_density_png", "speed_density_png",
                "flow_speed_png", "hysteresis_png"):
        assert paths[key].is_file()
    lines = paths["averages_csv"].read_text().splitlines()
    assert lines[0].startswith("interval,t_s,clock_h,analysed,truth_flow") and len(lines) == 13
    assert "OTOP-RV, 100 % coverage" in paths["errors_md"].read_text()


def test_parse_runs():
    runs = mfd.parse_runs("ours, otop-rv@100")
    assert runs == (PolicyRun("ours"), PolicyRun("otop-rv", 1.0))
    assert [r.label for r in runs] == ["ours", "otop-rv-100"]
    with pytest.raises(MFDError):
        mfd.parse_runs("ours,ours")
    with pytest.raises(MFDError):
        mfd.parse_runs("ours@x")
    assert [r.label for r in mfd.PAPER_RUNS] == ["ours", "linear", "noinfo", "otop-rv", "otop-rv-100"]


def test_mfd_cli(tmp_path):
    import typer
    from typer.testing import CliRunner

    from taopdp.analysis.cli import register

    app = typer.Typer()
    register(app)
    app.command("noop")(lambda: None)
    res = CliRunner().invoke(app, ["mfd", "--dataset", "synthetic:2:30", "--instance", str(SIOUX_GV),
                                   "--flights", "3", "--policies", "ours,noinfo", "--skip-hours", "0",
                                   "--no-figures", "-o", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "| Our Model |" in res.output and (tmp_path / "mfd-errors.csv").is_file()
    assert not (tmp_path / "mfd-hysteresis.png").exists()
    res = CliRunner().invoke(app, ["mfd", "--dataset", "synthetic:2:30", "--instance", str(SIOUX_GV),
                                   "--policies", "ours@x"])
    assert isinstance(res.exception, MFDError)
