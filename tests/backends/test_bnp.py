"""Branch-and-price backend ``bnp``: agreement with ``enum`` and brute force, valid bounds, refusals.

The hand-checked cases of the shared suite, seeded random tiny instances (brute force over every
plan) for every declaration bnp accepts, the Sioux Falls optima, a time limit that must still give
a plan with a valid bound, and the declarations it must refuse.
"""

from __future__ import annotations

import math
import random
from dataclasses import replace
from pathlib import Path

import pytest
from brute_force import brute_force_optimum
from tiny_instances import kite, random_instance, square, u

from taopdp.backends import get_backend
from taopdp.backends.problem import ProblemData
from taopdp.errors import UnsupportedError
from taopdp.formulations import (
    PAIR_ONCE,
    REPEATABLE,
    VERTEX_ONCE,
    PairProfit,
    RepeatedPairProfit,
    Sharing,
    VertexPrize,
    compose,
    get_formulation,
)
from taopdp.instance import UAV, load_instance
from taopdp.plan import SolutionStatus, SolveOptions, TerminationCondition
from taopdp.verify import verify_plan

ROOT = Path(__file__).resolve().parents[2]
SIOUX = ROOT / "instances" / "sioux.json"
BNP = get_backend("bnp")

#: declarations bnp accepts (shipped and composed)
ACCEPTED = {
    "taop-dp": get_formulation("taop-dp"),
    "taop": get_formulation("taop"),
    "top": get_formulation("top"),
    "top-dp": get_formulation("top-dp"),
    "taop-repeatable": compose("taop-rep", PairProfit(decay=False), sharing=REPEATABLE),
    "dp-vertex-once": compose("dp-vo", PairProfit(decay=True), sharing=VERTEX_ONCE),
    "dp+prize-both": compose("dp-both", PairProfit(decay=True), VertexPrize(decay=True),
                             sharing=Sharing(pair_once=True, vertex_once=True)),
}


def _solve(inst, form, **opts):
    res = BNP.solve(inst, form, SolveOptions(**{"time_limit": 60, **opts}))
    if res.plan is not None:
        verdict = verify_plan(inst, form, res.plan, res.objective)
        assert verdict.ok, verdict.violations
    return res


@pytest.mark.parametrize("key", list(ACCEPTED))
@pytest.mark.parametrize("seed", range(12))
def test_matches_brute_force_on_random_instances(key, seed):
    form = ACCEPTED[key]
    node = form.sharing.vertex_once and not form.sharing.pair_once
    rng = random.Random(1000 + seed)
    inst = random_instance(rng, 5 if node else 6, 2 + seed % 2, node_based=node)
    inst = replace(inst, prizes={v: float(rng.randint(0, 5)) for v in inst.network.node_ids})
    best = brute_force_optimum(inst, form)
    res = _solve(inst, form)
    if best is None:
        assert res.termination is TerminationCondition.INFEASIBLE and res.plan is None
        return
    assert res.termination is TerminationCondition.OPTIMAL, res.message
    assert res.objective == pytest.approx(best, abs=1e-6)
    assert res.bound >= best - 1e-6
    assert res.info["root_bound"] >= best - 1e-6


@pytest.mark.parametrize("formulation", ["taop-dp", "taop"])
@pytest.mark.parametrize("uavs", [[u("a", 1, 4, 60)], [u("a", 1, 4, 60), u("b", 4, 1, 60)],
                                  [u("a", 1, 1, 80), u("b", 1, 1, 80)], [u("a", 2, 3, 90), u("b", 1, 4, 90)]],
                         ids=["one", "opposite", "two-tours", "crossing"])
def test_agrees_with_enum_on_kite(formulation, uavs):
    inst, form = kite(uavs), get_formulation(formulation)
    ref = get_backend("enum").solve(inst, form)
    res = _solve(inst, form)
    assert res.termination is ref.termination
    if ref.plan is not None:
        assert res.objective == pytest.approx(ref.objective, abs=1e-9)
        assert res.bound >= ref.objective - 1e-6


@pytest.mark.parametrize("formulation", ["top", "top-dp"])
@pytest.mark.parametrize(("m", "budget"), [(1, 10.0), (1, 14.0), (2, 10.0), (3, 12.0)])
def test_agrees_with_brute_force_on_square(formulation, m, budget):
    inst = replace(square(m, budget), decay=20.0)
    form = get_formulation(formulation)
    best = brute_force_optimum(inst, form)
    res = _solve(inst, form)
    assert res.termination is TerminationCondition.OPTIMAL
    assert res.objective == pytest.approx(best, abs=1e-9)


@pytest.mark.parametrize(("formulation", "optimum"), [("taop-dp", 19.822474), ("taop", 56.0)])
def test_sioux_optimum(formulation, optimum):
    inst, form = load_instance(SIOUX), get_formulation(formulation)
    res = _solve(inst, form, time_limit=300)
    assert res.termination is TerminationCondition.OPTIMAL, res.message
    assert res.objective == pytest.approx(optimum, abs=1e-6)
    assert res.bound >= optimum - 1e-6
    assert res.info["root_bound"] >= optimum - 1e-6
    assert res.info["columns"] > 0 and res.info["nodes"] >= 1


def test_time_limit_returns_a_plan_with_a_valid_bound():
    inst, form = load_instance(SIOUX), get_formulation("taop")
    res = _solve(inst, form, time_limit=1.0)
    assert res.wall_time < 5.0
    if res.termination is TerminationCondition.TIME_LIMIT:
        assert res.status in (SolutionStatus.FEASIBLE, SolutionStatus.NO_SOLUTION)
    assert res.bound is not None and math.isfinite(res.bound) and res.bound >= 56.0 - 1e-6
    if res.plan is not None:
        assert res.objective <= 56.0 + 1e-9


def test_infeasible_budget_is_reported():
    inst = kite([UAV("a", 1, 4, 10.0, 5.0)])
    res = _solve(inst, get_formulation("taop-dp"))
    assert res.termination is TerminationCondition.INFEASIBLE and res.plan is None


@pytest.mark.parametrize(("form", "match"), [
    (get_formulation("otop-rv"), "RepeatedPairProfit.*not a set packing"),
    (compose("rv-dp", PairProfit(decay=True), RepeatedPairProfit(0.5), sharing=PAIR_ONCE), "RepeatedPairProfit"),
    (compose("prize-pairs", VertexPrize(decay=True), sharing=PAIR_ONCE), "VertexPrize.*VERTEX_ONCE"),
    (compose("prize-rv", VertexPrize(decay=False), sharing=REPEATABLE), "VertexPrize.*VERTEX_ONCE"),
])
def test_refuses_what_is_not_a_route_packing(form, match):
    assert BNP.unsupported(form.declare()) is not None
    with pytest.raises(UnsupportedError, match=match):
        BNP.solve(kite([u("a", 1, 4, 60)]), form)


def test_formulations_listed():
    assert BNP.formulations == {"taop-dp", "taop", "top", "top-dp"}


@pytest.mark.parametrize("formulation", ["taop-dp", "taop"])
def test_subset_row_cuts_are_violated_by_the_lp_and_kept_by_the_optimum(formulation, monkeypatch):
    """Every separated cut cuts off the fractional LP solution it came from (by at least the
    separation's threshold) and holds for the optimal plan's routes (at most one of them
    collects two of the cut's three pairs)."""
    from taopdp.backends.bnp import search

    seen = []
    separate = search.BranchAndPrice._separate

    def spy(self, master, x):
        cuts = separate(self, master, x)
        for cut in cuts:
            lhs = sum(cut.coef(c) * v for c, v in zip(master.columns, x, strict=True) if c is not None)
            seen.append((cut, lhs))
        return cuts

    monkeypatch.setattr(search.BranchAndPrice, "_separate", spy)
    inst, form = load_instance(SIOUX), get_formulation(formulation)
    res = _solve(inst, form, time_limit=120)
    assert res.termination is TerminationCondition.OPTIMAL
    assert seen and res.info["cuts"] == len(seen)
    data = ProblemData.build(inst, form.declare())
    pair_of = {frozenset((e.tail, e.head)): data.pair_index[k] for k, e in enumerate(inst.network.edges)}
    routes = [{pair_of[frozenset(uv)] for uv in zip(r.vertices, r.vertices[1:], strict=False)}
              for r in res.plan.routes]
    for cut, lhs in seen:
        assert len(cut.items) == 3 and lhs > 1.0 + search.CUT_VIOLATION[cut.kind] - 1e-9
        assert sum(len(cut.items & r) // 2 for r in routes) <= 1
