"""Exact enumeration backend ``enum``: hand-checked optima (incl. top-dp), infeasibility, closed
tours, the Sioux Falls optima, refusal above MAX_PATHS (counted, and estimated at once on a city
network), unsupported term combinations, and random small instances against brute force
(shipped formulations and composed ones)."""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from brute_force import TooMany, brute_force_optimum
from tiny_instances import kite, random_instance, square, u

from taopdp.backends.enumeration import EnumBackend
from taopdp.backends.problem import ProblemData
from taopdp.errors import UnsupportedError
from taopdp.formulations import get_formulation
from taopdp.formulations.base import compose
from taopdp.formulations.model import PAIR_ONCE, REPEATABLE, VERTEX_ONCE, Sharing
from taopdp.formulations.terms import PairProfit, RepeatedPairProfit, VertexPrize
from taopdp.instance import UAV, load_instance
from taopdp.plan import Plan, Route, SolutionStatus, SolveOptions, TerminationCondition
from taopdp.verify import verify_plan

INSTANCES = Path(__file__).resolve().parents[2] / "instances"
SIOUX = INSTANCES / "sioux.json"
F1 = 0.5 ** 0.8


#: (id, formulation, instance factory, optimum worked out by hand)
CASES = [
    # budget 40: only 1-2-3-4 (10+20+10 s); arrivals 10, 30, 40:
    # (2 - 0.02*10) + (4 - 0.04*30) + (2 - 0.02*40) = 1.8 + 2.8 + 1.2
    ("dp-40", "taop-dp", lambda: kite([u("a", 1, 4, 40)]), 5.8),
    # budget 60 adds 1-3-4 = (2 - 0.8) + (2 - 1.0) = 2.2 and 1-2-4 = (2 - 0.2) + (6 - 0.06*60) = 4.2
    ("dp-60", "taop-dp", lambda: kite([u("a", 1, 4, 60)]), 5.8),
    # budget 120 adds 1-3-2-4 (110 s): (2 - 0.8) + (4 - 2.4) + (6 - 6.6) = 2.2 — decay makes it lose
    ("dp-120", "taop-dp", lambda: kite([u("a", 1, 4, 120)]), 5.8),
    ("taop-60", "taop", lambda: kite([u("a", 1, 4, 60)]), 8.0),
    ("taop-120", "taop", lambda: kite([u("a", 1, 4, 120)]), 12.0),         # 1-3-2-4 = 2 + 4 + 6
    # two UAVs: eq. 5 leaves 1-2-4 + 1-3-4 (1-2-3-4 shares a pair with both)
    ("taop-two", "taop", lambda: kite([u("a", 1, 4, 60), u("b", 1, 4, 60)]), 12.0),
    ("dp-two", "taop-dp", lambda: kite([u("a", 1, 4, 60), u("b", 1, 4, 60)]), 4.2 + 2.2),
    ("otop-one", "otop-rv", lambda: kite([u("a", 1, 4, 60)]), 8.0 * F1),
    # 1-2-3-4 + 1-2-4: {1,2} q = 1 -> 2; {2,3}, {3,4}, {2,4} q = 0.5 -> (4 + 2 + 6) * 0.5^0.8
    ("otop-two", "otop-rv", lambda: kite([u("a", 1, 4, 60), u("b", 1, 4, 60)]), 2.0 + 12.0 * F1),
    # both UAVs can only fly 1-2-3-4: repeatable visits make it q = 1 on three pairs
    ("otop-forced", "otop-rv", lambda: kite([u("a", 1, 4, 40), u("b", 1, 4, 40)]), 8.0),
    # closed tours 2 -> 2, budget 80: 2-3-4-2 arrivals 20, 30, 80: (4 - 0.8) + (2 - 0.6) + (6 - 4.8)
    ("dp-tour", "taop-dp", lambda: kite([u("a", 2, 2, 80)]), 5.8),
    ("taop-tour", "taop", lambda: kite([u("a", 2, 2, 80)]), 12.0),
    ("otop-tour", "otop-rv", lambda: kite([u("a", 2, 2, 80)]), 12.0 * F1),
    # budget 60: the only tours are out-and-back (2-1-2, 2-3-2: pair twice, eq. 5 forbids) -> stay
    ("dp-stay", "taop-dp", lambda: kite([u("a", 2, 2, 60)]), 0.0),
    ("otop-back", "otop-rv", lambda: kite([u("a", 2, 2, 60)]), 4.0),        # 2-3-2: W = 4, q = 1
    # TOP, depot prize 1 counted once: budget 10 -> 1-3-1 (10): 1 + 7
    ("top-10", "top", lambda: square(1, 10.0), 8.0),
    ("top-14", "top", lambda: square(1, 14.0), 17.0),                       # 1-2-3-4-1 = 3+4+3+4
    ("top-two-10", "top", lambda: square(2, 10.0), 13.0),                   # 1-3-1 + 1-4-1
    ("top-two-12", "top", lambda: square(2, 12.0), 17.0),                   # 1-4-3-1 + 1-2-1
]

INFEASIBLE = [
    ("budget", "taop-dp", lambda: kite([u("a", 1, 4, 30)])),               # shortest 1->4 is 40 s
    ("budget-otop", "otop-rv", lambda: kite([u("a", 1, 4, 30)])),
    # each UAV alone is fine, but both can only fly 1-2-3-4 and eq. 5 forbids sharing it
    ("pair-conflict", "taop", lambda: kite([u("a", 1, 4, 40), u("b", 1, 4, 40)])),
    ("pair-conflict-dp", "taop-dp", lambda: kite([u("a", 1, 4, 40), u("b", 1, 4, 40)])),
    ("top", "top", lambda: square(1, 5.0).with_uavs([UAV("u0", 1, 3, 1.0, 4.0)])),   # 1 -> 3 is 5 > 4
]


@pytest.fixture(scope="module")
def backend() -> EnumBackend:
    return EnumBackend()


@pytest.mark.parametrize(("formulation", "make", "optimum"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_hand_optimum(backend, formulation, make, optimum):
    inst, form = make(), get_formulation(formulation)
    res = backend.solve(inst, form)
    assert res.termination is TerminationCondition.OPTIMAL, res.message
    assert res.status is SolutionStatus.OPTIMAL
    verdict = verify_plan(inst, form, res.plan, res.objective)
    assert verdict.ok, verdict.violations
    assert res.objective == pytest.approx(optimum, abs=1e-9)
    assert res.bound == pytest.approx(optimum, abs=1e-9)
    assert res.solver_objective == pytest.approx(res.objective, abs=1e-9)


def test_stay_route_when_no_tour_is_allowed(backend):
    inst = kite([u("a", 2, 2, 60)])
    res = backend.solve(inst, get_formulation("taop-dp"))
    assert res.plan == Plan((Route("a", (2,)),))


def test_out_and_back_tour_for_otop_rv(backend):
    inst = kite([u("a", 2, 2, 60)])
    res = backend.solve(inst, get_formulation("otop-rv"))
    assert res.plan.route("a").vertices == (2, 3, 2)     # W = 4 at q = 1 beats 2-1-2 (W = 2)
    assert res.objective == pytest.approx(4.0)


@pytest.mark.parametrize(("formulation", "make"), [c[1:] for c in INFEASIBLE], ids=[c[0] for c in INFEASIBLE])
def test_infeasible(backend, formulation, make):
    res = backend.solve(make(), get_formulation(formulation))
    assert res.termination is TerminationCondition.INFEASIBLE
    assert res.status is SolutionStatus.NO_SOLUTION
    assert res.plan is None and res.objective is None
    assert res.message


def test_sioux_optima(backend):
    """Sioux Falls, paper setting (values cross-checked with cpsat in test_cpsat.py)."""
    inst = load_instance(SIOUX)
    expected = {"taop-dp": 19.822474456, "taop": 56.0, "otop-rv": 38.379173680}
    for name, value in expected.items():
        form = get_formulation(name)
        res = backend.solve(inst, form)
        assert res.termination is TerminationCondition.OPTIMAL
        assert verify_plan(inst, form, res.plan, res.objective).ok
        assert res.objective == pytest.approx(value, abs=1e-8), name
        assert res.wall_time < 10
    data = ProblemData.build(inst, get_formulation("taop-dp").declare())
    ps = backend.paths(data, data.uavs[0])
    assert ps.enumerated == len(ps) == 1022


def test_deterministic(backend):
    inst = load_instance(SIOUX)
    form = get_formulation("taop")
    a, b = backend.solve(inst, form), backend.solve(inst, form)
    assert a.plan == b.plan and a.objective == b.objective


def test_refuses_above_max_paths():
    class Small(EnumBackend):
        MAX_PATHS = 10

    res = Small().solve(load_instance(SIOUX), get_formulation("taop-dp"))
    assert res.termination is TerminationCondition.ERROR
    assert res.plan is None and "MAX_PATHS" in res.message
    assert "use backend 'bnp' (exact) or 'alns' (heuristic)" in res.message
    # bnp refuses otop-rv (repeated visits): the exact one named is cpsat
    res = Small().solve(load_instance(SIOUX), get_formulation("otop-rv"))
    assert "use backend 'cpsat' (exact) or 'alns' (heuristic)" in res.message


def test_time_limit_returns_incumbent_or_nothing():
    # a path set of 3 identical-setting UAVs with a tiny clock interval: the limit is hit mid-search
    class Ticking(EnumBackend):
        _CLOCK_EVERY = 1

    inst = load_instance(SIOUX)
    inst = inst.with_uavs(list(inst.uavs) + [UAV("uav3", 6, 24, inst.uavs[0].speed, 1800.0)])
    res = Ticking().solve(inst, get_formulation("taop"), SolveOptions(time_limit=0.05))
    assert res.termination in (TerminationCondition.TIME_LIMIT, TerminationCondition.OPTIMAL)
    if res.plan is not None:
        assert verify_plan(inst, get_formulation("taop"), res.plan, res.objective).ok
        assert res.bound >= res.objective - 1e-9


def test_gap_option_prunes_within_gap(backend):
    inst = load_instance(SIOUX)
    res = backend.solve(inst, get_formulation("taop"), SolveOptions(gap=0.1))
    assert res.termination is TerminationCondition.OPTIMAL
    assert res.objective >= 56.0 / 1.1 - 1e-9
    assert res.bound >= 56.0


# -- random small instances against brute force --------------------------------------------------
@pytest.mark.parametrize("formulation", ["taop-dp", "taop", "otop-rv", "top"])
def test_random_against_brute_force(backend, formulation):
    rng = random.Random(f"enum-{formulation}")
    form = get_formulation(formulation)
    checked = 0
    while checked < 25:
        inst = random_instance(rng, n=rng.randint(4, 6), m=rng.randint(1, 3), node_based=formulation == "top")
        try:
            expected = brute_force_optimum(inst, form, max_combos=3000)
        except TooMany:
            continue
        checked += 1
        res = backend.solve(inst, form)
        if expected is None:
            assert res.termination is TerminationCondition.INFEASIBLE and res.plan is None
            continue
        assert res.termination is TerminationCondition.OPTIMAL, res.message
        assert verify_plan(inst, form, res.plan, res.objective).ok
        assert res.objective == pytest.approx(expected, abs=1e-9)


# -- top-dp, composed declarations, refusals -------------------------------------------------------
def test_top_dp_hand_optimum(backend):
    """square, c = 20 s, one UAV, budget 14: 1-2-3-4-1 arrives at 2, 3, 4 at 3, 7, 10 s:
    1 (depot) + (4 - 0.2*3) + (7 - 0.35*7) + (5 - 0.25*10) = 11.45; the reverse tour arrives at
    2 at 11 s (1 + 4 + 4.55 + 1.8 = 11.35). Two UAVs, budget 10: 1-3-1 + 1-4-1 =
    1 + (7 - 0.35*5) + (5 - 0.25*4) = 10.25."""
    from dataclasses import replace

    form = get_formulation("top-dp")
    for m, budget, optimum, route in ((1, 14.0, 11.45, (1, 2, 3, 4, 1)), (2, 10.0, 10.25, None)):
        inst = replace(square(m, budget), decay=20.0)
        res = backend.solve(inst, form)
        assert res.termination is TerminationCondition.OPTIMAL, res.message
        assert verify_plan(inst, form, res.plan, res.objective).ok
        assert res.objective == pytest.approx(optimum, abs=1e-9)
        assert res.bound == pytest.approx(optimum, abs=1e-9)
        assert res.solver_objective == pytest.approx(optimum, abs=1e-9)
        if route:
            assert res.plan.route("u0").vertices == route


#: term combinations the enumeration compiles, checked against brute force over every plan
COMPOSED = {
    "dp+prize/pair-once": (PAIR_ONCE, (PairProfit(decay=True), VertexPrize())),
    "taop+prize/repeatable": (REPEATABLE, (PairProfit(decay=False), VertexPrize())),
    "dp+dp-prize/both": (Sharing(pair_once=True, vertex_once=True), (PairProfit(decay=True), VertexPrize(decay=True))),
    "rv+dp-prize/vertex-once": (VERTEX_ONCE, (RepeatedPairProfit(0.6), VertexPrize(decay=True))),
    "rv+dp/repeatable": (REPEATABLE, (RepeatedPairProfit(0.8), PairProfit(decay=True))),
    "rv+prize/repeatable": (REPEATABLE, (RepeatedPairProfit(0.8), VertexPrize())),
    "rv/pair-once": (PAIR_ONCE, (RepeatedPairProfit(0.8),)),
}


@pytest.mark.parametrize("key", list(COMPOSED))
def test_composed_against_brute_force(backend, key):
    from dataclasses import replace

    sharing, terms = COMPOSED[key]
    form = compose(key, *terms, sharing=sharing)
    rng = random.Random(f"enum-composed-{key}")
    for _ in range(16):
        inst = random_instance(rng, n=rng.randint(4, 6), m=rng.randint(2, 3))
        inst = replace(inst, prizes={v: float(rng.randint(0, 5)) for v in inst.network.node_ids})
        expected = brute_force_optimum(inst, form)
        res = backend.solve(inst, form)
        if expected is None:
            assert res.termination is TerminationCondition.INFEASIBLE and res.plan is None
            continue
        assert res.termination is TerminationCondition.OPTIMAL, res.message
        assert verify_plan(inst, form, res.plan, res.objective).ok
        assert res.objective == pytest.approx(expected, abs=1e-9)
        assert res.solver_objective == pytest.approx(expected, abs=1e-9)
        assert res.bound >= expected - 1e-9


def test_refuses_decayed_prizes_on_shared_vertices(backend):
    for sharing in (REPEATABLE, PAIR_ONCE):
        form = compose("x", PairProfit(), VertexPrize(decay=True), sharing=sharing)
        assert "VertexPrize(decay=True)" in backend.unsupported(form.declare())
        with pytest.raises(UnsupportedError, match="earliest arrival"):
            backend.solve(kite([u("a", 1, 4, 60)]), form)


def test_size_estimate_keeps_what_it_can_solve():
    """Sioux Falls through the estimate (1022 paths per UAV, estimated ~1000): solved as before."""
    class Early(EnumBackend):
        PROBE_AFTER = 1

    res = Early().solve(load_instance(SIOUX), get_formulation("taop-dp"))
    assert res.termination is TerminationCondition.OPTIMAL
    assert res.objective == pytest.approx(19.822474456, abs=1e-8)


def test_refuses_a_city_network_at_once(backend):
    """Anaheim has millions of paths per UAV: refused from the estimate, without enumerating
    (the full count took over a minute)."""
    res = backend.solve(load_instance(INSTANCES / "anaheim.json"), get_formulation("taop-dp"))
    assert res.termination is TerminationCondition.ERROR
    assert res.plan is None and "MAX_PATHS" in res.message and "estimated" in res.message
    assert "'bnp' (exact)" in res.message
    assert res.wall_time < 5          # ~0.7 s on an idle machine
