"""Reference Pyomo MILPs compiled from declarations: named blocks, conventions, and optima on
hand-solved tiny instances.

The square instance (speed 1 m/s, so lengths are times; c = 100 s, d = w / 100):

    0 --10-- 1          pair values W = w_ij + w_ji:
    |  \\     |            {0,1}: 1 (w01 = 1, w10 = 0)      {1,2}: 5 (3 + 2)
    10   20  50           {0,3}: 3 (2 + 1)                 {3,2}: 2 (1.5 + 0.5)
    |      \\ |            {1,3}: 0.5 (w13 = 0.5, w31 = 0)
    3 --10-- 2

Simple paths 0 -> 2 (time, TAOP value): 0-1-2 (60, 6), 0-3-2 (20, 5), 0-1-3-2 (40, 3.5),
0-3-1-2 (80, 8.5). TAOP-DP values, each pair contributing W (1 - z / c) with z = arrival at its
far end:
    0-1-2   : 1(1 - 0.1) + 5(1 - 0.6)                  = 0.9 + 2.0        = 2.9
    0-3-2   : 3(1 - 0.1) + 2(1 - 0.2)                  = 2.7 + 1.6        = 4.3
    0-1-3-2 : 0.9 + 0.5(1 - 0.3) + 2(1 - 0.4)          = 0.9 + 0.35 + 1.2 = 2.45
    0-3-1-2 : 2.7 + 0.35 + 5(1 - 0.8)                  = 2.7 + 0.35 + 1.0 = 4.05
Closed tours 0 -> 0: 0-1-3-0 (40): 0.9 + 0.35 + 3(1 - 0.4) = 3.05; 0-3-1-0 (40): 2.7 + 0.35 +
1(1 - 0.4) = 3.65; 0-1-2-3-0 (80): 0.9 + 2.0 + 2(1 - 0.7) + 3(1 - 0.8) = 4.1; 0-3-2-1-0 (80):
2.7 + 1.6 + 5(1 - 0.7) + 1(1 - 0.8) = 6.0.
"""

from __future__ import annotations

import importlib
import math

import pyomo.environ as pyo
import pytest
from brute_force import brute_force_optimum

from taopdp.backends.pyomo_milp import HighsBackend, build_model
from taopdp.formulations import get_formulation
from taopdp.instance import UAV, Instance
from taopdp.network import Edge, Node, RoadNetwork
from taopdp.plan import SolutionStatus, SolveOptions, TerminationCondition
from taopdp.verify import verify_plan

B08 = 0.5 ** 0.8
VARIANTS = ("as-written", "strengthened")
WEIGHTS = {(0, 1): 1.0, (1, 0): 0.0, (1, 2): 3.0, (2, 1): 2.0, (0, 3): 2.0, (3, 0): 1.0,
           (3, 2): 1.5, (2, 3): 0.5, (1, 3): 0.5, (3, 1): 0.0}
LENGTHS = {(0, 1): 10.0, (1, 2): 50.0, (0, 3): 10.0, (3, 2): 10.0, (1, 3): 20.0}


def square(uavs, decay: float = 100.0, prizes: dict | None = None) -> Instance:
    nodes = tuple(Node(i, float(x), float(y)) for i, (x, y) in enumerate([(0, 1), (1, 1), (1, 0), (0, 0)]))
    edges = []
    for (a, b), ln in LENGTHS.items():
        edges += [Edge(f"{a}-{b}", a, b, ln), Edge(f"{b}-{a}", b, a, ln)]
    net = RoadNetwork(nodes, tuple(edges), crs="xy")
    w = tuple(WEIGHTS[e.tail, e.head] for e in edges)
    return Instance("square", net, tuple(uavs), w, decay=decay, prizes=prizes or {})


def model(name, inst, variant="as-written"):
    """The compiled reference MILP of the shipped formulation ``name``."""
    return build_model(inst, get_formulation(name).declare(), variant)


def solve(inst, name, variant="as-written", **params):
    form = get_formulation(name, **params)
    res = HighsBackend().solve(inst, form, SolveOptions(model_variant=variant, time_limit=30))
    if res.plan is not None:
        verdict = verify_plan(inst, form, res.plan, res.objective)
        assert verdict.ok, verdict.violations
        assert res.solver_objective == pytest.approx(res.objective, abs=1e-6)
    return res


# -- model structure ---------------------------------------------------------------------------

P1_BLOCKS = ["eq2_leave_start", "eq3_enter_end", "eq4_flow", "eq5_pair_once", "eq7_subtour", "eq8_budget"]


@pytest.mark.parametrize("variant", VARIANTS)
def test_taop_dp_named_blocks(variant):
    m = model("taop-dp", square([UAV("a", 0, 2, 1.0, 100.0)]), variant)
    for name in P1_BLOCKS + ["eq11_z_lower", "eq12_z_upper"]:
        assert isinstance(getattr(m, name), pyo.Constraint), name
        num = name.split("_")[0][2:]
        assert f"eq. {num}" in getattr(m, name).doc
    assert isinstance(m.eq1_objective, pyo.Objective) and m.eq1_objective.sense == pyo.maximize
    # eqs. 6, 9, 10 are domains
    assert all(v.domain is pyo.Binary for v in m.x.values())
    assert all(v.lb is not None and v.lb >= 0 for v in m.a.values())
    assert all(v.lb is not None and v.lb >= 0 for v in m.z.values())
    assert len(m.eq5_pair_once) == 5                       # one row per undirected pair
    doc = importlib.import_module("taopdp.formulations.taop_dp").__doc__
    for name in P1_BLOCKS + ["eq1_objective", "eq11_z_lower", "eq12_z_upper", "eq. 6", "eq. 9", "eq. 10"]:
        assert name in doc, name


def test_taop_has_no_decay_term():
    m = model("taop", square([UAV("a", 0, 2, 1.0, 100.0)]))
    for name in P1_BLOCKS:
        assert isinstance(getattr(m, name), pyo.Constraint), name
    assert not hasattr(m, "z") and not hasattr(m, "eq11_z_lower")


@pytest.mark.parametrize("variant", VARIANTS)
def test_otop_rv_named_blocks(variant):
    m = model("otop-rv", square([UAV("a", 0, 2, 1.0, 100.0)]), variant)
    for name in ["eq17_leave_start", "eq18_enter_end", "eq19_flow", "eq20_q_def", "eq21_subtour",
                 "eq22_budget"]:
        assert isinstance(getattr(m, name), pyo.Constraint), name
    assert isinstance(m.eq16_objective, pyo.Objective)
    assert hasattr(m, "q_onehot" if variant == "as-written" else "q_increments")
    assert not hasattr(m, "eq5_pair_once")


def test_top_named_blocks():
    m = model("top", square([UAV("a", 0, 2, 1.0, 100.0)], prizes={1: 1.0}))
    for name in ["leave_start", "enter_end", "flow", "subtour", "eq8_budget", "visit_def", "visit_once"]:
        assert isinstance(getattr(m, name), pyo.Constraint), name


def test_as_written_big_m_and_fixed_arcs():
    inst = square([UAV("a", 0, 2, 2.0, 100.0)])
    m = model("taop-dp", inst)
    # t = length / speed; M = T + max t = 100 + 50 / 2
    assert pyo.value(m.t[1, 2, "a"]) == pytest.approx(25.0)
    assert {pyo.value(m.M[i, j, k]) for (i, j, k) in m.M} == {125.0}
    for i, j in m.E:
        fixed = j == 0 or i == 2          # entering s, leaving e
        assert m.x[i, j, "a"].fixed == fixed
    assert len(m.Kc) == 0


def test_strengthened_bounds_and_per_arc_m():
    inst = square([UAV("a", 0, 2, 1.0, 100.0)])
    aw = model("taop-dp", inst, "as-written")
    st = model("taop-dp", inst, "strengthened")
    assert st.a[0, "a"].ub == 0.0
    assert st.a[1, "a"].lb == pytest.approx(10.0)      # shortest 0 -> 1
    assert st.a[1, "a"].ub == pytest.approx(70.0)      # 100 - shortest 1 -> 2 (via 3)
    for idx in aw.M:
        assert pyo.value(st.M[idx]) <= pyo.value(aw.M[idx]) + 1e-9
    assert hasattr(st, "s_indegree") and hasattr(st, "s_time_flow") and hasattr(st, "s_z_min")


def test_unknown_variant_rejected():
    with pytest.raises(ValueError, match="variant"):
        model("taop", square([UAV("a", 0, 2, 1.0, 100.0)]), "loose")


def test_closed_tour_has_sink_copy_and_stay():
    m = model("taop-dp", square([UAV("a", 0, 0, 1.0, 100.0)]))
    assert list(m.Kc) == ["a"] and "a" in m.stay and "a" in m.a_end
    assert not any(v.fixed for v in m.x.values())
    # the MTZ row of an arc into s uses the copy's time, not a[s]
    body = str(m.eq7_subtour[1, 0, "a"].body)
    assert "a_end" in body


# -- optima checked by hand ----------------------------------------------------------------------

ONE = [UAV("a", 0, 2, 1.0, 100.0)]


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize(("name", "uavs", "decay", "optimum", "route"), [
    ("taop", ONE, 100.0, 8.5, (0, 3, 1, 2)),
    ("taop-dp", ONE, 100.0, 4.3, (0, 3, 2)),
    ("otop-rv", ONE, 100.0, 8.5 * B08, (0, 3, 1, 2)),
    # budget 70 rules out 0-3-1-2 (80 s): TAOP takes 0-1-2 (6)
    ("taop", [UAV("a", 0, 2, 1.0, 70.0)], 100.0, 6.0, (0, 1, 2)),
    # c = 1000: decay is small, 0-3-1-2 = 8.5 - (3*10 + 0.5*30 + 5*80)/1000 = 8.055 beats 0-1-2
    ("taop-dp", ONE, 1000.0, 8.055, (0, 3, 1, 2)),
])
def test_single_uav_optimum(variant, name, uavs, decay, optimum, route):
    res = solve(square(uavs, decay), name, variant)
    assert res.termination is TerminationCondition.OPTIMAL and res.status is SolutionStatus.OPTIMAL
    assert res.objective == pytest.approx(optimum, abs=1e-6)
    assert res.plan.route("a").vertices == route
    assert res.bound >= optimum - 1e-6


@pytest.mark.parametrize("variant", VARIANTS)
def test_two_uavs_pair_once(variant):
    # pair-disjoint 0->2 paths: only {0-1-2, 0-3-2}; TAOP 6 + 5, TAOP-DP 2.9 + 4.3
    two = [UAV("a", 0, 2, 1.0, 100.0), UAV("b", 0, 2, 1.0, 100.0)]
    assert solve(square(two), "taop", variant).objective == pytest.approx(11.0)
    res = solve(square(two), "taop-dp", variant)
    assert res.objective == pytest.approx(7.2)
    assert {r.vertices for r in res.plan.routes} == {(0, 1, 2), (0, 3, 2)}


@pytest.mark.parametrize("variant", VARIANTS)
def test_otop_rv_repeatable_visits(variant):
    # budget 20: both UAVs must fly 0-3-2; q = 1 on {0,3} and {3,2}: 3 * 1 + 2 * 1 = 5
    two = [UAV("a", 0, 2, 1.0, 20.0), UAV("b", 0, 2, 1.0, 20.0)]
    res = solve(square(two), "otop-rv", variant)
    assert res.objective == pytest.approx(5.0)
    # beta = 0.5 on one UAV over 0-3-1-2: 8.5 * 0.5^0.5
    res = solve(square(ONE), "otop-rv", variant, beta=0.5)
    assert res.objective == pytest.approx(8.5 * 0.5 ** 0.5)


@pytest.mark.parametrize("variant", VARIANTS)
def test_closed_tour(variant):
    res = solve(square([UAV("a", 0, 0, 1.0, 100.0)]), "taop-dp", variant)
    assert res.objective == pytest.approx(6.0)
    assert res.plan.route("a").vertices == (0, 3, 2, 1, 0)
    res = solve(square([UAV("a", 0, 0, 1.0, 50.0)]), "taop-dp", variant)
    assert res.objective == pytest.approx(3.65)
    assert res.plan.route("a").vertices == (0, 3, 1, 0)
    # c = 5 s: every edge costs more than it brings -> stay at 0 (route (0,), objective 0)
    res = solve(square([UAV("a", 0, 0, 1.0, 100.0)], decay=5.0), "taop-dp", variant)
    assert res.plan.route("a").vertices == (0,) and res.objective == 0.0
    # OTOP-RV, budget 25: out and back on {0,3} gives q = 1: 3 * 1^0.8 = 3 > 1 (on {0,1})
    res = solve(square([UAV("a", 0, 0, 1.0, 25.0)]), "otop-rv", variant)
    assert res.objective == pytest.approx(3.0)
    assert res.plan.route("a").vertices == (0, 3, 0)
    # TAOP forbids out-and-back (eq. 5): budget 25 leaves only staying
    res = solve(square([UAV("a", 0, 0, 1.0, 25.0)]), "taop", variant)
    assert res.plan.route("a").vertices == (0,)


@pytest.mark.parametrize("variant", VARIANTS)
def test_top(variant):
    prizes = {0: 1.0, 1: 5.0, 3: 4.0}                  # 0 is a depot: its prize is always collected
    res = solve(square(ONE, prizes=prizes), "top", variant)
    assert res.objective == pytest.approx(10.0)
    # budget 20: only 0-3-2
    res = solve(square([UAV("a", 0, 2, 1.0, 20.0)], prizes=prizes), "top", variant)
    assert res.objective == pytest.approx(5.0) and res.plan.route("a").vertices == (0, 3, 2)
    # two UAVs, budget 60: 0-1-2 and 0-3-2, each vertex once
    two = [UAV("a", 0, 2, 1.0, 60.0), UAV("b", 0, 2, 1.0, 60.0)]
    assert solve(square(two, prizes=prizes), "top", variant).objective == pytest.approx(10.0)
    # closed tour at 0, budget 25: out and back 0-1-0 (20 s) collects 1 + 5
    res = solve(square([UAV("a", 0, 0, 1.0, 25.0)], prizes=prizes), "top", variant)
    assert res.objective == pytest.approx(6.0) and res.plan.route("a").vertices == (0, 1, 0)


@pytest.mark.parametrize("variant", VARIANTS)
def test_infeasible(variant):
    # shortest 0 -> 2 is 20 s
    for name in ("taop", "taop-dp", "otop-rv", "top"):
        res = HighsBackend().solve(square([UAV("a", 0, 2, 1.0, 15.0)]), get_formulation(name),
                                   SolveOptions(model_variant=variant))
        assert res.termination is TerminationCondition.INFEASIBLE, name
        assert res.plan is None and res.objective is None and res.bound is None


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("name", ["taop", "taop-dp", "otop-rv", "top"])
def test_matches_brute_force(variant, name):
    """Two UAVs with different speeds, one closed tour, asymmetric weights: MILP = enumeration."""
    uavs = [UAV("a", 0, 2, 1.0, 70.0), UAV("b", 3, 3, 2.0, 90.0)]
    inst = square(uavs, decay=60.0, prizes={1: 2.0, 2: 1.0, 0: 3.0})
    form = get_formulation(name)
    best = brute_force_optimum(inst, form)
    res = solve(inst, name, variant)
    assert best is not None and math.isclose(res.objective, best, abs_tol=1e-6), (res.plan, best)


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("name", ["otop-rv", "top"])
def test_detached_zero_length_cycle_is_cut(variant, name):
    """A zero-length pair {3,4} off the only feasible route 0-1-2: MTZ alone would let x fly 3-4-3."""
    nodes = tuple(Node(i, float(i), 0.0) for i in range(5))
    pairs = [(0, 1, 10.0), (1, 2, 10.0), (1, 3, 10.0), (3, 4, 0.0)]
    edges = []
    for a, b, ln in pairs:
        edges += [Edge(f"{a}-{b}", a, b, ln), Edge(f"{b}-{a}", b, a, ln)]
    net = RoadNetwork(nodes, tuple(edges), crs="xy")
    w = tuple(10.0 if {e.tail, e.head} == {3, 4} else 1.0 for e in edges)
    inst = Instance("zero", net, (UAV("a", 0, 2, 1.0, 20.0),), w, prizes={3: 5.0, 4: 5.0, 1: 1.0})
    res = solve(inst, name, variant)
    assert res.plan.route("a").vertices == (0, 1, 2)
    assert res.objective == pytest.approx(2 * 2 * B08 if name == "otop-rv" else 1.0)
