"""Information-loss curves: eq. 14, eq. 15, No Info, clamping, (de)serialisation."""

from __future__ import annotations

import json

import numpy as np
import pytest

from taopdp.monitoring.curves import (
    PAPER_EQ14,
    ConstantCurve,
    ExpCurve,
    LinearCurve,
    LogCurve,
    curve_from_dict,
    get_curve,
    load_curve,
)
from taopdp.monitoring.errors import CurveError


@pytest.mark.parametrize(
    ("v", "expected"),
    [
        # (1.1531 ln(v − 573.8506) − 4.6229) / 2, worked by hand:
        # v = 1800: ln 1226.1494 = 7.11164 → 8.20043 − 4.6229 = 3.57753 → 1.78876
        (1800.0, 1.78876),
        # v = 3600: ln 3026.1494 = 8.01504 → 9.24214 − 4.6229 = 4.61924 → 2.30962
        (3600.0, 2.30962),
        # v = 1300: ln 726.1494 = 6.58776 → 7.59635 − 4.6229 = 2.97345 → 1.48672
        (1300.0, 1.48672),
    ],
)
def test_eq14_values(v, expected):
    assert float(PAPER_EQ14(v)) == pytest.approx(expected, abs=1e-4)


@pytest.mark.parametrize("v", [0.0, 300.0, 573.8506, 573.9, 600.0, 628.9])
def test_eq14_clamped_to_zero_where_undefined_or_negative(v):
    # v ≤ b: ln undefined; b < v < b + e^(4.6229/1.1531) ≈ 628.95 s: negative value
    assert float(PAPER_EQ14(v)) == 0.0


def test_eq14_zero_crossing_and_vectorised():
    assert PAPER_EQ14.zero_until == pytest.approx(628.948, abs=1e-3)
    out = PAPER_EQ14(np.array([0.0, 629.0, 1800.0]))
    assert out.shape == (3,)
    assert out[0] == 0.0 and 0 < out[1] < 1e-3 and out[2] == pytest.approx(1.78876, abs=1e-4)
    assert not np.any(np.isnan(PAPER_EQ14(np.linspace(0, 600, 50))))


@pytest.mark.parametrize(
    ("v", "expected"),
    [(0.0, 0.0), (300.0, 0.0), (600.0, 0.0), (900.0, 0.25), (1200.0, 0.5), (1800.0, 1.0), (3000.0, 2.0)],
)
def test_eq15_linear(v, expected):
    # (v − 600) / (1800 − 600), 0 below 600 s; D is applied once by the policy
    assert float(LinearCurve(600.0, 1800.0)(v)) == pytest.approx(expected)


def test_eq15_with_demand_by_hand():
    from taopdp.monitoring.policies import WeightInputs, get_policy

    inp = WeightInputs(
        demand=np.array([5.0, 3.0, 6.0]),
        initial_demand=np.full(3, 3.0),
        revisit=np.array([1200.0, 500.0, 2400.0]),
        flight_duration=1800.0,
        data_interval=600.0,
        flight=1,
    )
    # 5·(1200−600)/1200 = 2.5; 3·0 = 0; 6·(2400−600)/1200 = 9
    assert get_policy("linear").next_weights(inp) == pytest.approx([2.5, 0.0, 9.0])
    assert get_policy("noinfo").next_weights(inp) == pytest.approx([5.0, 3.0, 6.0])
    assert get_policy("otop-rv").next_weights(inp) == pytest.approx([3.0, 3.0, 3.0])
    # eq. 14: 5·f(1200) = 5·1.40130, 3·f(500) = 0, 6·f(2400) = 6·(1.1531 ln 1826.1494 − 4.6229)/2
    ours = get_policy("ours").next_weights(inp)
    assert ours == pytest.approx([5 * 1.401295, 0.0, 6 * (1.1531 * np.log(1826.1494) - 4.6229) / 2], abs=1e-5)


def test_no_info_is_one():
    assert ConstantCurve()(np.array([0.0, 1e6])).tolist() == [1.0, 1.0]


@pytest.mark.parametrize(
    "curve",
    [
        PAPER_EQ14,
        LinearCurve(600, 1800),
        ConstantCurve(),
        ExpCurve(12.0, 14.0, 2600.0, divisor=2.0),
        LogCurve(3.0, 370.0, -16.0),
    ],
)
def test_roundtrip(curve):
    back = curve_from_dict(json.loads(json.dumps(curve.to_dict())))
    v = np.array([0.0, 650.0, 1800.0, 40000.0])
    assert np.allclose(back(v), curve(v))


def test_get_curve_and_errors(tmp_path):
    assert get_curve("paper") is PAPER_EQ14
    assert get_curve("linear", horizon=1800.0)(1200.0) == pytest.approx(0.5)
    assert float(get_curve("none")(5.0)) == 1.0
    p = tmp_path / "c.json"
    p.write_text(json.dumps(PAPER_EQ14.to_dict()))
    assert float(load_curve(p)(1800.0)) == pytest.approx(1.78876, abs=1e-4)
    with pytest.raises(CurveError, match="not found"):
        get_curve(str(tmp_path / "missing.json"))
    p.write_text('{"kind": "spline"}')
    with pytest.raises(CurveError, match="unknown curve kind"):
        load_curve(p)
    with pytest.raises(CurveError):
        LinearCurve(600.0, 600.0)
