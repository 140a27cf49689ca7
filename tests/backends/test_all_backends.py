"""One suite over every registered backend × supported formulation (as Pyomo's solver tests).

Tiny instances whose optima are computed by hand in the comments; an infeasible instance; a closed
tour (start == end). Every returned plan must pass the independent verifier, exact backends must
hit the optimum, heuristics must never exceed it.
"""

from __future__ import annotations

import math

import pytest

from taopdp.backends import BACKENDS, get_backend
from taopdp.formulations import FORMULATIONS, get_formulation
from taopdp.instance import UAV, Instance
from taopdp.network import Edge, Node, RoadNetwork
from taopdp.plan import SolutionStatus, SolveOptions, TerminationCondition
from taopdp.verify import verify_plan

B08 = 0.5 ** 0.8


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


def top_points(m: int, budget: float) -> Instance:
    """Complete graph on 1 (0,0) start, 2 (5,3) prize 10, 3 (5,-3) prize 10, 4 (5,0) prize 3,
    5 (10,0) end; Euclidean lengths, speed 1."""
    pts = {1: (0, 0), 2: (5, 3), 3: (5, -3), 4: (5, 0), 5: (10, 0)}
    nodes = tuple(Node(i, float(x), float(y)) for i, (x, y) in pts.items())
    edges = tuple(Edge(f"{a}-{b}", a, b, math.dist(pts[a], pts[b])) for a in pts for b in pts if a != b)
    net = RoadNetwork(nodes, edges, crs="xy")
    uavs = tuple(UAV(f"u{k}", 1, 5, 1.0, budget) for k in range(m))
    return Instance("top5", net, uavs, (0.0,) * len(edges), prizes={2: 10.0, 3: 10.0, 4: 3.0})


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
]

_infeasible_arc = lambda: diamond([UAV("a", 1, 4, 1.0, 150.0)])  # noqa: E731  shortest 1->4 is 200 s
#: (case id, formulation, instance factory): no plan exists
INFEASIBLE = [(f"infeasible-{f}", f, _infeasible_arc) for f in ("taop", "taop-dp", "otop-rv")] + [
    ("infeasible-top", "top", lambda: top_points(1, 9.0)),   # start->end alone is 10 > 9
]


def backend_params(cases):
    """``(backend, formulation, *rest)`` for each registered backend and each case it supports."""
    return [pytest.param(name, case[1], *case[2:], id=f"{name}-{case[0]}")
            for name in BACKENDS for case in cases if case[1] in get_backend(name).formulations]


def test_every_backend_and_formulation_is_covered():
    """No registered backend or formulation escapes this suite."""
    covered = {(p.values[0], p.values[1]) for p in backend_params(CASES)}
    for name in BACKENDS:
        backend = get_backend(name)
        assert backend.available(), f"backend {name} is not available in the test environment"
        assert backend.formulations, name
        assert set(backend.formulations) <= set(FORMULATIONS)
        for f in backend.formulations:
            assert (name, f) in covered, f"no test case for {name} × {f}"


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
