"""The expected-error policy (weights by hand on a tiny dataset, reproducible runs) and the
information-theoretic curve of info-gain."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taopdp.monitoring.curves import InfoCurve, calibrate_info_curve, curve_from_dict
from taopdp.monitoring.errors import CurveError
from taopdp.monitoring.policies import WeightInputs, get_policy
from taopdp.monitoring.policies.expected_error import (
    ErrorModel,
    calibrate_error_model,
    expected_error_weights,
)

# edge 0 rises by 10 per interval (levels 3, 3, 4, 4), edge 1 is constant 50 (level 6)
TINY = np.array([[0.0, 10.0, 20.0, 30.0], [50.0, 50.0, 50.0, 50.0]])


def test_calibration_by_hand():
    m = calibrate_error_model(TINY, 600.0, max_lag=2)
    # lag 1: |Δ| = 10, 10, 10 on edge 0 (levels 3, 3, 4), 0, 0, 0 on edge 1 (level 6)
    # lag 2: 20, 20 on edge 0 (level 3), 0, 0 on edge 1; level 4 has no lag-2 pair -> whole row = ḡ
    assert m.overall == (0.0, 5.0, 10.0)
    assert m.table == ((0.0, 10.0, 20.0), (0.0, 5.0, 10.0), (0.0, 5.0, 10.0), (0.0, 0.0, 0.0))
    assert m.prior == pytest.approx((0 + 10 + 20 + 30 + 4 * 50) / 8)
    # history: edge 0 mean 15 (level 3), mean |x - 15| = 10; edge 1: level 6, 0
    assert m.history_error == pytest.approx((10.0, 32.5, 32.5, 0.0))
    assert ErrorModel.from_dict(m.to_dict()) == m


def _inputs(estimate, revisit, observed, covered):
    from taopdp.monitoring.estimation import demand_levels

    est = np.asarray(estimate, float)
    return WeightInputs(demand=demand_levels(est), initial_demand=np.full(est.size, 3.0),
                        revisit=np.asarray(revisit, float), flight_duration=1200.0, data_interval=600.0,
                        flight=1, estimate=est, observed=np.asarray(observed, bool),
                        covered=np.asarray(covered, bool))


def test_weights_by_hand():
    m = calibrate_error_model(TINY, 600.0, max_lag=2)
    inp = _inputs(
        estimate=[10, 50, 0, 15, 20, 10, 10],
        revisit=[600, 600, 1800, 1200, 900, 0, 2400],
        observed=[1, 1, 0, 0, 1, 1, 1],
        covered=[0, 0, 0, 1, 0, 0, 0],
    )
    w = expected_error_weights(m, inp)
    expected = [
        (10 + 20) - (0 + 10),           # level 3, lag 1 and 2 stale vs 0 and 1 fresh (H = T_h = 2 steps)
        0.0,                            # level 6: no error growth
        3 * 32.5 - (0 + 5 + 10),        # never seen, no history: prior 32.5 vs ḡ (H = v = 3 steps)
        (10 + 10) - (0 + 10),           # history only (level 3): m_3 = 10 vs g_3
        (7.5 + 10) - (0 + 5),           # level 4 row = ḡ; lag 1.5 interpolated, lag 2.5 capped at 2
        0.0,                            # v = 0 (fixed sensor)
        4 * 20 - (0 + 10 + 20 + 20),    # H = v = 4 steps, lags beyond 2 capped
    ]
    np.testing.assert_allclose(w, expected)
    # the policy object gives the same weights, and its parameters record the model
    pol = get_policy("expected-error", model=m.to_dict())
    np.testing.assert_allclose(pol.next_weights(inp), expected)
    assert pol.to_dict()["params"]["model"]["prior"] == m.prior
    # horizon = one flight: the never-seen edge counts 2 steps only
    w2 = expected_error_weights(m, inp, "flight")
    assert w2[2] == pytest.approx(2 * 32.5 - (0 + 5))


def test_bad_parameters():
    m = calibrate_error_model(TINY, 600.0, max_lag=2)
    with pytest.raises(CurveError, match="horizon"):
        get_policy("expected-error", model=m, horizon="forever")
    with pytest.raises(CurveError, match="not an error model"):
        ErrorModel.from_dict({"format": "nope"})


def test_info_curve_by_hand():
    c = InfoCurve(lags=(0.0, 600.0, 1200.0), variance=(0.0, 4.0, 12.0), noise=4.0, prior_variance=60.0)
    np.testing.assert_allclose(c([0, 300, 600, 1200, 5000]),
                               [0.0, 0.5 * math.log2(1.5), 0.5, 0.5 * math.log2(4), 0.5 * math.log2(4)])
    assert c.prior_bits == pytest.approx(0.5 * math.log2(16))
    assert curve_from_dict(c.to_dict()) == c
    cal = calibrate_info_curve(TINY, 600.0, max_lag=2)
    # lag 1: squared differences 100, 100, 100, 0, 0, 0 -> 50; lag 2: 400, 400, 0, 0 -> 200
    assert cal.variance == (0.0, 50.0, 200.0) and cal.noise == 50.0
    assert cal.prior_variance == pytest.approx((0 + 100 + 400 + 900 + 4 * 2500) / 8)
    pol = get_policy("info-gain", curve=c)
    inp = _inputs(estimate=[10, 0], revisit=[600, 600], observed=[1, 0], covered=[0, 0])
    np.testing.assert_allclose(pol.next_weights(inp), [3 * 0.5, 3 * 2.0])


def test_run_is_reproducible():
    from taopdp.monitoring.driver import run_policy
    from taopdp.monitoring.estimation import dataset_from_spec, instance_flow
    from taopdp.presets import sioux_falls_gv

    inst = sioux_falls_gv()
    gt = dataset_from_spec("synthetic:3:40", inst)
    model = calibrate_error_model(instance_flow(gt, inst), gt.interval, max_lag=10).to_dict()
    runs = [run_policy(inst, gt, "expected-error", flights=3, start=0.0, coverage=0.5, seed=4,
                       backend="enum", policy_params={"model": model}) for _ in range(2)]
    assert runs[0].mae == runs[1].mae
    assert [f.plan for f in runs[0].flights] == [f.plan for f in runs[1].flights]
    assert runs[0].mae < float(np.abs(instance_flow(gt, inst)).mean())  # better than estimating 0
