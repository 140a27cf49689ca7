"""The ``alns`` backend (taopdp.backends.alns): determinism, never above a proven optimum, the time
limit, feasibility of every destroy operator (road graphs and the dense engine), the route pool
and its set-packing MIP, the adaptive weights and the acceptance.

Brute force over every plan gives the optimum of seeded random tiny instances; Sioux Falls optima
are the proven ones of the shared suite (taop-dp 19.822474, taop 56, otop-rv 38.379174).
"""

from __future__ import annotations

import random
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from brute_force import brute_force_optimum
from tiny_instances import random_instance

from taopdp.backends import get_backend
from taopdp.backends.alns import AlnsBackend, dense_jit, operators
from taopdp.backends.alns.adaptive import Annealing, RouletteWheel, iteration_outcome
from taopdp.backends.alns.backend import default_time_limit
from taopdp.backends.alns.dense import DESTROY as DENSE_DESTROY
from taopdp.backends.alns.dense import DenseEngine
from taopdp.backends.alns.dense_search import DENSE_REPAIRS
from taopdp.backends.alns.pool import RoutePool, route_valuer
from taopdp.backends.alns.problem import FastProblem
from taopdp.backends.heuristic import evaluators
from taopdp.backends.heuristic.search import Search
from taopdp.backends.heuristic.start import start_routes
from taopdp.backends.heuristic.state import Problem
from taopdp.backends.problem import ProblemData
from taopdp.formulations import get_formulation
from taopdp.importers import instance_from_chao
from taopdp.instance import UAV, load_instance
from taopdp.plan import SolveOptions, TerminationCondition
from taopdp.verify import verify_plan

ROOT = Path(__file__).resolve().parents[2]
SIOUX = ROOT / "instances" / "sioux.json"
CHAO = ROOT / "data" / "benchmarks" / "top_chao1996"
SIOUX_OPTIMA = {"taop-dp": 19.822474, "taop": 56.0, "otop-rv": 38.379174}


def fast_alns() -> AlnsBackend:
    """Stops after 60 iterations without a new best plan (well before any time limit here)."""
    return AlnsBackend(patience=60, restart=20)


def solve(backend, inst, name: str, **opts):
    form = get_formulation(name)
    res = backend.solve(inst, form, SolveOptions(**opts))
    assert res.plan is not None, res.message
    assert verify_plan(inst, form, res.plan, res.objective).ok
    return res


def test_registered_and_heuristic():
    b = get_backend("alns")
    assert isinstance(b, AlnsBackend)
    assert not b.exact
    assert {"taop-dp", "taop", "otop-rv", "top", "top-dp"} <= b.formulations


def test_default_time_limit_scales_with_the_fleet():
    assert default_time_limit(1) == default_time_limit(2) == 2.0
    assert default_time_limit(10) == pytest.approx(5.0)


@pytest.mark.parametrize("name", ["taop-dp", "otop-rv"])
def test_same_seed_same_plan(name):
    inst = load_instance(SIOUX)
    a = solve(fast_alns(), inst, name, seed=3, time_limit=120)
    b = solve(fast_alns(), inst, name, seed=3, time_limit=120)
    assert a.termination is b.termination is TerminationCondition.COMPLETED
    assert a.plan == b.plan
    assert a.objective == b.objective
    assert (a.info["pool_mips"] > 0) is (name == "taop-dp")   # otop-rv: no pool (coupled routes)


@pytest.mark.parametrize("name", sorted(SIOUX_OPTIMA))
def test_sioux_reaches_and_never_exceeds_the_optimum(name):
    res = solve(fast_alns(), load_instance(SIOUX), name, seed=0, time_limit=120)
    assert res.objective <= SIOUX_OPTIMA[name] + 1e-5
    assert res.objective == pytest.approx(SIOUX_OPTIMA[name], abs=1e-5)
    assert res.status.value == "feasible" and res.bound is None      # never claims optimality


@pytest.mark.parametrize("m", [3, 4])
def test_sioux_fleets_never_above_enum(m):
    """Sioux Falls with 3-4 UAVs (+ 6 -> 24, 24 -> 6): never above enum's proven optimum."""
    inst = load_instance(SIOUX)
    u = inst.uavs[0]
    extra = (UAV("uav3", 6, 24, u.speed, u.budget), UAV("uav4", 24, 6, u.speed, u.budget))
    inst = replace(inst, uavs=inst.uavs + extra[:m - 2])
    exact = get_backend("enum").solve(inst, get_formulation("taop-dp"), SolveOptions(time_limit=60))
    assert exact.status.value == "optimal"
    res = solve(fast_alns(), inst, "taop-dp", seed=0, time_limit=60)
    assert res.objective <= exact.objective + 1e-6


@pytest.mark.parametrize("name", ["taop-dp", "taop", "otop-rv", "top", "top-dp"])
@pytest.mark.parametrize("seed", range(4))
def test_never_above_brute_force(name, seed):
    rng = random.Random(100 + seed)
    inst = random_instance(rng, 6, 2, node_based=name.startswith("top"))
    form = get_formulation(name)
    opt = brute_force_optimum(inst, form)
    res = fast_alns().solve(inst, form, SolveOptions(seed=seed, time_limit=60))
    if opt is None:
        assert res.plan is None
        return
    assert res.plan is not None and verify_plan(inst, form, res.plan, res.objective).ok
    assert res.objective <= opt + 1e-6


def test_time_limit_returns_a_verified_plan():
    """A limit far below what the search needs: it stops and returns a plan that passes."""
    inst = load_instance(ROOT / "instances" / "chicago-sketch-fleet10.json")
    res = solve(get_backend("alns"), inst, "taop-dp", seed=0, time_limit=0.05)
    assert res.termination in (TerminationCondition.TIME_LIMIT, TerminationCondition.COMPLETED)


def test_chao_top_never_above_published():
    inst = instance_from_chao(CHAO / "p2.3.d.txt")
    res = solve(get_backend("alns"), inst, "top", seed=0, time_limit=0.5)
    assert res.objective <= 105 + 1e-6          # proven optimum (known_values.csv)


def _search(inst, name):
    data = ProblemData.build(inst, get_formulation(name).declare())
    pb = FastProblem(data)
    search = Search(pb, evaluators.compile_objective(data.declaration, pb))
    if search.dense is None:
        search.segments.step = pb.chain_step
    search.state.set_routes(start_routes(pb))
    search.improve(True, float("inf"))
    return data, search


@pytest.mark.parametrize("name", ["taop-dp", "otop-rv"])
def test_destroy_and_repair_keep_every_rule(name):
    """Each operator, applied 25 times with a seeded generator: the plan passes the verifier,
    the counters equal a fresh recount, the evaluator equals the formulation's evaluate."""
    inst = load_instance(SIOUX)
    data, search = _search(inst, name)
    form, rng, state = get_formulation(name), random.Random(5), search.state
    applied = 0
    for op in operators.ROAD_DESTROY:
        for _ in range(25):
            touched = op(search, rng)
            if touched is None:
                continue
            applied += 1
            assert set(touched) <= set(range(len(state.routes)))
            operators.Repair(0.3, sequential=True)(search, touched, rng, float("inf"))
            plan = search.plan()
            value = form.evaluate(inst, plan)
            assert verify_plan(inst, form, plan, value).ok, op.__name__
            pc, vc = list(state.pc), list(state.vc)
            state.set_routes(state.copy_routes())
            assert (pc, vc) == (state.pc, state.vc), op.__name__
            assert search.value() == pytest.approx(value, abs=1e-6), op.__name__
    assert applied > 0


def _engine(path: Path):
    inst = instance_from_chao(path)
    data, search = _search(inst, "top")
    assert search.dense is not None                      # Chao TOP: the dense engine's case
    engine = DenseEngine(search.problem, search.objective.prizes)
    engine.set_routes(start_routes(search.problem))
    return inst, search, engine


def _check_engine(inst, search, engine) -> None:
    """Budgets, vertex-once, lengths / free set against a recount, value = evaluate."""
    form = get_formulation("top")
    search.state.set_routes(engine.export())
    plan = search.plan()
    value = form.evaluate(inst, plan)
    assert verify_plan(inst, form, plan, value).ok
    fresh = DenseEngine(search.problem, search.objective.prizes)
    fresh.set_routes(engine.export())
    assert engine.length == pytest.approx(fresh.length)
    assert (engine.free == fresh.free).all()
    depots = sum(inst.prizes.get(v, 0.0) for v in inst.depots)
    assert engine.value() + depots == pytest.approx(value)


@pytest.mark.parametrize("op", DENSE_DESTROY, ids=lambda f: f.__name__)
def test_dense_engine_keeps_every_rule(op):
    """Each dense destroy operator then each repair, 20 times: the plan passes the verifier and
    the engine's caches equal a fresh recount."""
    inst, search, engine = _engine(CHAO / "p3.4.k.txt")
    engine.improve(list(range(len(engine.routes))), None, 0.0)
    rng, gen = random.Random(3), np.random.default_rng(3)
    applied = 0
    for i in range(20):
        touched = op(engine, rng)
        if not touched:
            continue
        applied += 1
        engine.improve(touched, gen, *DENSE_REPAIRS[i % len(DENSE_REPAIRS)])
        _check_engine(inst, search, engine)
    assert applied > 0


def test_dense_local_search_moves():
    """2-opt / or-opt, replacement, relocation and 2-opt* (compiled, :mod:`.dense_jit`) each keep
    the rules and never lengthen (2-opt / or-opt, relocation, 2-opt*) or lose prize (replacement)."""
    inst, search, engine = _engine(CHAO / "p4.3.e.txt")
    R, cnt, length, budget = engine.pack()
    dense_jit.fill(engine.D, engine.cand, engine.cprize, R, cnt, length, budget, engine.free,
                   np.ones(len(engine.cand), dtype=bool), 1.0, 1.0, engine.tiny, np.zeros(len(cnt), dtype=bool))
    for k in range(len(cnt)):
        before = length[k]
        dense_jit.two_opt(engine.D, R, cnt, length, k)
        assert length[k] <= before + 1e-9
        engine.unpack(R, cnt, length)
        value = engine.value()
        dense_jit.replace(engine.D, engine.cand, engine.cpos, engine.cprize, R, cnt, length, budget, engine.free, k)
        engine.unpack(R, cnt, length)
        assert engine.value() >= value
    total = length.sum()
    while dense_jit.relocate(engine.D, R, cnt, length, budget)[0] >= 0 or \
            dense_jit.cross(engine.D, R, cnt, length, budget)[0] >= 0:
        assert length.sum() < total
        total = length.sum()
    engine.unpack(R, cnt, length)
    _check_engine(inst, search, engine)


def test_dense_same_seed_same_plan():
    inst = instance_from_chao(CHAO / "p3.4.k.txt")
    backend = AlnsBackend(patience=60, restart=20, dense_pool_every=100)
    a = solve(backend, inst, "top", seed=2, time_limit=120)
    b = solve(backend, inst, "top", seed=2, time_limit=120)
    assert a.termination is b.termination is TerminationCondition.COMPLETED
    assert a.plan == b.plan
    assert a.info["pool_mips"] > 0                       # the MIP step ran, and is deterministic


@pytest.mark.parametrize("name", ["p2.2.i", "p2.3.j", "p3.4.s"])
def test_dense_never_above_known_optimum(name):
    known = {"p2.2.i": 230, "p2.3.j": 200, "p3.4.s": 670}      # proven optima (known_values.csv)
    inst = instance_from_chao(CHAO / f"{name}.txt")
    res = solve(fast_alns(), inst, "top", seed=0, time_limit=120)
    assert res.objective <= known[name] + 1e-6


@pytest.mark.parametrize("name", ["taop-dp", "taop", "top", "top-dp"])
def test_pool_values_are_the_evaluator_values(name):
    """A plan's per-route values add up to the evaluator's value (up to the depot constant)."""
    inst = instance_from_chao(CHAO / "p2.3.d.txt") if name.startswith("top") else load_instance(SIOUX)
    if name == "top-dp":
        inst = replace(inst, decay=40.0)
    _, search = _search(inst, name)
    value = route_valuer(search.objective, search.problem)
    assert value is not None
    pb = search.problem
    depots = sum(pb.prize[v] for v in range(pb.n) if pb.depot[v]) if name.startswith("top") else 0.0
    total = sum(value(k, r) for k, r in enumerate(search.state.routes))
    assert total + depots == pytest.approx(search.value())


def test_no_pool_for_coupled_objectives():
    _, search = _search(load_instance(SIOUX), "otop-rv")
    assert route_valuer(search.objective, search.problem) is None


def test_pool_mip_recombines_routes():
    """Two plans, each with one good route: the MIP takes the good route of each, keeps the
    sharing rule, and is never worse than the plan it starts from."""
    inst = load_instance(SIOUX)
    form = get_formulation("taop-dp")
    _, search = _search(inst, "taop-dp")
    pb, state = search.problem, search.state
    pool = RoutePool(pb, route_valuer(search.objective, pb))
    search.improve(False, float("inf"))
    good = state.copy_routes()
    plans = [[good[0], start_routes(pb)[1]], [start_routes(pb)[0], good[1]]]
    for plan in plans:
        pool.add(plan)
    got = pool.solve(plans[0], 10.0)
    assert got is not None
    state.set_routes(got[1])
    assert not any(state.conflicts(k) for k in range(len(got[1])))
    assert search.value() == pytest.approx(got[0])
    assert got[0] >= max(sum(route_valuer(search.objective, pb)(k, r) for k, r in enumerate(p)) for p in plans) - 1e-9
    assert form.evaluate(inst, state.plan()) == pytest.approx(search.value())
    assert pool.solve(plans[0], 10.0) is None                # nothing new since the last solve


def test_fast_problem_matches_the_heuristic_problem():
    data = ProblemData.build(load_instance(SIOUX), get_formulation("taop-dp").declare())
    slow, fast = Problem(data), FastProblem(data)
    assert [x for r in fast.dist for x in r] == pytest.approx([x for r in slow.dist for x in r])
    assert sum(fast.chain_step) < fast.n


def test_roulette_wheel_favours_the_scoring_operator():
    wheel, rng = RouletteWheel(2, segment=10), random.Random(0)
    for _ in range(200):
        i = wheel.pick(rng)
        wheel.reward(i, "best" if i == 0 else "rejected")
    assert wheel.weights[0] > 5 * wheel.weights[1]
    assert wheel.weights[1] >= wheel.floor


def test_annealing_accepts_better_and_cools():
    acc, rng = Annealing(start=0.1, cooling=0.5), random.Random(0)
    acc.reheat(10.0)
    assert acc.temperature == pytest.approx(1.0)
    assert acc(5.0, 4.0, rng)
    assert acc.temperature == pytest.approx(0.5)
    for _ in range(60):
        acc(0.0, 0.0, rng)
    assert not acc(0.0, 1.0, rng)              # frozen: a worse plan is refused


def test_iteration_outcome_classes():
    # a new best counts as best even when the annealing rejects the move; otherwise acceptance decides
    assert iteration_outcome(True, False, True) == "best"
    assert iteration_outcome(True, True, False) == "best"
    assert iteration_outcome(False, True, True) == "better"
    assert iteration_outcome(False, True, False) == "accepted"
    assert iteration_outcome(False, False, True) == "rejected"
