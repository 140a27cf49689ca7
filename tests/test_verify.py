"""The independent verifier: every violation kind is caught; valid plans pass; objectives by hand.

Test graph (both directions of every link, speed 10 m/s, so a 100 m link takes 10 s)::

        2
      / | \\          {1,2} 100 m   {2,3} 100 m   {1,3} 100 m
     1  |  4         {2,4} 100 m   {3,4} 100 m   {1,4} 300 m
      \\ | /
        3

Weights 1 except w(1,2) = 2 (w(2,1) = 1), so the pair {1,2} is worth 3 and every other pair 2.
Decay c = 100 s, so d = w / 100: d(1,2) + d(2,1) = 0.03, other pairs 0.02.
"""

from __future__ import annotations

import pytest

from taopdp.formulations import get_formulation
from taopdp.plan import Plan, Route
from taopdp.verify import verify_plan

LINKS = [(1, 2, 100.0), (2, 3, 100.0), (1, 3, 100.0), (2, 4, 100.0), (3, 4, 100.0), (1, 4, 300.0)]
B08 = 0.5 ** 0.8


@pytest.fixture
def inst(make_instance):
    """Two UAVs from 1 to 4, budget 40 s each."""
    return make_instance(LINKS, [(1, 4, 40.0), (1, 4, 40.0)], speed=10.0, weights={(1, 2): 2.0}, decay=100.0,
                         prizes={2: 5.0, 3: 7.0, 4: 1.0})


def plan(*routes):
    return Plan(tuple(Route(f"u{k}", tuple(r)) for k, r in enumerate(routes, 1)))


#: u1 1-2-4 (arrivals 10, 20 s), u2 1-3-4 (10, 20 s): disjoint pairs
VALID = plan((1, 2, 4), (1, 3, 4))


def _one(verdict, text):
    assert not verdict.ok
    assert any(text in v for v in verdict.violations), verdict.violations


# -- objectives computed by hand ----------------------------------------------------------------


def test_taop_dp_objective_by_hand(inst):
    # u1: {1,2}: 3 - 0.03*10 = 2.7; {2,4}: 2 - 0.02*20 = 1.6 -> 4.3
    # u2: {1,3}: 2 - 0.02*10 = 1.8; {3,4}: 2 - 0.02*20 = 1.6 -> 3.4;  total 7.7
    f = get_formulation("taop-dp")
    assert f.route_profits(inst, VALID) == pytest.approx({"u1": 4.3, "u2": 3.4})
    v = verify_plan(inst, f, VALID, claimed_objective=7.7)
    assert v.ok and v.objective == pytest.approx(7.7)


def test_taop_objective_by_hand(inst):
    # no decay: 3 + 2 + 2 + 2 = 9
    v = verify_plan(inst, get_formulation("taop"), VALID, claimed_objective=9.0)
    assert v.ok and v.objective == pytest.approx(9.0)


def test_otop_rv_objective_by_hand(inst):
    # every pair traversed once: q = 0.5, value (w_ij + w_ji) 0.5^β: 9 · 0.5^0.8
    f = get_formulation("otop-rv", beta=0.8)
    assert verify_plan(inst, f, VALID, claimed_objective=9 * B08).ok
    # {1,2} traversed by both UAVs: q = 1 -> 3 · 1^0.8; {2,4}, {2,3}, {3,4} once: 3 · 2 · 0.5^0.8
    shared = plan((1, 2, 4), (1, 2, 3, 4))
    v = verify_plan(inst, f, shared, claimed_objective=3.0 + 6 * B08)
    assert v.ok, v.violations
    # β = 1: q^β is linear, so the shared pair is worth 3·1 and the others 2·0.5 each -> 6
    assert verify_plan(inst, get_formulation("otop-rv", beta=1.0), shared, claimed_objective=6.0).ok


def test_top_objective_by_hand(inst):
    # prizes 2 -> 5, 3 -> 7, end 4 -> 1 (collected once although both UAVs end there): 13
    v = verify_plan(inst, get_formulation("top"), VALID, claimed_objective=13.0)
    assert v.ok and v.objective == pytest.approx(13.0)


# -- valid special cases ----------------------------------------------------------------------


def test_closed_tour_and_stay_route_are_valid(make_instance):
    inst = make_instance(LINKS, [(1, 1, 30.0), (1, 1, 30.0)], speed=10.0, weights={(1, 2): 2.0}, decay=100.0)
    p = plan((1, 2, 3, 1), (1,))
    # tour arrivals 10, 20, 30: {1,2} 3 - 0.03*10 = 2.7, {2,3} 2 - 0.02*20 = 1.6, {3,1} 2 - 0.02*30 = 1.4
    for name, value in (("taop-dp", 5.7), ("taop", 7.0), ("otop-rv", 7 * B08), ("top", 0.0)):
        v = verify_plan(inst, get_formulation(name), p, claimed_objective=value)
        assert v.ok, (name, v.violations)


def test_budget_equality_and_float_noise_are_accepted(make_instance):
    inst = make_instance([(1, 2, 0.1), (2, 3, 0.2)], [(1, 3, 0.3)])
    p = Plan((Route("u1", (1, 2, 3)),))
    assert 0.1 + 0.2 > 0.3                                      # the walk's time is 0.30000000000000004
    assert verify_plan(inst, get_formulation("taop"), p).ok


# -- each violation kind ----------------------------------------------------------------------

ALL = ["taop-dp", "taop", "otop-rv", "top"]


@pytest.mark.parametrize("name", ALL)
def test_wrong_start(inst, name):
    _one(verify_plan(inst, get_formulation(name), plan((2, 4), (1, 3, 4))),
         "starts at 2, not at its start vertex 1")


@pytest.mark.parametrize("name", ALL)
def test_wrong_end(inst, name):
    _one(verify_plan(inst, get_formulation(name), plan((1, 2, 3), (1, 3, 4))),
         "ends at 3, not at its end vertex 4")


@pytest.mark.parametrize("name", ALL)
def test_missing_edge(make_instance, name):
    one_way = make_instance([(1, 2, 100.0), (2, 4, 100.0)], [(4, 1, 1e6)], both_ways=False)
    v = verify_plan(one_way, get_formulation(name), Plan((Route("u1", (4, 2, 1)),)))
    _one(v, "no edge 4->2 in the network")
    _one(v, "objective cannot be computed")      # every term's times come from walking the edges


@pytest.mark.parametrize("name", ALL)
def test_budget_exceeded(inst, name):
    # 1-3-2-4 and 1-4 both take 30 s: within the 40 s budget; with a 29.9 s budget 1-4 is not
    assert verify_plan(inst, get_formulation(name), plan((1, 3, 2, 4), (1, 4))).ok
    tight = inst.with_uavs([inst.uavs[0], type(inst.uavs[1])("u2", 1, 4, 10.0, 29.9)])
    _one(verify_plan(tight, get_formulation(name), plan((1, 2, 4), (1, 4))),
         "u2': flight time 30.000 s exceeds budget 29.900 s (eq. 8)")


@pytest.mark.parametrize("name", ALL)
def test_repeated_vertex(inst, name):
    # 1-2-3-1-4 visits vertex 1 twice with four distinct pairs (40 s + 30 s > budget too: give room)
    roomy = inst.with_uavs([type(u)(u.id, 1, 4, 10.0, 100.0) for u in inst.uavs])
    _one(verify_plan(roomy, get_formulation(name), plan((1, 2, 3, 1, 4), (1, 4))), "vertex 1 visited twice")


@pytest.mark.parametrize("name", ["taop-dp", "taop"])
def test_pair_used_twice(inst, name):
    v = verify_plan(inst, get_formulation(name), plan((1, 2, 4), (1, 2, 3, 4)))
    _one(v, "edge {1,2} traversed 2 times (eq. 5 allows once)")
    # the reverse direction counts for the same pair
    _one(verify_plan(inst, get_formulation(name), plan((1, 2, 4), (1, 3, 2, 4))),
         "edge {2,4} traversed 2 times")


def test_pair_used_twice_is_fine_for_otop_rv(inst):
    assert verify_plan(inst, get_formulation("otop-rv"), plan((1, 2, 4), (1, 2, 3, 4))).ok


def test_vertex_twice_for_top(inst):
    v = verify_plan(inst, get_formulation("top"), plan((1, 2, 4), (1, 3, 2, 4)))
    _one(v, "vertex 2 visited by 2 UAVs ['u1', 'u2']")
    # start and end vertices are shared by design
    assert verify_plan(inst, get_formulation("top"), VALID).ok


@pytest.mark.parametrize("name", ALL)
def test_missing_uav_route(inst, name):
    _one(verify_plan(inst, get_formulation(name), Plan((Route("u1", (1, 2, 4)),))), "UAV 'u2' has no route")


@pytest.mark.parametrize("name", ALL)
def test_route_twice_unknown_uav_unknown_vertex_empty(inst, name):
    f = get_formulation(name)
    twice = Plan((Route("u1", (1, 2, 4)), Route("u1", (1, 3, 4)), Route("u2", (1, 4))))
    _one(verify_plan(inst, f, twice), "UAV 'u1' has 2 routes")
    _one(verify_plan(inst, f, Plan((*VALID.routes, Route("ghost", (1, 4))))), "route for unknown UAV 'ghost'")
    _one(verify_plan(inst, f, plan((1, 9, 4), (1, 3, 4))), "unknown vertex 9")
    _one(verify_plan(inst, f, plan((), (1, 3, 4))), "empty route")


@pytest.mark.parametrize("name", ALL)
def test_stay_route_needs_start_equal_end(inst, name):
    _one(verify_plan(inst, get_formulation(name), plan((1,), (1, 3, 4))), "must leave its start vertex 1")


@pytest.mark.parametrize(("name", "true_value"), [("taop-dp", 7.7), ("taop", 9.0), ("otop-rv", 9 * B08),
                                                  ("top", 13.0)])
def test_wrong_claimed_objective(inst, name, true_value):
    f = get_formulation(name)
    assert verify_plan(inst, f, VALID, claimed_objective=true_value * (1 + 1e-9)).ok     # within tolerance
    _one(verify_plan(inst, f, VALID, claimed_objective=true_value + 0.01), "claimed objective")


def test_every_violation_is_listed_not_just_the_first(inst):
    v = verify_plan(inst, get_formulation("taop"), Plan((Route("u1", (2, 3)),)), claimed_objective=99.0)
    kinds = ["starts at 2", "ends at 3", "UAV 'u2' has no route", "claimed objective"]
    assert all(any(k in s for s in v.violations) for k in kinds), v.violations
