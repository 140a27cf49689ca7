"""The ``greedy`` heuristic backend (taopdp.backends.heuristic): feasibility, determinism,
delta evaluators, swappable acceptance / perturbation, quality.

Brute force (every combination of budget-feasible simple paths) gives the optimum of small random
instances; greedy must never exceed it and should usually reach it. The Sioux Falls optimum of
TAOP-DP is recomputed here by enumerating both UAVs' paths (~1000 each). Every delta a move
reports is checked against the declaration's ``evaluate`` for every term type.
"""

from __future__ import annotations

import csv
import itertools
import math
import random
from dataclasses import replace
from pathlib import Path

import pytest
from brute_force import brute_force_optimum, simple_paths

from taopdp.backends import get_backend
from taopdp.backends.heuristic import GreedyBackend
from taopdp.backends.heuristic.acceptance import ThresholdAcceptance, improving_only
from taopdp.backends.heuristic.evaluators import Sum
from taopdp.backends.heuristic.moves import Exchanges, Replace, SegmentReplacement, TwoOpt
from taopdp.backends.heuristic.perturbation import Ruin
from taopdp.backends.heuristic.search import Search
from taopdp.backends.heuristic.start import start_routes
from taopdp.backends.problem import ProblemData
from taopdp.errors import UnsupportedError
from taopdp.formulations import PAIR_ONCE, REPEATABLE, VERTEX_ONCE, compose, get_formulation
from taopdp.formulations.terms import PairProfit, RepeatedPairProfit, VertexPrize
from taopdp.instance import UAV, Instance, load_instance
from taopdp.network import Edge, Node, RoadNetwork
from taopdp.plan import Plan, Route, SolutionStatus, SolveOptions, TerminationCondition
from taopdp.verify import verify_plan

ROOT = Path(__file__).resolve().parents[2]
SIOUX = ROOT / "instances" / "sioux.json"
CHAO = ROOT / "data" / "benchmarks" / "top_chao1996"
FORMULATIONS = ("taop-dp", "taop", "otop-rv", "top", "top-dp")
#: one declaration per term type and variant, and sums of two terms
DECLARED = {
    "pair-decay": compose("pair-decay", PairProfit(decay=True), sharing=PAIR_ONCE),
    "pair": compose("pair", PairProfit(decay=False), sharing=PAIR_ONCE),
    "pair-decay-rv": compose("pair-decay-rv", PairProfit(decay=True), sharing=REPEATABLE),
    "repeated": compose("repeated", RepeatedPairProfit(beta=0.8), sharing=REPEATABLE),
    "prize": compose("prize", VertexPrize(decay=False), sharing=VERTEX_ONCE),
    "prize-decay": compose("prize-decay", VertexPrize(decay=True), sharing=VERTEX_ONCE),
    "pair+prize": compose("pair+prize", PairProfit(decay=True), VertexPrize(decay=False), sharing=PAIR_ONCE),
    "prize-decay+pair": compose("prize-decay+pair", VertexPrize(decay=True), PairProfit(decay=False),
                                sharing=VERTEX_ONCE),
}


# -- instance builders ---------------------------------------------------------------------------
def random_instance(rng: random.Random, n: int, n_uavs: int, *, p_edge: float = 0.5,
                    closed: bool = False) -> Instance:
    """Connected random undirected road graph (both directions, own weight each), random prizes."""
    pts = {i: (rng.uniform(0, 100), rng.uniform(0, 100)) for i in range(1, n + 1)}
    und = {(i, i + 1) for i in range(1, n)}                      # a path keeps it connected
    und |= {(a, b) for a, b in itertools.combinations(pts, 2) if rng.random() < p_edge}
    edges = []
    for a, b in sorted(und):
        ln = math.dist(pts[a], pts[b]) * rng.uniform(1.0, 1.3)
        edges += [Edge(f"{a}-{b}", a, b, ln), Edge(f"{b}-{a}", b, a, ln)]
    net = RoadNetwork(tuple(Node(i, *pts[i]) for i in pts), tuple(edges), crs="xy")
    uavs = []
    for k in range(n_uavs):
        s = rng.randint(1, n)
        e = s if closed else rng.choice([v for v in pts if v != s])
        uavs.append(UAV(f"u{k}", s, e, rng.uniform(1.0, 2.0), rng.uniform(80, 250)))
    weights = tuple(float(rng.randint(0, 5)) for _ in edges)
    prizes = {v: float(rng.randint(0, 9)) for v in pts}
    return Instance("random", net, tuple(uavs), weights, decay=rng.uniform(50, 300), prizes=prizes)


def chao_instance(path: Path) -> Instance:
    """Chao et al. (1996) TOP file: complete graph, Euclidean lengths, speed 1, budget tmax."""
    lines = path.read_text().split("\n")
    n, m, tmax = int(lines[0].split()[1]), int(lines[1].split()[1]), float(lines[2].split()[1])
    pts = [tuple(map(float, line.split())) for line in lines[3:3 + n]]
    nodes = tuple(Node(i, x, y) for i, (x, y, _) in enumerate(pts))
    edges = tuple(Edge(f"{a}-{b}", a, b, math.dist(pts[a][:2], pts[b][:2]))
                  for a in range(n) for b in range(n) if a != b)
    net = RoadNetwork(nodes, edges, crs="xy")
    prizes = {i: s for i, (_, _, s) in enumerate(pts) if s}
    uavs = tuple(UAV(f"u{k}", 0, n - 1, 1.0, tmax) for k in range(m))
    return Instance(path.stem, net, uavs, (0.0,) * len(edges), prizes=prizes)


def sioux_taop_dp_optimum(inst: Instance) -> float:
    """Route profits of TAOP-DP are separable; best pair of paths with disjoint edge pairs."""
    form = get_formulation("taop-dp")
    net = inst.network
    sides = []
    for u in inst.uavs:
        rows = []
        for r in simple_paths(inst, u):
            plan = Plan((Route(u.id, r),))
            pairs = [net.pair_id[net.edge_index(a, b)] for a, b in zip(r, r[1:], strict=False)]
            if len(set(pairs)) < len(pairs):        # out-and-back tour: eq. 5 forbids it
                continue
            mask = sum(1 << p for p in pairs)
            rows.append((form.route_profits(inst, plan)[u.id], mask))
        sides.append(sorted(rows, reverse=True))
    (a_side, b_side), best = sides, -math.inf
    for va, ma in a_side:
        if va + b_side[0][0] <= best:
            break
        for vb, mb in b_side:
            if va + vb <= best:
                break
            if not ma & mb:
                best = va + vb
                break
    return best


def search_for(inst, form, **kw) -> Search:
    """A search on ``inst`` for ``form``'s declaration (the backend's own construction)."""
    return GreedyBackend(**kw).search(ProblemData.build(inst, form.declare()))


def started(inst, form, **kw) -> Search | None:
    """:func:`search_for` with its start plan set, ``None`` if there is none."""
    s = search_for(inst, form, **kw)
    if s.problem.unreachable_uavs():
        return None
    routes = start_routes(s.problem)
    if routes is None:
        return None
    s.state.set_routes(routes)
    return s


def solve(inst, name, seed=0, backend=None, **opts):
    form = get_formulation(name) if isinstance(name, str) else name
    res = (backend or get_backend("greedy")).solve(inst, form, SolveOptions(seed=seed, **opts))
    if res.plan is not None:
        verdict = verify_plan(inst, form, res.plan, res.objective)
        assert verdict.ok, verdict.violations
    return res


# -- tests -------------------------------------------------------------------------------------------
def test_registered_and_declared():
    b = get_backend("greedy")
    assert isinstance(b, GreedyBackend)
    assert b.name == "greedy" and not b.exact and b.available()
    assert b.formulations == frozenset(FORMULATIONS)


def test_objective_compiled_per_term():
    """One evaluator per term, a Sum for several; a decaying prize needs vertex-once sharing."""
    inst = random_instance(random.Random(1), 6, 2)
    assert not isinstance(search_for(inst, get_formulation("top-dp")).objective, Sum)
    s = search_for(inst, DECLARED["pair+prize"])
    assert isinstance(s.objective, Sum) and len(s.objective.parts) == 2 and s.objective.time_dependent
    bad = compose("prize-decay-rv", VertexPrize(decay=True), sharing=REPEATABLE)
    with pytest.raises(UnsupportedError, match=r"VertexPrize\(decay=True\) without the vertex-once"):
        solve(inst, bad)
    assert not get_backend("greedy").supports(bad)


@pytest.mark.parametrize("name", list(FORMULATIONS) + list(DECLARED))
def test_incremental_value_matches_evaluate(name):
    """The search's own objective equals formulation.evaluate in every visited state."""
    rng = random.Random(7)
    form = DECLARED.get(name) or get_formulation(name)
    perturb = Ruin()
    for trial in range(6):
        inst = random_instance(rng, 7, 2, closed=trial % 3 == 0)
        s = started(inst, form)
        if s is None:
            continue
        for step in range(8):
            if step % 2:
                perturb(s, rng)
            else:
                s.improve(step == 0, math.inf, rng, 0.5)
            plan = s.plan()
            assert not form.violations(inst, plan), (plan, form.violations(inst, plan))
            assert s.value() == pytest.approx(form.evaluate(inst, plan), abs=1e-9)


@pytest.mark.parametrize("name", list(FORMULATIONS) + list(DECLARED))
def test_cached_segment_searches_match_fresh_ones(name):
    """The segment replacement's cached searches return what a fresh search returns, in every
    visited state (moves, perturbations, whole routes set back), with and without chain steps."""
    rng = random.Random(11)
    form = DECLARED.get(name) or get_formulation(name)
    perturb = Ruin()
    for trial in range(6):
        # sparse graphs keep searches far from a move; budgets tight or loose
        inst = random_instance(rng, 14, 2, p_edge=0.15, closed=trial % 3 == 0)
        inst = replace(inst, uavs=tuple(replace(u, budget=(1 + trial % 2) * u.budget) for u in inst.uavs))
        s = started(inst, form)
        if s is None:
            continue
        if trial % 3 == 1:
            s.segments.step = [rng.randint(0, 1) for _ in range(s.problem.n)]
        saved = s.state.copy_routes()
        for step in range(30):
            if step % 10 == 8:
                perturb(s, rng)
            elif step % 10 == 9:
                s.state.set_routes(saved)
            else:                       # one move at a time: searches kept across each move
                move = s.sweep(step % 10 < 4, rng, 0.5)
                if move is not None:
                    move.apply(s.state)
                saved = s.state.copy_routes()
            st, seg = s.state, s.segments
            fresh = SegmentReplacement(s.objective, seg.dfs_cap)
            fresh.M, fresh.span, fresh.step = seg.M, seg.span, seg.step
            for k in range(len(st.routes)):
                for p, q in seg.segments(st, k):
                    for ratio, f in ((False, 1.0), (True, 1.0), (True, 1.3)):
                        assert seg.best(st, k, p, q, ratio, -math.inf, f) == \
                            fresh.best(st, k, p, q, ratio, -math.inf, f), (k, p, q, ratio)
            st.watchers.remove(fresh)


def detours(budget: float) -> Instance:
    """A path 0 - 1 - ... - 9 (10 m edges) with detours 0 - 10 - 1 and 7 - 11 - 8 (2 m longer)."""
    und = [(i, i + 1, 10.0) for i in range(9)] + [(0, 10, 6.0), (10, 1, 6.0), (7, 11, 6.0), (11, 8, 6.0)]
    edges = tuple(Edge(f"{a}-{b}{d}", *((a, b) if d else (b, a)), ln) for a, b, ln in und for d in (0, 1))
    net = RoadNetwork(tuple(Node(i, float(i), 0.0) for i in range(12)), edges, crs="xy")
    weights = tuple(1.0 if max(e.tail, e.head) < 10 else 3.0 for e in edges)
    return Instance("detours", net, (UAV("a", 0, 9, 1.0, budget),), weights, decay=500.0)


def test_cached_segment_search_rechecks_the_slack():
    """A cached search before a move is used again only if the move left its slack in range: a
    detour that fitted before a later detour took the slack fits no more."""
    s = search_for(detours(93.0), get_formulation("taop"), max_interior=1, max_span=1)
    st, seg = s.state, s.segments
    st.set_routes([list(range(10))])
    assert seg.best(st, 0, 0, 1, False, -math.inf).seg == [0, 10, 1]
    st.replace(0, 7, 8, [7, 11, 8])                   # slack 3 m -> 1 m
    assert seg.best(st, 0, 0, 1, False, -math.inf).seg == [0, 1]    # only the edge itself


def test_cached_segment_search_after_a_move_is_priced_again():
    """A cached search after a move moves with its segment and is priced at the new times."""
    s = search_for(detours(95.0), get_formulation("taop-dp"), max_interior=1, max_span=1)
    st, seg = s.state, s.segments
    st.set_routes([list(range(10))])
    before = seg.best(st, 0, 7, 8, False, -math.inf)
    st.replace(0, 0, 1, [0, 10, 1])                   # 2 m longer before it: later arrivals
    got = seg.best(st, 0, 8, 9, False, -math.inf)
    fresh = SegmentReplacement(s.objective, seg.dfs_cap)
    fresh.M, fresh.span = seg.M, seg.span
    assert got == fresh.best(st, 0, 8, 9, False, -math.inf)
    assert got.seg == before.seg == [7, 11, 8] and got.gain != before.gain


@pytest.mark.parametrize("name", FORMULATIONS)
def test_never_above_brute_force_and_usually_optimal(name):
    rng = random.Random(2024)
    form = get_formulation(name)
    hits = total = 0
    for trial in range(12):
        inst = random_instance(rng, 6, 1 + trial % 2, closed=trial % 4 == 3)
        opt = brute_force_optimum(inst, form)
        res = solve(inst, name, seed=trial)
        if opt is None:
            assert res.plan is None
            continue
        assert res.plan is not None, res.message
        assert res.objective <= opt + 1e-9
        total += 1
        hits += res.objective >= opt - 1e-6
    assert total >= 8 and hits >= total - 1, (hits, total)


def test_infeasible_is_proved():
    net = RoadNetwork((Node(1, 0, 0), Node(2, 100, 0)),
                      (Edge("a", 1, 2, 100.0), Edge("b", 2, 1, 100.0)), crs="xy")
    inst = Instance("line", net, (UAV("u", 1, 2, 1.0, 99.0),), (1.0, 1.0))
    for name in FORMULATIONS:
        res = solve(inst, name)
        assert res.termination is TerminationCondition.INFEASIBLE
        assert res.status is SolutionStatus.NO_SOLUTION and res.plan is None
        assert "shortest path" in res.message


def test_disconnected_end_is_infeasible():
    net = RoadNetwork((Node(1, 0, 0), Node(2, 100, 0), Node(3, 5, 5)),
                      (Edge("a", 1, 2, 100.0), Edge("b", 2, 1, 100.0)), crs="xy")
    inst = Instance("cut", net, (UAV("u", 1, 3, 1.0, 1e6),), (1.0, 1.0))
    res = solve(inst, "taop-dp")
    assert res.termination is TerminationCondition.INFEASIBLE and "unreachable" in res.message


def triangle(budget: float, weights=(1.0,) * 6) -> Instance:
    """1-2-3 triangle, 100 m sides, both directions; one UAV 1 -> 1 at 1 m/s."""
    nodes = (Node(1, 0, 0), Node(2, 100, 0), Node(3, 50, 80))
    edges = []
    for a, b in ((1, 2), (2, 3), (1, 3)):
        edges += [Edge(f"{a}-{b}", a, b, 100.0), Edge(f"{b}-{a}", b, a, 100.0)]
    return Instance("tri", RoadNetwork(nodes, tuple(edges), crs="xy"), (UAV("u", 1, 1, 1.0, budget),),
                    tuple(weights), decay=1000.0, prizes={2: 5.0, 3: 1.0})


def test_closed_tour():
    # budget 300: the triangle 1-2-3-1 (no 2-cycle 1-2-1: eq. 5 forbids the pair twice)
    res = solve(triangle(300.0), "taop")
    assert res.objective == pytest.approx(6.0)
    vs = res.plan.route("u").vertices
    assert vs[0] == vs[-1] == 1 and len(vs) == 4
    # taop-dp: (2 - 0.2) + (2 - 0.4) + (2 - 0.6) = 4.8
    assert solve(triangle(300.0), "taop-dp").objective == pytest.approx(4.8)
    # otop-rv: the tour (6 * 0.5^0.8 = 3.45) beats the out-and-back 1-2-1 (q = 1 on {1,2}: 2)
    assert solve(triangle(300.0), "otop-rv").objective == pytest.approx(6 * 0.5 ** 0.8)
    # top: the tour 1-2-3-1 collects 5 + 1
    assert solve(triangle(300.0), "top").objective == pytest.approx(6.0)


def test_closed_tour_out_and_back_and_stay():
    # budget 250: no triangle; otop-rv flies 1-2-1 (pair {1,2} twice, q = 1): w = 2
    assert solve(triangle(250.0), "otop-rv").plan.route("u").vertices in ((1, 2, 1), (1, 3, 1))
    assert solve(triangle(250.0), "otop-rv").objective == pytest.approx(2.0)
    # taop: eq. 5 forbids the out-and-back, so the UAV stays
    res = solve(triangle(250.0), "taop")
    assert res.plan.route("u").vertices == (1,) and res.objective == 0.0
    # budget 50: nothing reachable, stay
    assert solve(triangle(50.0), "top").plan.route("u").vertices == (1,)


def test_pair_once_shares_edges_between_uavs():
    """Two UAVs 1 -> 3 on the triangle: one flies 1-3, the other 1-2-3 (not 1-3 again)."""
    inst = triangle(1000.0)
    inst = inst.with_uavs([UAV("a", 1, 3, 1.0, 1000.0), UAV("b", 1, 3, 1.0, 1000.0)])
    res = solve(inst, "taop")
    assert res.objective == pytest.approx(6.0)
    assert sorted(len(r.vertices) for r in res.plan.routes) == [2, 3]


def test_start_plan_by_negotiation():
    """Both UAVs 1 -> 4: the shortest path 1-2-3-4 of the first leaves the second no way out, in
    either order; negotiated congestion finds 1-2-4 + 1-3-4."""
    pts = {1: (0, 0), 2: (1, 1), 3: (1, -1), 4: (2, 0)}
    edges = []
    for a, b, ln in ((1, 2, 1.0), (2, 3, 1.0), (3, 4, 1.0), (1, 3, 2.5), (2, 4, 2.5)):
        edges += [Edge(f"{a}-{b}", a, b, ln), Edge(f"{b}-{a}", b, a, ln)]
    net = RoadNetwork(tuple(Node(i, *p) for i, p in pts.items()), tuple(edges), crs="xy")
    inst = Instance("trap", net, (UAV("a", 1, 4, 1.0, 4.0), UAV("b", 1, 4, 1.0, 4.0)),
                    (1.0,) * len(edges), decay=100.0)
    res = solve(inst, "taop")
    assert res.objective == pytest.approx(8.0)
    assert sorted(r.vertices for r in res.plan.routes) == [(1, 2, 4), (1, 3, 4)]


def test_no_start_plan_is_not_called_infeasible():
    """Two UAVs 1 -> 2 over a single edge: eq. 5 makes it infeasible, which greedy cannot prove."""
    net = RoadNetwork((Node(1, 0, 0), Node(2, 1, 0)), (Edge("a", 1, 2, 1.0), Edge("b", 2, 1, 1.0)),
                      crs="xy")
    inst = Instance("bridge", net, (UAV("a", 1, 2, 1.0, 5.0), UAV("b", 1, 2, 1.0, 5.0)), (1.0, 1.0))
    res = solve(inst, "taop-dp")
    assert res.termination is TerminationCondition.COMPLETED
    assert res.plan is None and res.status is SolutionStatus.NO_SOLUTION
    assert "not proven" in res.message
    assert solve(inst, "otop-rv").objective == pytest.approx(2.0)      # sharing allowed there


def test_same_seed_same_plan():
    inst = load_instance(SIOUX)
    for name in ("taop-dp", "otop-rv"):
        a, b = solve(inst, name, seed=3), solve(inst, name, seed=3)
        assert a.plan == b.plan and a.objective == b.objective
    rng = random.Random(5)
    inst = random_instance(rng, 8, 2)
    for name in ("top", "top-dp"):
        assert solve(inst, name, seed=11).plan == solve(inst, name, seed=11).plan


def test_time_limit_returns_the_start_plan():
    inst = load_instance(SIOUX)
    res = solve(inst, "taop-dp", time_limit=1e-9)
    assert res.termination is TerminationCondition.TIME_LIMIT
    assert res.status is SolutionStatus.FEASIBLE and res.plan is not None


def test_sioux_taop_dp_within_one_percent():
    inst = load_instance(SIOUX)
    opt = sioux_taop_dp_optimum(inst)
    assert opt == pytest.approx(19.82247, abs=1e-4)
    res = solve(inst, "taop-dp", seed=0)
    assert res.termination is TerminationCondition.COMPLETED
    assert opt * 0.99 <= res.objective <= opt + 1e-9
    assert res.wall_time < 10


def test_dense_moves_match_the_generic_search():
    """Vectorised TOP moves (insert/remove/replace, 2-opt) agree with the generic search."""
    rng = random.Random(3)
    pts = [(rng.uniform(0, 20), rng.uniform(0, 20)) for _ in range(14)]
    nodes = tuple(Node(i, *p) for i, p in enumerate(pts))
    edges = tuple(Edge(f"{a}-{b}", a, b, math.dist(pts[a], pts[b]))
                  for a in range(14) for b in range(14) if a != b)
    net = RoadNetwork(nodes, edges, crs="xy")
    inst = Instance("dense", net, (UAV("a", 0, 13, 1.0, 60.0), UAV("b", 0, 13, 1.0, 60.0)),
                    (0.0,) * len(edges), prizes={i: float(rng.randint(1, 9)) for i in range(1, 13)})
    s = search_for(inst, get_formulation("top"), max_interior=1, max_span=3)
    assert s.dense is not None and s.two_opt.dense is s.dense
    st = s.state
    st.set_routes([[0, 3, 7, 1, 13], [0, 5, 2, 13]])
    free = s.dense.free(st)
    for k in range(2):
        for ratio in (False, True):
            fast = s.dense.best(st, k, ratio, -math.inf, free, None, 0.0)
            slow = [s.segments.best(st, k, p, q, ratio, -math.inf) for p, q in s.segments.segments(st, k)]
            slow = max((c for c in slow if c is not None), key=lambda c: c.key, default=None)
            assert (fast is None) == (slow is None)
            if fast is not None:
                assert fast.key == pytest.approx(slow.key, rel=1e-9)
        # 2-opt: brute force over reversals
        r = st.routes[k]
        best = min((s.problem.length(r[:p + 1] + r[q - 1:p:-1] + r[q:]) - st.cum[k][-1], p, q)
                   for p in range(len(r) - 3) for q in range(p + 3, len(r)))
        got = s.two_opt.best(st, k, -math.inf)
        assert got.dlen == pytest.approx(best[0])
        generic = TwoOpt(s.objective).best(st, k, -math.inf)      # the loop over reversals
        assert generic.dlen == pytest.approx(best[0]) and generic.gain == 0.0


def complete_instance(rng, n, m, budget, decay=None):
    pts = [(rng.uniform(0, 30), rng.uniform(0, 30)) for _ in range(n)]
    edges = tuple(Edge(f"{a}-{b}", a, b, math.dist(pts[a], pts[b]))
                  for a in range(n) for b in range(n) if a != b)
    net = RoadNetwork(tuple(Node(i, *p) for i, p in enumerate(pts)), edges, crs="xy")
    return Instance("dense", net, tuple(UAV(f"u{k}", 0, n - 1, 1.0, budget) for k in range(m)),
                    (0.0,) * len(edges), prizes={i: float(rng.randint(1, 9)) for i in range(1, n - 1)},
                    decay=decay if decay is not None else 900.0)


@pytest.mark.parametrize("name", ["top", "top-dp"])
def test_dense_search_states_are_consistent(name):
    """TOP on a complete graph (vectorised moves, cached between sweeps) and TOP-DP (generic
    moves there: the vectorised ones assume no decay): every state feasible, its value equal to
    evaluate, and a local optimum stays one when the cache is dropped."""
    rng = random.Random(9)
    inst = complete_instance(rng, 25, 3, 70.0, decay=140.0)
    form = get_formulation(name)
    s = started(inst, form)
    assert s is not None and s.problem.dense
    assert (s.dense is not None) == (name == "top")
    perturb = Ruin()
    for step in range(10):
        if step % 2:
            perturb(s, rng)
        else:
            assert s.improve(step % 4 == 0, math.inf, rng, 0.5)
            if step % 4:
                if s.dense is not None:
                    s.dense.reset()
                assert s.sweep(False) is None
        plan = s.plan()
        assert not form.violations(inst, plan)
        assert s.value() == pytest.approx(form.evaluate(inst, plan))


def applied(s: Search, move) -> Plan:
    """The plan after ``move``; the state is left unchanged."""
    saved = s.state.copy_routes()
    move.apply(s.state)
    plan = s.plan()
    s.state.set_routes(saved)
    return plan


@pytest.mark.parametrize("name", list(DECLARED) + ["top-dp"])
def test_move_deltas_match_evaluate(name):
    """Every move's reported gain equals the change of ``evaluate`` (delta evaluators of each term
    type: segment replacements for every segment, 2-opt, route exchanges; also on dense graphs)."""
    form = DECLARED.get(name) or get_formulation(name)
    rng = random.Random(11)
    checked = 0
    for trial in range(8):
        inst = (complete_instance(rng, 9, 2, 60.0, decay=80.0) if trial % 4 == 3 else
                random_instance(rng, 7, 2, closed=trial % 3 == 0))
        s = started(inst, form, max_interior=2, max_span=3)
        if s is None:
            continue
        st, perturb = s.state, Ruin()
        for step in range(3):
            before = form.evaluate(inst, s.plan())
            assert not form.violations(inst, s.plan()), (trial, step)
            assert s.value() == pytest.approx(before, abs=1e-9)
            moves = [s.segments.best(st, k, p, q, False, -math.inf)
                     for k in range(len(st.routes)) for p, q in s.segments.segments(st, k)]
            moves += [TwoOpt(s.objective).best(st, k, -math.inf) for k in range(len(st.routes))]
            moves += list(Exchanges(s.objective).all(st))
            for m in moves:
                if m is None:
                    continue
                plan = applied(s, m)
                assert not form.violations(inst, plan), (m, form.violations(inst, plan))
                assert form.evaluate(inst, plan) - before == pytest.approx(m.gain, abs=1e-9), m
                assert m.dlen == pytest.approx(sum(st.problem.length(r) for r in _routes(s, plan))
                                               - sum(c[-1] for c in st.cum), abs=1e-9)
                checked += 1
            s.improve(step == 0, math.inf, rng, 0.5)
            perturb(s, rng)
    assert checked > 50


def _routes(s: Search, plan: Plan) -> list[list[int]]:
    idx = {v: i for i, v in enumerate(s.problem.ids)}
    return [[idx[v] for v in r.vertices] for r in plan.routes]


def test_dense_prize_moves_are_exact_gains():
    """The vectorised TOP moves report the change of evaluate."""
    rng = random.Random(4)
    inst = complete_instance(rng, 16, 2, 60.0)
    form = get_formulation("top")
    s = started(inst, form)
    s.improve(True, math.inf)
    before = form.evaluate(inst, s.plan())
    for k in range(2):
        m = s.dense.best(s.state, k, False, -math.inf, s.dense.free(s.state), None, 0.0)
        assert isinstance(m, Replace)
        assert form.evaluate(inst, applied(s, m)) - before == pytest.approx(m.gain, abs=1e-9)


class Recorder:
    """An acceptance criterion that records its decisions."""

    def __init__(self, inner):
        self.inner, self.calls = inner, []

    def __call__(self, candidate, current, best, it, n):
        ok = self.inner(candidate, current, best, it, n)
        self.calls.append((candidate, current, ok))
        return ok


def test_acceptance_is_swappable():
    """Threshold acceptance keeps some worse plans; accept-only-improvements never does, takes
    another path (its log differs) and still returns a verified plan."""
    inst = load_instance(SIOUX)
    runs = {}
    for label, inner in (("threshold", ThresholdAcceptance()), ("improving", improving_only)):
        rec = Recorder(inner)
        res = solve(inst, "taop-dp", seed=2, backend=GreedyBackend(accept=rec))
        assert res.plan is not None and rec.calls
        runs[label] = (res, rec.calls)
    assert any(ok and c < cur for c, cur, ok in runs["threshold"][1])
    assert not any(ok and c <= cur for c, cur, ok in runs["improving"][1])
    assert runs["threshold"][0].log != runs["improving"][0].log
    assert runs["improving"][0].objective <= sioux_taop_dp_optimum(inst) + 1e-9


def test_perturbation_is_swappable():
    """A perturbation that does nothing leaves the ILS at its first local optimum."""
    inst = load_instance(SIOUX)
    calls = []

    def idle(search, rng):
        calls.append(len(search.state.routes))

    res = solve(inst, "taop-dp", seed=0, backend=GreedyBackend(perturb=idle, patience=5))
    assert len(calls) == 5 and res.plan is not None
    assert res.objective == pytest.approx(float(res.log.split("local optimum ")[1].split()[0]), abs=1e-6)


def test_chao_instance_near_best_known():
    known = {r["instance"]: float(r["best_known"]) for r in csv.DictReader(
        (CHAO / "known_values.csv").open())}
    inst = chao_instance(CHAO / "p1.2.h.txt")
    res = solve(inst, "top", seed=0)
    assert known["p1.2.h"] * 0.95 <= res.objective <= known["p1.2.h"]
    # top-dp on the same file: every prize decays, so below the TOP value; same seed, same plan
    inst = replace(inst, decay=2 * inst.uavs[0].budget)
    a, b = solve(inst, "top-dp", seed=0), solve(inst, "top-dp", seed=0)
    assert a.plan == b.plan and 0 < a.objective < res.objective
