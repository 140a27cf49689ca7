"""Pyomo backends: ``highs`` (contrib HiGHS interface) and ``pyomo:NAME`` (legacy SolverFactory).

Tiny instance (speed 1 m/s, lengths = times): a square 0-1-2-3 with the chord 1-3,
{0,1} = 10, {1,2} = 50, {0,3} = 10, {3,2} = 10, {1,3} = 20, weight 1 per direction. One UAV
0 -> 2 within 100 s: TAOP takes 0-3-1-2 (80 s, 3 pairs × 2 = 6) or 0-1-3-2 (40 s, also 6).
"""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import pytest

from taopdp.backends import get_backend
from taopdp.backends.pyomo_milp import SOLVER_OPTIONS, HighsBackend, PyomoBackend
from taopdp.errors import UnsupportedError
from taopdp.formulations import FORMULATIONS, get_formulation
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
