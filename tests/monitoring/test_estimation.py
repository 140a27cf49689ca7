"""Estimation and MAE by hand: latest observation, else historical average, else 0."""

from __future__ import annotations

import math

import numpy as np
import pytest

from taopdp.instance import UAV, GVSchedule, Instance
from taopdp.monitoring.driver import run_policy
from taopdp.monitoring.estimation import demand_levels, forward_fill
from taopdp.monitoring.metrics import mae_tables
from taopdp.network import Edge, Node, RoadNetwork


@pytest.mark.parametrize(
    ("flow", "level"),
    [(0, 3), (15, 3), (15.01, 4), (30, 4), (30.5, 5), (45, 5), (45.01, 6), (300, 6), (float("nan"), 3)],
)
def test_eq13_levels(flow, level):
    assert demand_levels([flow])[0] == level


def test_forward_fill_and_mae_by_hand():
    truth = np.array([[10.0, 20.0, 30.0, 40.0], [5.0, 5.0, 5.0, 5.0], [1.0, 2.0, 3.0, 4.0]])
    observed = np.array(
        [[False, True, False, False], [False, False, False, False], [True, False, False, True]]
    )
    prior = np.array([0.0, 7.0, 0.0])  # edge 1 has a historical average of 7
    est = forward_fill(truth, observed, prior)
    assert est.tolist() == [[0.0, 20.0, 20.0, 20.0], [7.0, 7.0, 7.0, 7.0], [1.0, 1.0, 1.0, 4.0]]
    per_int, per_edge, total = mae_tables(est, truth)
    # |errors|: row 0: 10, 0, 10, 20 | row 1: 2, 2, 2, 2 | row 2: 0, 1, 2, 0
    assert per_int.tolist() == pytest.approx([12 / 3, 3 / 3, 14 / 3, 22 / 3])
    assert per_edge.tolist() == pytest.approx([40 / 4, 8 / 4, 3 / 4])
    assert total == pytest.approx(51 / 12)


def _line_instance() -> Instance:
    """1 — 2 — 3 in a line, 500 m links, one UAV at 1 m/s shuttling 1 → 3 → 1 (GV cycle (1, 3))."""
    nodes = (Node(1, 0.0, 0.0), Node(2, 500.0, 0.0), Node(3, 1000.0, 0.0))
    edges = (
        Edge("1-2", 1, 2, 500.0),
        Edge("2-1", 2, 1, 500.0),
        Edge("2-3", 2, 3, 500.0),
        Edge("3-2", 3, 2, 500.0),
    )
    net = RoadNetwork(nodes, edges, crs="xy")
    return Instance(
        "line",
        net,
        (UAV("u", 1, 3, 1.0, 1800.0),),
        (1.0,) * 4,
        900.0,
        gv_schedules=(GVSchedule("u", (1, 3), 1800.0),),
    )


def test_driver_observations_and_mae_by_hand(make_gt):
    inst = _line_instance()
    # flows per interval (600 s); rows: 1-2, 2-1, 2-3, 3-2
    flow = np.array(
        [[10, 12, 14, 16, 18, 20], [1, 2, 3, 4, 5, 6], [30, 30, 30, 30, 30, 30], [50, 40, 30, 20, 10, 0]],
        dtype=float,
    )
    gt = make_gt([e.id for e in inst.network.edges], flow)
    res = run_policy(inst, gt, "ours", flights=2, backend="enum")
    # flight 1 (0–1800 s): 1→2 done at 500 s (interval 0: sees 1-2 and 2-1), 2→3 at 1000 s (interval 1)
    # flight 2 (1800–3600 s): 3→2 at 2300 s (interval 3), 2→1 at 2800 s (interval 4)
    assert [f.flown["u"] for f in res.flights] == [[1, 2, 3], [3, 2, 1]]
    assert res.observed.tolist() == [
        [True, False, False, False, True, False],
        [True, False, False, False, True, False],
        [False, True, False, True, False, False],
        [False, True, False, True, False, False],
    ]
    expected = np.array(
        [[10, 10, 10, 10, 18, 18], [1, 1, 1, 1, 5, 5], [0, 30, 30, 30, 30, 30], [0, 40, 40, 20, 20, 20]],
        dtype=float,
    )
    assert res.estimate.tolist() == expected.tolist()
    # |errors| row by row: [0,2,4,6,0,2] [0,1,2,3,0,1] [30,0,0,0,0,0] [50,0,10,0,10,20]
    assert res.mae_edge.tolist() == pytest.approx([14 / 6, 7 / 6, 30 / 6, 90 / 6])
    assert res.mae_interval.tolist() == pytest.approx([80 / 4, 3 / 4, 16 / 4, 9 / 4, 10 / 4, 23 / 4])
    assert res.mae == pytest.approx(141 / 24)
    assert [f.mae for f in res.flights] == pytest.approx([(80 + 3 + 16) / 12, (9 + 10 + 23) / 12])
    # weights of flight 2 by hand: v(1-2) = v(2-1) = 1800 − 500 = 1300 s, v(2-3) = v(3-2) = 800 s;
    # D: 1-2 saw 10 → 3, 2-1 saw 1 → 3, 2-3 saw 30 → 4, 3-2 saw 40 → 5; f = eq. 14
    f = lambda v: max(0.0, (1.1531 * math.log(v - 573.8506) - 4.6229) / 2)  # noqa: E731
    assert res.flights[0].weights == [3.0, 3.0, 3.0, 3.0]  # Step 0: D_0, lowest level
    assert res.flights[1].weights == pytest.approx([3 * f(1300), 3 * f(1300), 4 * f(800), 5 * f(800)])


def test_historical_coverage_is_the_prior(make_gt):
    inst = _line_instance()
    flow = np.tile(np.array([[10.0], [20.0], [40.0], [50.0]]), (1, 6))
    gt = make_gt([e.id for e in inst.network.edges], flow)
    res = run_policy(inst, gt, "noinfo", flights=2, backend="enum", coverage=1.0)
    # with full history every estimate is exact from the start (constant flows)
    assert res.mae == 0.0
    # Step 0 demand levels from the historical averages: 10 → 3, 20 → 4, 40 → 5, 50 → 6
    assert res.flights[0].weights == [3.0, 4.0, 5.0, 6.0]
