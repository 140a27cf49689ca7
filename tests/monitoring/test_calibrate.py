"""Algorithm 1: vectorised implementation against a literal loop; fits; JSON; speed."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from taopdp.monitoring.calibrate import calibrate, fit_exp, fit_log, information_loss_points
from taopdp.monitoring.curves import load_curve
from taopdp.monitoring.errors import DatasetError


def _naive(values, interval, reps, seed, sizes):
    """Algorithm 1 written as the pseudocode, with the same random draws as the vectorised code."""
    rng = np.random.default_rng(seed)
    n_edges, n_int = values.shape
    out = {s: 0.0 for s in sizes}
    for _ in range(reps):
        keys = rng.random((n_edges, n_int))
        for s in sizes:
            latest = [None] * n_edges
            err = 0.0
            for t in range(n_int):
                chosen = set(np.argsort(keys[:, t], kind="stable")[:s].tolist())
                for e in range(n_edges):
                    if e in chosen:
                        latest[e] = values[e, t]
                    est = latest[e] if latest[e] is not None else 0.0
                    err += abs(est - values[e, t])
            out[s] += err / (n_edges * n_int)
    return {s: out[s] / reps for s in sizes}, {s: n_edges / s * interval for s in sizes}


def test_matches_literal_algorithm_1():
    rng = np.random.default_rng(3)
    values = rng.poisson(20, size=(7, 15)).astype(float)
    pts = information_loss_points(values, 600.0, reps=3, seed=11)
    err, revisit = _naive(values, 600.0, 3, 11, range(1, 8))
    assert pts.sizes.tolist() == list(range(1, 8))
    assert pts.error == pytest.approx([err[s] for s in range(1, 8)], abs=1e-12)
    assert pts.revisit == pytest.approx([revisit[s] for s in range(1, 8)])
    assert pts.error[-1] == 0.0  # S = |E|: everything observed
    assert pts.revisit[-1] == 600.0


def test_fits_recover_known_curves():
    t = np.linspace(600, 45600, 60)
    f = fit_log(t, 2.0 * np.log(t - 500.0) - 3.0)
    assert f.params["a"] == pytest.approx(2.0, rel=1e-4)
    assert f.params["b"] == pytest.approx(500.0, rel=1e-3)
    assert f.params["k"] == pytest.approx(-3.0, rel=1e-3)
    assert f.r2 == pytest.approx(1.0, abs=1e-9)
    g = fit_exp(t, 12.0 - 14.0 * np.exp(-t / 3000.0))
    assert (g.params["A"], g.params["B"], g.params["tau"]) == pytest.approx((12.0, 14.0, 3000.0), rel=1e-4)


def test_calibrate_sioux_fast_and_saved(sioux_gv, tmp_path):
    from taopdp.monitoring.synthetic import synthetic_ground_truth

    gt = synthetic_ground_truth(sioux_gv, n_intervals=600, seed=1)
    t0 = time.perf_counter()
    cal = calibrate(gt, instance=sioux_gv)  # 76 edges × 600 intervals × 10 reps, all S
    assert time.perf_counter() - t0 < 10.0  # ≈ 0.6 s on one core
    assert cal.points.sizes.tolist() == list(range(1, 77))
    assert cal.fits["log"].r2 > 0.9
    c = cal.curve()
    assert float(c(600.0)) == 0.0 and float(c(1800.0)) > 0
    path = tmp_path / "curve.json"
    cal.save(path)
    data = json.loads(path.read_text())
    assert data["format"] == "taopdp-curve" and set(data["fits"]) == {"log", "exp"}
    assert float(load_curve(path)(3600.0)) == pytest.approx(float(c(3600.0)))
    assert float(load_curve(path, "exp")(3600.0)) == pytest.approx(float(cal.curve("exp")(3600.0)))
    # normalisations: paper halves the fit; horizon makes f(T_h) = 1
    assert float(
        calibrate(gt, instance=sioux_gv, reps=1, sizes=range(1, 77, 5), normalise="horizon").curve()(1800.0)
    ) == pytest.approx(1.0)
    again = calibrate(gt, instance=sioux_gv, reps=2, sizes=[1, 5, 20, 76], seed=4)
    assert (
        again.points.error.tolist()
        == calibrate(gt, instance=sioux_gv, reps=2, sizes=[1, 5, 20, 76], seed=4).points.error.tolist()
    )


def test_bad_sizes():
    with pytest.raises(DatasetError):
        information_loss_points(np.ones((3, 4)), 600.0, sizes=[0, 1])
