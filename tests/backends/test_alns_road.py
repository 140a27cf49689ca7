"""The road-graph parts of ``alns`` built on ``bnp``'s labelling (taopdp.backends.alns.reopt):
single-route re-optimisation against the other routes, block coordinate ascent, column
generation over the route pool, the destroy-and-rebuild operators, and the backend on the Sioux
fleets and Anaheim against their proven optima.

Brute force over every plan of a one-UAV instance is the reference of the best single route;
the proven optima are Sioux Falls with 2-4 UAVs (enum: 19.822474, 25.172387, 27.825891) and Anaheim
with 2 UAVs (strengthened MILP and bnp: 29.423624).
"""

from __future__ import annotations

import random
from dataclasses import replace
from itertools import pairwise
from pathlib import Path

import pytest
from brute_force import brute_force_optimum
from tiny_instances import random_instance

from taopdp.backends.alns import AlnsBackend
from taopdp.backends.alns.pool import RoutePool, route_valuer
from taopdp.backends.alns.problem import FastProblem
from taopdp.backends.alns.reopt import (
    Reoptimise,
    Restart,
    Rounding,
    RouteOptimiser,
    _draw,
    descend,
    generate,
    route_optimiser,
)
from taopdp.backends.heuristic import evaluators
from taopdp.backends.heuristic.search import Search
from taopdp.backends.heuristic.start import start_routes
from taopdp.backends.problem import ProblemData
from taopdp.formulations import get_formulation
from taopdp.instance import UAV, load_instance
from taopdp.plan import SolveOptions, TerminationCondition
from taopdp.verify import verify_plan

ROOT = Path(__file__).resolve().parents[2]
SIOUX = ROOT / "instances" / "sioux.json"
#: proven taop-dp optima of Sioux Falls with 2, 3 and 4 UAVs (enum)
SIOUX_FLEET_OPTIMA = {2: 19.822474, 3: 25.172387, 4: 27.825891}
ANAHEIM_OPTIMUM = 29.423624
INF = float("inf")


def sioux_fleet(m: int):
    inst = load_instance(SIOUX)
    u = inst.uavs[0]
    extra = (UAV("uav3", 6, 24, u.speed, u.budget), UAV("uav4", 24, 6, u.speed, u.budget))
    return replace(inst, uavs=inst.uavs + extra[:m - 2])


def setup(inst, name: str = "taop-dp", exact_cap: float = 60.0):
    data = ProblemData.build(inst, get_formulation(name).declare())
    pb = FastProblem(data)
    search = Search(pb, evaluators.compile_objective(data.declaration, pb))
    search.segments.step = pb.chain_step
    routes = start_routes(pb)
    assert routes is not None
    search.state.set_routes(routes)
    opt = route_optimiser(data, pb, exact_cap)
    valuer = route_valuer(search.objective, pb)
    assert opt is not None and valuer is not None
    return search, opt, RoutePool(pb, valuer)


def feasible_instance(seed: int, n: int, m: int):
    """The first random instance from ``seed`` on whose UAVs all have a start plan."""
    rng = random.Random(seed)
    while True:
        inst = random_instance(rng, n, m)
        data = ProblemData.build(inst, get_formulation("taop-dp").declare())
        pb = FastProblem(data)
        if not pb.unreachable_uavs() and start_routes(pb) is not None:
            return inst


def check_plan(inst, search, name: str = "taop-dp") -> float:
    """The search's plan passes the verifier, its counters equal a recount, value = evaluate."""
    form = get_formulation(name)
    plan = search.plan()
    value = form.evaluate(inst, plan)
    assert verify_plan(inst, form, plan, value).ok
    state = search.state
    pc, vc = list(state.pc), list(state.vc)
    state.set_routes(state.copy_routes())
    assert (pc, vc) == (state.pc, state.vc)
    assert search.value() == pytest.approx(value, abs=1e-6)
    return value


@pytest.mark.parametrize("name", ["taop-dp", "taop"])
@pytest.mark.parametrize("seed", range(6))
def test_best_route_is_the_brute_force_best(name, seed):
    """One UAV: the first route of the exact labelling is worth the best of all its routes."""
    inst = feasible_instance(300 + seed, 7, 1)
    search, opt, pool = setup(inst, name)
    routes = opt.best_routes(search.state, 0, INF)
    best = brute_force_optimum(inst, get_formulation(name))
    assert best is not None
    if best <= 1e-6:                                    # no route of positive value: none offered
        assert all(pool.value(0, r) <= 1e-6 for r in routes)
        return
    assert routes and pool.value(0, routes[0]) == pytest.approx(best, abs=1e-6)
    assert all(pool.value(0, a) >= pool.value(0, b) - 1e-9 for a, b in pairwise(routes))
    for r in routes:                                    # each one a verified plan on its own
        search.state.set_routes([r])
        check_plan(inst, search, name)


@pytest.mark.parametrize("seed", range(6))
def test_best_routes_avoid_what_the_others_hold(seed):
    """Two UAVs under PAIR_ONCE: every route offered to one shares no pair with the other's
    route, and the best offered is worth at least what the route has now."""
    inst = feasible_instance(400 + seed, 8, 2)
    search, opt, pool = setup(inst)
    search.improve(True, INF)
    state = search.state
    for k in range(2):
        others = {pr for j, rp in enumerate(state.rp) if j != k for pr in rp}
        routes = opt.best_routes(state, k, INF)
        for r in routes:
            assert others.isdisjoint(search.problem.arc[a][b][1] for a, b in pairwise(r))
            assert search.problem.length(r) <= search.problem.uavs[k].length_budget
        if routes:
            assert pool.value(k, routes[0]) >= pool.value(k, state.routes[k]) - 1e-9


def test_heuristic_labelling_after_an_exact_run_outlasts_its_cap():
    """With no time for the exact labelling the optimiser switches it off and still finds
    routes with the heuristic one."""
    search, opt, _ = setup(sioux_fleet(2), exact_cap=0.0)
    assert not opt.exact
    assert opt.best_routes(search.state, 0, INF)
    search, opt, _ = setup(sioux_fleet(2), exact_cap=1e-9)
    assert opt.exact
    opt.best_routes(search.state, 0, INF)
    assert not opt.exact


@pytest.mark.parametrize("case", [2, 3, 4, "r0", "r1", "r2", "r3"])
def test_descend_gains_and_keeps_every_rule(case):
    """Block coordinate ascent from the start plan (Sioux with 2-4 UAVs, random instances with 3)
    never loses value and leaves a verified plan in which no route can be replaced by a better
    one against the others."""
    inst = sioux_fleet(case) if isinstance(case, int) else feasible_instance(500 + int(case[1]), 9, 3)
    m = len(inst.uavs)
    search, opt, pool = setup(inst)                     # from shortest start-end paths
    before = search.value()
    descend(search, opt, pool, INF)
    after = check_plan(inst, search)
    assert after >= before - 1e-9
    assert after <= (SIOUX_FLEET_OPTIMA[case] if isinstance(case, int) else INF) + 1e-6
    state = search.state
    for k in range(m):
        best = opt.best_routes(state, k, INF)
        assert not best or pool.value(k, best[0]) <= pool.value(k, state.routes[k]) + 1e-6
    assert len(pool) >= m


def test_column_generation_adds_routes_and_the_mip_reaches_the_sioux_4_optimum():
    """Column generation from the ascent's routes: every added route has a positive reduced
    profit at the duals it was priced at (so the LP bound moves); the MIP over the pool is at
    least the plan's value and here reaches the proven optimum, never above it."""
    inst = sioux_fleet(4)
    search, opt, pool = setup(inst)
    search.improve(True, INF)
    descend(search, opt, pool, INF)
    routes = search.state.copy_routes()
    start = sum(pool.value(k, r) for k, r in enumerate(routes))
    size = len(pool)
    duals = pool.duals(routes, 60.0)
    assert duals is not None
    for k, (sigma, pair_dual, vertex_dual) in enumerate(duals):
        for r in opt.reduced_routes(k, duals[k], INF):
            pairs = [search.problem.arc[a][b][1] for a, b in pairwise(r)]
            reduced = pool.value(k, r) - sum(pair_dual.get(p, 0.0) for p in pairs) - sigma
            assert reduced > 0
            assert not vertex_dual
    added = generate(pool, opt, routes, 20, INF)
    assert added > 0 and len(pool) == size + added
    got = pool.solve(routes, 60.0)
    assert got is not None
    value, plan = got
    assert start - 1e-9 <= value <= SIOUX_FLEET_OPTIMA[4] + 1e-6
    assert value == pytest.approx(SIOUX_FLEET_OPTIMA[4], abs=1e-5)
    search.state.set_routes(plan)
    assert check_plan(inst, search) == pytest.approx(value, abs=1e-6)


@pytest.mark.parametrize("op", ["reoptimise0", "reoptimise1", "restart"])
def test_rebuild_operators_keep_every_rule(op):
    """Each destroy-and-rebuild operator, 15 times on Sioux with 4 UAVs: a verified plan with
    counters equal to a recount after every application."""
    inst = sioux_fleet(4)
    search, opt, pool = setup(inst)
    start = search.state.copy_routes()
    ops = {"reoptimise0": Reoptimise(opt, pool, 0, 3, INF), "reoptimise1": Reoptimise(opt, pool, 1, 1, INF),
           "restart": Restart(opt, pool, start, 3, INF)}
    rng = random.Random(7)
    changed = 0
    for _ in range(15):
        before = search.state.copy_routes()
        touched = ops[op](search, rng)
        if touched is None:
            assert search.state.routes == before
            continue
        assert set(touched) <= set(range(4))
        changed += search.state.routes != before
        check_plan(inst, search)
    assert changed > 0


def sioux_4_optimum_by_the_pool():
    """Sioux with 4 UAVs: the search from the start plan, the optimiser, and the proven optimal
    plan that column generation and the pool MIP reach (see the test above)."""
    inst = sioux_fleet(4)
    search, opt, pool = setup(inst)
    start = search.state.copy_routes()
    search.improve(True, INF)
    descend(search, opt, pool, INF)
    generate(pool, opt, search.state.routes, 20, INF)
    got = pool.solve(search.state.routes, 60.0)
    assert got is not None and got[0] == pytest.approx(SIOUX_FLEET_OPTIMA[4], abs=1e-5)
    return inst, search, opt, pool, start, got[1]


def test_lp_support_is_a_fractional_plan_of_pooled_routes():
    """The LP support of the pool: pooled routes (or the plan's), weights summing to the UAVs of
    each class, and a value between the pool MIP's and the sum of each UAV's best pooled route."""
    inst, search, opt, pool, start, best = sioux_4_optimum_by_the_pool()
    support = pool.support(start, 60.0)
    assert support is not None and len(support) == len(pool.members)
    lp = 0.0
    for g, cols in enumerate(support):
        assert sum(lam for lam, _ in cols) == pytest.approx(len(pool.members[g]), abs=1e-6)
        for lam, r in cols:
            assert lam > 0 and (tuple(r) in pool.routes[g] or r in start)
            lp += lam * pool.value(pool.members[g][0], r)
    assert lp >= SIOUX_FLEET_OPTIMA[4] - 1e-6
    assert lp <= sum(max(pool.routes[g].values()) * len(m) for g, m in enumerate(pool.members)) + 1e-6


def test_rounding_takes_the_routes_of_an_integral_lp():
    """With a pool of the optimal plan's routes and the start plan's, the LP is the optimal plan
    (weight 1 each): a rounding restart from the start plan rebuilds exactly that plan."""
    inst, search, opt, _, start, best = sioux_4_optimum_by_the_pool()
    small = RoutePool(search.problem, route_valuer(search.objective, search.problem))
    small.add(best)
    small.add(start)
    search.state.set_routes(start)
    rng = random.Random(3)
    assert Rounding(opt, small, start, 3, INF)(search, rng) == {}
    assert search.state.routes == best
    assert check_plan(inst, search) == pytest.approx(SIOUX_FLEET_OPTIMA[4], abs=1e-5)


def test_rounding_of_the_current_plan_is_a_grasp_restart():
    """When the LP's solution is the current plan (a pool of its routes only), a rounding restart
    is the GRASP restart: the same plan from the same random draws."""
    inst, search, opt, _, start, best = sioux_4_optimum_by_the_pool()
    small = RoutePool(search.problem, route_valuer(search.objective, search.problem))
    small.add(best)
    search.state.set_routes(best)
    assert Rounding(opt, small, start, 3, INF)(search, random.Random(5)) == {}
    rounded = search.state.copy_routes()
    search.state.set_routes(best)
    Restart(opt, small, start, 3, INF)(search, random.Random(5))
    assert search.state.routes == rounded
    check_plan(inst, search)


def test_rounding_restarts_keep_every_rule():
    """Rounding restarts over the pool after column generation on Sioux with 4 UAVs (where two
    routes of the LP support can leave a third UAV without any route), 12 times from whatever the
    last one left: verified plans never above the optimum, or (``None``) the plan unchanged."""
    inst, search, opt, pool, start, _ = sioux_4_optimum_by_the_pool()
    op = Rounding(opt, pool, start, 3, INF)
    rng = random.Random(11)
    done = 0
    for _ in range(12):
        before = search.state.copy_routes()
        if op(search, rng) is None:
            assert search.state.routes == before
            continue
        done += 1
        assert check_plan(inst, search) <= SIOUX_FLEET_OPTIMA[4] + 1e-6
    assert done > 0


def test_draw_is_proportional_to_the_weights():
    rng = random.Random(0)
    routes = [(0.75, [0]), (0.25, [1]), (0.0, [2])]
    picks = [_draw(routes, rng)[0] for _ in range(4000)]
    assert picks.count(2) == 0
    assert picks.count(0) / len(picks) == pytest.approx(0.75, abs=0.03)


def test_optimiser_only_for_compiled_terms():
    """otop-rv (repeated pair profit) has no pricing network: no optimiser."""
    data = ProblemData.build(load_instance(SIOUX), get_formulation("otop-rv").declare())
    assert route_optimiser(data, FastProblem(data), 1.0) is None
    data = ProblemData.build(load_instance(SIOUX), get_formulation("taop-dp").declare())
    assert isinstance(route_optimiser(data, FastProblem(data), 1.0), RouteOptimiser)


def solve(inst, **opts):
    form = get_formulation("taop-dp")
    res = AlnsBackend(patience=40, restart=20).solve(inst, form, SolveOptions(**opts))
    assert res.plan is not None and verify_plan(inst, form, res.plan, res.objective).ok
    return res


@pytest.mark.parametrize("m", [2, 3, 4])
def test_sioux_fleets_reach_and_never_exceed_the_optimum(m):
    res = solve(sioux_fleet(m), seed=0, time_limit=60)
    assert res.objective <= SIOUX_FLEET_OPTIMA[m] + 1e-6
    assert res.objective == pytest.approx(SIOUX_FLEET_OPTIMA[m], abs=1e-5)


def test_sioux_fleet_same_seed_same_plan():
    a = solve(sioux_fleet(4), seed=5, time_limit=60)
    b = solve(sioux_fleet(4), seed=5, time_limit=60)
    assert a.termination is b.termination is TerminationCondition.COMPLETED
    assert a.plan == b.plan and a.objective == b.objective


def test_anaheim_never_above_the_optimum():
    inst = load_instance(ROOT / "instances" / "anaheim.json")
    res = solve(inst, seed=0, time_limit=3)
    assert res.objective <= ANAHEIM_OPTIMUM + 1e-6
    assert res.objective >= 0.9 * ANAHEIM_OPTIMUM
