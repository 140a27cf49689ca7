"""One suite over every registered backend × supported formulation (as Pyomo's solver tests).

Tiny instances whose optima are computed by hand in the comments; an infeasible instance; a closed
tour (start == end); renamed subclasses and composed formulations, which must solve exactly as the
formulation they copy; brute force over every plan of seeded random tiny instances. Every returned
plan must pass the independent verifier, exact backends must hit the optimum, heuristics must never
exceed it.
"""

from __future__ import annotations

import math
import random
import re
from dataclasses import dataclass, replace
from pathlib import Path

import pytest
from brute_force import brute_force_optimum
from tiny_instances import random_instance

from taopdp.backends import BACKENDS, get_backend
from taopdp.errors import UnsupportedError
from taopdp.formulations import (
    FORMULATIONS,
    PAIR_ONCE,
    REPEATABLE,
    VERTEX_ONCE,
    PairProfit,
    RepeatedPairProfit,
    Term,
    VertexPrize,
    compose,
    get_formulation,
)
from taopdp.instance import UAV, Instance
from taopdp.network import Edge, Node, RoadNetwork
from taopdp.plan import SolutionStatus, SolveOptions, TerminationCondition
from taopdp.verify import verify_plan

B08 = 0.5 ** 0.8
S34 = math.sqrt(34.0)


def diamond(uavs, weights13: float = 2.0) -> Instance:
    """1-2 (100 m), 2-4 (100), 1-3 (100), 3-4 (100), 2-3 (150), both directions, speed 1 m/s.

    Weights 1, except both directions of {1,3}: ``weights13``. c = 1000 s.
    """
    nodes = tuple(Node(i, float(i), 0.0) for i in (1, 2, 3, 4))
    pairs = [(1, 2, 100.0), (2, 4, 100.0), (1, 3, 100.0), (3, 4, 100.0), (2, 3, 150.0)]
    edges = []
    for a, b, ln in pairs:
        edges += [Edge(f"{a}-{b}", a, b, ln), Edge(f"{b}-{a}", b, a, ln)]
    net = RoadNetwork(nodes, tuple(edges), crs="xy")
    w = tuple(weights13 if {e.tail, e.head} == {1, 3} else 1.0 for e in edges)
    return Instance("diamond", net, tuple(uavs), w, decay=1000.0)


def top_points(m: int, budget: float, decay: float = 900.0) -> Instance:
    """Complete graph on 1 (0,0) start, 2 (5,3) prize 10, 3 (5,-3) prize 10, 4 (5,0) prize 3,
    5 (10,0) end; Euclidean lengths, speed 1; c = ``decay``."""
    pts = {1: (0, 0), 2: (5, 3), 3: (5, -3), 4: (5, 0), 5: (10, 0)}
    nodes = tuple(Node(i, float(x), float(y)) for i, (x, y) in pts.items())
    edges = tuple(Edge(f"{a}-{b}", a, b, math.dist(pts[a], pts[b])) for a in pts for b in pts if a != b)
    net = RoadNetwork(nodes, edges, crs="xy")
    uavs = tuple(UAV(f"u{k}", 1, 5, 1.0, budget) for k in range(m))
    return Instance("top5", net, uavs, (0.0,) * len(edges), prizes={2: 10.0, 3: 10.0, 4: 3.0}, decay=decay)


one = [UAV("a", 1, 4, 1.0, 350.0)]
two = [UAV("a", 1, 4, 1.0, 200.0), UAV("b", 1, 4, 1.0, 200.0)]
tour = [UAV("a", 1, 1, 1.0, 350.0)]

#: (case id, formulation, instance factory, optimum computed by hand)
CASES = [
    # one UAV 1->4, budget 350: 1-3-2-4 takes pairs {1,3}=4, {3,2}=2, {2,4}=2 -> 8
    ("one-taop", "taop", lambda: diamond(one), 8.0),
    # arrivals 100, 250, 350: (4 - 0.004*100) + (2 - 0.002*250) + (2 - 0.002*350) = 6.4
    ("one-taop-dp", "taop-dp", lambda: diamond(one), 6.4),
    ("one-otop-rv", "otop-rv", lambda: diamond(one), 8.0 * B08),
    # two UAVs 1->4, budget 200 (only 1-2-4 / 1-3-4): eq. 5 forces 1-3-4 + 1-2-4 = 6 + 4
    ("two-taop", "taop", lambda: diamond(two), 10.0),
    # (4 - 0.4 + 2 - 0.4) + (2 - 0.2 + 2 - 0.4) = 5.2 + 3.4
    ("two-taop-dp", "taop-dp", lambda: diamond(two), 8.6),
    # repeatable visits: both on 1-3-4 gives q = 1 on {1,3},{3,4}: 4 + 2 = 6 > 10 * 0.5^0.8 = 5.74
    ("two-otop-rv", "otop-rv", lambda: diamond(two), 6.0),
    # closed tour 1->1, budget 350: 1-3-2-1 = (4 - 0.4) + (2 - 0.5) + (2 - 0.7) = 6.4
    ("tour-taop-dp", "taop-dp", lambda: diamond(tour), 6.4),
    ("tour-taop", "taop", lambda: diamond(tour), 8.0),
    # 1-3-2-1 = 8 * 0.5^0.8 = 4.595 beats out-and-back 1-3-1 (q = 1 on {1,3}) = 4
    ("tour-otop-rv", "otop-rv", lambda: diamond(tour), 8.0 * B08),
    # TOP: budget 12 lets one UAV reach one prize-10 vertex (2*sqrt(34) = 11.66)
    ("top-1uav", "top", lambda: top_points(1, 12.0), 10.0),
    ("top-2uav", "top", lambda: top_points(2, 12.0), 20.0),
    # budget 18: 1-2-4-3-5 = 2*sqrt(34) + 6 = 17.66 collects 23
    ("top-long", "top", lambda: top_points(1, 18.0), 23.0),
    # TOP-DP, c = 20 s: a prize p reached at time a is worth p - p a / 20.
    # budget 12: 1-2-5 (|12| = |25| = sqrt 34) gives 10 - sqrt(34)/2 = 7.08 > 1-4-5: 3 - 0.15 * 5 = 2.25
    ("topdp-1uav", "top-dp", lambda: top_points(1, 12.0, decay=20.0), 10.0 - S34 / 2),
    ("topdp-2uav", "top-dp", lambda: top_points(2, 12.0, decay=20.0), 20.0 - S34),
    # budget 18: 1-2-4-3-5, arrivals s, s + 3, s + 6 (s = sqrt 34): 10 - s/2 + 3 - 0.15 (s + 3) + 10 - (s + 6)/2
    ("topdp-long", "top-dp", lambda: top_points(1, 18.0, decay=20.0), 19.55 - 1.15 * S34),
]

_infeasible_arc = lambda: diamond([UAV("a", 1, 4, 1.0, 150.0)])  # noqa: E731  shortest 1->4 is 200 s
#: (case id, formulation, instance factory): no plan exists
INFEASIBLE = [(f"infeasible-{f}", f, _infeasible_arc) for f in ("taop", "taop-dp", "otop-rv")] + [
    (f"infeasible-{f}", f, lambda: top_points(1, 9.0)) for f in ("top", "top-dp")   # start->end is 10 > 9
]


def backend_params(cases):
    """``(backend, formulation, *rest)`` for each registered backend and each case it supports."""
    return [pytest.param(name, case[1], *case[2:], id=f"{name}-{case[0]}")
            for name in BACKENDS for case in cases if case[1] in get_backend(name).formulations]


#: the backends that predate the declared seam solve every shipped formulation
ALL_FORMULATIONS = ("enum", "cpsat", "highs", "greedy")


def test_every_backend_and_formulation_is_covered():
    """No registered backend or formulation escapes this suite."""
    for name in ALL_FORMULATIONS:
        assert get_backend(name).formulations == set(FORMULATIONS), name
    covered = {(p.values[0], p.values[1]) for p in backend_params(CASES)}
    for name in BACKENDS:
        backend = get_backend(name)
        assert backend.available(), f"backend {name} is not available in the test environment"
        assert "top-dp" in backend.formulations, f"{name} does not solve top-dp (a declaration only)"
        for f in set(FORMULATIONS) - set(backend.formulations):      # refused with a reason, by term
            reason = backend.unsupported(get_formulation(f).declare())
            assert reason and ("term" in reason or "sharing" in reason), (name, f, reason)
        for f in backend.formulations:
            assert (name, f) in covered, f"no test case for {name} × {f}"


BACKEND_SOURCES = Path(__file__).resolve().parents[2] / "taopdp" / "backends"


@pytest.mark.parametrize("source", sorted(BACKEND_SOURCES.rglob("*.py")), ids=lambda p: p.name)
def test_no_backend_names_a_formulation(source):
    """Backends read declarations: no formulation name or formulation class appears in their code."""
    text = source.read_text()
    for name, cls in FORMULATIONS.items():
        assert f'"{name}"' not in text and f"'{name}'" not in text, f"{source.name} names formulation {name!r}"
        assert not re.search(rf"\b{cls.__name__}\b", text), f"{source.name} refers to class {cls.__name__}"


@pytest.mark.parametrize(("backend", "formulation", "make", "optimum"), backend_params(CASES))
def test_known_optimum(backend, formulation, make, optimum):
    inst = make()
    b = get_backend(backend)
    form = get_formulation(formulation)
    res = b.solve(inst, form, SolveOptions(seed=1, time_limit=60))
    assert res.plan is not None, res.message
    verdict = verify_plan(inst, form, res.plan, res.objective)
    assert verdict.ok, verdict.violations
    if b.exact:
        assert res.termination is TerminationCondition.OPTIMAL
        assert res.status is SolutionStatus.OPTIMAL
        assert res.objective == pytest.approx(optimum, abs=1e-6)
        assert res.bound is not None and res.bound >= optimum - 1e-4
    else:
        assert res.objective <= optimum + 1e-9


@pytest.mark.parametrize(("backend", "formulation", "make"), backend_params(INFEASIBLE))
def test_infeasible_is_reported_not_raised(backend, formulation, make):
    res = get_backend(backend).solve(make(), get_formulation(formulation), SolveOptions(time_limit=60))
    assert res.termination is TerminationCondition.INFEASIBLE
    assert res.status is SolutionStatus.NO_SOLUTION
    assert res.plan is None and res.objective is None


@pytest.mark.parametrize("order", [("highspy", "ortools.sat.python.cp_model"),
                                   ("ortools.sat.python.cp_model", "highspy")])
def test_highs_and_ortools_load_in_one_process(order):
    """highspy and ortools each ship a libhighs.so.1; with mismatched versions whichever loads second
    fails with an undefined symbol. pyproject pins highspy to the HiGHS that ortools bundles."""
    import subprocess
    import sys

    code = "; ".join(f"import {m}" for m in order)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-500:]


SIOUX = __import__("pathlib").Path(__file__).resolve().parents[2] / "instances" / "sioux.json"


def _sioux_agreement(formulation, others):
    from taopdp.instance import load_instance

    inst, form = load_instance(SIOUX), get_formulation(formulation)
    ref = get_backend("enum").solve(inst, form, SolveOptions(threads=1))
    assert ref.termination is TerminationCondition.OPTIMAL
    for name, variant in others:
        res = get_backend(name).solve(inst, form, SolveOptions(threads=1, model_variant=variant, seed=0))
        assert verify_plan(inst, form, res.plan, res.objective).ok
        if name == "greedy":
            assert res.objective <= ref.objective + 1e-9
            continue
        assert res.termination is TerminationCondition.OPTIMAL, (name, variant, res.message)
        # CP-SAT is optimal within 2 E of its integer time/weight resolution (see its docstring)
        tol = 2 * res.info["error_bound"] if name == "cpsat" else 1e-6
        assert res.objective == pytest.approx(ref.objective, abs=tol), (name, variant)
        assert res.bound >= ref.objective - tol and ref.bound >= res.objective - 1e-6


@pytest.mark.parametrize("formulation", ["taop-dp", "taop", "otop-rv"])
def test_sioux_exact_backends_agree(formulation):
    """enum, cpsat and the strengthened reference MILP find the same Sioux Falls optimum."""
    _sioux_agreement(formulation, [("cpsat", "as-written"), ("highs", "strengthened"), ("greedy", "as-written")])


@pytest.mark.slow
@pytest.mark.parametrize("formulation", ["taop-dp", "taop"])
def test_sioux_as_written_milp_agrees(formulation):
    """The paper's MILP exactly as written (minutes with HiGHS) reaches the same optimum."""
    _sioux_agreement(formulation, [("highs", "as-written")])


def test_greedy_within_one_percent_on_sioux_taop_dp():
    from taopdp.instance import load_instance

    inst, form = load_instance(SIOUX), get_formulation("taop-dp")
    opt = get_backend("enum").solve(inst, form).objective
    for seed in range(3):
        assert get_backend("greedy").solve(inst, form, SolveOptions(seed=seed)).objective >= 0.99 * opt


# -- the declared seam: renamed subclasses, composed formulations, unsupported terms -------------

def _renamed(name: str):
    """``class Renamed(Shipped): name = "renamed-..."``, as docs/extending.md shows a user doing."""
    cls = FORMULATIONS[name]
    return type(f"Renamed{cls.__name__}", (cls,), {"name": f"renamed-{name}"})()


def _tol(res) -> float:
    # CP-SAT is optimal within 2 E of its integer time/weight resolution (see its docstring)
    return 2 * res.info.get("error_bound", 0.0) + 1e-6


def _check(backend: str, inst, form, optimum: float) -> None:
    b = get_backend(backend)
    res = b.solve(inst, form, SolveOptions(seed=1, time_limit=60))
    assert res.plan is not None, res.message
    verdict = verify_plan(inst, form, res.plan, res.objective)
    assert verdict.ok, verdict.violations
    assert res.formulation == form.name
    if b.exact:
        assert res.termination is TerminationCondition.OPTIMAL, res.message
        assert res.objective == pytest.approx(optimum, abs=_tol(res))
        assert res.bound >= optimum - _tol(res)
    else:
        assert res.objective <= optimum + 1e-9


@pytest.mark.parametrize(("backend", "formulation", "make", "optimum"), backend_params(CASES))
def test_renamed_subclass_solves_like_its_parent(backend, formulation, make, optimum):
    """Following docs/extending.md literally (a subclass with a new name) changes nothing."""
    _check(backend, make(), _renamed(formulation), optimum)


#: composed formulations equal to shipped ones (same terms, no class)
COMPOSED = {
    "taop-dp": compose("my-dp", PairProfit(decay=True), sharing=PAIR_ONCE),
    "taop": compose("my-taop", PairProfit(decay=False), sharing=PAIR_ONCE),
    "otop-rv": compose("my-rv", RepeatedPairProfit(beta=0.8), sharing=REPEATABLE),
    "top": compose("my-top", VertexPrize(decay=False), sharing=VERTEX_ONCE),
    "top-dp": compose("my-top-dp", VertexPrize(decay=True), sharing=VERTEX_ONCE),
}


@pytest.mark.parametrize(("backend", "formulation", "make", "optimum"), backend_params(CASES))
def test_composed_formulation_solves_like_the_shipped_one(backend, formulation, make, optimum):
    _check(backend, make(), COMPOSED[formulation], optimum)


@dataclass(frozen=True)
class EdgeCount(Term):
    """A term no backend knows: one point per traversed edge."""

    def route_values(self, instance, walks):
        return {uid: float(len(wk.edges)) for uid, wk in walks.items()}

    def describe(self) -> str:
        return "one point per edge"


@pytest.mark.parametrize("backend", list(BACKENDS))
def test_unknown_term_gives_a_clear_error(backend):
    form = compose("edge-count", EdgeCount(), sharing=PAIR_ONCE)
    with pytest.raises(UnsupportedError, match=r"EdgeCount.*backends that can: none"):
        get_backend(backend).solve(diamond(one), form)


# -- brute force over every plan of random tiny instances -----------------------------------------

#: declarations checked against brute force: the shipped ones and term combinations
RANDOM_FORMULATIONS = {
    **{name: get_formulation(name) for name in FORMULATIONS},
    "dp+prize": compose("dp+prize", PairProfit(decay=True), VertexPrize(decay=True), sharing=PAIR_ONCE),
    "taop-rv": compose("taop-rv", PairProfit(decay=False), sharing=REPEATABLE),
    "prize-rv": compose("prize-rv", VertexPrize(decay=False), sharing=REPEATABLE),
}


def _random_case(seed: int, node_based: bool):
    rng = random.Random(seed)
    inst = random_instance(rng, 5 if node_based else 6, 2, node_based=node_based)
    if not inst.prizes:                          # arc instances: prizes too, for the mixed terms
        inst = replace(inst, prizes={v: float(rng.randint(0, 5)) for v in inst.network.node_ids})
    return inst


@pytest.mark.parametrize("backend", [b for b in BACKENDS if get_backend(b).exact])
@pytest.mark.parametrize("key", list(RANDOM_FORMULATIONS))
def test_exact_backends_match_brute_force(backend, key):
    """On 6 seeded random instances, every exact backend that accepts the declaration reaches the
    optimum that brute force over all plans finds (or refuses it with a clear error)."""
    form = RANDOM_FORMULATIONS[key]
    b = get_backend(backend)
    node = form.sharing.vertex_once and not form.sharing.pair_once
    if b.unsupported(form.declare()) is not None:
        with pytest.raises(UnsupportedError, match="backends that can"):
            b.solve(_random_case(0, node), form)
        return
    for seed in range(6):
        inst = _random_case(seed, node)
        best = brute_force_optimum(inst, form)
        res = b.solve(inst, form, SolveOptions(seed=0, time_limit=60))
        if best is None:
            assert res.plan is None and res.termination is TerminationCondition.INFEASIBLE, (seed, res.message)
            continue
        assert res.termination is TerminationCondition.OPTIMAL, (seed, res.message)
        assert verify_plan(inst, form, res.plan, res.objective).ok, seed
        assert res.objective == pytest.approx(best, abs=_tol(res)), seed
        assert res.bound >= best - _tol(res), seed


def test_every_declaration_has_an_exact_backend():
    """Each declaration of the brute-force suite is solved exactly by at least two backends."""
    for key, form in RANDOM_FORMULATIONS.items():
        exact = [n for n in BACKENDS if get_backend(n).exact and get_backend(n).unsupported(form.declare()) is None]
        assert len(exact) >= 2, (key, exact)
