"""Demand model: profile file, OD loading, trip generation (no SUMO needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from taopdp.instance import load_instance
from taopdp.simulation.demand import (
    DAILY_PROFILE_FILE,
    DemandError,
    DemandSpec,
    load_daily_profile,
    load_od,
    shortest_path_mix,
    static_assignment,
    trips_for_hour,
)
from taopdp.simulation.network import _split_durations

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def inst():
    return load_instance(ROOT / "instances" / "sioux.json")


@pytest.fixture(scope="module")
def od(inst):
    return load_od(None, inst.network)


def test_profile_shape():
    p = load_daily_profile()
    assert len(p) == 24 and max(p) == 1.0 and min(p) > 0
    morning, noon, evening, night = max(p[6:11]), p[12], max(p[15:20]), p[3]
    assert morning == 1.0 and evening == 1.0 and noon < morning and night < 0.1
    assert DAILY_PROFILE_FILE.is_file()


def test_profile_errors(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("hour,factor\n0,1\n")
    with pytest.raises(DemandError, match="each hour"):
        load_daily_profile(f)
    with pytest.raises(DemandError, match="not found"):
        load_daily_profile(tmp_path / "none.csv")


def test_od(od):
    assert len(od) == 528 and sum(od.values()) == pytest.approx(360600)


def test_od_not_matching_network(tmp_path, inst):
    f = tmp_path / "t.tntp"
    f.write_text("<NUMBER OF ZONES> 2\n<END OF METADATA>\nOrigin 1\n 99 : 5.0;\n")
    with pytest.raises(DemandError, match="not vertices"):
        load_od(f, inst.network)


def test_daily_factor_clock():
    p = tuple(range(24))
    spec = DemandSpec("daily", 0.03, warmup=7200.0, profile=p)
    assert spec.factor(2) == 0 and spec.factor(0) == 22 and spec.factor(1) == 23 and spec.factor(26) == 0
    assert DemandSpec("static", 0.03, 7200.0).factor(5) == 1.0


def test_trips_deterministic_and_scaled(inst, od):
    mix = shortest_path_mix(inst.network, od)
    spec = DemandSpec("static", 0.03, 0.0)
    a = trips_for_hour(od, spec, 3, seed=5, mix=mix)
    b = trips_for_hour(od, spec, 3, seed=5, mix=mix)
    c = trips_for_hour(od, spec, 3, seed=6, mix=mix)
    assert a == b and a != c
    assert abs(len(a) - 0.03 * 360600) < 150
    assert all(3 * 3600 <= t.depart < 4 * 3600 for t in a)
    assert [t.depart for t in a] == sorted(t.depart for t in a)
    hours = np.histogram([t.depart for t in a], bins=6)[0]
    assert hours.min() > 0.8 * hours.mean()  # uniform departures


def test_shortest_path_mix_valid(inst, od):
    mix = shortest_path_mix(inst.network, od)
    ids = {e.id: e for e in inst.network.edges}
    for (o, d), alts in mix.routes.items():
        edges = [ids[e] for e in alts[0][0]]
        assert edges[0].tail == o and edges[-1].head == d
        assert all(x.head == y.tail for x, y in zip(edges, edges[1:], strict=False))


def test_static_assignment_positive(inst, od):
    flows = static_assignment(inst.network, od, iterations=10)
    assert flows.shape == (76,) and (flows > 0).all()


def test_split_durations():
    g = _split_durations([1, 1, 2], 100, 3, 5)
    assert sum(g) + 9 == 100 and g[2] > g[0] and min(g) >= 5
    assert sum(_split_durations([0, 0], 100, 3, 5)) == 94
