"""Pyomo backends: ``highs`` (contrib HiGHS interface) and ``pyomo:NAME`` (legacy SolverFactory).

Tiny instance (speed 1 m/s, lengths = times): a square 0-1-2-3 with the chord 1-3,
{0,1} = 10, {1,2} = 50, {0,3} = 10, {3,2} = 10, {1,3} = 20, weight 1 per direction. One UAV
0 -> 2 within 100 s: TAOP takes 0-3-1-2 (80 s, 3 pairs × 2 = 6) or 0-1-3-2 (40 s, also 6).
"""

from __future__ import annotations

import importlib.metadata
import random
import sys
from dataclasses import replace
from pathlib import Path

import pyomo.environ as pyo
import pytest
from brute_force import brute_force_optimum
from tiny_instances import random_instance

from taopdp.backends import get_backend
from taopdp.backends.pyomo_milp import SOLVER_OPTIONS, HighsBackend, PyomoBackend, build_model
from taopdp.errors import UnsupportedError
from taopdp.formulations import (
    FORMULATIONS,
    PAIR_ONCE,
    REPEATABLE,
    VERTEX_ONCE,
    PairProfit,
    RepeatedPairProfit,
    VertexPrize,
    compose,
    get_formulation,
)
from taopdp.instance import UAV, Instance, load_instance
from taopdp.network import Edge, Node, RoadNetwork
from taopdp.plan import SolutionStatus, SolveOptions, TerminationCondition
from taopdp.verify import verify_plan

LENGTHS = {(0, 1): 10.0, (1, 2): 50.0, (0, 3): 10.0, (3, 2): 10.0, (1, 3): 20.0}
SIOUX = Path(__file__).resolve().parents[2] / "instances" / "sioux.json"


def square(budget: float = 100.0, start: int = 0, end: int = 2) -> Instance:
    nodes = tuple(Node(i, float(x), float(y)) for i, (x, y) in enumerate([(0, 1), (1, 1), (1, 0), (0, 0)]))
    edges = []
    for (a, b), ln in LENGTHS.items():
        edges += [Edge(f"{a}-{b}", a, b, ln), Edge(f"{b}-{a}", b, a, ln)]
    net = RoadNetwork(nodes, tuple(edges), crs="xy")
    return Instance("square", net, (UAV("a", start, end, 1.0, budget),), (1.0,) * len(edges), decay=100.0)


def test_registry_and_metadata():
    b = get_backend("highs")
    assert isinstance(b, HighsBackend) and b.name == "highs" and b.available()
    assert b.version() == importlib.metadata.version("highspy")
    assert b.formulations == set(FORMULATIONS)          # top-dp too: no code names it
    p = get_backend("pyomo:appsi_highs")
    assert isinstance(p, PyomoBackend) and p.name == "pyomo:appsi_highs" and p.available()


def test_missing_solver_is_a_clear_error():
    b = PyomoBackend("no_such_solver_xyz")
    assert b.name == "pyomo:no_such_solver_xyz"
    assert not b.available()
    with pytest.raises(UnsupportedError, match="not available"):
        b.solve(square(), get_formulation("taop"))


@pytest.mark.parametrize("backend", ["highs", "pyomo:appsi_highs"])
@pytest.mark.parametrize("name", ["taop", "taop-dp", "otop-rv"])
def test_solve_fills_result(backend, name):
    inst, form = square(), get_formulation(name)
    res = get_backend(backend).solve(inst, form, SolveOptions(seed=3, threads=1, time_limit=20))
    assert res.termination is TerminationCondition.OPTIMAL and res.status is SolutionStatus.OPTIMAL
    assert verify_plan(inst, form, res.plan, res.objective).ok
    assert res.solver_objective == pytest.approx(res.objective, abs=1e-6)
    assert res.bound == pytest.approx(res.objective, abs=1e-5)
    assert res.seed == 3 and res.solver_version
    assert "HiGHS" in res.log
    if name == "taop":
        assert res.objective == pytest.approx(6.0)


@pytest.mark.parametrize("backend", ["highs", "pyomo:appsi_highs"])
def test_infeasible(backend):
    res = get_backend(backend).solve(square(budget=15.0), get_formulation("taop-dp"))
    assert res.termination is TerminationCondition.INFEASIBLE
    assert res.status is SolutionStatus.NO_SOLUTION
    assert res.plan is None and res.objective is None and res.bound is None


def test_closed_tour():
    inst, form = square(start=0, end=0), get_formulation("taop")
    res = get_backend("highs").solve(inst, form)
    # 0-1-2-3-0 (80 s) and its reverse collect 4 pairs = 8
    assert res.objective == pytest.approx(8.0)
    assert verify_plan(inst, form, res.plan).ok


@pytest.mark.parametrize("suffix", [".lp", ".mps"])
@pytest.mark.parametrize("variant", ["as-written", "strengthened"])
def test_export_model(tmp_path, suffix, variant):
    path = tmp_path / f"model{suffix}"
    res = get_backend("highs").solve(square(), get_formulation("taop-dp"),
                                     SolveOptions(export_model=str(path), model_variant=variant))
    assert res.termination is TerminationCondition.OPTIMAL
    text = path.read_text()
    assert "eq2_leave_start" in text and "eq11_z_lower" in text
    assert text.lstrip().startswith("\\* Source Pyomo") if suffix == ".lp" else "OBJSENSE" in text
    assert "max" in text.lower()


def test_export_rejects_other_formats(tmp_path):
    with pytest.raises(UnsupportedError, match=r"\.lp or \.mps"):
        get_backend("highs").solve(square(), get_formulation("taop"),
                                   SolveOptions(export_model=str(tmp_path / "model.nl")))


def test_option_mapping():
    opts = SolveOptions(time_limit=5, gap=0.01, threads=2, seed=7)
    assert PyomoBackend("cbc").solver_options(opts) == {"sec": 5, "ratioGap": 0.01, "threads": 2,
                                                         "randomCbcSeed": 7}
    assert PyomoBackend("glpk").solver_options(opts) == {"tmlim": 5, "mipgap": 0.01}
    # gap None -> 0 (exact reference optimum), unknown solver -> nothing mapped
    assert PyomoBackend("gurobi").solver_options(SolveOptions())["MIPGap"] == 0.0
    assert PyomoBackend("exotic").solver_options(opts) == {}
    assert set(SOLVER_OPTIONS) >= {"cbc", "glpk", "gurobi", "cplex", "scip", "highs"}


def test_time_limit_on_sioux():
    """As-written TAOP-DP on Sioux Falls does not close in 1 s: TIME_LIMIT, any plan verified."""
    inst, form = load_instance(SIOUX), get_formulation("taop-dp")
    res = get_backend("highs").solve(inst, form, SolveOptions(time_limit=1.0, threads=1))
    assert res.termination is TerminationCondition.TIME_LIMIT
    assert res.bound is not None
    if res.plan is not None:
        assert res.status is SolutionStatus.FEASIBLE
        assert verify_plan(inst, form, res.plan).ok
        assert res.bound >= res.objective - 1e-6


# Sioux Falls optima (instances/sioux.json), measured with both model variants and HiGHS 1.15.1;
# cross-checked against the other exact backends. As written, TAOP-DP takes ~3.5 min: only the
# strengthened model (seconds) is run here, plus as-written TAOP (~6 s).
SIOUX_OPTIMA = {"taop-dp": 19.82247445612459, "taop": 56.0, "otop-rv": 38.37917367995255}


@pytest.mark.slow
@pytest.mark.parametrize(("name", "variant"), [(n, "strengthened") for n in sorted(SIOUX_OPTIMA)]
                         + [("taop", "as-written")])
def test_sioux_optimum(name, variant):
    inst, form = load_instance(SIOUX), get_formulation(name)
    res = get_backend("highs").solve(inst, form, SolveOptions(model_variant=variant, threads=1))
    assert res.termination is TerminationCondition.OPTIMAL
    assert verify_plan(inst, form, res.plan, res.objective).ok
    assert res.objective == pytest.approx(SIOUX_OPTIMA[name], abs=1e-6)
    assert res.bound == pytest.approx(SIOUX_OPTIMA[name], abs=1e-5)


# -- the declared seam: top-dp, composed formulations, labels ---------------------------------------

def prized(uavs, decay: float = 100.0) -> Instance:
    """The square with vertex prizes {0: 1 (depot), 1: 5, 3: 4} and the given UAVs (speed 1)."""
    return replace(square(), uavs=tuple(uavs), decay=decay, prizes={0: 1.0, 1: 5.0, 3: 4.0})


@pytest.mark.parametrize("variant", ["as-written", "strengthened"])
@pytest.mark.parametrize(("uavs", "decay", "optimum", "routes"), [
    # 0 -> 2 within 100 s, prize p (1 - a / 100): 0-1-2 = 1 + 4.5 = 5.5, 0-3-2 = 1 + 3.6 = 4.6,
    # 0-1-3-2 = 1 + 5 (1 - 0.1) + 4 (1 - 0.3) = 8.3, 0-3-1-2 = 1 + 3.6 + 3.5 = 8.1
    ([UAV("a", 0, 2, 1.0, 100.0)], 100.0, 8.3, {(0, 1, 3, 2)}),
    # c = 25 s: 0-1-2 = 1 + 3 = 4 beats 0-1-3-2 = 1 + 3 + 4 (1 - 30/25) = 3.2 (a negative prize counts)
    ([UAV("a", 0, 2, 1.0, 100.0)], 25.0, 4.0, {(0, 1, 2)}),
    # two UAVs, budget 60, each vertex once: 0-1-2 + 0-3-2 = 1 + 4.5 + 3.6 (0-1-3-2 leaves b no path)
    ([UAV("a", 0, 2, 1.0, 60.0), UAV("b", 0, 2, 1.0, 60.0)], 100.0, 9.1, {(0, 1, 2), (0, 3, 2)}),
    # closed tour at 0, budget 25: 0-1-0 = 1 + 4.5 beats 0-3-0 = 4.6 and staying = 1
    ([UAV("a", 0, 0, 1.0, 25.0)], 100.0, 5.5, {(0, 1, 0)}),
    # budget 20 forces 0-3-2; c = 5 s: vertex 3 at 10 s is worth 4 (1 - 2) = -4, and it counts
    ([UAV("a", 0, 2, 1.0, 20.0)], 5.0, -3.0, {(0, 3, 2)}),
])
def test_top_dp(variant, uavs, decay, optimum, routes):
    inst, form = prized(uavs, decay), get_formulation("top-dp")
    res = get_backend("highs").solve(inst, form, SolveOptions(model_variant=variant))
    assert res.termination is TerminationCondition.OPTIMAL
    assert verify_plan(inst, form, res.plan, res.objective).ok
    assert res.objective == pytest.approx(optimum, abs=1e-6)
    assert res.solver_objective == pytest.approx(optimum, abs=1e-6)
    assert {r.vertices for r in res.plan.routes} == routes


@pytest.mark.parametrize("variant", ["as-written", "strengthened"])
def test_late_prize_counts_under_repeatable_visits(variant):
    """Two UAVs must both fly 0-3-2 (budget 20); c = 5 s: vertex 3 (reached at 10 s) is worth
    4 (1 - 10/5) = -4 once: the model must credit it although crediting nobody would pay more."""
    form = compose("prize-dp-rv", VertexPrize(decay=True), sharing=REPEATABLE)
    inst = prized([UAV("a", 0, 2, 1.0, 20.0), UAV("b", 0, 2, 1.0, 20.0)], decay=5.0)
    res = get_backend("highs").solve(inst, form, SolveOptions(model_variant=variant))
    assert res.objective == pytest.approx(-3.0) and res.solver_objective == pytest.approx(-3.0)


#: term sums the shipped formulations do not have, each against brute force
COMPOSED = [
    compose("dp+prize-dp", PairProfit(decay=True), VertexPrize(decay=True), sharing=PAIR_ONCE),
    compose("rv+prize-dp", RepeatedPairProfit(beta=0.8), VertexPrize(decay=True), sharing=REPEATABLE),
    compose("prize-dp+pairs", VertexPrize(decay=True), PairProfit(decay=False), sharing=VERTEX_ONCE),
    compose("prize-rv", VertexPrize(decay=False), sharing=REPEATABLE),
]


@pytest.mark.parametrize("variant", ["as-written", "strengthened"])
@pytest.mark.parametrize("form", COMPOSED, ids=lambda f: f.name)
def test_composed_equals_brute_force(form, variant):
    for seed in range(3):
        rng = random.Random(seed)
        inst = random_instance(rng, 6, 2)
        inst = replace(inst, prizes={v: float(rng.randint(0, 5)) for v in inst.network.node_ids})
        best = brute_force_optimum(inst, form)
        res = get_backend("highs").solve(inst, form, SolveOptions(model_variant=variant))
        if best is None:
            assert res.termination is TerminationCondition.INFEASIBLE, seed
            continue
        assert res.termination is TerminationCondition.OPTIMAL, (seed, res.message)
        assert verify_plan(inst, form, res.plan, res.objective).ok, seed
        assert res.objective == pytest.approx(best, abs=1e-6), seed
        assert res.solver_objective == pytest.approx(best, abs=1e-6), seed


def test_generic_names_without_labels():
    form = compose("dp+prize", PairProfit(decay=True), VertexPrize(decay=False), sharing=PAIR_ONCE)
    m = build_model(prized([UAV("a", 0, 2, 1.0, 100.0)]), form.declare())
    for name in ["leave_start", "enter_end", "flow", "subtour", "budget", "pair_once", "z_lower", "z_upper",
                 "visit_def", "credit_once"]:
        assert isinstance(getattr(m, name), pyo.Constraint), name
    assert isinstance(m.objective, pyo.Objective)


def test_one_hot_and_visits_do_not_clash():
    """RepeatedPairProfit's one-hot y and the visit variables y both exist (the second is renamed)."""
    form = compose("rv+prize", RepeatedPairProfit(beta=0.8), VertexPrize(decay=False), sharing=VERTEX_ONCE)
    m = build_model(prized([UAV("a", 0, 2, 1.0, 100.0)]), form.declare())
    assert m.y.dim() == 2 and m.y_2.dim() == 3 and hasattr(m, "q_onehot")


@pytest.mark.parametrize("name", ["taop-dp", "taop", "otop-rv", "top"])
@pytest.mark.parametrize("variant", ["as-written", "strengthened"])
def test_declared_labels_are_the_blocks(name, variant):
    """Every label a shipped formulation declares names a block of its model and its docstring."""
    form = get_formulation(name)
    decl = form.declare()
    m = build_model(prized([UAV("a", 0, 2, 1.0, 100.0)]), decl, variant)
    doc = sys.modules[type(form).__module__].__doc__
    for role, label in decl.labels:
        if role.startswith("z_") and not decl.objective[0].decay:
            continue                                   # TAOP has no z (eqs. 10-12)
        component = getattr(m, label)
        assert isinstance(component, pyo.Objective if role == "objective" else pyo.Constraint), label
        assert label in doc, label
    budget = dict(decl.labels).get("budget")
    if budget is None:                                  # OTOP-RV: eq. 22 bounds the arrival time at e_k
        assert "a[2,a]" in str(m.eq22_budget["a"].body)
        assert hasattr(m, "s_budget") == (variant == "strengthened") and not hasattr(m, "budget")


def test_unknown_row_role_is_rejected():
    decl = replace(get_formulation("taop").declare(), labels=(("budgets", "eq8"),))
    with pytest.raises(ValueError, match="unknown row role"):
        build_model(prized([UAV("a", 0, 2, 1.0, 100.0)]), decl)


def test_unknown_variant_rejected():
    with pytest.raises(ValueError, match="variant"):
        build_model(square(), get_formulation("taop").declare(), "loose")
